"""pymeshlab's pristine default parameters, the same in every process.

A pymeshlab filter fills in the parameters a call leaves out, and neither of its answers is a
reliable source: MeshLab reuses the last call's values of some filters in the same process
(isotropic remeshing, quadric decimation), and ``MeshSet.filter_parameter_values`` answered
``checksurfdist=False`` for isotropic remeshing in some fresh processes where its printed
parameter list says True. nm_filters therefore passes every parameter of a pymeshlab step,
taking those the caller leaves out from a table shipped with the package, one per pymeshlab
version (``nm_filters/data/pymeshlab_defaults/<version>.json``). The table is made by
``tools/make_pymeshlab_defaults.py`` (:func:`build_table`): it reads the defaults in many fresh
processes, on three probe MeshSets (four meshes) of different size, position, resolution,
names and scalar values, and refuses any value that ever differed between two processes or from
``pymeshlab.print_filter_parameter_list``.

A default is kept as plain data (:func:`nm_filters.pymeshlab_params.plain`): numbers, bools,
text, enumerations as their index, 3-vectors and matrices as lists, colours as
``{"color": [r, g, b, a]}``, and a length as ``{"percent": p}``: pymeshlab's own
``PercentageValue(p)`` of the parameter's range (not always the bounding-box diagonal: the
range of ``apply_coord_fractal_displacement``'s ``maxheight`` is half of it), resolved on each
mesh; a length whose default is the same in mesh units on every mesh and that no percentage
gives is ``{"absolute": x}``. A parameter whose default depends on the mesh in any other way
(face counts, the mesh's name, its position, its scalar values), or whose type is not plain
data, is listed under ``from_mesh`` and left to pymeshlab, which computes it on each mesh.

With a pymeshlab version that has no table, :func:`defaults` warns once and reads the
defaults in one fresh process, as nm_filters did before it shipped tables.

Examples
--------
>>> defaults(["meshing_isotropic_explicit_remeshing"])["meshing_isotropic_explicit_remeshing"]["checksurfdist"]
True
>>> sorted(arguments({"targetlen": {"percent": 1.0}, "iterations": 3}).items())[1]
('targetlen', <pymeshlab.pmeshlab.PercentageValue object at ...>)
"""

from __future__ import annotations

import json
import math
import os
import sys
from functools import lru_cache
from pathlib import Path
from typing import Iterable, Mapping

from .errors import NMFilterError, NMFilterWarning, warn
from .lazy import installed_version

__all__ = ["TABLES", "table_path", "table", "defaults", "arguments", "complete", "read_processes",
           "build_table", "MissingTableWarning"]

SCHEMA = 1
TABLES = Path(__file__).resolve().parent / "data" / "pymeshlab_defaults"
_DIGITS = 6   # a percentage is kept to pymeshlab's printed precision (6 significant digits)


class MissingTableWarning(NMFilterWarning):
    """The installed pymeshlab has no table of pristine defaults in nm_filters."""


@lru_cache(maxsize=1)
def pymeshlab_version() -> str:
    """The installed pymeshlab's version, read without importing it
    (:func:`nm_filters.lazy.installed_version`).

    Examples
    --------
    >>> from importlib import metadata
    >>> pymeshlab_version() == metadata.version("pymeshlab")
    True
    """
    return installed_version("pymeshlab")


def table_path(version: str | None = None) -> Path:
    """Where the table of a pymeshlab version (default: the installed one) is shipped.

    Examples
    --------
    >>> table_path("2025.7.post1").name
    '2025.7.post1.json'
    """
    return TABLES / f"{version or pymeshlab_version()}.json"


def table(version: str | None = None) -> dict | None:
    """The shipped table of a pymeshlab version (default: the installed one), or None.

    Examples
    --------
    >>> table("2025.7.post1")["filters"]["compute_normal_per_vertex"]["defaults"]
    {'weightmode': 0}
    >>> table("0.1") is None
    True
    """
    return _load(table_path(version))


@lru_cache(maxsize=4)
def _load(path: Path) -> dict | None:
    return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None


_read_cache: dict = {}


def defaults(filters: Iterable[str]) -> dict:
    """The pristine defaults of pymeshlab ``filters`` as plain data, by filter name.

    From the installed pymeshlab's shipped table; with a version (or a filter) the table does
    not have, read in one fresh process after a :class:`MissingTableWarning` (once per
    process; the values are cached).

    Examples
    --------
    >>> defaults(["meshing_decimation_quadric_edge_collapse"])[
    ...     "meshing_decimation_quadric_edge_collapse"]["preserveboundary"]
    False
    """
    filters = list(filters)
    shipped = table()
    known = (shipped or {}).get("filters", {})
    missing = sorted({f for f in filters if f not in known} - set(_read_cache))
    if missing:
        if not _read_cache:   # one warning a process
            where = table_path()
            warn("pymeshlab", (f"version {pymeshlab_version()} has no table of pristine defaults in "
                               f"nm_filters ({where.name} in {where.parent})" if shipped is None else
                               f"the table of pristine defaults has no {', '.join(missing)}")
                 + "; reading them in a fresh process, whose answers pymeshlab does not always give "
                 "the same (docs/pipelines.md; tools/make_pymeshlab_defaults.py makes a table)",
                 category=MissingTableWarning)
        _read_cache.update({name: entry["defaults"]
                            for name, entry in derive(read_processes(missing)[0]).items()})
    return {f: dict(known[f]["defaults"] if f in known else _read_cache[f]) for f in filters}


def arguments(plain_defaults: Mapping) -> dict:
    """Plain defaults (as in the table) as pymeshlab's filter calls take them.

    Examples
    --------
    >>> arguments({"iterations": 3, "axis": [1.0, 0.0, 0.0], "color1": {"color": [0, 0, 0, 255]}})["axis"]
    [1.0, 0.0, 0.0]
    """
    import pymeshlab

    def value(data):
        if isinstance(data, Mapping):
            (kind, inner), = data.items()
            return {"percent": pymeshlab.PercentageValue, "absolute": pymeshlab.PureValue,
                    "color": lambda rgba: pymeshlab.Color(*rgba)}[kind](inner)
        return data
    return {name: value(data) for name, data in plain_defaults.items()}


def complete(filter_name: str, params: Mapping) -> dict:
    """``params`` of a pymeshlab filter call with every parameter they leave out taken from
    :func:`defaults`, except lengths: pymeshlab computes a default length on each mesh and never
    reuses one from an earlier call, so those (like the defaults computed on the mesh) stay out
    and resolve exactly as pymeshlab's own.

    Examples
    --------
    >>> called = complete("meshing_isotropic_explicit_remeshing", {"iterations": 2})
    >>> called["checksurfdist"], "targetlen" in called
    (True, False)
    """
    fixed = {k: v for k, v in defaults([filter_name])[filter_name].items()
             if not (isinstance(v, Mapping) and "percent" in v)}
    return {**arguments(fixed), **params}


# -- reading the defaults in fresh processes ---------------------------------------------------
_CHILD = ("import json, sys\n"
          "from nm_filters.pristine_defaults import _probe\n"
          "with open(sys.argv[2], 'w', encoding='utf-8') as out:\n"
          "    json.dump(_probe(json.loads(sys.argv[1])), out)\n")


def read_processes(filters: Iterable[str], processes: int = 1, jobs: int = 1) -> list[dict]:
    """What ``processes`` fresh Python processes (``jobs`` at a time) read of the defaults of
    ``filters``: one raw probe result per process (see :func:`derive`)."""
    import subprocess
    import tempfile
    from concurrent.futures import ThreadPoolExecutor
    filters = sorted(set(filters))
    env = dict(os.environ)
    root = str(Path(__file__).resolve().parent.parent)   # the child imports this very nm_filters
    env["PYTHONPATH"] = os.pathsep.join([root] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])

    def one(_):
        with tempfile.TemporaryDirectory(prefix="nm_defaults_") as tmp:
            out = Path(tmp) / "probe.json"
            done = subprocess.run([sys.executable, "-c", _CHILD, json.dumps(filters), str(out)],
                                  capture_output=True, text=True, env=env, check=False)
            if done.returncode or not out.is_file():
                raise NMFilterError("pymeshlab", "could not read pymeshlab's default parameters: "
                                    + (done.stderr.strip().splitlines() or ["no output"])[-1])
            return json.loads(out.read_text(encoding="utf-8"))
    with ThreadPoolExecutor(max(1, jobs)) as pool:
        return list(pool.map(one, range(processes)))


def _probe_meshes() -> list:
    """Three MeshSets on which a mesh-independent default is the same: the 1 x 1 x 1 cube of
    pymeshlab's printed lists; a sphere (diagonal 2√3, quality x per vertex, y per face); a
    cube then a sphere 7 times larger, moved by (3, -2, 5), with its own qualities (two meshes,
    the current one second). Every parameter of their making is given."""
    import pymeshlab

    from .samples import sample_folder
    cube = pymeshlab.MeshSet()
    cube.load_new_mesh(str(sample_folder() / "cube.obj"))
    small = pymeshlab.MeshSet()
    small.create_sphere(radius=1.0, subdiv=2)
    _qualities(small, "x", "y0")
    pair = pymeshlab.MeshSet()
    pair.create_cube(size=1.0)
    pair.create_sphere(radius=1.0, subdiv=3)
    pair.compute_matrix_from_scaling_or_normalization(
        axisx=7.0, axisy=7.0, axisz=7.0, uniformflag=True, scalecenter=0, unitflag=False,
        freeze=True, alllayers=False)
    pair.compute_matrix_from_translation(traslmethod=0, axisx=3.0, axisy=-2.0, axisz=5.0,
                                         freeze=True, alllayers=False)
    _qualities(pair, "2*y+3", "z0*z0")
    return [cube, small, pair]


def _qualities(ms, per_vertex: str, per_face: str) -> None:
    ms.compute_scalar_by_function_per_vertex(q=per_vertex, normalize=False, map=False, onselected=False)
    ms.compute_scalar_by_function_per_face(q=per_face, normalize=False, map=False, onselected=False)


def _probe(filters: list) -> dict:
    """In a fresh process: each filter's printed declaration and, on each probe mesh, its
    defaults, the range a ``PercentageValue`` spans (the values of 0 % and 100 %) and the index
    of each printed enumeration name. Run by :func:`read_processes`."""
    import pymeshlab

    from .pymeshlab_params import declared_parameters, plain
    meshes = _probe_meshes()
    out = {}
    for name in filters:
        declared = declared_parameters(name)
        probes = []
        for ms in meshes:
            try:
                values = ms.filter_parameter_values(name)
                probe = {"values": {k: _probe_value(v) for k, v in values.items()}, "ranges": {},
                         "enums": {}}
                for param, decl in declared.items():
                    if decl.kind == "percent":
                        probe["ranges"][param] = [ms.filter_parameter_values(
                            name, **{param: pymeshlab.PercentageValue(p)})[param] for p in (0.0, 100.0)]
                    elif decl.kind == "str" and isinstance(values.get(param), int):
                        probe["enums"][param] = ms.filter_parameter_values(
                            name, **{param: decl.default[1:-1]})[param]
            except Exception as error:   # pymeshlab refuses this mesh (a missing component, ...)
                probe = {"error": f"{type(error).__name__}: {str(error).strip()}"}
            probes.append(plain(probe))
        out[name] = {"declared": {p: [d.kind, d.default] for p, d in declared.items()}, "probes": probes}
    return out


def _probe_value(value):
    from .pymeshlab_params import plain
    data = plain(value)
    if isinstance(data, str) and not isinstance(value, str):   # an object JSON cannot hold
        return {"unsupported": type(value).__name__}
    return data


# -- from what the processes read to the table ---------------------------------------------------
def derive(raw: Mapping) -> dict:
    """Each filter's pristine ``defaults`` and the parameters left to pymeshlab (``from_mesh``,
    with why) from one process's raw probe result."""
    out = {}
    for name, entry in raw.items():
        probes = [p for p in entry["probes"] if "error" not in p]
        fixed, from_mesh = {}, {}
        for param, (kind, _) in entry["declared"].items():
            if not probes:
                from_mesh[param] = "pymeshlab reads no defaults on the probe meshes"
                continue
            found = [p["values"][param] for p in probes]
            unsupported = [v["unsupported"] for v in found if isinstance(v, dict) and "unsupported" in v]
            if kind == "other" or unsupported:
                from_mesh[param] = "not plain data" + (f" ({unsupported[0]})" if unsupported else "")
            elif kind == "percent":
                length = _length(found, [p["ranges"][param] for p in probes])
                if length is None:
                    from_mesh[param] = "a length that depends on the mesh"
                else:
                    fixed[param] = length
            elif all(v == found[0] for v in found):
                fixed[param] = found[0]
            else:
                from_mesh[param] = "depends on the mesh"
        out[name] = {"defaults": fixed, "from_mesh": from_mesh}
    return out


def _length(values: list, ranges: list) -> dict | None:
    """``{"percent": p}`` when ``PercentageValue(p)`` gives the default on every probe mesh,
    ``{"absolute": x}`` when the default is ``x`` on every mesh; None when neither."""
    if all(high != low for low, high in ranges):
        percents = {float(f"{100.0 * (v - low) / (high - low):.{_DIGITS}g}") for v, (low, high) in zip(values, ranges)}
        if len(percents) == 1:
            p, = percents
            if all(math.isclose(low + p / 100.0 * (high - low), v, rel_tol=1e-5, abs_tol=1e-7 * abs(high - low))
                   for v, (low, high) in zip(values, ranges)):
                return {"percent": p}
    if all(v == values[0] for v in values):
        return {"absolute": values[0]}
    return None


def _printed_problem(kind: str, printed: str, value, enums: list) -> str | None:
    """How a table value disagrees with pymeshlab's printed default, or None."""
    try:
        if isinstance(value, dict) and "percent" in value:
            agrees = printed.endswith("%") and math.isclose(float(printed[:-1]), value["percent"], rel_tol=1e-5)
        elif isinstance(value, dict) and "absolute" in value:
            return None   # printed as a percentage of an empty range: nothing to compare
        elif isinstance(value, dict) and "color" in value:
            agrees = [int(c) for c in printed.strip("[]").split(";")] == value["color"]
        elif kind == "bool":
            agrees = printed == str(value)
        elif kind == "str" and isinstance(value, int):   # an enumeration: its printed name's index
            agrees = bool(enums) and all(e == value for e in enums)
        elif kind == "str":
            agrees = printed == f"'{value}'"
        elif kind == "int":
            agrees = int(printed) == value
        elif kind == "float":
            agrees = math.isclose(float(printed.split(" [")[0]), value, rel_tol=1e-5, abs_tol=1e-9)
        elif kind in ("vector3", "matrix44"):
            agrees = json.loads(printed) == value
        else:
            return f"no check for parameters of kind {kind!r}"
    except (ValueError, TypeError):
        agrees = False
    return None if agrees else f"the table's {value!r} is not the printed default {printed}"


def _disagreements(runs: list, name: str) -> list[str]:
    problems = []
    first = runs[0][name]
    for index, run in enumerate(runs[1:], start=2):
        other = run[name]
        if other == first:
            continue
        params = sorted({p for probe_a, probe_b in zip(first["probes"], other["probes"])
                         for p in set(probe_a.get("values", {})) | set(probe_b.get("values", {}))
                         if probe_a.get("values", {}).get(p) != probe_b.get("values", {}).get(p)
                         or probe_a.get("ranges", {}).get(p) != probe_b.get("ranges", {}).get(p)
                         or probe_a.get("enums", {}).get(p) != probe_b.get("enums", {}).get(p)})
        problems.append(f"{name}: process {index} read other defaults than process 1 ("
                        + (", ".join(params) or "declarations or errors") + ")")
    return problems


def build_table(filters: Iterable[str] | None = None, *, processes: int = 24, jobs: int = 2) -> dict:
    """The table of pristine defaults of the installed pymeshlab, read in ``processes`` fresh
    processes.

    Raises
    ------
    NMFilterError
        When any value differed between two processes, or a table value differs from
        ``pymeshlab.print_filter_parameter_list``; the message lists every one.
    """
    import pymeshlab
    filters = sorted(filters if filters is not None else pymeshlab.filter_list())
    runs = read_processes(filters, processes=processes, jobs=jobs)
    problems = [p for name in filters for p in _disagreements(runs, name)]
    entries = derive(runs[0])
    for name in filters:
        declared, probes = runs[0][name]["declared"], runs[0][name]["probes"]
        for param, value in entries[name]["defaults"].items():
            kind, printed = declared[param]
            enums = [p["enums"][param] for p in probes if param in p.get("enums", {})]
            problem = _printed_problem(kind, printed, value, enums)
            if problem:
                problems.append(f"{name}: parameter '{param}': {problem}")
    if problems:
        raise NMFilterError("pymeshlab", f"{len(problems)} default(s) are not reliable, no table "
                            "written:\n  " + "\n  ".join(problems))
    return {"schema": SCHEMA, "pymeshlab": pymeshlab_version(), "processes": processes,
            "made_by": "tools/make_pymeshlab_defaults.py", "filters": entries}


def table_text(data: Mapping) -> str:
    """The table as the JSON text it is shipped as: sorted keys, one filter a line.

    Examples
    --------
    >>> print(table_text({"schema": 1, "filters": {"f": {"defaults": {"a": 1}, "from_mesh": {}}}}), end="")
    {
     "schema": 1,
     "filters": {
      "f": {"defaults": {"a": 1}, "from_mesh": {}}
     }
    }
    """
    head = [f" {json.dumps(k)}: {json.dumps(v)}," for k, v in sorted(data.items()) if k != "filters"]
    rows = [f"  {json.dumps(name)}: {json.dumps(entry, sort_keys=True)}"
            for name, entry in sorted(data["filters"].items())]
    return "\n".join(["{", *head, ' "filters": {', ",\n".join(rows), " }", "}"]) + "\n"
