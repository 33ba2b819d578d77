"""The virtual range scanner: one view of 1.3 M faces against pymeshlab-side occlusion, and
the stages of a 6-view scan with reconstruction of 100 k faces.

Run: ``python benchmarks/bench_scan.py``. Two measurements, each in one run:

1. ``generate_virtual_scan`` (defaults: Kinect v1, 640 × 480, the ``front`` viewpoint, the
   ``points`` output) on the 1.31 M-face sphere (``create_sphere(subdiv=7)`` + one midpoint
   subdivision), as a ratio to ``compute_selection_occluded_vertices`` with its defaults
   (``front``, 1024 px) on the same mesh, each on a fresh copy, best of 2 (target ≤ 2×);
2. 6 views (``view_count=6``) and the reconstruction of a 100 k-face torus, stage by stage:
   reading the arrays, the six views (rasterise + per-pixel model), the point normals
   (pymeshlab), screened Poisson, trimming, cleanup and the nearest-point ground truth; and
   the whole ``generate_virtual_scan(output="mesh")`` call.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

import nm_filters
from nm_filters import meshset
from nm_filters.filters import scan
from nm_filters.kernels.scan import scan_view
from nm_filters.kernels.scan_camera import focal_length, image_size

sys.path.insert(0, str(Path(__file__).parent))
from common import big_sphere, torus  # noqa: E402


def timed(function):
    start = time.perf_counter()
    result = function()
    return result, time.perf_counter() - start


def one_view_against_occlusion() -> None:
    # the mesh is made outside the timed part: time the filters only
    times = {"scan": [], "occlusion": []}
    for _ in range(2):
        ms = big_sphere()
        times["occlusion"].append(timed(lambda: nm_filters.compute_selection_occluded_vertices(ms))[1])
        ms = big_sphere()
        times["scan"].append(timed(lambda: nm_filters.generate_virtual_scan(ms, seed=0))[1])
        samples = ms.current_mesh().vertex_number()
    scan_time, occlusion = min(times["scan"]), min(times["occlusion"])
    print(f"one 640x480 view of the sphere (1310720 faces, {samples} samples): generate_virtual_scan "
          f"{scan_time:.2f} s, compute_selection_occluded_vertices {occlusion:.2f} s, "
          f"ratio {scan_time / occlusion:.2f} (target <= 2)")


def six_views_and_reconstruction() -> None:
    ms = torus()
    rng = np.random.default_rng(0)
    (vertices, faces), read = timed(lambda: (meshset.vertex_matrix(ms), meshset.face_matrix(ms)))
    target = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    positions = scan._camera_positions("bench", vertices, target, ("front",), 6, None, 1.5)
    scale = 1.5 / float(np.linalg.norm(positions[0] - target))
    width, height = image_size(640, 4 / 3)
    focal = focal_length(width, scan.DEFAULT_FIELD_OF_VIEW["kinect_v1"])
    constants = {p.name: p.default for p in scan.MODEL_CONSTANTS}
    views, view_time = timed(lambda: [
        scan_view(rng, vertices, faces, p, target, width=width, height=height, focal=focal, scale=scale,
                  model="kinect_v1", constants=constants, grazing_limit=80.0, max_angle=85.0)
        for p in positions])
    (points, _, cameras), fuse = timed(lambda: scan.fused_samples(views))
    normals, normal_time = timed(lambda: scan.oriented_point_normals(ms, points, cameras))
    footprint = float(np.mean(np.concatenate([v.depth for v in views]))) / focal
    depth = scan.poisson_depth_for(points, footprint)
    (V, F), poisson = timed(lambda: meshset.poisson_surface(ms, points, normals, depth))
    (V, F), trim = timed(lambda: scan.trimmed(V, F, points, 2.0 * footprint))
    _, cleanup = timed(lambda: meshset.add_cleaned_mesh(ms, V, F, "bench"))
    cleaned = meshset.vertex_matrix(ms)
    _, truth = timed(lambda: scan.nearest_clean_truth(cleaned, vertices, faces))
    whole = torus()
    _, total = timed(lambda: nm_filters.generate_virtual_scan(whole, view_count=6, output="mesh", seed=0))
    print(f"6 views + reconstruction of the torus ({len(faces)} faces, {len(points)} samples, Poisson "
          f"depth {depth}, {whole.current_mesh().face_number()} faces out): read {read:.2f} s | 6 views "
          f"{view_time:.2f} s | fuse {fuse:.2f} s | point normals {normal_time:.2f} s | screened Poisson "
          f"{poisson:.2f} s | trim {trim:.2f} s | cleanup {cleanup:.2f} s | ground truth {truth:.2f} s | "
          f"whole generate_virtual_scan(output='mesh') {total:.2f} s")


def main() -> None:
    one_view_against_occlusion()
    six_views_and_reconstruction()


if __name__ == "__main__":
    main()
