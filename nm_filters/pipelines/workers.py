"""Worker processes for batch runs: recycled, time-limited and memory-capped.

Every task runs in a worker process of its own making, never in the process that started
the run (some corrupt files make pymeshlab abort its process; pymeshlab never frees the
custom attributes a task leaves behind). A worker runs one task at a time and is replaced
by a fresh one after ``max_tasks`` tasks, or when its resident memory after a task has
grown by more than ``recycle_growth`` bytes over what it had after its first task, so a
run's memory stays flat however long it is. Limits, off by default: a task that runs
longer than ``task_timeout`` seconds, or whose worker's resident memory goes above
``max_memory`` bytes, is killed with its worker and becomes a ``failed`` row; the rest
goes on. A worker that dies otherwise gets its task once more in a fresh worker; a second
death is a ``failed`` row.

On a process pool (``jobs`` slots) the run's own process starts the workers. On Dask,
each Dask worker process runs its tasks in such a worker of its own, so the same limits
and recycling hold there and a crash never takes the Dask worker down. Workers start from
a fork server that has imported the library (Linux, macOS; cheap, and safe beside the run's
threads), else they are spawned; tasks carry plain data, so the bytes never depend on it.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections import deque
from multiprocessing import current_process, get_all_start_methods, get_context
from multiprocessing.connection import wait

from .limits import Limits, size_text

__all__ = ["Limits", "WorkerSlot", "local_results", "dask_results", "DIED"]

DIED = ("WorkerDied: the worker process died while processing this input "
        "(pymeshlab crashed on it, or it ran out of memory)")
_POLL = 0.05  # seconds between memory checks of a running task


def resident_bytes(pid: int | None = None) -> int:
    """Resident memory of process ``pid`` (default: this one) in bytes; 0 where unknown."""
    try:
        with open(f"/proc/{pid or 'self'}/statm") as handle:
            return int(handle.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


def _context(preload: list[str]):
    if "forkserver" in get_all_start_methods():
        context = get_context("forkserver")
        context.set_forkserver_preload(preload)
        return context
    return get_context("spawn")


def _serve(connection, worker, lifeline) -> None:
    """A worker's life: run the tasks it is sent until told to stop or its parent is gone."""
    _die_with_parent(lifeline)
    from .. import meshset
    try:
        while True:
            try:
                task = connection.recv()
            except (EOFError, OSError):
                return
            if task is None:
                return
            row = worker(task)
            try:
                connection.send((row, resident_bytes()))
            except OSError:   # the run is gone (SIGTERM, kill -9): nobody to tell, and no traceback
                return
    finally:
        meshset.remove_temporary_folder()


_F_SETSIG = 10   # Linux's fcntl command, which Python's fcntl module does not name


def _die_with_parent(lifeline) -> None:
    """End this worker at once (SIGKILL, from the kernel) when the run that started it ends,
    however it ends (kill -9 too), even while the worker is deep inside pymeshlab, so no orphan
    of a killed run writes into the folder of its resumed run.

    ``lifeline`` is the reading end of a pipe whose only writing end the run holds and never
    writes to: when the run's process ends, the kernel closes that end and signals the reader
    (``O_ASYNC`` with the signal set to SIGKILL). The parent-death signal alone is not enough:
    workers are forked from the fork server, which lives on while any worker lives. Elsewhere
    than on Linux the parent-death signal and the pipe are not there; the run stops its workers
    itself when it ends normally.
    """
    import signal
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError, TypeError):
        pass
    if not sys.platform.startswith("linux"):
        return
    import fcntl
    fd = lifeline.fileno()
    fcntl.fcntl(fd, fcntl.F_SETOWN, os.getpid())
    fcntl.fcntl(fd, _F_SETSIG, signal.SIGKILL)
    fcntl.fcntl(fd, fcntl.F_SETFL, fcntl.fcntl(fd, fcntl.F_GETFL) | os.O_ASYNC)
    if lifeline.poll():   # the run ended before the signal was armed: its end is closed already
        os._exit(1)


class WorkerSlot:
    """One worker process at a time, replaced as :class:`Limits` say.

    Examples
    --------
    >>> slot = WorkerSlot(len, Limits(max_tasks=2))
    >>> [slot.run("ab"), slot.run("abc")]
    [2, 3]
    >>> slot.close()
    """

    def __init__(self, worker, limits: Limits):
        self.worker, self.limits = worker, limits
        self.process = self.connection = self.lifeline = None
        self.tasks_done = 0
        self.baseline = 0
        self.task = None
        self.started = 0.0

    # -- one task, started and then polled (the process pool drives several slots so)
    def start(self, task) -> None:
        """Send ``task`` to the worker, starting a fresh one if there is none."""
        if self.process is None:
            context = _context(["pymeshlab", "nm_filters.pipelines.batch", self.worker.__module__])
            connection, child = context.Pipe()
            lifeline, self.lifeline = context.Pipe(duplex=False)   # (reader, writer): _die_with_parent
            process = context.Process(target=_serve, args=(child, self.worker, lifeline), daemon=True)
            # a Dask worker is a daemonic process, which multiprocessing forbids children; ours
            # end with it anyway (_die_with_parent)
            config = current_process()._config
            daemonic = config.get("daemon")
            config["daemon"] = False
            try:
                process.start()
            finally:
                config["daemon"] = daemonic
                child.close()
                lifeline.close()
            self.process, self.connection = process, connection
            self.tasks_done, self.baseline = 0, 0
        self.task, self.started = task, time.monotonic()
        self.connection.send(task)

    def waitables(self) -> list:
        return [self.connection, self.process.sentinel]

    def poll(self):
        """``(finished, result, error)`` of the running task: ``error`` is None, ``'died'``,
        ``'timeout'`` or ``'memory'``; the worker is gone after any error."""
        if self.connection.poll():
            try:
                result, rss = self.connection.recv()
            except (EOFError, OSError):
                return self._lost("died")
            self.tasks_done += 1
            self.baseline = self.baseline or rss
            if (self.tasks_done >= self.limits.max_tasks
                    or (self.limits.recycle_growth is not None and rss - self.baseline > self.limits.recycle_growth)):
                self.close()
            self.task = None
            return True, result, None
        if not self.process.is_alive():
            return self._lost("died")
        limits = self.limits
        if limits.task_timeout is not None and time.monotonic() - self.started > limits.task_timeout:
            return self._lost("timeout")
        if limits.max_memory is not None and resident_bytes(self.process.pid) > limits.max_memory:
            return self._lost("memory")
        return False, None, None

    def timeout(self) -> float | None:
        """Seconds until the running task should be looked at again (None: when it speaks)."""
        if self.limits.max_memory is not None:
            return _POLL
        if self.limits.task_timeout is not None:
            return max(0.0, self.started + self.limits.task_timeout - time.monotonic()) + 0.01
        return None

    def _lost(self, why: str):
        self.kill()
        self.task = None
        return True, None, why

    # -- one task, blocking (a Dask worker runs its tasks so)
    def run(self, task):
        """Run ``task`` and return its result; raises :class:`TaskLost` on a limit or a death."""
        self.start(task)
        while True:
            wait(self.waitables(), timeout=self.timeout())
            finished, result, error = self.poll()
            if finished:
                if error:
                    raise TaskLost(error)
                return result

    def kill(self) -> None:
        """Stop the worker at once (SIGKILL)."""
        if self.process is not None:
            self.process.kill()
            self.process.join()
            self._close_pipes()
        self.process = self.connection = None

    def _close_pipes(self) -> None:
        self.connection.close()
        self.lifeline.close()   # after the worker ended: closing it kills a live worker
        self.lifeline = None

    def close(self) -> None:
        """Let the worker finish and exit."""
        if self.process is not None:
            try:
                self.connection.send(None)
            except OSError:
                pass
            self.process.join(5)
            if self.process.is_alive():
                self.process.kill()
                self.process.join()
            self._close_pipes()
        self.process = self.connection = None


class TaskLost(Exception):
    """A task's worker was killed by a limit or died: ``args[0]`` is 'died', 'timeout' or 'memory'."""


def lost_error(why: str, limits: Limits) -> str:
    """The manifest error of a task lost for ``why``.

    Examples
    --------
    >>> lost_error("timeout", Limits(task_timeout=2))
    'TaskTimeout: the task ran longer than the time limit (--task-timeout 2 s) and was stopped'
    """
    if why == "timeout":
        return (f"TaskTimeout: the task ran longer than the time limit (--task-timeout "
                f"{limits.task_timeout:g} s) and was stopped")
    if why == "memory":
        return (f"MemoryLimit: the task's worker went above the memory limit (--max-memory "
                f"{size_text(limits.max_memory)}) and was stopped")
    return DIED


def local_results(tasks: list, jobs: int, worker, limits: Limits, failed_row):
    """``worker(task)`` for every task on ``jobs`` worker slots, yielded as they finish;
    a lost task gives ``failed_row(task, error)``."""
    queue = deque(tasks)
    slots = [WorkerSlot(worker, limits) for _ in range(jobs)]
    retried = set()
    try:
        while queue or any(slot.task is not None for slot in slots):
            for slot in slots:
                if slot.task is None and queue:
                    slot.start(queue.popleft())
            busy = [slot for slot in slots if slot.task is not None]
            timeouts = [t for t in (slot.timeout() for slot in busy) if t is not None]
            wait([w for slot in busy for w in slot.waitables()], timeout=min(timeouts, default=None))
            for slot in busy:
                task = slot.task
                finished, result, error = slot.poll()
                if not finished:
                    continue
                if error == "died" and id(task) not in retried:
                    retried.add(id(task))   # once more, in a fresh worker
                    queue.appendleft(task)
                    continue
                yield failed_row(task, lost_error(error, limits)) if error else result
    finally:
        for slot in slots:
            slot.kill() if slot.task is not None else slot.close()


_dask_slot: "WorkerSlot | None" = None
_dask_lock = threading.Lock()


def run_on_dask_worker(task, worker, limits: Limits, failed_row):
    """The function Dask runs: ``task`` in this Dask worker's own recycled worker process."""
    global _dask_slot
    with _dask_lock:
        if _dask_slot is None or _dask_slot.worker is not worker or _dask_slot.limits != limits:
            if _dask_slot is not None:
                _dask_slot.close()
            _dask_slot = WorkerSlot(worker, limits)
        for attempt in range(2):
            try:
                return _dask_slot.run(task)
            except TaskLost as lost:
                if lost.args[0] != "died" or attempt:
                    return failed_row(task, lost_error(lost.args[0], limits))


def dask_results(tasks: list, jobs: int, scheduler: str, worker, limits: Limits, failed_row):
    """Like :func:`local_results` on Dask: ``'local-dask'`` (a LocalCluster of ``jobs``
    single-threaded workers) or the address of a running scheduler."""
    import dask
    from distributed import Client, LocalCluster, as_completed as dask_completed
    cluster = None
    if scheduler == "local-dask":
        # Dask sets MALLOC_TRIM_THRESHOLD_=65536 for its workers, which disables glibc's
        # adaptive mmap threshold: every large numpy array is then mapped and unmapped
        # afresh, about 30 % more CPU per mesh here. None leaves glibc's default.
        with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
            cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        futures = {client.submit(run_on_dask_worker, task, worker, limits, failed_row, pure=False): task
                   for task in tasks}
        for future in dask_completed(futures):
            try:
                yield future.result()
            except Exception:  # KilledWorker: the task took down every Dask worker it was tried on
                yield failed_row(futures[future], DIED)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
