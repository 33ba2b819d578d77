"""``nm-filters corrupt NAME SEVERITY INPUT OUTPUT [--seed N]``: one noise filter at a level."""

from __future__ import annotations

from pathlib import Path

from ..pipelines.one_mesh import transform_file
from ..pipelines.outputs import check_paths
from ..severity import corrupt, levels

__all__ = ["register"]


def register(subparsers) -> None:
    """Add the ``corrupt`` subcommand.

    Examples
    --------
    >>> import argparse
    >>> sub = argparse.ArgumentParser().add_subparsers()
    >>> register(sub)
    """
    p = subparsers.add_parser("corrupt", help="apply a noise filter at severity 1..5 to a mesh file "
                              "(the levels: nm-filters describe NAME)")
    p.add_argument("name", help="a noise filter, e.g. apply_coord_noise_gaussian")
    p.add_argument("severity", type=int, help="1 (mild) to 5 (severe)")
    p.add_argument("input", type=Path, help="any mesh format pymeshlab reads")
    p.add_argument("output", type=Path, help="output mesh; OUTPUT.json and OUTPUT.npz are written beside it")
    p.add_argument("--seed", type=int, help="random seed (default: fresh entropy, recorded in the sidecar)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing OUTPUT, OUTPUT.json or OUTPUT.npz")
    p.add_argument("--compress", action="store_true",
                   help="deflate OUTPUT.npz: about 40 %% smaller, about ten times slower to write")
    p.set_defaults(func=_corrupt)


def _corrupt(args) -> int:
    check_paths(args.input, args.output, overwrite=args.overwrite)
    levels(args.name)  # unknown filter or no levels: fail before loading the mesh

    def change(ms) -> bool:
        corrupt(ms, args.name, args.severity, seed=args.seed)
        return True
    return transform_file(args, f"{args.name} level {args.severity}", change,
                          {"severity": {"filter": args.name, "level": args.severity}})
