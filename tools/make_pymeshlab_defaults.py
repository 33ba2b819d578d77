"""Write the table of pymeshlab's pristine defaults for the installed pymeshlab.

Reads the defaults of every pymeshlab filter in many fresh processes
(:func:`nm_filters.pristine_defaults.build_table`) and writes
``nm_filters/data/pymeshlab_defaults/<version>.json``; refuses, writing nothing, when any value
differed between two processes or from pymeshlab's printed parameter lists.

    python tools/make_pymeshlab_defaults.py [--processes 24] [--jobs 2] [--check]

``--check`` compares with the shipped table instead of writing it (exit 1 when they differ).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from nm_filters import pristine_defaults  # noqa: E402
from nm_filters.errors import NMFilterError  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--processes", type=int, default=24, help="fresh processes to read in (default 24)")
    parser.add_argument("--jobs", type=int, default=2, help="processes at a time (default 2)")
    parser.add_argument("--check", action="store_true", help="compare with the shipped table, write nothing")
    args = parser.parse_args(argv)
    if args.processes < 2:
        parser.error("--processes must be at least 2: a table is read in more than one process")
    try:
        data = pristine_defaults.build_table(processes=args.processes, jobs=args.jobs)
    except NMFilterError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    path = pristine_defaults.table_path(data["pymeshlab"])
    if args.check:
        shipped = pristine_defaults.table(data["pymeshlab"])
        same = shipped is not None and shipped["filters"] == data["filters"]
        print(f"{path}: {'fresh' if same else 'differs from what pymeshlab reads now'}")
        return 0 if same else 1
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(pristine_defaults.table_text(data), encoding="utf-8")
    entries = data["filters"].values()
    print(f"{path}: {len(data['filters'])} filters, {sum(len(e['defaults']) for e in entries)} defaults, "
          f"{sum(len(e['from_mesh']) for e in entries)} left to pymeshlab; read in {args.processes} processes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
