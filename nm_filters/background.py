"""Run one numpy computation on a thread while the caller keeps pymeshlab busy.

pymeshlab releases the GIL inside its filters, and numpy and the compiled loops do inside
their big array operations, so a kernel on arrays already copied out of the MeshSet (never
the MeshSet itself: pymeshlab is not thread-safe) runs alongside a filter on a second core.
The result is the same as a direct call; only the wall time changes.

The threads are kept: a finished one waits for the next computation (up to
:data:`KEPT_THREADS` of them), so handing one over costs about 15 µs instead of the 130 µs
of starting a thread, and the array filters can use it on meshes of a few thousand faces.
A forked child starts with none (its parent's threads do not exist in it).
"""

from __future__ import annotations

import os
import queue
import threading
from typing import Any, Callable

__all__ = ["KEPT_THREADS", "in_background"]

#: idle threads kept for the next computation (more run at once when asked; the extra ones end)
KEPT_THREADS = 2

_idle: list["_Worker"] = []
_idle_lock = threading.Lock()


class _Worker:
    """A daemon thread that runs the jobs put on its queue, then offers itself as idle."""

    def __init__(self):
        self.jobs: queue.SimpleQueue = queue.SimpleQueue()
        threading.Thread(target=self._serve, name="nm_filters-background", daemon=True).start()

    def _serve(self) -> None:
        while True:
            function, args, outcome, done = self.jobs.get()
            try:
                outcome["value"] = function(*args)
            except BaseException as error:  # handed over to the waiting caller
                outcome["error"] = error
            del function, args, outcome     # nothing of the job stays alive with the thread
            with _idle_lock:                # idle before the caller hears: the next call finds it
                kept = len(_idle) < KEPT_THREADS
                if kept:
                    _idle.append(self)
            done.release()
            del done
            if not kept:
                return


def _forget_workers() -> None:
    """In a forked child: the parent's threads are not there; start afresh."""
    global _idle_lock
    _idle_lock = threading.Lock()
    _idle.clear()


os.register_at_fork(after_in_child=_forget_workers)


def in_background(function: Callable[..., Any], *args: Any) -> Callable[[], Any]:
    """Start ``function(*args)`` on a thread; return a function that waits for its result.

    The waiting function returns what ``function`` returned, or raises what it raised.

    Examples
    --------
    >>> result = in_background(sum, [1, 2, 3])
    >>> result()
    6
    """
    with _idle_lock:
        worker = _idle.pop() if _idle else None
    if worker is None:
        worker = _Worker()
    outcome: dict = {}
    done = threading.Lock()
    done.acquire()
    worker.jobs.put((function, args, outcome, done))

    def result():
        with done:
            pass
        if "error" in outcome:
            raise outcome["error"]
        return outcome["value"]

    return result
