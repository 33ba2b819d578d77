"""``nm-filters demo``: the library's main job on the bundled bunny — a small dataset made
by the paper_table1 and topology_holes pipelines and every registered filter once, with
pictures."""

from __future__ import annotations

from pathlib import Path

from ..pipelines.demo import BUNNY, LIGHT_FACES, describe, run_demo


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "demo", help="make a small dataset from the bundled bunny (paper_table1, topology_holes "
                     "and every filter once) with pictures",
        description="Make a small real dataset from pymeshlab's bundled bunny, no download: "
                    "paper_table1/ (the paper's 9 node-noise meshes), topology_holes/ (5 kinds of "
                    "holes) and every_filter/ (each registered filter once, with its defaults), "
                    "each with sidecars, ground truth and a manifest; paper_table1.png and "
                    f"topology_holes.png. The bunny is decimated to {LIGHT_FACES} faces "
                    "(input/bunny.ply, 34 MB in all); --full uses the full 56 k-face bunny "
                    "(155 MB). A rerun skips what is done.")
    p.add_argument("--output", type=Path, default=Path("nm-demo"), help="output folder (default ./nm-demo)")
    p.add_argument("--full", action="store_true",
                   help=f"use the full-resolution bunny ({BUNNY.name}, 56 k faces) instead of the light one")
    p.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    p.add_argument("--no-pictures", action="store_true", help="write the meshes only")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=_demo)


def _demo(args) -> int:
    result = run_demo(args.output, mesh=BUNNY if args.full else None, jobs=args.jobs,
                      pictures=not args.no_pictures, show_progress=not args.quiet)
    print(describe(result))
    failed = sum(s.failed + (1 if s.failures and not s.failed else 0)
                 for name, s in result.items() if name != "pictures")
    return 1 if failed else 0
