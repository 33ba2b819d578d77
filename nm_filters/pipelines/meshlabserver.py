"""``nm-meshlabserver``: meshlabserver's command line (MeshLab ≤ 2020.09), pymeshlab underneath.

An old batch loop ``meshlabserver -i IN -o OUT -m vn -s script.mlx`` runs unchanged as
``nm-meshlabserver -i IN -o OUT -m vn -s script.mlx``; the script may name filters as MeshLab
1.2–2016.12 did (:mod:`nm_filters.pipelines.legacy_filters`), today's pymeshlab filters and nm filters, or
be any pipeline file ``nm-filters run`` reads (``.json``, ``.toml``, a meshlab script).

Flags, as meshlabserver 2016.12 read them (and 1.3.x's ``-om``):

* ``-i FILE...`` loads meshes, in order, as layers 0, 1, …; the last one loaded is current;
* ``-o FILE... [-m|-om ATTR...]`` saves layer k to the k-th output name (counting every ``-o``
  name in order), with only the attributes named (``vc vf vq vn vt fc ff fq fn wc wn wt``);
  without a mask only coordinates and faces are saved;
* ``-s FILE`` applies a script to the current mesh (several ``-s`` run in order); the lengths of
  an ``.mlx`` script (``RichAbsPerc``) are the absolute values it holds, as meshlabserver took
  them (``nm-filters run`` makes them relative to each mesh);
* ``-l FILE`` appends the log to FILE instead of standard output.

Every script is read and checked before any mesh is loaded, so nothing runs when one is
wrong. Random steps get the seeds ``nm-filters run`` would give the same input (derived from
its SHA-256), so both commands write the same mesh when the script holds no length.

Examples
--------
>>> import pymeshlab, pathlib, tempfile
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> bunny = pathlib.Path(pymeshlab.__file__).parent / "tests/sample_meshes/bunny.obj"
>>> main(["-i", str(bunny), "-o", str(folder / "out.ply"), "-m", "vn", "-l", str(folder / "log.txt")])
0
>>> (folder / "log.txt").read_text().splitlines()[-1]  # doctest: +ELLIPSIS
'Mesh bunny.obj saved as .../out.ply (28088 vn 56172 fn)'
"""

from __future__ import annotations

import contextlib
import sys
import warnings
from pathlib import Path

from ..errors import NMFilterError, NMFilterWarning, run_guarded

__all__ = ["main", "parse_command_line", "MASK_ATTRIBUTES", "FLAGS"]

FLAGS = ("-i", "-o", "-m", "-om", "-s", "-l")
# meshlabserver's mask letters → pymeshlab's save_current_mesh option (None: no writer stores it)
MASK_ATTRIBUTES = {
    "vc": "save_vertex_color", "vf": "save_vertex_flag", "vq": "save_vertex_quality",
    "vn": "save_vertex_normal", "vt": "save_vertex_coord", "fc": "save_face_color",
    "ff": "save_face_flag", "fq": "save_face_quality", "fn": None, "wc": "save_wedge_color",
    "wn": "save_wedge_normal", "wt": "save_wedge_texcoord",
}
# the attribute options each of pymeshlab's writers takes (checked on pymeshlab 2025.7)
_WRITER_OPTIONS = {
    ".ply": {"save_vertex_quality", "save_vertex_flag", "save_vertex_color", "save_vertex_coord",
             "save_vertex_normal", "save_vertex_radius", "save_face_quality", "save_face_flag",
             "save_face_color", "save_wedge_color", "save_wedge_texcoord", "save_wedge_normal"},
    ".obj": {"save_vertex_color", "save_vertex_coord", "save_vertex_normal", "save_face_color",
             "save_wedge_texcoord", "save_wedge_normal"},
    ".off": {"save_vertex_color", "save_vertex_coord", "save_vertex_normal", "save_face_color"},
    ".stl": {"save_face_color"},
}
_PROG = "nm-meshlabserver"


def _refuse(message: str):
    raise NMFilterError("command line", message + "; it accepts " + ", ".join(FLAGS)
                        + " (see nm-meshlabserver with no arguments)")


def parse_command_line(argv: list[str]) -> dict:
    """meshlabserver's arguments as ``{"inputs", "outputs": [(path, mask)], "scripts", "log"}``.

    Examples
    --------
    >>> parse_command_line(["-i", "a.obj", "-o", "b.ply", "-om", "vc", "fq", "-s", "x.mlx"])["outputs"]
    [('b.ply', ('vc', 'fq'))]
    >>> parse_command_line(["-i", "a.obj", "-x"])
    Traceback (most recent call last):
    ...
    nm_filters.errors.NMFilterError: command line: unknown flag '-x'; it accepts -i, -o, -m, -om, -s, -l (see nm-meshlabserver with no arguments)
    """
    found = {"inputs": [], "outputs": [], "scripts": [], "log": None}
    i, pending = 0, 0   # pending: outputs of the last -o still without a mask
    while i < len(argv):
        flag = argv[i]
        values = []
        while i + 1 < len(argv) and not argv[i + 1].startswith("-"):
            values.append(argv[i + 1])
            i += 1
        i += 1
        if flag not in FLAGS:
            _refuse(f"unknown flag {flag!r}" if flag.startswith("-") else f"{flag!r} follows no flag")
        if not values:
            _refuse(f"{flag} needs a value")
        if flag == "-i":
            found["inputs"] += values
        elif flag == "-o":
            found["outputs"] += [(v, ()) for v in values]
            pending = len(values)
        elif flag in ("-m", "-om"):
            if not pending:
                _refuse(f"{flag} must follow the -o it applies to")
            unknown = [v for v in values if v not in MASK_ATTRIBUTES]
            if unknown:
                raise NMFilterError("command line", f"{flag}: unknown attribute {unknown[0]!r}; the attributes are "
                                    + " ".join(MASK_ATTRIBUTES))
            found["outputs"][-pending:] = [(path, tuple(values)) for path, _ in found["outputs"][-pending:]]
            pending = 0
        elif flag == "-s":
            if len(values) > 1:
                _refuse(f"-s takes one script, got {len(values)} ({' '.join(values)}); give -s once per script")
            found["scripts"] += values
        elif flag == "-l":
            if len(values) > 1 or found["log"] is not None:
                _refuse("-l takes one log file")
            found["log"] = values[0]
    if not found["inputs"]:
        _refuse("no input mesh (-i FILE)")
    return found


def _save_options(path: Path, mask: tuple, log) -> dict:
    writer = _WRITER_OPTIONS.get(path.suffix.lower())
    wanted = {MASK_ATTRIBUTES[a] for a in mask} - {None}
    for attribute in mask:
        option = MASK_ATTRIBUTES[attribute]
        if option is None or (writer is not None and option not in writer):
            log(f"warning: {path.name}: {attribute} is not stored in {path.suffix or 'this'} files; not saved")
    if writer is None:   # another format: ask only for what the mask names
        return {option: True for option in wanted}
    return {option: option in wanted for option in writer}


@contextlib.contextmanager
def _log_to(path):
    handle = open(path, "a", encoding="utf-8") if path else None
    try:
        def log(line: str) -> None:
            print(line, file=handle or sys.stdout, flush=True)
        yield log
    finally:
        if handle:
            handle.close()


def _layers(ms) -> list[int]:
    """The mesh ids of the MeshSet in order (layer k is the k-th)."""
    ids, probe = [], 0
    while len(ids) < ms.mesh_number() and probe < 10 * ms.mesh_number() + 10:
        if ms.mesh_id_exists(probe):
            ids.append(probe)
        probe += 1
    return ids


def _run(argv: list[str]) -> int:
    import pymeshlab

    from ..loading import load
    from .mlx import load_mlx
    from .outputs import check_output_suffix, file_sha256
    from .pipeline_files import load_pipeline

    args = parse_command_line(argv)
    with _log_to(args["log"]) as log, warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always", NMFilterWarning)

        def flush_warnings() -> None:
            for warning in seen:
                log(f"warning: {warning.message}")
                print(f"{_PROG}: warning: {warning.message}", file=sys.stderr)
            seen.clear()

        pipelines = []
        for script in args["scripts"]:   # every script read and checked before anything runs
            # meshlabserver applied an .mlx file's lengths as the absolute values it holds
            pipelines.append((script, load_mlx(script, lengths="absolute") if Path(script).suffix.lower() == ".mlx"
                              else load_pipeline(script)))
            flush_warnings()
            pipelines[-1][1].validate()
        for output, _ in args["outputs"]:
            check_output_suffix(output)
        ms = pymeshlab.MeshSet()
        for path in args["inputs"]:
            mesh = load(path, ms).current_mesh()
            log(f"Mesh {Path(path).resolve()} loaded has {mesh.vertex_number()} vn {mesh.face_number()} fn")
        key = file_sha256(args["inputs"][-1])
        for script, pipeline in pipelines:
            log(f"Apply FilterScript: '{script}'")
            records = pipeline.apply(ms, key=key)
            flush_warnings()
            for record in records:
                log(f"filter: {record['filter']}" + (f" {record['resolved']}" if record.get("resolved") else "")
                    + (f" (seed {record['seed']})" if record.get("seed") is not None else ""))
        layers = _layers(ms)
        if len(args["outputs"]) > len(layers):
            raise NMFilterError("-o", f"trying to save {len(args['outputs'])} meshes, but only {len(layers)} "
                                "are in the document (output k is layer k, as in meshlabserver 2016.12)")
        for (output, mask), layer in zip(args["outputs"], layers):
            ms.set_current_mesh(layer)
            try:
                ms.save_current_mesh(str(output), **_save_options(Path(output), mask, log))
            except pymeshlab.PyMeshLabException as error:
                raise NMFilterError("-o", f"cannot save {output}: {str(error).strip()}") from None
            mesh = ms.current_mesh()
            log(f"Mesh {mesh.label()} saved as {Path(output).resolve()} "
                f"({mesh.vertex_number()} vn {mesh.face_number()} fn)")
    return 0


USAGE = f"""usage: {_PROG} -i FILE... [-o FILE... [-m ATTR...]] [-s SCRIPT]... [-l LOGFILE]

meshlabserver's command line, run by pymeshlab (nm_filters):
  -i FILE...       meshes to load, in order (layers 0, 1, ...); the last is the current mesh
  -o FILE...       output k saves layer k; the format is the file's extension
  -m / -om ATTR... attributes to save with the preceding -o (default: coordinates and faces):
                   {' '.join(MASK_ATTRIBUTES)}
  -s SCRIPT        an .mlx filter script (MeshLab 1.2-2016.12 or today's names, nm filters too)
                   or a pipeline file (.json, .toml, meshlab script); several -s run in order
  -l LOGFILE       append the log to LOGFILE instead of printing it
"""


def main(argv: list[str] | None = None) -> int:
    """The console script ``nm-meshlabserver``; returns the exit status (1 on any error, in one
    line on standard error).

    Examples
    --------
    >>> main(["-i", "in.obj", "-p", "project.mlp"])
    1
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv:
        print(USAGE, end="")
        return 1
    return run_guarded(_PROG, _run, argv)


if __name__ == "__main__":
    sys.exit(main())
