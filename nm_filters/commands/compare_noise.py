"""``nm-filters compare-noise CLEAN NOISY [CLEAN NOISY ...] [--output DIR]``.

The paper's Table 2 for the given pairs (see :func:`nm_filters.evaluation.stats.compare_noise`):
printed, saved as ``DIR/noise_comparison.csv``, with the shift histograms (the paper's
Figure 6) as ``DIR/noise_comparison.png``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..errors import ParameterError

__all__ = ["register", "run"]

CSV_NAME = "noise_comparison.csv"
PNG_NAME = "noise_comparison.png"


def add_arguments(parser) -> None:
    """The arguments of ``nm-filters compare-noise`` (also ``meshlab_scripts/noise_verification.py``)."""
    parser.add_argument("meshes", nargs="+", type=Path, metavar="CLEAN NOISY",
                        help="pairs of mesh files: clean, then noisy (any format pymeshlab reads)")
    parser.add_argument("--output", type=Path, default=Path("."), metavar="DIR",
                        help=f"folder for {CSV_NAME} and {PNG_NAME} (default: current folder)")
    parser.add_argument("--bins", type=int, default=100, help="histogram bins (default 100)")
    parser.add_argument("--rank-by", choices=("kl", "chi2", "ks"), default="kl",
                        help="distance that ranks the fitted laws (default kl)")
    parser.add_argument("--correspondence", choices=("auto", "vertex", "index", "surface"), default="auto",
                        help="how noisy vertices are matched to the clean mesh (default auto: same "
                             "index when the vertex counts agree, else nearest surface point)")
    parser.add_argument("--resolution", type=float, default=1e-5,
                        help="shifts below this (in ℓ) are rounding noise of the files (default 1e-5)")
    parser.add_argument("--force", action="store_true",
                        help="compare a pair even when it does not look like one surface, clean and "
                             "noisy (noisy box outside the clean one, or median shift beyond a few ℓ); "
                             "without it such a pair is refused (exit 1)")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")


def register(subparsers) -> None:
    p = subparsers.add_parser("compare-noise", help="shift statistics of clean/noisy pairs "
                              "against their mean and their best fitted node noise (paper Table 2)")
    add_arguments(p)
    p.set_defaults(func=run)


def run(args) -> int:
    """Compute, print and save the comparison for parsed ``args``; returns 0.

    A pair that is not one surface is refused (MeshError, exit 1) unless ``args.force``;
    then each such pair gets a ``warning:`` line on stderr.
    """
    from ..progress import progress
    from ..evaluation.render import plot_shift_histograms
    from ..evaluation.stats import compare_noise

    if len(args.meshes) % 2:
        raise ParameterError("compare-noise", f"expected CLEAN NOISY pairs, got {len(args.meshes)} "
                             "paths (an odd number)", "meshes")
    for path in args.meshes:
        if not path.is_file():
            raise FileNotFoundError(f"mesh {path} not found")
    pairs = list(zip(args.meshes[0::2], args.meshes[1::2]))
    comparison = compare_noise(pairs, bins=args.bins, rank_by=args.rank_by,
                               correspondence=args.correspondence, resolution=args.resolution,
                               mismatch="record" if args.force else "raise",
                               progress=None if args.quiet else progress)
    for name, reason in zip(comparison.names, comparison.mismatches):
        if reason:
            print(f"warning: {name}: the clean and noisy meshes are not one surface: {reason}; "
                  "its fit means nothing", file=sys.stderr)
    args.output.mkdir(parents=True, exist_ok=True)
    csv_path = comparison.write_csv(args.output / CSV_NAME)
    png_path = plot_shift_histograms(comparison, args.output / PNG_NAME)
    print(comparison.table())
    print()
    for row in comparison.rows:
        print(f"{row['pair']}: {row['fit_call']}")
    print(f"\nwrote {csv_path} and {png_path}")
    return 0
