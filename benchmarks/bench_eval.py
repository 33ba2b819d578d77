"""Metrics and denoisers on 82 k and 1.3 M faces, as time per million faces, and our
vertex-to-surface distance as a ratio to pymeshlab's ``get_hausdorff_distance``.

Run: ``python benchmarks/bench_eval.py`` (``--small-only`` skips the 1.3 M-face mesh).

Meshes: ``create_sphere(subdiv=6)`` (81 920 faces) and ``create_sphere(subdiv=7)`` then
``meshing_surface_subdivision_midpoint(iterations=1, threshold=PureValue(0))`` (1 310 720
faces); the noisy copy is ``apply_coord_noise_gaussian(sigma=0.3, seed=0)``. Timed on the
same pair in one run:

* ``vertex→surface``: :func:`nm_filters.evaluation.metrics.vertex_distances` (noisy vertices to the
  clean surface, exact), and pymeshlab's ``get_hausdorff_distance`` on the same pair with
  vertex sampling (``samplevert=True``, every vertex, ``maxdist`` 100 %): the ratio is
  ours / pymeshlab's; the mean distances of both are printed to show they agree;
* ``hausdorff_eq5`` (vertex distances + minimal OBB), ``obb_diagonal``, ``normal_angle``,
  ``chamfer`` (vertices), symmetric ``hausdorff`` on vertices (``samples=0``), ``hole_count``;
* every denoiser with its defaults — ours and pymeshlab's four smoothers — on a fresh copy.
"""

from __future__ import annotations

import argparse
import time

import pymeshlab

import nm_filters
from nm_filters.evaluation import metrics

DENOISERS = ("apply_coord_denoise_bilateral_normal", "apply_coord_denoise_guided_normal",
             "apply_coord_denoise_feature_preserving", "apply_coord_laplacian_smoothing",
             "apply_coord_taubin_smoothing", "apply_coord_hc_laplacian_smoothing",
             "apply_coord_two_steps_smoothing")


def sphere(large: bool) -> pymeshlab.MeshSet:
    ms = pymeshlab.MeshSet()
    if large:
        ms.create_sphere(subdiv=7)
        ms.meshing_surface_subdivision_midpoint(iterations=1, threshold=pymeshlab.PureValue(0))
    else:
        ms.create_sphere(subdiv=6)
    return ms


def timed(function):
    start = time.perf_counter()
    value = function()
    return time.perf_counter() - start, value


def pymeshlab_vertex_hausdorff(noisy, clean):
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(*clean))
    ms.add_mesh(pymeshlab.Mesh(*noisy))
    return ms.get_hausdorff_distance(sampledmesh=1, targetmesh=0, samplevert=True, sampleface=False,
                                     sampleedge=False, samplenum=len(noisy[0]),
                                     maxdist=pymeshlab.PercentageValue(100))


def run(large: bool) -> None:
    clean_ms = sphere(large)
    clean = metrics.as_arrays(clean_ms)
    noisy_ms = sphere(large)
    nm_filters.apply_coord_noise_gaussian(noisy_ms, sigma=0.3, seed=0)
    noisy = metrics.as_arrays(noisy_ms)
    faces = len(clean[1])
    per_m = 1e6 / faces
    print(f"\n== sphere, {faces} faces, {len(clean[0])} vertices ==")

    t_ours, d = timed(lambda: metrics.vertex_distances(noisy, clean))
    t_pml, ref = timed(lambda: pymeshlab_vertex_hausdorff(noisy, clean))
    print(f"vertex→surface   ours {t_ours:7.2f} s ({t_ours * per_m:7.2f} s/M faces)   pymeshlab "
          f"{t_pml:6.2f} s   ratio ours/pymeshlab {t_ours / t_pml:5.2f}   "
          f"mean {d.mean():.6g} vs {ref['mean']:.6g}, max {d.max():.6g} vs {ref['max']:.6g}")
    for label, call in [
        ("hausdorff_eq5", lambda: metrics.hausdorff_eq5(noisy, clean)),
        ("obb_diagonal", lambda: metrics.obb_diagonal(noisy)),
        ("normal_angle", lambda: metrics.normal_angle(noisy, clean)),
        ("chamfer", lambda: metrics.chamfer(noisy, clean)),
        ("hausdorff sym.", lambda: metrics.hausdorff(noisy, clean, samples=0)),
        ("hole_count", lambda: metrics.hole_count(noisy)),
    ]:
        seconds, value = timed(call)
        print(f"{label:16s} {seconds:7.2f} s ({seconds * per_m:7.2f} s/M faces)   value {value:.6g}")
    for name in DENOISERS:
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(*noisy))
        seconds, _ = timed(lambda: nm_filters.apply_filter(ms, name))
        angle = metrics.normal_angle(ms, clean)
        print(f"{name:40s} {seconds:7.2f} s ({seconds * per_m:7.2f} s/M faces)   angle after {angle:.3f}°")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--small-only", action="store_true", help="skip the 1.3 M-face sphere")
    args = parser.parse_args()
    run(large=False)
    if not args.small_only:
        run(large=True)


if __name__ == "__main__":
    main()
