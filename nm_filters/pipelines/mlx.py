"""MeshLab ``.mlx`` filter scripts to and from :class:`~nm_filters.pipelines.pipeline.Pipeline`.

An ``.mlx`` file names filters and parameters as MeshLab's GUI does ("Remeshing:
Isotropic Explicit Remeshing", ``TargetLen``) and freezes every length as an absolute
value, storing the bounding-box diagonal of the mesh it was recorded on as the
parameter's ``max``. MeshLab writes only its own filters in it; :func:`load_mlx` also takes an
nm filter by its name (``<filter name="apply_coord_noise_gaussian">``, for ``nm-meshlabserver``
scripts; MeshLab cannot read those) and the filter names of MeshLab 1.2–2016.12
(:mod:`nm_filters.pipelines.legacy_filters`).

* :func:`load_mlx` maps GUI names to pymeshlab's Python names (the GUI name lowercased,
  non-alphanumerics as ``_``, then pymeshlab's own rename table ``keys.txt``) and refuses
  the whole file if any filter is unknown, so nothing runs half-way. Lengths come back
  relative, as ``percent(100 · value / max)`` (what pymeshlab itself prints for a loaded
  script), or as ``absolute(value)`` with ``lengths='absolute'`` (what MeshLab does).
* :func:`save_mlx` writes the explicit parameters of each step. The GUI names, types and
  ranges are taken from pymeshlab's own ``save_filter_script`` after running the step once
  on a reference mesh, which also freezes ``percent()`` lengths on that mesh (default: the
  3-subdivision icosphere, bounding-box diagonal 2√3).
"""

from __future__ import annotations

import math

import os
import re
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import pymeshlab

from ..errors import NMFilterError, ParameterError, UnknownFilterError
from .legacy_filters import legacy_step, unknown_filter_hint
from .pipeline import Percent, Pipeline, Step, absolute, percent, pymeshlab_arguments
from ..pymeshlab_params import renames
from ..registry import is_nm_filter, list_filters, pymeshlab_filter_names

__all__ = ["load_mlx", "save_mlx", "python_filter_name"]


def python_filter_name(gui_name: str) -> str | None:
    """pymeshlab's Python name for a MeshLab GUI filter name, or None if pymeshlab has none.

    Examples
    --------
    >>> python_filter_name("Remeshing: Isotropic Explicit Remeshing")
    'meshing_isotropic_explicit_remeshing'
    >>> python_filter_name("No Such Filter") is None
    True
    """
    old = re.sub(r"[^a-z0-9]+", "_", gui_name.lower()).strip("_")
    name = renames().get(old, old)
    return name if name in set(pymeshlab_filter_names()) else None


def _significant(x: float) -> float:
    return float(f"{x:.12g}")


def _finite(text) -> float:
    """``float(text)``, refusing inf and NaN (ValueError), as every nm_filters number is."""
    number = float(text)
    if not math.isfinite(number):
        raise ValueError("not a finite number")
    return number


#: a RichBool's text: MeshLab writes 'true' / 'false' (any case accepted); a hand-written 1 / 0
#: means what it says (MeshLab 1.x read anything but 'false' as true, 2016.12 on ignores it)
_BOOLS = {"true": True, "false": False, "1": True, "0": False}


def _read_value(filter_name: str, param: ET.Element, lengths: str):
    kind, name = param.get("type", ""), param.get("name", "")
    value = param.get("value")
    try:
        if kind == "RichBool":
            text = str(value).strip().lower()
            if text not in _BOOLS:
                raise ValueError("expected true or false")
            return _BOOLS[text]
        if kind in ("RichInt", "RichEnum", "RichMesh"):
            return int(value)
        if kind in ("RichFloat", "RichDynamicFloat"):
            return _finite(value)
        if kind in ("RichString", "RichFileOpen", "RichFileSave", "RichSaveFile", "RichOpenFile"):
            return value
        if kind == "RichAbsPerc":
            if lengths == "absolute":
                return absolute(_finite(value))
            bounds = {b: param.get(b, "0") for b in ("min", "max")}
            if not all(math.isfinite(float(t)) for t in bounds.values()):
                raise ValueError(f"its range min={bounds['min']!r} max={bounds['max']!r} is not finite")
            span = float(bounds["max"]) - float(bounds["min"])
            if not span > 0:
                raise ValueError("no positive max to make it relative")
            return percent(_significant(100.0 * _finite(value) / span))
        if kind in ("RichPoint3f", "RichPosition", "RichDirection"):
            return tuple(_finite(param.get(axis)) for axis in ("x", "y", "z"))
        if kind == "RichColor":
            return tuple(int(param.get(c)) for c in ("r", "g", "b", "a"))
    except (TypeError, ValueError) as error:
        raise ParameterError(filter_name, f"cannot read {kind} value {value!r}: {error}", name) from None
    raise ParameterError(filter_name, f"parameter type {kind!r} is not supported in .mlx import", name)


def load_mlx(path, *, lengths: str = "relative", seed: int = 0, name: str | None = None) -> Pipeline:
    """Read a MeshLab ``.mlx`` filter script as a single-chain pipeline.

    Parameters
    ----------
    path : path
        The ``.mlx`` file.
    lengths : {'relative', 'absolute'}
        How ``RichAbsPerc`` lengths come back: ``percent(100 · value / max)``, resolved on
        each mesh (default), or the frozen absolute value.
    seed : int
        The pipeline seed.
    name : str, optional
        Pipeline name (default: the file's stem).

    Raises
    ------
    UnknownFilterError
        If any filter of the file is neither a pymeshlab filter (by today's or an old MeshLab
        name) nor an nm filter, or is an old filter without a faithful successor (nothing is
        returned, nothing runs).

    Examples
    --------
    >>> import pymeshlab
    >>> from pathlib import Path
    >>> sample = Path(pymeshlab.__file__).parent / "tests/sample_meshes/sample_filter_script.mlx"
    >>> [s.filter for s in load_mlx(sample).variants[""]]
    ['create_cube', 'meshing_surface_subdivision_catmull_clark', 'meshing_surface_subdivision_butterfly']
    """
    if lengths not in ("relative", "absolute"):
        raise ParameterError("load_mlx", f"lengths must be 'relative' or 'absolute', got {lengths!r}", "lengths")
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as error:
        raise NMFilterError("load_mlx", f"{path} is not a readable .mlx file: {error}") from None
    if root.tag != "FilterScript":
        raise NMFilterError("load_mlx", f"{path} is not a MeshLab filter script (root <{root.tag}>)")
    steps, unknown = [], []
    for element in root:
        gui = element.get("name", "")
        old = (legacy_step(element, lengths, read_value=_read_value, todays_name=python_filter_name)
               if element.tag == "filter" else None)
        if old is not None:   # a MeshLab 1.2–2016.12 name (nm_filters.pipelines.legacy_filters)
            steps += old
            continue
        python = python_filter_name(gui) if element.tag == "filter" else None
        if python is None and element.tag == "filter" and is_nm_filter(gui):
            python = gui
        if python is None:
            unknown.append(gui or f"<{element.tag}>")
            continue
        params = {p.get("name", "").lower(): _read_value(python, p, lengths)
                  for p in element if p.tag == "Param"}
        steps.append(Step(python, params))
    if unknown:
        raise UnknownFilterError(unknown[0], f"{path.name}: pymeshlab does not know the filter(s) "
                                 + ", ".join(repr(u) for u in unknown) + unknown_filter_hint(unknown[0])
                                 + "; nothing was run")
    if not steps:
        raise NMFilterError("load_mlx", f"{path} holds no filter")
    return Pipeline.chain(steps, seed=seed, name=name if name is not None else path.stem)


def _reference(reference):
    if reference is not None:
        from ..loading import load
        return load(reference)
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=3)
    return ms


def _gui_entry(step: Step, reference) -> ET.Element:
    """The <filter> element pymeshlab writes for ``step`` run once on the reference mesh."""
    ms = _reference(reference)
    try:
        ms.apply_filter(step.filter, **pymeshlab_arguments(step.params))
    except pymeshlab.PyMeshLabException as error:
        raise NMFilterError(step.filter, "cannot export to .mlx: pymeshlab could not run the step on "
                            f"the reference mesh ({str(error).strip()})") from None
    handle, name = tempfile.mkstemp(suffix=".mlx")
    os.close(handle)
    try:
        ms.save_filter_script(name)
        entries = list(ET.parse(name).getroot())
    finally:
        os.unlink(name)
    entry = entries[-1] if entries else None  # the reference mesh's own creation may come first
    if entry is None or python_filter_name(entry.get("name", "")) != step.filter:
        raise NMFilterError(step.filter, "cannot export to .mlx: pymeshlab does not record this "
                            "filter in its filter scripts")
    given = {k.lower(): v for k, v in step.params.items()}
    for param in list(entry):
        value = given.get(param.get("name", "").lower(), entry)
        if value is entry:
            entry.remove(param)
        elif isinstance(value, Percent) and param.get("type") == "RichAbsPerc":
            # pymeshlab writes 6 digits; full precision keeps the percentage exact on reload
            span = float(param.get("max", "0")) - float(param.get("min", "0"))
            param.set("value", repr(value.value / 100.0 * span))
        elif isinstance(value, float) and param.get("type") in ("RichFloat", "RichDynamicFloat"):
            param.set("value", repr(value))
    return entry


def save_mlx(pipeline: Pipeline, path, *, variant: str = "", reference=None) -> Path:
    """Write one variant of ``pipeline`` as a MeshLab ``.mlx`` filter script.

    Parameters
    ----------
    pipeline : Pipeline
        Every step of the variant must be a pymeshlab filter.
    path : path
        The ``.mlx`` file to write.
    variant : str
        Which chain (``""`` for a plain chain).
    reference : path, optional
        The mesh on which ``percent()`` lengths are frozen (default: an icosphere with
        bounding-box diagonal 2√3); each step is run once on it to learn MeshLab's names.

    Examples
    --------
    >>> import tempfile, os
    >>> from nm_filters.pipelines.pipeline import Pipeline, Step, percent
    >>> p = Pipeline.chain([Step("meshing_isotropic_explicit_remeshing",
    ...                          {"iterations": 2, "targetlen": percent(5)})])
    >>> out = save_mlx(p, os.path.join(tempfile.mkdtemp(), "remesh.mlx"))
    >>> load_mlx(out).variants == p.variants
    True
    """
    if variant not in pipeline.variants:
        raise ParameterError("save_mlx", f"unknown variant {variant!r}", "variant")
    steps = pipeline.variants[variant]
    nm_steps = [s.filter for s in steps if s.filter in set(list_filters())]
    if nm_steps:
        raise NMFilterError("save_mlx", "an .mlx file can hold only pymeshlab filters; these are nm "
                            "filters: " + ", ".join(nm_steps))
    missing = pipeline.missing_filters()
    if missing:
        raise UnknownFilterError(missing[0], "unknown pymeshlab filter")
    root = ET.Element("FilterScript")
    for step in steps:
        root.append(_gui_entry(step, reference))
    ET.indent(root, space=" ")
    path = Path(path)
    path.write_text("<!DOCTYPE FilterScript>\n" + ET.tostring(root, encoding="unicode") + "\n",
                    encoding="utf-8")
    return path

