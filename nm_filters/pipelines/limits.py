"""What a batch run allows its worker processes: :class:`Limits` (the workers themselves are in
:mod:`nm_filters.pipelines.workers`; this module imports nothing heavy, so the command line can build
its options without starting multiprocessing)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Limits", "size_text", "MIN_MEMORY"]

#: The smallest ``max_memory`` accepted: a worker process that has imported pymeshlab and
#: nm_filters holds about 85 MB before its first task, so a lower limit fails every task.
MIN_MEMORY = 128 * 2 ** 20


@dataclass(frozen=True)
class Limits:
    """How long workers live and what a task may use.

    Parameters
    ----------
    max_tasks : int
        Tasks a worker runs before it is replaced (default 50).
    recycle_growth : int or None
        Bytes of resident-memory growth over the worker's first task after which it is
        replaced (default 100 MB); None: only ``max_tasks`` counts.
    task_timeout : float or None
        Seconds a task may run; None (default): no limit.
    max_memory : int or None
        Bytes of resident memory a worker may reach during a task; None (default): no limit.

    Examples
    --------
    >>> Limits().max_tasks, Limits(task_timeout=30).task_timeout
    (50, 30)
    """

    max_tasks: int = 50
    recycle_growth: int | None = 100 * 2 ** 20
    task_timeout: float | None = None
    max_memory: int | None = None


def size_text(size: int) -> str:
    """A byte count as people write it: the largest unit that leaves at least 1, three
    significant digits at most.

    Examples
    --------
    >>> size_text(1024), size_text(500 * 2 ** 20), size_text(1536 * 2 ** 20), size_text(100)
    ('1 KB', '500 MB', '1.5 GB', '100 B')
    """
    for power, unit in ((4, "TB"), (3, "GB"), (2, "MB"), (1, "KB")):
        if size >= 1024 ** power:
            return f"{size / 1024 ** power:.3g} {unit}"
    return f"{size} B"
