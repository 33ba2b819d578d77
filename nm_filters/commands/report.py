"""``nm-filters report RUN_DIR``: one HTML page to look over the outputs of ``nm-filters run``."""

from __future__ import annotations

from pathlib import Path

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "report", help="an HTML page of thumbnails of the outputs of an 'nm-filters run' folder",
        description="Writes RUN_DIR/report.html and its thumbnails in RUN_DIR/report_files/: one card per "
                    "output with its filter chain, seeds and ground truth (moved vertices, removed faces, "
                    "holes; removed area with --inputs). Opens in any browser, no network.")
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a folder written by nm-filters run")
    p.add_argument("--inputs", nargs="+", type=Path, default=[], metavar="MESH|DIR",
                   help="the run's clean inputs, to measure removed area and new holes against them")
    p.add_argument("--jobs", "-j", type=int, default=1, help="processes rendering thumbnails (default 1)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    """Write the page for parsed ``args``; returns 0."""
    from ..pipelines.batch import check_executor
    from ..evaluation.report import run_page
    if not args.run_dir.is_dir():
        raise FileNotFoundError(f"run folder {args.run_dir} not found")
    check_executor(args.jobs, None)
    print(f"wrote {run_page(args.run_dir, inputs=args.inputs, jobs=args.jobs, show_progress=not args.quiet)}")
    return 0
