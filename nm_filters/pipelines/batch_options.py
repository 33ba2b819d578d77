"""The command-line options of batch runs: ``nm-filters run``, the meshlab scripts and
``nm-filters benchmark`` declare them from here, without importing the batch engine
(:mod:`nm_filters.pipelines.batch`, which imports the loaders, the pipelines and the worker pool:
≈ 45 ms that every other command would pay just to build its parser).
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from .limits import MIN_MEMORY, Limits, size_text

__all__ = ["FORMATS", "add_arguments", "add_limit_arguments", "limits_from_args"]

FORMATS = ("ply", "obj", "off")


def add_arguments(parser: argparse.ArgumentParser, *, positional_inputs: bool = False) -> None:
    """The batch options shared by ``nm-filters run`` (``--input``) and the meshlab scripts
    (positional ``INPUT...``); the inputs end up in ``args.input``.

    Examples
    --------
    >>> parser = argparse.ArgumentParser(); add_arguments(parser, positional_inputs=True)
    >>> args = parser.parse_args(["a.obj", "--output", "out", "--jobs", "2"])
    >>> [str(p) for p in args.input], args.jobs, args.format
    (['a.obj'], 2, 'ply')
    """
    names = ["input"] if positional_inputs else ["--input", "-i"]
    extra = {} if positional_inputs else {"required": True}
    parser.add_argument(*names, nargs="+", type=Path, metavar="DIR|FILE", **extra,
                        help="mesh files and folders (searched recursively)")
    parser.add_argument("--output", "-o", type=Path, required=True, metavar="DIR",
                        help="output folder (outputs, sidecars, ground truth, manifest.jsonl)")
    parser.add_argument("--jobs", "-j", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on Dask: 'local-dask' or tcp://HOST:PORT (extra 'dask')")
    parser.add_argument("--seed", type=int, help="replace the pipeline's seed")
    parser.add_argument("--format", choices=FORMATS, default="ply", help="output format (default ply)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace files at the outputs' names that another recipe, seed or input made")
    add_limit_arguments(parser)


def add_limit_arguments(parser: argparse.ArgumentParser) -> None:
    """The worker options (``--max-tasks-per-worker``, ``--task-timeout``, ``--max-memory``) of
    :func:`add_arguments`, for other commands on the batch engine; see :func:`limits_from_args`.

    Examples
    --------
    >>> parser = argparse.ArgumentParser(); add_limit_arguments(parser)
    >>> limits_from_args(parser.parse_args(["--task-timeout", "30"])).task_timeout
    30.0
    """
    parser.add_argument("--max-tasks-per-worker", type=_positive_int, default=Limits.max_tasks, metavar="N",
                        help=f"replace a worker process after N tasks (default {Limits.max_tasks}; it is "
                             "also replaced when it grew by 100 MB): pymeshlab never frees some memory")
    parser.add_argument("--task-timeout", type=_positive_float, metavar="SECONDS",
                        help="stop a task after this long and record it as failed (default: no limit)")
    parser.add_argument("--max-memory", type=_memory_size, metavar="SIZE",
                        help="stop a task whose worker's resident memory goes above SIZE (e.g. 4G, "
                             "500M) and record it as failed (default: no limit)")


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, got {text!r}")
    return value


def _memory_size(text: str) -> int:
    """``'4G'``, ``'500M'``, ``'1.5g'`` or a number of bytes, as bytes.

    Examples
    --------
    >>> _memory_size("1.5G"), _memory_size("500M"), _memory_size("134217728")
    (1610612736, 524288000, 134217728)
    >>> _memory_size("1K")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: '1K' is 1 KB, below what a worker process holds before its first task (about 85 MB): every task would be stopped; give at least 128 MB (a bare number is bytes: 4G, 500M)
    """
    match = re.fullmatch(r"\s*(\d+(?:\.\d*)?)\s*([kmgt]?)b?\s*", text.lower())
    if not match or float(match[1]) <= 0:
        raise argparse.ArgumentTypeError(f"expected a size such as 4G or 500M, got {text!r}")
    size = int(float(match[1]) * 1024 ** "bkmgt".index(match[2] or "b"))
    if size < MIN_MEMORY:
        raise argparse.ArgumentTypeError(
            f"{text!r} is {size_text(size)}, below what a worker process holds before its first task "
            f"(about 85 MB): every task would be stopped; give at least {size_text(MIN_MEMORY)} "
            "(a bare number is bytes: 4G, 500M)")
    return size


def limits_from_args(args) -> Limits:
    """The :class:`~nm_filters.pipelines.workers.Limits` of parsed :func:`add_limit_arguments` options."""
    return Limits(max_tasks=args.max_tasks_per_worker, task_timeout=args.task_timeout,
                  max_memory=args.max_memory)
