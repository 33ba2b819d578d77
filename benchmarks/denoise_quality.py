"""Normal-angle error (Eq. 6) and time of our denoisers and pymeshlab's smoothers, with
their defaults, under the GuidedDenoising test conventions: Gaussian noise of 0.2-0.7 ℓ
along the normals and impulsive noise (half the vertices, σ 0.5 ℓ), seed 7, on block,
fandisk, trim-star, fertility (``../shared/data/meshes``) and pymeshlab's bunny.

One line per (model, noise): the noisy error, then ``method=angle(seconds)``. The table
in ``docs/denoising_and_metrics.md`` comes from this output.

    PYTHONPATH=. python benchmarks/denoise_quality.py [--meshes block,bunny] [--noises g0.2,i0.5]

(``NM_SHARED_DATA`` points at the shared data when the project is not beside it.)
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import pymeshlab

import nm_filters
from nm_filters.evaluation import metrics

SHARED = Path(os.environ.get("NM_SHARED_DATA", Path(__file__).resolve().parents[2] / "shared" / "data")) / "meshes"
MESHES = {"block": SHARED / "block.obj", "fandisk": SHARED / "fandisk.obj", "trim-star": SHARED / "trim-star.obj",
          "fertility": SHARED / "fertility.obj",
          "bunny": Path(pymeshlab.__file__).parent / "tests" / "sample_meshes" / "bunny.obj"}
NOISES = {"g0.2": ("apply_coord_noise_gaussian", {"sigma": 0.2}),
          "g0.3": ("apply_coord_noise_gaussian", {"sigma": 0.3}),
          "g0.5": ("apply_coord_noise_gaussian", {"sigma": 0.5}),
          "g0.7": ("apply_coord_noise_gaussian", {"sigma": 0.7}),
          "i0.5": ("apply_coord_noise_impulsive", {"sigma": 0.5, "fraction": 0.5})}
METHODS = ("apply_coord_laplacian_smoothing", "apply_coord_taubin_smoothing",
           "apply_coord_hc_laplacian_smoothing", "apply_coord_two_steps_smoothing",
           "apply_coord_denoise_bilateral_normal", "apply_coord_denoise_guided_normal",
           "apply_coord_denoise_feature_preserving")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--meshes", default=",".join(MESHES))
    parser.add_argument("--noises", default=",".join(NOISES))
    args = parser.parse_args(argv)
    for model in args.meshes.split(","):
        if not MESHES[model].is_file():
            print(f"{model}: {MESHES[model]} not found, skipped")
            continue
        clean = metrics.as_arrays(MESHES[model])
        for label in args.noises.split(","):
            noise, params = NOISES[label]
            ms = pymeshlab.MeshSet()
            ms.add_mesh(pymeshlab.Mesh(*clean))
            nm_filters.apply_filter(ms, noise, seed=7, **params)
            noisy = metrics.as_arrays(ms)
            cells = []
            for name in METHODS:
                work = pymeshlab.MeshSet()
                work.add_mesh(pymeshlab.Mesh(*noisy))
                start = time.perf_counter()
                nm_filters.apply_filter(work, name)
                seconds = time.perf_counter() - start
                cells.append(f"{name.removeprefix('apply_coord_')}={metrics.normal_angle(work, clean):.2f}({seconds:.2f}s)")
            print(f"{model} {label} faces={len(clean[1])} noisy={metrics.normal_angle(noisy, clean):.2f} "
                  + " | ".join(cells), flush=True)


if __name__ == "__main__":
    main()
