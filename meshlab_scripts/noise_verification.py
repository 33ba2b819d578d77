"""Noise verification (Noisemaker 3D, section 5): compare the shift distributions of
clean/noisy pairs with their mean and with the best fitted node-noise law.

Usage::

    python meshlab_scripts/noise_verification.py CLEAN NOISY [CLEAN NOISY ...] --output DIR

Prints the paper's Table 2 layout (KL and Chi-squared distances of each pair to the mean
natural distribution and to its fitted law, plus the ready-to-use filter call), writes
``DIR/noise_comparison.csv`` and the histogram figure ``DIR/noise_comparison.png``.
Same as ``nm-filters compare-noise``.
"""

from __future__ import annotations

import sys

from nm_filters import cli


def main(argv: list[str] | None = None) -> int:
    """Run ``nm-filters compare-noise`` with ``argv`` (default: the script's arguments); returns the exit status."""
    return cli.main(["compare-noise", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
