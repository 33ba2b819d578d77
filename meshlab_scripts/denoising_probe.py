"""Denoising probe (Noisemaker 3D, section 6): clean meshes → noise → denoisers → metrics.

Usage::

    python meshlab_scripts/denoising_probe.py CLEAN [CLEAN ...] --output DIR
        [--noise FILTER[:key=value,...] | PIPELINE_FILE] ...
        [--denoiser FILTER[:key=value,...]] ... [--denoiser-cmd "prog {input} {output}"] ...
        [--family MODEL=FAMILY] ... [--seed N]

Writes the paper's Tables 3–5 (one table per noise, one row per method, columns
Hausdorff ×10⁻³ (Eq. 5), angle (Eq. 6), Chamfer ×10⁻⁴ (Eq. 7), grouped by model family)
to ``DIR/probe.md``, every measurement to ``DIR/probe.csv`` and the settings and seeds to
``DIR/probe.json``. Same as ``nm-filters probe``.
"""

from __future__ import annotations

import sys

from nm_filters import cli


def main(argv: list[str] | None = None) -> int:
    """Run ``nm-filters probe`` with ``argv`` (default: the script's arguments); returns the exit status."""
    return cli.main(["probe", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
