"""Batch runs: a pipeline over many meshes, on a process pool or a Dask cluster.

Every (input mesh, variant) pair is one task and one output ``<stem>_<variant>.<fmt>``
(``<stem>.<fmt>`` for a plain chain), written with its JSON sidecar and ``.npz`` ground
truth by :func:`nm_filters.pipelines.outputs.save_result` (temporary names, renamed when complete).
A step that generates several meshes (``generate_virtual_scan``'s range meshes) also writes
each other mesh it added as an output of its own, ``<output stem>-<mesh label>.<fmt>``.
Tasks carry paths and plain data only (MeshSets cannot be pickled); each worker loads its
input itself, so the inputs are never written. Tasks always run in worker processes: some
corrupt files make pymeshlab abort its process, which then fails that input alone.

``manifest.jsonl`` in the output folder has one row per output, sorted by output name, with
no times in it: the input's name and SHA-256, the variant, the recipe hash (steps + seed),
``status`` (``done`` or ``failed``), the SHA-256 of each written file, or the error. Rows are
appended as tasks finish and the file is rewritten sorted at the end, so a run that was
killed and then resumed ends with exactly the files and manifest of an uninterrupted run:
a rerun skips an output whose row is ``done`` with the same input hash and recipe and
whose files still have the recorded hashes, and redoes everything else. One run per output
folder at a time (a lock file guards it); leftovers of a killed run are removed first.

Executors give identical bytes: the seeds depend only on the pipeline seed, the input's
content hash, the variant and the step index (:meth:`Pipeline.apply`).
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import json
import os
import shutil
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from .batch_options import FORMATS, add_arguments, limits_from_args
from ..errors import NMFilterError, ParameterError, run_guarded
from ..loading import load
from .outputs import file_sha256, further_outputs, ground_truth_path, open_new, save_result, sidecar_path, temporary_of
from .pipeline import Pipeline, pymeshlab_defaults
from .pipeline_files import load_pipeline
from ..progress import progress
from .workers import Limits, dask_results, local_results

__all__ = ["MESH_SUFFIXES", "MANIFEST", "BatchSummary", "find_inputs", "plan",
           "manifest_row", "run_lock", "run_task", "run_tasks", "check_executor", "run_batch", "read_manifest", "run_from_args",
           "script_main"]

MESH_SUFFIXES = {".obj", ".ply", ".off", ".stl", ".tri", ".asc", ".xyz", ".pts", ".3ds",
                 ".dae", ".wrl", ".x3d", ".vmi", ".ptx", ".glb", ".gltf"}
MANIFEST = "manifest.jsonl"
_LOCK_FILE = ".nm-run.lock"
_NAME_MAX = 255     # bytes in a file name on the usual file systems
_NAME_ROOM = 24     # what the sidecar's and the temporary names add to an output name
_PYMESHLAB_LOCK = threading.Lock()  # pymeshlab is not thread-safe: one task per process at a time


@dataclass
class BatchSummary:
    """What a batch run did: counts, the failures and the wall time; ``manifest_error`` says
    why ``manifest.jsonl`` could not be written (a full disk), if it could not.

    Examples
    --------
    >>> print(BatchSummary(done=2, failed=1, failures=[("a_x.ply", "OSError: unreadable")]))
    2 done, 0 skipped, 1 failed in 0.0 s
      failed: a_x.ply: OSError: unreadable
    """

    done: int = 0
    skipped: int = 0
    failed: int = 0
    seconds: float = 0.0
    failures: list = field(default_factory=list)
    manifest_error: str | None = None

    def __str__(self) -> str:
        text = (f"{self.done} done, {self.skipped} skipped, {self.failed} failed "
                f"in {self.seconds:.1f} s")
        lines = [text] + [f"  failed: {out}: {err}" for out, err in self.failures]
        return "\n".join(lines + ([f"  manifest not written: {self.manifest_error}"] if self.manifest_error else []))


def find_inputs(sources, output_dir=None) -> list[tuple[Path, str]]:
    """Input meshes as ``(path, name)``: files as given, folders searched recursively.

    ``name`` is the file's name for a file argument and its path relative to the folder
    otherwise; files inside ``output_dir`` are never taken as inputs.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp()); (d / "a.obj").write_text("v 0 0 0\\n")
    8
    >>> [name for _, name in find_inputs([d])]
    ['a.obj']
    """
    output_dir = Path(output_dir).resolve() if output_dir is not None else None
    found = []
    for source in sources:
        source = Path(source)
        if source.is_dir():
            for path in sorted(source.rglob("*")):
                if (path.is_file() and path.suffix.lower() in MESH_SUFFIXES
                        and not path.name.startswith(".")
                        and not (output_dir and output_dir in path.resolve().parents)):
                    found.append((path, path.relative_to(source).as_posix()))
        elif source.exists():
            found.append((source, source.name))
        else:
            raise FileNotFoundError(f"input {source} not found")
    return found


def _refuse_inputs_inside_output(inputs, output_dir: Path) -> None:
    """Refuse an input folder that is the output folder or inside it: the files of the output
    folder are never taken as inputs, so such a folder would give none."""
    out = output_dir.resolve()
    for source in inputs:
        source = Path(source)
        if source.is_dir() and (source.resolve() == out or out in source.resolve().parents):
            where = "is" if source.resolve() == out else "is inside"
            raise ParameterError("run", f"the input folder {source} {where} the output folder {output_dir}, "
                                 "whose files are never taken as inputs; choose another --output", "output")


def _named_task(out: str, name: str, variant: str, digest, pipeline: Pipeline, error: str) -> dict:
    """A task that fails before it starts (``output_error``), e.g. an output name too long."""
    return {"input_name": name, "input_sha256": digest, "variant": variant, "output": out,
            "recipe": pipeline.recipe_hash(variant), "output_error": error}


def _output_name(input_name: str, variant: str, fmt: str) -> str:
    stem = input_name.rsplit(".", 1)[0].replace("/", "-")
    return f"{stem}_{variant}.{fmt}" if variant else f"{stem}.{fmt}"


def plan(pipeline: Pipeline, inputs, output_dir, fmt: str = "ply") -> list[dict]:
    """The tasks of a batch run, sorted by output name (plain data, safe to send anywhere).

    Raises ParameterError on an unknown format, two inputs that would write the same
    output, or an output that would replace an input.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from nm_filters.pipelines.pipeline import Step
    >>> d = pathlib.Path(tempfile.mkdtemp()); _ = (d / "a.obj").write_text("v 0 0 0\\n")
    >>> p = Pipeline({"x": [Step("meshing_remove_null_faces")]})
    >>> [t["output"] for t in plan(p, find_inputs([d]), d / "out")]
    ['a_x.ply']
    """
    if fmt not in FORMATS:
        raise ParameterError("run", f"format {fmt!r} is not one of {', '.join(FORMATS)}", "format")
    from ..registry import list_filters
    output_dir = Path(output_dir).resolve()
    data = pipeline.to_dict()
    nm = set(list_filters())
    defaults = pymeshlab_defaults([f for f in pipeline.filters() if f not in nm])
    tasks, owners = [], {}
    input_paths = {Path(p).resolve() for p, _ in inputs}
    for path, name in inputs:
        try:
            digest, error = file_sha256(path), None
        except OSError as exc:
            digest, error = None, f"{type(exc).__name__}: {exc}"
        for variant in pipeline.variants:
            out = _output_name(name, variant, fmt)
            if out in owners:
                raise ParameterError("run", f"inputs {owners[out]!r} and {name!r} would both write {out}", "input")
            if len(os.fsencode(out)) + _NAME_ROOM > _NAME_MAX:
                tasks.append(_named_task(out, name, variant, digest, pipeline, f"OSError: the output name "
                             f"{out!r} is too long for the file system ({len(os.fsencode(out))} bytes; "
                             f"at most {_NAME_MAX - _NAME_ROOM} leave room for the sidecar and the "
                             "temporary names): rename the input"))
                owners[out] = name
                continue
            if (output_dir / out).resolve() in input_paths:
                raise ParameterError("run", f"output {out} would replace an input; choose another --output", "output")
            owners[out] = name
            tasks.append({"input": str(Path(path).resolve()), "input_name": name, "input_sha256": digest,
                          "input_error": error, "variant": variant, "output": out,
                          "output_dir": str(output_dir), "recipe": pipeline.recipe_hash(variant),
                          "pipeline": data, "pymeshlab_defaults": defaults})
    _refuse_shared_names(tasks, pipeline)
    return sorted(tasks, key=lambda t: t["output"])


def _further_names(steps, out: str) -> list[str]:
    """Every name a mesh added by one of ``steps`` may be written under beside ``out``
    (:func:`nm_filters.pipelines.outputs.further_outputs`: ``<out stem>-<mesh label>.<fmt>``), known
    from the parameters alone: the range meshes of ``generate_virtual_scan``, labelled
    ``virtual_scan_view<k>`` for camera k (a camera that sees nothing adds none). Its other
    outputs and every other step leave one mesh, the output itself."""
    from ..registry import get_spec
    stem, fmt = out.rsplit(".", 1)
    names = []
    for step in steps:
        if step.filter == "generate_virtual_scan":
            values = get_spec(step.filter).resolve(dict(step.params))
            if values["output"] == "range_meshes":
                views = (1 if values["camera_position"] is not None else values["view_count"]
                         if values["view_count"] is not None else len(values["viewpoints"]))
                names += [f"{stem}-virtual_scan_view{k}.{fmt}" for k in range(views)]
    return names


def _refuse_shared_names(tasks: list[dict], pipeline: Pipeline) -> None:
    """Refuse two outputs of a run that would share a name, an output and a further mesh of
    another's (a variant named like another variant's range meshes), before anything runs."""
    writers = {}
    for task in sorted(tasks, key=lambda t: t["output"]):
        for name in [task["output"]] + _further_names(pipeline.variants[task["variant"]], task["output"]):
            first = writers.setdefault(name, task["output"])
            if first != task["output"]:
                raise ParameterError("run", f"{name} would be written twice, as {_role(name, first)} and "
                                     f"as {_role(name, task['output'])}: rename a variant or an input", "variant")


def _role(name: str, output: str) -> str:
    return f"the output {output}" if output == name else f"a mesh the steps of {output} add"


def manifest_row(task: dict, status: str, **more) -> dict:
    """The manifest row of ``task`` with ``status`` (``done`` or ``failed``) and more fields.

    Examples
    --------
    >>> task = {"output": "a.ply", "input_name": "a.obj", "input_sha256": "00", "variant": "",
    ...         "recipe": "ff"}
    >>> manifest_row(task, "failed", error="OSError: unreadable")["error"]
    'OSError: unreadable'
    """
    row = {"output": task["output"], "input": task["input_name"], "input_sha256": task["input_sha256"],
           "variant": task["variant"], "recipe": task["recipe"], "status": status}
    row.update(more)
    return row


def _output_files(out: Path) -> list[Path]:
    return [out, ground_truth_path(out), sidecar_path(out)]


def run_task(task: dict) -> dict:
    """Run one (input, variant) task and write its output; returns its manifest row.

    Never raises for a bad input: the error goes into the row (``status='failed'``) and
    no output file of the task is left behind.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from nm_filters.pipelines.pipeline import Step
    >>> d = pathlib.Path(tempfile.mkdtemp()); _ = (d / "bad.obj").write_text("nonsense")
    >>> task, = plan(Pipeline({"x": [Step("meshing_remove_null_faces")]}), find_inputs([d]), d)
    >>> run_task(task)["status"]
    'failed'
    """
    out = Path(task["output_dir"]) / task["output"]
    written = _output_files(out)
    with _PYMESHLAB_LOCK:
        try:
            if task["input_error"]:
                raise OSError(task["input_error"])
            pipeline = Pipeline.from_dict(task["pipeline"])
            ms = load(task["input"])
            _check_loaded(ms)
            chain = pipeline.apply(ms, task["variant"], key=task["input_sha256"],
                                   defaults=task["pymeshlab_defaults"])
            extra = {
                "input": {"name": task["input_name"], "sha256": task["input_sha256"]},
                "pipeline": {"name": pipeline.name, "variant": task["variant"], "seed": pipeline.seed,
                             "recipe": task["recipe"],
                             "steps": [s.to_dict() for s in pipeline.variants[task["variant"]]]},
                "chain": chain,
            }
            further = further_outputs(ms, out)
            for _, path in further:   # never replace a file this recipe did not make
                if path.exists() and not task.get("overwrite") and not _sidecar_says_made_here(task, path):
                    raise FileExistsError(f"{path.name} exists and was not made by this recipe from "
                                          "this input; use --overwrite to replace it")
            # the writer's companions (an OBJ's .mtl, texture images) are the row's files too;
            # a texture shared by outputs of one folder is owned by each of their rows
            companions = save_result(ms, out, extra=extra, overwrite=True).get("companions", [])
            current = ms.current_mesh_id()
            for mesh_id, path in further:
                written += _output_files(path)
                ms.set_current_mesh(mesh_id)
                companions += save_result(ms, path, extra=extra, overwrite=True).get("companions", [])
            ms.set_current_mesh(current)
        except Exception as error:  # a bad input is reported, never stops the batch
            for path in written:
                with contextlib.suppress(OSError):
                    path.unlink(missing_ok=True)
            # the input's name, not its absolute path: rows do not depend on where inputs live
            message = " ".join(str(error).replace(task["input"], task["input_name"]).split())
            return manifest_row(task, "failed", error=f"{type(error).__name__}: {message}")
    files = written + [out.parent / name for name in sorted(set(companions))]
    return manifest_row(task, "done", files={p.name: file_sha256(p) for p in files})


def _check_loaded(ms) -> None:
    """Refuse faces that refer to vertices the file does not have, which pymeshlab can load from
    some corrupt files (:func:`nm_filters.load` has refused no vertices and NaN already)."""
    from ..errors import MeshError
    mesh = ms.current_mesh()
    if mesh.face_number():
        faces = mesh.face_matrix()
        if not 0 <= faces.min() <= faces.max() < mesh.vertex_number():
            raise MeshError("load_new_mesh", "faces refer to vertices the file does not have (a corrupt file)")


def read_manifest(output_dir) -> dict:
    """The manifest rows of ``output_dir`` by output name (later rows win; a torn last line is ignored).

    Examples
    --------
    >>> import tempfile
    >>> read_manifest(tempfile.mkdtemp())
    {}
    """
    path = Path(output_dir) / MANIFEST
    rows = {}
    if path.exists():
        for line in path.read_text(encoding="utf-8").splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(row, dict) and "output" in row:
                rows[row["output"]] = row
    return rows


def _still_valid(row: dict | None, task: dict, output_dir: Path) -> bool:
    if not row or row.get("status") != "done":
        return False
    if any(row.get(k) != task[k] for k in ("input_sha256", "recipe", "variant")):
        return False
    files = row.get("files") or {}
    expected = set(_task_files(task))
    if not expected <= set(files):   # a generating step may have written further outputs
        return False
    return all((output_dir / n).is_file() and file_sha256(output_dir / n) == h for n, h in files.items())


def _append_row(handle, row: dict) -> None:
    # written, not fsynced: a row lost in a crash only makes the next run redo that output
    handle.write((json.dumps(row, sort_keys=True) + "\n").encode("utf-8"))


def _refuse_links(output_dir: Path) -> None:
    """A run never writes through a symbolic link: the manifest being one is refused (its
    other files are written under temporary names and renamed over whatever is there)."""
    path = output_dir / MANIFEST
    if path.is_symlink():
        raise NMFilterError("run", f"{path} is a symbolic link (to {os.readlink(path)}): a run never "
                            "writes through one; remove it or choose another --output", "output")


def _open_manifest(output_dir: Path):
    fd = os.open(output_dir / MANIFEST, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NOFOLLOW
                 | os.O_CLOEXEC, 0o644)
    return os.fdopen(fd, "ab", buffering=0)   # unbuffered: a failed write leaves nothing to flush


def _write_manifest(output_dir: Path, rows: list[dict]) -> None:
    tmp = output_dir / f".{MANIFEST}.partial"
    try:
        with open_new(tmp, "w", encoding="utf-8") as handle:
            handle.write("".join(json.dumps(r, sort_keys=True) + "\n" for r in rows))
        os.replace(tmp, output_dir / MANIFEST)
    finally:
        tmp.unlink(missing_ok=True)   # left only by a failure


def _manifest_error(output_dir: Path, error: OSError) -> str:
    return (f"{output_dir / MANIFEST}: {error.strerror or error}: rows not recorded; "
            "a rerun redoes the outputs they stand for")


@contextlib.contextmanager
def run_lock(output_dir):
    """Hold the lock of ``output_dir`` for a run: one run per output folder at a time.

    An operating-system lock (``flock``) on ``.nm-run.lock`` in the folder, which the kernel
    releases when its holder dies, however it dies: a lock file left by a killed run is taken
    over by the next run, and runs that start at once over it never hold it together (the
    file is unlinked only by its holder, which a run checks after locking). While one run
    holds it, another is refused at once with an :class:`~nm_filters.errors.NMFilterError`
    "another run is writing into DIR". The file is opened without following a symbolic link
    (one is refused). A file system without ``flock`` (some network ones) refuses the run.

    Examples
    --------
    >>> import tempfile
    >>> folder = tempfile.mkdtemp()
    >>> with run_lock(folder):
    ...     with run_lock(folder):
    ...         pass  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    nm_filters.errors.NMFilterError: run: another run (pid ...) is writing into ...
    """
    import fcntl
    output_dir = Path(output_dir)
    lock = output_dir / _LOCK_FILE
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
        except OSError as error:
            raise NMFilterError("run", f"cannot open the lock file {lock}: {error.strerror or error} "
                                "(a symbolic link is never followed)") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as error:
            os.close(fd)
            if error.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise NMFilterError("run", f"cannot lock {lock}: {error.strerror or error}") from None
            holder = _lock_holder(lock)
            raise NMFilterError("run", f"another run{holder} is writing into {output_dir}") from None
        try:
            same = os.fstat(fd).st_ino == os.stat(lock, follow_symlinks=False).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)   # the holder before us unlinked it after we opened it: lock the new one
    try:
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        yield lock
    finally:
        with contextlib.suppress(OSError):
            lock.unlink()   # while still locked: whoever locks the unlinked file sees it is stale
        os.close(fd)


def _lock_holder(lock: Path) -> str:
    try:
        fd = os.open(lock, os.O_RDONLY | os.O_NOFOLLOW)
        try:
            text = os.read(fd, 32).decode().strip()
        finally:
            os.close(fd)
    except (OSError, UnicodeDecodeError):
        return ""
    return f" (pid {text})" if text.isdigit() else ""


def _task_files(task: dict) -> list[str]:
    return list(task.get("files") or (p.name for p in _output_files(Path(task["output"]))))


def _clean_leftovers(output_dir: Path, tasks: list[dict]) -> None:
    """Remove the temporary names of this run's outputs (left by a killed run or worker):
    the hidden ``.NAME.partial-PID.EXT`` files and ``.nm-partial-PID-NAME`` folders of the
    files the tasks write, and the manifest's own; nothing else."""
    ours = {name for task in tasks for name in _task_files(task)}
    for path in output_dir.iterdir():
        stands_for = temporary_of(path.name)
        if path.name == f".{MANIFEST}.partial":
            path.unlink(missing_ok=True)
        elif stands_for and stands_for[0] in ours and stands_for[1] == path.is_dir():
            if stands_for[1]:
                shutil.rmtree(path, ignore_errors=True)
            else:
                path.unlink(missing_ok=True)


def _made_here(task: dict, row: dict | None, output_dir: Path) -> bool:
    """Whether the files already at ``task``'s names may be replaced: none exists, or the
    manifest row or the sidecar says they were made by this recipe from this input."""
    if not any((output_dir / name).exists() for name in _task_files(task)):
        return True
    if row and all(row.get(k) == task[k] for k in ("input_sha256", "recipe", "variant")):
        return True
    return _sidecar_says_made_here(task, output_dir / task["output"])


def _sidecar_says_made_here(task: dict, output: Path) -> bool:
    """Whether the sidecar of ``output`` says this recipe made it from this input."""
    try:
        sidecar = json.loads(sidecar_path(output).read_text(encoding="utf-8"))
        return (sidecar["pipeline"]["recipe"] == task["recipe"]
                and sidecar["input"]["sha256"] == task["input_sha256"])
    except (OSError, ValueError, KeyError, TypeError):
        return False


def _executor_results(tasks: list[dict], jobs: int, scheduler: str | None, worker, limits: Limits):
    """The rows of ``worker(task)`` for ``tasks`` as they finish, on the chosen executor, in
    recycled, limited worker processes (:mod:`nm_filters.pipelines.workers`; work starts now)."""
    if scheduler:
        return dask_results(tasks, jobs, scheduler, worker, limits, _lost_row)
    return local_results(tasks, jobs, worker, limits, _lost_row)


def _lost_row(task: dict, error: str) -> dict:
    return manifest_row(task, "failed", error=error)


def check_executor(jobs: int, scheduler: str | None) -> None:
    """Refuse a bad number of jobs, a malformed scheduler, or Dask missing, before anything
    is written.

    Examples
    --------
    >>> check_executor(0, None)
    Traceback (most recent call last):
    ...
    nm_filters.errors.ParameterError: run: parameter 'jobs': jobs must be a whole number >= 1, got 0
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ParameterError("run", f"jobs must be a whole number >= 1, got {jobs!r}", "jobs")
    if scheduler is None:
        return
    if scheduler != "local-dask" and not scheduler.startswith(("tcp://", "tls://", "ws://", "wss://")):
        raise ParameterError("run", f"scheduler {scheduler!r} is neither 'local-dask' nor an "
                             "address such as tcp://HOST:PORT", "scheduler")
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise NMFilterError("run", "--scheduler needs Dask distributed, an optional extra: "
                            "pip install 'nm-filters[dask]'", "scheduler") from None


def run_batch(pipeline, inputs, output_dir, *, jobs: int = 1, scheduler: str | None = None,
              fmt: str = "ply", seed: int | None = None, show_progress: bool = True,
              limits: Limits | None = None, overwrite: bool = False) -> BatchSummary:
    """Run ``pipeline`` over every input mesh; write outputs, sidecars and the manifest.

    Parameters
    ----------
    pipeline : Pipeline or path or str
        A pipeline, a pipeline file (``.json``, ``.toml``, ``.mlx``) or a meshlab script.
    inputs : iterable of path
        Mesh files and folders (searched recursively).
    output_dir : path
        Created if needed; never an input's folder in a way that would replace an input.
    jobs : int
        Worker processes (:mod:`nm_filters.pipelines.workers`: this process never runs pymeshlab on an
        input, so a crash in it only fails that input); with ``scheduler='local-dask'`` the
        number of Dask workers (ignored for an address).
    scheduler : str, optional
        ``'local-dask'`` or a Dask scheduler address ``tcp://HOST:PORT``.
    fmt : {'ply', 'obj', 'off'}
    seed : int, optional
        Replaces the pipeline's seed.
    show_progress : bool
    limits : nm_filters.pipelines.workers.Limits, optional
        Tasks per worker before it is replaced (default 50), time limit and memory ceiling
        per task (default none).
    overwrite : bool
        Replace files at the outputs' names that this recipe did not make from the same
        input (otherwise the run is refused, naming the first).

    Returns
    -------
    BatchSummary

    Examples
    --------
    >>> import tempfile, pymeshlab
    >>> from nm_filters.pipelines.pipeline import Pipeline, Step
    >>> src = tempfile.mkdtemp(); ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
    >>> ms.save_current_mesh(src + "/ball.ply")
    >>> p = Pipeline({"g": [Step("apply_coord_noise_gaussian")]}, seed=1)
    >>> print(run_batch(p, [src], tempfile.mkdtemp(), show_progress=False))  # doctest: +ELLIPSIS
    1 done, 0 skipped, 0 failed in ...
    """
    start = time.perf_counter()
    pipeline = load_pipeline(pipeline)
    if seed is not None:
        pipeline = pipeline.with_seed(seed)
    check_executor(jobs, scheduler)
    pipeline.validate()
    output_dir = Path(output_dir)
    inputs = list(inputs)
    _refuse_inputs_inside_output(inputs, output_dir)
    found = find_inputs(inputs, output_dir)
    if not found:
        raise ParameterError("run", "no mesh files in the inputs (looked for "
                             + ", ".join(sorted(MESH_SUFFIXES)) + ")", "input")
    tasks = plan(pipeline, found, output_dir, fmt)
    _, summary = run_tasks(tasks, output_dir, jobs=jobs, scheduler=scheduler,
                           desc=pipeline.name or "run", show_progress=show_progress,
                           limits=limits, overwrite=overwrite)
    summary.seconds = time.perf_counter() - start
    return summary


def run_tasks(tasks: list[dict], output_dir, *, worker=None, jobs: int = 1,
              scheduler: str | None = None, desc: str = "run", show_progress: bool = True,
              limits: Limits | None = None, overwrite: bool = False,
              unit: str = "mesh") -> tuple[dict, BatchSummary]:
    """Run ``worker`` over ``tasks`` with the batch engine's guarantees; write the manifest.

    The engine under :func:`run_batch`, for other kinds of task (the denoising benchmark's
    rows): one run per folder (lock), the temporary names of this run's outputs left by a
    killed run removed (before and after), a task skipped when its manifest row is ``done``
    with the same ``input_sha256``, ``recipe`` and ``variant`` and its files still have the
    recorded hashes, the others run in recycled, limited worker processes or on Dask with a
    progress bar, a worker's death a ``failed`` row. A file at an output's name that this
    recipe did not make from this input (per the manifest row or the sidecar) is never
    replaced: the run is refused, naming the first such file, unless ``overwrite``.

    Parameters
    ----------
    tasks : list of dict
        Plain data, sorted by ``output``; each has the keys of :func:`plan`'s tasks that the
        manifest uses (``output``, ``input_name``, ``input_sha256``, ``variant``, ``recipe``)
        and may list its files (names in ``output_dir``) as ``files`` (default: the output
        mesh, its ``.npz`` and ``.json``); a task with ``output_error`` is a failed row at once.
    output_dir : path
    worker : callable, optional
        Default :func:`run_task`. A module-level function ``worker(task) -> row`` (picklable), which never raises and
        returns a row like :func:`run_task`'s (``status``, ``files`` name → SHA-256 or ``error``).
    jobs, scheduler, show_progress
        As in :func:`run_batch` (``scheduler`` is checked here).
    desc : str
        Label of the progress bar.
    limits : nm_filters.pipelines.workers.Limits, optional
        Worker recycling, time limit and memory ceiling (default ``Limits()``).
    overwrite : bool
        Replace files at the outputs' names whatever made them.
    unit : str
        What the progress bar counts (a task of :func:`run_batch` is one output mesh).

    Returns
    -------
    (dict, BatchSummary)
        The manifest rows by output name, and the counts (``seconds`` is this call's time).

    Examples
    --------
    >>> import tempfile
    >>> rows, summary = run_tasks([], tempfile.mkdtemp(), show_progress=False)
    >>> rows, summary.done
    ({}, 0)
    """
    start = time.perf_counter()
    check_executor(jobs, scheduler)
    worker = worker or run_task
    limits = limits or Limits()
    output_dir = Path(output_dir)
    output_dir.mkdir(parents=True, exist_ok=True)
    with run_lock(output_dir):
        _refuse_links(output_dir)
        named = [t for t in tasks if not t.get("output_error")]
        _clean_leftovers(output_dir, named)
        previous = read_manifest(output_dir)
        if not overwrite:
            for task in named:
                if not _made_here(task, previous.get(task["output"]), output_dir):
                    raise NMFilterError("run", f"{output_dir / task['output']} exists and was not made by "
                                        "this recipe from this input (an earlier run with another seed "
                                        "or recipe, or a file of yours); use --overwrite to replace it, "
                                        "or another --output", "output")
        rows, todo, summary = {}, [], BatchSummary()
        for task in tasks:
            if task.get("output_error"):
                rows[task["output"]] = manifest_row(task, "failed", error=task["output_error"])
                summary.failed += 1
                summary.failures.append((task["output"], task["output_error"]))
            elif _still_valid(previous.get(task["output"]), task, output_dir):
                rows[task["output"]] = previous[task["output"]]
                summary.skipped += 1
            else:
                todo.append({**task, "overwrite": True} if overwrite else task)
        with _open_manifest(output_dir) as handle:
            results = _executor_results(todo, jobs, scheduler, worker, limits) if todo else iter(())
            for row in progress(results, total=len(todo), desc=desc, unit=unit,
                                enabled=show_progress and bool(todo)):
                if summary.manifest_error is None:
                    try:
                        _append_row(handle, row)
                    except OSError as error:   # a full disk: the run goes on, its summary says so
                        summary.manifest_error = _manifest_error(output_dir, error)
                rows[row["output"]] = row
                if row["status"] == "done":
                    summary.done += 1
                else:
                    summary.failed += 1
                    summary.failures.append((row["output"], row["error"]))
        try:
            _write_manifest(output_dir, [rows[t["output"]] for t in tasks])
        except OSError as error:
            summary.manifest_error = summary.manifest_error or _manifest_error(output_dir, error)
        _clean_leftovers(output_dir, named)   # of workers killed by a limit, or lost on Dask
    summary.failures.sort()
    summary.seconds = time.perf_counter() - start
    return rows, summary


def run_from_args(pipeline, args) -> int:
    """Run a batch from parsed :func:`add_arguments` options; print the summary.

    Returns 0, or 1 when any output failed or the manifest could not be written.

    Examples
    --------
    >>> parser = argparse.ArgumentParser(); add_arguments(parser)
    >>> run_from_args("paper_table1", parser.parse_args(["-i", "m.obj", "-o", "out"]))  # doctest: +SKIP
    """
    limits = limits_from_args(args)
    summary = run_batch(pipeline, args.input, args.output, jobs=args.jobs, scheduler=args.scheduler,
                        fmt=args.format, seed=args.seed, show_progress=not args.quiet,
                        limits=limits, overwrite=args.overwrite)
    print(summary)
    return 1 if summary.failed or summary.manifest_error else 0


def script_main(pipeline: Pipeline, argv=None) -> int:
    """Entry point of a meshlab script: ``python SCRIPT.py INPUT... --output DIR [options]``.

    Examples
    --------
    >>> from nm_filters.pipelines.pipeline_files import load_pipeline
    >>> script_main(load_pipeline("paper_table1"), ["--help"])  # doctest: +SKIP
    """
    parser = argparse.ArgumentParser(description=pipeline.description or pipeline.name)
    add_arguments(parser, positional_inputs=True)
    return run_guarded(pipeline.name, lambda args: run_from_args(pipeline, args), parser.parse_args(argv))
