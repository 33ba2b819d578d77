"""Writing results: the mesh, its JSON sidecar and its ground truth, each atomically.

Every output ``NAME.ext`` comes with ``NAME.ext.json`` (what was applied, seeds,
versions, the input's hash) and ``NAME.ext.npz`` (the arrays of
:func:`nm_filters.ground_truth`). All three are written under temporary names in the
same folder, fsynced together (one wait for the file system, not one per file) and only
then renamed, the sidecar last, and the folder is fsynced once: an interrupted run, even
by a power cut, never leaves a half-written file under a final name, the sidecar marks
the output as complete, and an output once written is not lost. The bytes depend only on the data (no time stamps), so the same
computation gives identical files on any machine or executor.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import platform
import re
import shutil
import zipfile
from pathlib import Path

import numpy as np

from .._version import __version__
from ..background import in_background
from ..errors import NMFilterError
from ..lazy import installed_version
from ..records import ground_truth, history
from ..registry import GENERATED_MESHES

__all__ = ["versions", "file_sha256", "save", "save_result", "further_outputs", "check_paths", "check_output_suffix",
           "write_npz", "write_json", "open_new", "sidecar_path", "ground_truth_path", "temporary_of"]

SIDECAR_SCHEMA = 1
_ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)


def versions() -> dict:
    """Versions of nm_filters and of the libraries that shape its output.

    Examples
    --------
    >>> sorted(versions())
    ['nm_filters', 'numpy', 'pymeshlab', 'python', 'scipy']
    """
    return {"nm_filters": __version__, "pymeshlab": installed_version("pymeshlab"), "numpy": np.__version__,
            "scipy": installed_version("scipy"), "python": platform.python_version()}


def file_sha256(path) -> str:
    """SHA-256 of a file's bytes, as hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


#: Extensions pymeshlab 2025.7 writes meshes to.
WRITABLE_SUFFIXES = frozenset({".obj", ".ply", ".off", ".stl", ".xyz", ".3ds", ".dae", ".wrl",
                               ".x3d", ".ctm", ".e57", ".u3d", ".idtf", ".nxs", ".nxz", ".3mf"})


def check_output_suffix(path) -> None:
    """Refuse an output path whose extension pymeshlab cannot write, before any work is done.

    Examples
    --------
    >>> check_output_suffix("out.txt")
    Traceback (most recent call last):
    ...
    nm_filters.errors.NMFilterError: out.txt: pymeshlab cannot write '.txt' meshes; use .obj, .ply, .off, .stl, ...
    """
    suffix = Path(path).suffix.lower()
    if suffix not in WRITABLE_SUFFIXES:
        raise NMFilterError(str(path), f"pymeshlab cannot write {suffix or 'extension-less'!r} meshes; "
                            "use .obj, .ply, .off, .stl, ...")


def check_paths(input_path, output, *, overwrite: bool = False) -> None:
    """Refuse a missing input, an output pymeshlab cannot write (:func:`check_output_suffix`),
    an existing output (unless ``overwrite``) and output = input.

    Examples
    --------
    >>> check_paths("no/such/mesh.obj", "out.ply")
    Traceback (most recent call last):
    ...
    FileNotFoundError: input no/such/mesh.obj not found
    """
    input_path, output = Path(input_path), Path(output)
    if not input_path.is_file():
        raise FileNotFoundError(f"input {input_path} not found")
    check_output_suffix(output)
    if output.exists() and not overwrite:
        raise FileExistsError(f"output {output} exists (use --overwrite to replace it)")
    if output.resolve() == input_path.resolve():
        raise FileExistsError("output must differ from input: the input file is never changed")


def sidecar_path(output) -> Path:
    """``OUTPUT.json`` for an output mesh path."""
    output = Path(output)
    return output.with_name(output.name + ".json")


def ground_truth_path(output) -> Path:
    """``OUTPUT.npz`` for an output mesh path."""
    output = Path(output)
    return output.with_name(output.name + ".npz")


def _temporary(path: Path) -> Path:
    # keep the extension: pymeshlab picks the format from it
    return path.with_name(f".{path.stem}.partial-{os.getpid()}{path.suffix}")


def _temporary_folder(output: Path) -> Path:
    return output.parent / f".nm-partial-{os.getpid()}-{output.name}"


def open_new(path, mode: str = "wb", **options):
    """A new file at ``path``, opened for writing: whatever was at the name (a leftover, a
    symbolic link) is removed first, never written through, and the file is created
    exclusively (a link put there meanwhile is an error, not a way out of the folder).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp()); (d / "elsewhere").write_text("mine")
    4
    >>> (d / "out.txt").symlink_to(d / "elsewhere")
    >>> with open_new(d / "out.txt", "w") as handle:
    ...     _ = handle.write("new")
    >>> (d / "elsewhere").read_text(), (d / "out.txt").is_symlink()
    ('mine', False)
    """
    path = Path(path)
    _remove(path)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
                 | getattr(os, "O_CLOEXEC", 0), 0o644)
    return os.fdopen(fd, mode, **options)


def _remove(path: Path) -> None:
    """Remove a file, a link (not what it points to) or a folder of ours at ``path``, if any."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


# the names :func:`_temporary` and :func:`_temporary_folder` make
_TEMPORARY_NAME = re.compile(r"\.nm-partial-\d+-(?P<folder_of>.+)|\.(?P<stem>.+)\.partial-\d+(?P<suffix>\.[^.]*)?")


def temporary_of(name: str) -> tuple[str, bool] | None:
    """What a temporary name of :func:`save_result` stands for: ``(output name, is a folder)``,
    or None for any other name (a killed run leaves these; the batch removes its own).

    Examples
    --------
    >>> temporary_of(".ball.partial-123.ply"), temporary_of(".nm-partial-9-ball.obj"), temporary_of("ball.ply")
    (('ball.ply', False), ('ball.obj', True), None)
    """
    match = _TEMPORARY_NAME.fullmatch(name)
    if match is None:
        return None
    if match["folder_of"]:
        return match["folder_of"], True
    return match["stem"] + (match["suffix"] or ""), False


def _fsync(path: Path) -> None:
    with open(path, "rb") as handle:
        os.fsync(handle.fileno())


def _fsync_folder(folder: Path) -> None:
    try:   # POSIX: a folder opened read-only can be fsynced (not on every system)
        handle = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(handle)
    except OSError:
        pass
    finally:
        os.close(handle)


def _commit(moves: list[tuple[Path, Path]]) -> None:
    """Move written temporary files to their final names, durably, in the order given.

    Every temporary file is fsynced first, all at once (one thread each: the file system
    commits them together, so the wait is about that of a single fsync), so that no final
    name ever holds a half-written file, not even after a power cut; then each is renamed
    (atomic), and each folder is fsynced once, so that the new names survive a power cut
    too.
    """
    waits = [in_background(_fsync, tmp) for tmp, _ in moves]
    for wait in waits:
        wait()
    for tmp, final in moves:
        os.replace(tmp, final)
    for folder in dict.fromkeys(final.parent for _, final in moves):
        _fsync_folder(folder)


def _stage_mesh(ms, output: Path, options: dict, folder: Path) -> list[tuple[Path, Path]]:
    """Save the current mesh into the private ``folder`` beside ``output``; return the moves.

    Writers such as OBJ add companions (``NAME.obj.mtl``, textures) that reference the mesh's
    own name, so the mesh is written under its final name in the private folder; the
    companions move first and the mesh last.
    """
    try:
        ms.save_current_mesh(str(folder / output.name), **options)
    except Exception as error:   # pymeshlab's "Output Stream Error" on a full disk, say
        if type(error).__name__ != "PyMeshLabException":
            raise
        text = " ".join(str(error).replace(str(folder / output.name), str(output)).split())
        free = shutil.disk_usage(output.parent).free
        raise NMFilterError(str(output), f"pymeshlab could not write it ({text}; {free} bytes free "
                            "on its file system)") from None
    companions = [p for p in folder.iterdir() if p.name != output.name]
    return [(path, output.parent / path.name) for path in companions + [folder / output.name]]


@contextlib.contextmanager
def _staging(path: Path):
    """The temporary name of ``path``, removed if writing it fails; an ``OSError`` that names
    no file (a full disk: ENOSPC) is raised again naming ``path``."""
    tmp = _temporary(path)
    try:
        yield tmp
    except BaseException as error:
        tmp.unlink(missing_ok=True)
        if isinstance(error, OSError) and error.filename is None and error.errno:
            raise OSError(error.errno, f"{error.strerror or error} (writing {path.name})", str(path)) from error
        raise


def _stage_npz(path: Path, arrays: dict, compress: bool) -> Path:
    method = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    with _staging(path) as tmp, open_new(tmp) as handle, \
            zipfile.ZipFile(handle, "w", compression=method) as archive:
        for name in sorted(arrays):
            buffer = io.BytesIO()
            np.lib.format.write_array(buffer, np.ascontiguousarray(arrays[name]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_EPOCH)
            info.external_attr = 0o644 << 16
            info.compress_type = method
            archive.writestr(info, buffer.getvalue(), compresslevel=1 if compress else None)
    return tmp


def _stage_json(path: Path, data: dict) -> Path:
    try:   # strict JSON: a NaN would make the sidecar unreadable by other tools
        text = json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n"
    except ValueError as error:
        raise NMFilterError("sidecar", f"{path.name}: {error} (NaN or infinity)") from None
    with _staging(path) as tmp, open_new(tmp, "w", encoding="utf-8") as handle:
        handle.write(text)
    return tmp


def write_npz(path, arrays: dict, *, compress: bool = False) -> None:
    """Write ``arrays`` as an ``.npz`` with fixed zip time stamps, atomically and durably.

    ``numpy.savez`` stamps the current time into the archive; this writer does not, so equal
    arrays give equal bytes. Uncompressed by default (the fast path: ≈ 0.1 s for the ground
    truth of 1.3 M faces); ``compress=True`` deflates at level 1, which roughly halves the
    file for about ten times the time (figures in docs/quickstart.md). ``numpy.load`` reads both.
    """
    path = Path(path)
    _commit([(_stage_npz(path, arrays, compress), path)])


def write_json(path, data: dict) -> None:
    """Write ``data`` as indented, key-sorted JSON, atomically and durably."""
    path = Path(path)
    _commit([(_stage_json(path, data), path)])


def save_result(ms, output, *, extra: dict | None = None, overwrite: bool = False,
                save_options: dict | None = None, with_ground_truth: bool = True,
                compress_ground_truth: bool = False) -> dict:
    """Save the current mesh of ``ms`` with its sidecar and ground truth.

    Parameters
    ----------
    ms : pymeshlab.MeshSet
    output : path
        Mesh file to write; its extension picks the format (any that pymeshlab writes).
    extra : dict, optional
        More sidecar fields (input file and hash, pipeline, ...).
    overwrite : bool
        Replace existing files; otherwise an existing ``output`` raises FileExistsError.
    save_options : dict, optional
        Passed to ``MeshSet.save_current_mesh`` (e.g. ``binary=True``).
    with_ground_truth : bool
        Write ``OUTPUT.npz``. With False (a mesh no nm filter touched, which has no ground
        truth) no ``.npz`` is written, an old one beside ``output`` is removed, and the
        sidecar's ``ground_truth`` is None instead of the file name.
    compress_ground_truth : bool
        Deflate ``OUTPUT.npz`` (see :func:`write_npz`): smaller, slower.

    Returns
    -------
    dict
        The sidecar that was written. Its ``companions`` (present when there are any) name the
        files the mesh writer put beside the mesh and the mesh refers to: an OBJ's
        ``NAME.obj.mtl``, and the mesh's texture images, written as pymeshlab's
        ``save_current_mesh`` does, so that a textured input stays textured.

    Examples
    --------
    >>> import pymeshlab, tempfile, os, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
    >>> _ = nm_filters.apply_coord_noise_gaussian(ms, seed=1)
    >>> out = os.path.join(tempfile.mkdtemp(), "noisy.ply")
    >>> save_result(ms, out)["steps"][0]["filter"]
    'apply_coord_noise_gaussian'
    """
    output = Path(output)
    if output.exists() and not overwrite:
        raise FileExistsError(f"{output} exists (use overwrite to replace it)")
    output.parent.mkdir(parents=True, exist_ok=True)
    folder = _temporary_folder(output)
    _remove(folder)   # a leftover, or a link that would take the mesh out of the folder
    folder.mkdir()
    moves = []
    try:   # everything is written before anything is moved into place, the sidecar last
        moves += _stage_mesh(ms, output, save_options or {}, folder)
        companions = sorted(final.name for _, final in moves if final != output)
        sidecar = {
            "schema": SIDECAR_SCHEMA,
            "output": output.name,
            "steps": history(ms),
            "versions": versions(),
            "vertices": ms.current_mesh().vertex_number(),
            "faces": ms.current_mesh().face_number(),
        }
        sidecar["ground_truth"] = ground_truth_path(output).name if with_ground_truth else None
        if companions:   # files the writer added beside the mesh that it refers to (.mtl, textures)
            sidecar["companions"] = companions
        sidecar.update(extra or {})
        if with_ground_truth:
            npz = ground_truth_path(output)
            moves.append((_stage_npz(npz, ground_truth(ms), compress_ground_truth), npz))
        moves.append((_stage_json(sidecar_path(output), sidecar), sidecar_path(output)))
        if not with_ground_truth:
            ground_truth_path(output).unlink(missing_ok=True)   # never leave another run's truth beside it
        _commit(moves)
    finally:
        for tmp, _ in moves:
            tmp.unlink(missing_ok=True)   # left only by a failure
        for path in folder.iterdir():
            path.unlink()
        folder.rmdir()
    return sidecar


def save(ms, path, *, overwrite: bool = True, **options) -> dict:
    """Save the current mesh like ``ms.save_current_mesh(path)``, with its sidecar
    ``PATH.json`` (filters, parameters, seeds, versions) and ground truth ``PATH.npz``.

    ``nm_filters.save``: :func:`save_result` with ``overwrite=True`` by default, as
    ``save_current_mesh`` replaces an existing file, and the ground truth only for a mesh an
    nm filter changed (else no ``.npz``); ``options`` are :func:`save_result`'s
    (``save_options``, ``extra``, ``compress_ground_truth``, ``with_ground_truth``).

    Examples
    --------
    >>> import os, tempfile, pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_torus()
    >>> ms = nm_filters.meshing_remove_random_vertices(ms, probability=0.1, seed=0)
    >>> folder = tempfile.mkdtemp(); _ = nm_filters.save(ms, os.path.join(folder, "holed.ply"))
    >>> sorted(os.listdir(folder))
    ['holed.ply', 'holed.ply.json', 'holed.ply.npz']
    """
    options.setdefault("with_ground_truth", bool(history(ms)))
    return save_result(ms, path, overwrite=overwrite, **options)


def further_outputs(ms, output) -> list[tuple[int, Path]]:
    """The other meshes that the last generating step of the current mesh added (a
    ``generator`` filter's further outputs, :data:`nm_filters.registry.GENERATED_MESHES`: e.g.
    one range mesh per view of ``generate_virtual_scan``), each with its own output path
    ``<output stem>-<mesh label>.<fmt>`` beside ``output``.

    Returns
    -------
    list of (int, pathlib.Path)
        Mesh id and output path of each further mesh; empty when no step generated meshes.

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=1)
    >>> further_outputs(ms, "out.ply")
    []
    """
    output = Path(output)
    current = ms.current_mesh_id()
    for entry in reversed(history(ms)):
        ids = entry["info"].get(GENERATED_MESHES)
        if ids:
            return [(i, output.with_name(f"{output.stem}-{ms.mesh(i).label()}{output.suffix}"))
                    for i in ids if i != current and ms.mesh_id_exists(i)]
    return []
