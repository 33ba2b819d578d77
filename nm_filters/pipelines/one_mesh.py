"""What the one-mesh commands (``apply``, ``corrupt``, ``render``, ``probe``) share: the work
run in a child process, so that a crash of pymeshlab is one line and exit status 1, and
load → change → save with the same rule for every file written.

pymeshlab kills its process on some degenerate inputs (``generate_sampling_poisson_disk`` on
coincident vertices: SIGSEGV; ``generate_convex_hull`` on collinear faces: a corrupted heap,
SIGABRT). A batch runs every task in a worker process and records such a death as a failed
row; these commands fork a child for their work instead and wait for it (a few milliseconds:
the child shares the parent's memory until it writes). Pre-checks of the known degenerate
inputs would be cheaper still but only cover the crashes found so far; the child catches
every one, including those nobody has met yet. The child's output and errors come back to
the parent, which prints them as its own; a crash removes the temporary files the child had
started and leaves no output.

The command line forks before any pymeshlab filter has run in its process, so no OpenMP
thread pool (pymeshlab's) or other threads exist to be lost in the child; a program that calls
:func:`nm_filters.cli.main` after running filters itself forks a process that has.
"""

from __future__ import annotations

import io
import os
import pickle
import re
import selectors
import signal
import sys
import traceback
from pathlib import Path

from ..errors import NMFilterError
from .outputs import file_sha256, further_outputs, ground_truth_path, save_result, sidecar_path, temporary_of

__all__ = ["isolated", "refuse_existing", "transform_file"]


class _Forward(io.TextIOBase):
    """A text stream of the child that sends what is written to the parent through a pipe."""

    def __init__(self, fd: int, like):
        self.fd, self.like = fd, like

    def write(self, text: str) -> int:
        data = text.encode("utf-8", "replace")
        while data:
            data = data[os.write(self.fd, data):]
        return len(text)

    def isatty(self) -> bool:   # progress bars decide as the parent's stream would
        return self.like.isatty()


def isolated(what: str, func, args, folders=()) -> int:
    """``func(args)`` in a forked child process; its exit status, or the exception it raised.

    What the child writes to ``sys.stdout`` and ``sys.stderr`` is written to the parent's.
    If the child dies by a signal (pymeshlab crashed), the temporary files it left in
    ``folders`` are removed and an :class:`~nm_filters.errors.NMFilterError` naming ``what``
    is raised: one line, exit status 1 in the command line. Without ``os.fork`` (Windows)
    ``func`` runs in this process.

    Examples
    --------
    >>> isolated("demo", lambda args: print("from the child", args) or 0, 7)
    from the child 7
    0
    >>> isolated("demo", lambda args: os.kill(os.getpid(), signal.SIGSEGV), None)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    nm_filters.errors.NMFilterError: demo: pymeshlab crashed (SIGSEGV) on this input (a degenerate mesh, ...
    """
    if not hasattr(os, "fork"):
        return func(args)
    pipes = [os.pipe() for _ in range(4)]   # sys.stdout, sys.stderr, the outcome, file descriptor 2
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:   # the child: never returns
        _child(func, args, pipes)
    for reader, writer in pipes:
        os.close(writer)
    outcome, native = _relay(pipes)
    _, status = os.waitpid(pid, 0)
    if not os.WIFSIGNALED(status) and native:
        sys.stderr.write(native.decode("utf-8", "replace"))
    if os.WIFSIGNALED(status):   # what the C library printed as it died is not shown
        for folder in folders:
            _remove_temporaries(Path(folder), pid)
        try:
            name = signal.Signals(os.WTERMSIG(status)).name
        except ValueError:
            name = f"signal {os.WTERMSIG(status)}"
        raise NMFilterError(what, f"pymeshlab crashed ({name}) on this input (a degenerate mesh, such as "
                            "coincident vertices or collinear faces, does that to some of its filters)")
    kind, value, trace = pickle.loads(outcome) if outcome else ("exit", os.WEXITSTATUS(status), "")
    if kind == "error":   # with the child's traceback, which --debug shows
        raise value from _ChildTraceback(trace)
    return value


class _ChildTraceback(Exception):
    """The traceback of an exception raised in :func:`isolated`'s child, as text."""

    def __str__(self) -> str:
        return "in the child process:\n" + self.args[0]


def _child(func, args, pipes) -> None:
    out, err, result, native = (writer for _, writer in pipes)
    for reader, _ in pipes:
        os.close(reader)
    code = 1
    try:
        sys.stdout, sys.stderr = _Forward(out, sys.stdout), _Forward(err, sys.stderr)
        os.dup2(native, 2)   # what C code writes to stderr (a dying C library's last words)
        try:
            outcome = ("exit", int(func(args) or 0), "")
        except BaseException as error:   # raised again in the parent, which reports it
            outcome = ("error", error, traceback.format_exc())
        try:
            data = pickle.dumps(outcome)
        except Exception:
            data = pickle.dumps(("error", NMFilterError(type(outcome[1]).__name__, str(outcome[1])), outcome[2]))
        while data:
            data = data[os.write(result, data):]
        code = 0
    finally:
        os._exit(code)


def _relay(pipes) -> tuple[bytes, bytes]:
    """Copy the child's ``sys.stdout`` and ``sys.stderr`` to ours until it closes them; the
    bytes of its outcome and of what it wrote to file descriptor 2."""
    streams = {pipes[0][0]: sys.stdout, pipes[1][0]: sys.stderr}
    kept = {pipes[2][0]: bytearray(), pipes[3][0]: bytearray()}
    selector = selectors.DefaultSelector()
    for fd in [*streams, *kept]:
        selector.register(fd, selectors.EVENT_READ)
    open_fds = len(streams) + len(kept)
    while open_fds:
        for key, _ in selector.select():
            data = os.read(key.fd, 1 << 16)
            if not data:
                selector.unregister(key.fd)
                os.close(key.fd)
                open_fds -= 1
            elif key.fd in streams:
                streams[key.fd].write(data.decode("utf-8", "replace"))
                streams[key.fd].flush()
            else:
                kept[key.fd] += data
    selector.close()
    return bytes(kept[pipes[2][0]]), bytes(kept[pipes[3][0]])


def _remove_temporaries(folder: Path, pid: int) -> None:
    """The temporary files and folders of :func:`nm_filters.pipelines.outputs.save_result` made by
    process ``pid`` in ``folder``."""
    import shutil
    if not folder.is_dir():
        return
    mine = re.compile(rf"\.nm-partial-{pid}-.+|\..+\.partial-{pid}(\.[^.]*)?")
    for path in folder.iterdir():
        if temporary_of(path.name) and mine.fullmatch(path.name):
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path, ignore_errors=True)
            else:
                path.unlink(missing_ok=True)


def refuse_existing(outputs, overwrite: bool) -> None:
    """Refuse, unless ``overwrite``, any of the files :func:`nm_filters.pipelines.outputs.save_result`
    writes for each output mesh (the mesh, ``OUTPUT.json``, ``OUTPUT.npz``) that exists.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp()); _ = (d / "out.ply.json").write_text("my notes")
    >>> refuse_existing([d / "out.ply"], overwrite=False)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    FileExistsError: .../out.ply.json exists (use --overwrite to replace it)
    """
    if overwrite:
        return
    for output in outputs:
        for path in (output, sidecar_path(output), ground_truth_path(output)):
            if os.path.lexists(path):
                raise FileExistsError(f"{path} exists (use --overwrite to replace it)")


def transform_file(args, what: str, change, extra: dict) -> int:
    """Load ``args.input``, run ``change(ms)``, save the result to ``args.output`` with its
    sidecar (``extra`` added) and ground truth, and the further meshes a generating step
    added beside it; in a child process (:func:`isolated`). Prints ``wrote PATH`` for each.

    ``change(ms)`` returns whether an nm filter ran (then ``OUTPUT.npz`` is written). No file
    at any name written is replaced unless ``args.overwrite`` (checked for the output before
    the input is read, for the further meshes before anything is written).
    """
    refuse_existing([args.output], args.overwrite)
    return isolated(what, lambda _: _transform(args, what, change, extra), None, [args.output.parent])


def _transform(args, what: str, change, extra: dict) -> int:
    from ..loading import load
    from ..progress import Steps, is_big_input
    with Steps(3, desc=getattr(args, "command", None) or what, enabled=is_big_input([args.input])) as steps:
        steps(f"reading {args.input.name}")
        ms = load(args.input)
        steps(what)
        nm_filter = change(ms)
        steps(f"writing {args.output.name}")
        extra = {"input": {"path": str(args.input), "sha256": file_sha256(args.input)}, **extra}
        further = further_outputs(ms, args.output)   # e.g. one range mesh per view of a scan
        refuse_existing([path for _, path in further], args.overwrite)
        save_result(ms, args.output, extra=extra, overwrite=args.overwrite, with_ground_truth=nm_filter,
                    compress_ground_truth=args.compress)
        for mesh_id, path in further:
            ms.set_current_mesh(mesh_id)
            save_result(ms, path, extra=extra, overwrite=True, compress_ground_truth=args.compress)
    for path in [args.output, *(path for _, path in further)]:
        print(f"wrote {path}")
    return 0
