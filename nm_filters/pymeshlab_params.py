"""pymeshlab's own filters run through nm_filters: old names, and parameters checked against
pymeshlab's declarations before pymeshlab sees them.

pymeshlab declares each parameter's type (``pymeshlab.print_filter_parameter_list``), but it
does not stop every bad value: ``targetfacenum=-1`` on quadric decimation, a NaN
``targetperc`` or a mesh id that does not exist kill the interpreter (SIGBUS, SIGSEGV), and
NaN smoothing weights give NaN coordinates. :func:`check_parameters` refuses, with a
:class:`~nm_filters.errors.ParameterError` naming the filter and the parameter:

* a name the filter does not take (with "did you mean");
* a value of another type than pymeshlab declares: ``int`` (a whole number, not a bool, in
  C's 32-bit range), ``float`` (a real number within float32's range), ``bool``, ``str`` (an
  enumeration also takes its index, as in ``.mlx`` files), ``PercentageValue`` (a
  ``PercentageValue`` or ``PureValue``), 3-vectors and 4 × 4 matrices;
* NaN or infinite numbers, anywhere;
* **a negative value for an integer parameter whose pymeshlab default is >= 0** (counts,
  iterations, sizes: pymeshlab declares them only as ``int``), and a mesh id (an integer
  parameter named ``...mesh``) that is not a mesh of the MeshSet.

Bounds of pymeshlab's "bounded" floats are not checked: pymeshlab computes some of them on
the mesh and clamps values to them itself.

Scripts written before pymeshlab 2022.2 used other filter names (``laplacian_smooth``);
:func:`current_name` maps them through pymeshlab's own table ``keys.txt`` with a
``DeprecationWarning`` naming the new filter.

The declarations are read lazily, one filter at a time, from pymeshlab's own printout
(about 0.5 ms each) and cached.

Examples
--------
>>> check_parameters("meshing_decimation_quadric_edge_collapse", {"targetfacenum": -1})
Traceback (most recent call last):
...
nm_filters.errors.ParameterError: meshing_decimation_quadric_edge_collapse: parameter 'targetfacenum': -1 is negative; pymeshlab's default is 6 (a count or size), so it must be >= 0
"""

from __future__ import annotations

import ctypes
import math
import numbers
import os
import re
import sys
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from .errors import NMFilterWarning, ParameterError, short_repr, suggest, warn

__all__ = ["Declared", "declared_parameters", "check_parameters", "current_name", "renames",
           "plain", "RenamedFilterWarning"]

_INT32 = (-2**31, 2**31 - 1)
_FLOAT32_MAX = float(np.finfo(np.float32).max)
_LINE = re.compile(r"^\t(\w+) : (.+?) = (.*)$")


class RenamedFilterWarning(NMFilterWarning, DeprecationWarning):
    """A filter was named as before pymeshlab 2022.2; the message names the new filter."""


@dataclass(frozen=True)
class Declared:
    """One parameter as pymeshlab declares it: ``kind`` is ``int``, ``float``, ``bool``, ``str``,
    ``percent``, ``vector3``, ``matrix44``, ``color`` or ``other``; ``default`` is pymeshlab's
    printed default (computed on a 1 × 1 × 1 cube)."""

    name: str
    kind: str
    default: str


def _kind(text: str) -> str:
    text = text.strip()
    if text.startswith("float"):
        return "float"
    if text.startswith("numpy.ndarray"):
        return "matrix44" if "4, 4" in text else "vector3"
    return {"int": "int", "bool": "bool", "str": "str", "PercentageValue": "percent",
            "Color": "color"}.get(text, "other")


def _printed(filter_name: str) -> str:
    """What ``pymeshlab.print_filter_parameter_list`` prints (from C++, on file descriptor 1)."""
    import pymeshlab
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with tempfile.TemporaryFile() as capture:
            os.dup2(capture.fileno(), 1)
            try:
                pymeshlab.print_filter_parameter_list(filter_name)
            finally:
                _flush_c_stdout()
                os.dup2(saved, 1)
            capture.seek(0)
            return capture.read().decode("utf-8", "replace")
    finally:
        os.close(saved)


def _flush_c_stdout() -> None:
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no C library handle: pymeshlab's own flush has to do
        pass


@lru_cache(maxsize=None)
def declared_parameters(filter_name: str) -> dict:
    """pymeshlab's declared parameters of one of its filters, by name (read once, cached).

    Examples
    --------
    >>> declared_parameters("apply_coord_laplacian_smoothing")["stepsmoothnum"]
    Declared(name='stepsmoothnum', kind='int', default='3')
    """
    found = {}
    for line in _printed(filter_name).splitlines():
        match = _LINE.match(line)
        if match:
            name, kind, default = match.groups()
            found[name] = Declared(name, _kind(kind), default.strip())
    return found


def check_parameters(filter_name: str, params: dict, ms=None) -> None:
    """Refuse parameters of a pymeshlab filter that pymeshlab would misread or crash on.

    Parameters
    ----------
    filter_name : str
        A pymeshlab filter (its current name).
    params : dict
        The keyword arguments for ``MeshSet.apply_filter``; :class:`nm_filters.pipelines.pipeline.Percent`
        and ``Absolute`` are taken as pymeshlab's ``PercentageValue`` and ``PureValue``.
    ms : pymeshlab.MeshSet, optional
        When given, mesh-id parameters must name one of its meshes.

    Raises
    ------
    ParameterError

    Examples
    --------
    >>> check_parameters("apply_coord_laplacian_smoothing", {"stepsmoothnum": 2})
    >>> check_parameters("apply_coord_laplacian_smoothing", {"iteration": 2})
    Traceback (most recent call last):
    ...
    nm_filters.errors.ParameterError: apply_coord_laplacian_smoothing: parameter 'iteration': unknown parameter; this filter takes stepsmoothnum, boundary, cotangentweight, selected
    """
    declared = declared_parameters(filter_name)
    for name, value in params.items():
        if name not in declared:
            close = suggest(name, declared)
            raise ParameterError(filter_name, "unknown parameter; " + (
                "did you mean " + " or ".join(repr(c) for c in close) + "?" if close else
                "this filter takes " + (", ".join(declared) or "no parameters")), name)
        problem = _problem(declared[name], value, ms)
        if problem:
            raise ParameterError(filter_name, problem, name)


def _problem(declared: Declared, value, ms) -> str | None:
    kind = declared.kind
    if kind == "int":
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
            return f"expected a whole number (pymeshlab declares int), got {value!r}"
        value = int(value)
        if not _INT32[0] <= value <= _INT32[1]:
            return f"{short_repr(value)} does not fit pymeshlab's 32-bit int"
        if value < 0 and _number(declared.default) is not None and _number(declared.default) >= 0:
            return (f"{value} is negative; pymeshlab's default is {declared.default} (a count or size), "
                    "so it must be >= 0")
        if declared.name.endswith("mesh") and ms is not None and not ms.mesh_id_exists(value):
            return f"no mesh with id {value} in the MeshSet (ids: {_mesh_ids(ms)})"
        return None
    if kind == "float":
        return _real_problem(value, "a number (pymeshlab declares float)")
    if kind == "bool":
        return None if isinstance(value, (bool, np.bool_)) else f"expected True or False, got {value!r}"
    if kind == "str":
        if isinstance(value, str) or (isinstance(value, numbers.Integral) and not isinstance(value, bool)):
            return None
        return f"expected text (pymeshlab declares str), got {type(value).__name__} {value!r}"
    if kind == "percent":
        inner = _length_value(value)
        if inner is None:
            return ("expected a length: pymeshlab.PercentageValue(p) (of the bounding-box diagonal) or "
                    f"pymeshlab.PureValue(x), got {value!r}")
        return _real_problem(inner, "a finite length")
    if kind in ("vector3", "matrix44"):
        shape = (3,) if kind == "vector3" else (4, 4)
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            array = None
        if array is None or array.shape != shape or not np.all(np.isfinite(array)):
            return f"expected {'3 finite numbers' if kind == 'vector3' else 'a 4 x 4 matrix of finite numbers'}, got {value!r}"
        return None
    if isinstance(value, numbers.Real) and not math.isfinite(value):
        return f"expected a finite value, got {value!r}"
    return None


def _real_problem(value, what: str) -> str | None:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return f"expected {what}, got {type(value).__name__} {value!r}"
    try:
        number = float(value)
    except OverflowError:
        return f"{short_repr(value)} is too large for pymeshlab (32-bit floats)"
    if not math.isfinite(number):
        return f"expected a finite number, got {value!r}"
    if abs(number) > _FLOAT32_MAX:
        return f"{short_repr(value)} is too large for pymeshlab (32-bit floats, up to {_FLOAT32_MAX:.3g})"
    return None


def _length_value(value):
    kind = type(value).__name__
    if kind in ("PercentageValue", "PureValue"):
        return value.value()
    if kind in ("Percent", "Absolute"):
        return value.value
    return None


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def _mesh_ids(ms) -> str:
    ids, probe = [], 0
    while len(ids) < ms.mesh_number() and probe < 10 * ms.mesh_number() + 10:
        if ms.mesh_id_exists(probe):
            ids.append(str(probe))
        probe += 1
    return ", ".join(ids)


@lru_cache(maxsize=1)
def renames() -> dict:
    """pymeshlab's own table of filter names before 2022.2 → current names (``keys.txt``),
    read without importing pymeshlab.

    Examples
    --------
    >>> renames()["laplacian_smooth"]
    'apply_coord_laplacian_smoothing'
    """
    from .samples import pymeshlab_folder
    path = pymeshlab_folder() / "keys.txt"
    table = {}
    if path.is_file():
        for line in path.read_text(encoding="utf-8").splitlines():
            parts = line.split()
            if len(parts) == 2 and parts[0] != parts[1]:
                table[parts[0]] = parts[1]
    return table


def current_name(name: str) -> str:
    """The current pymeshlab name of a filter named as before pymeshlab 2022.2, with a
    ``DeprecationWarning`` naming the new filter; any other name comes back unchanged.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     current_name("laplacian_smooth")
    'apply_coord_laplacian_smoothing'
    >>> str(caught[0].message)
    "laplacian_smooth: pymeshlab renamed this filter to 'apply_coord_laplacian_smoothing' (2022.2); use the new name"
    >>> issubclass(caught[0].category, DeprecationWarning)
    True
    """
    new = renames().get(name) if isinstance(name, str) else None
    if new is not None:
        warn(name, f"pymeshlab renamed this filter to {new!r} (2022.2); use the new name",
             category=RenamedFilterWarning)
    return new or name


def plain(value):
    """pymeshlab parameters and values as JSON-ready data, the one conversion nm_filters uses
    (pipelines' resolved parameters, histories, the table of pristine defaults): lengths as
    ``{"percent": p}`` / ``{"absolute": x}``, colours as ``{"color": [r, g, b, a]}``, arrays as
    lists, numpy scalars as Python numbers, tables and sequences element by element, other
    objects as their text.

    Examples
    --------
    >>> import pymeshlab
    >>> plain({"targetlen": pymeshlab.PercentageValue(1.5), "iterations": np.int64(3), "axis": (1, 0)})
    {'targetlen': {'percent': 1.5}, 'iterations': 3, 'axis': [1, 0]}
    """
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    inner = _length_value(value)
    if inner is not None:
        kind = "percent" if type(value).__name__ in ("PercentageValue", "Percent") else "absolute"
        return {kind: float(inner)}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (bool, int, float, str)) or value is None:
        return value
    if type(value).__name__ == "Color":
        return {"color": [value.red(), value.green(), value.blue(), value.alpha()]}
    return repr(value)
