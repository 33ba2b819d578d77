"""Our three denoisers against pymeshlab's two-step smoothing, on a 100 k- and a 1 M-face mesh.

Each mesh is pymeshlab's torus with Gaussian noise of 0.3 ℓ (``--sigma``) along the normals (seed 0);
every method runs with its defaults on a fresh copy of the same noisy mesh, in this one
process. Printed per mesh: the seconds of each method (best of ``--repeat`` calls), its
ratio to ``apply_coord_two_steps_smoothing`` and its normal-angle error (Eq. 6) against the
clean torus.

    PYTHONPATH=. python benchmarks/bench_denoise.py [--repeat N] [--sizes 100000 1000000] [--sigma 0.3]
"""

from __future__ import annotations

import argparse
import math

import pymeshlab

import nm_filters
from nm_filters.evaluation import metrics

from common import best_of, torus

METHODS = ("apply_coord_two_steps_smoothing", "apply_coord_denoise_bilateral_normal",
           "apply_coord_denoise_guided_normal", "apply_coord_denoise_feature_preserving")


def noisy_torus(faces: int, sigma: float = 0.3):
    """Clean and noisy (vertices, faces) of a torus with about ``faces`` faces."""
    v = max(3, round(math.sqrt(faces / 2.5)))
    h = max(3, round(faces / (2 * v)))
    ms = torus(hsubdiv=h, vsubdiv=v)
    clean = metrics.as_arrays(ms)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=sigma, seed=0)
    return clean, metrics.as_arrays(ms)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--sizes", type=int, nargs="+", default=[100_000, 1_000_000])
    parser.add_argument("--sigma", type=float, default=0.3, help="Gaussian noise, × the mean edge length")
    args = parser.parse_args(argv)
    for size in args.sizes:
        clean, noisy = noisy_torus(size, args.sigma)
        print(f"torus, {len(noisy[1])} faces, Gaussian {args.sigma:g} ℓ: noisy angle "
              f"{metrics.normal_angle(noisy, clean):.2f}°")
        baseline = None
        for name in METHODS:
            holder = {}

            def run():
                ms = pymeshlab.MeshSet()
                ms.add_mesh(pymeshlab.Mesh(*noisy))
                nm_filters.apply_filter(ms, name)
                holder["ms"] = ms

            seconds = best_of(run, args.repeat)
            baseline = baseline or seconds
            angle = metrics.normal_angle(holder["ms"], clean)
            print(f"  {name:42s} {seconds:8.2f} s  ×{seconds / baseline:5.2f} of two-step  angle {angle:6.2f}°",
                  flush=True)


if __name__ == "__main__":
    main()
