"""What a batch run allows its worker processes: :class:`Limits` (the workers themselves are in
:mod:`nm_filters.workers`; this module imports nothing heavy, so the command line can build
its options without starting multiprocessing)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Limits"]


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
