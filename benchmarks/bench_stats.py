"""Noise statistics and pictures on large meshes: shift extraction (same vertices and
nearest surface), fitting the 13 candidate laws, and rendering. All measured in this one
run, as CPU seconds of this process (wall seconds beside them: other jobs on a shared
machine inflate those), per million vertices / faces and as ratios on the same mesh:

* same-vertex shifts vs. applying ``apply_coord_noise_gaussian`` itself (the cost of
  making the noise);
* nearest-surface shifts vs. pymeshlab's ``get_hausdorff_distance`` from every noisy
  vertex to the clean surface (the same nearest-point search, in C++);
* a render vs. loading the same mesh from a PLY file with pymeshlab.

    python benchmarks/bench_stats.py [--subdiv 8]      # subdiv 8: 655 k vertices, 1.31 M faces
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import pymeshlab

import nm_filters
from nm_filters.evaluation.render import render_mesh
from nm_filters.evaluation.stats import fit_sample, noise_shifts


def timed(function):
    """(CPU seconds, wall seconds, result) of ``function()``."""
    cpu, wall = time.process_time(), time.perf_counter()
    result = function()
    return time.process_time() - cpu, time.perf_counter() - wall, result


def sphere(subdiv: int) -> pymeshlab.MeshSet:
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=subdiv)
    return ms


def pair(clean: pymeshlab.MeshSet, noisy: pymeshlab.MeshSet) -> pymeshlab.MeshSet:
    """Clean (id 0) and noisy (id 1) in one MeshSet, rebuilt from arrays (no attributes)."""
    both = pymeshlab.MeshSet()
    for ms in (clean, noisy):
        mesh = ms.current_mesh()
        both.add_mesh(pymeshlab.Mesh(mesh.vertex_matrix(), mesh.face_matrix()))
    return both


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--subdiv", type=int, default=8, help="icosphere subdivision (8: 1.31 M faces)")
    args = parser.parse_args()

    clean, noisy = sphere(args.subdiv), sphere(args.subdiv)
    n, m = clean.current_mesh().vertex_number(), clean.current_mesh().face_number()
    print(f"icosphere subdiv {args.subdiv}: {n:,} vertices, {m:,} faces; Gaussian σ 0.3 ℓ along the normal")
    c_noise, w_noise, _ = timed(lambda: nm_filters.apply_coord_noise_gaussian(noisy, sigma=0.3, seed=1))
    c_vert, w_vert, shifts = timed(lambda: noise_shifts(clean, noisy))
    c_surf, w_surf, surface = timed(lambda: noise_shifts(clean, noisy, correspondence="surface"))
    both = pair(clean, noisy)
    c_haus, w_haus, _ = timed(lambda: both.get_hausdorff_distance(
        sampledmesh=1, targetmesh=0, samplevert=True, sampleedge=False, samplefauxedge=False,
        sampleface=False, samplenum=n))
    c_fit, w_fit, fits = timed(lambda: fit_sample(shifts.sample))
    per_m = 1e6 / n
    print(f"apply_coord_noise_gaussian       {c_noise:7.2f} s CPU (wall {w_noise:6.2f})  {c_noise * per_m:6.2f} s per M vertices")
    print(f"noise_shifts, same vertices      {c_vert:7.2f} s CPU (wall {w_vert:6.2f})  {c_vert * per_m:6.2f} s per M vertices; "
          f"ratio to making the noise {c_vert / c_noise:.2f}")
    print(f"noise_shifts, nearest surface    {c_surf:7.2f} s CPU (wall {w_surf:6.2f})  {c_surf * per_m:6.2f} s per M vertices")
    print(f"pymeshlab get_hausdorff_distance {c_haus:7.2f} s CPU (wall {w_haus:6.2f})  ratio ours / pymeshlab {c_surf / c_haus:.2f}")
    print(f"fit_sample, 13 laws, {shifts.sample.size:,} values: {c_fit:.2f} s CPU (wall {w_fit:.2f}); "
          f"best {fits[0].call()}")
    print(f"nearest-surface vs same-vertex shifts: median |difference| "
          f"{float(np.median(np.abs(surface.sample - shifts.sample))):.1e} ℓ")

    with tempfile.TemporaryDirectory() as folder:
        render_mesh(sphere(2), Path(folder) / "warm.png")   # import matplotlib outside the timing
        for subdiv in (6, args.subdiv):                      # about 82 k faces, then the big mesh
            ms = sphere(subdiv)
            nm_filters.apply_coord_noise_gaussian(ms, sigma=0.3, seed=2)
            faces = ms.current_mesh().face_number()
            ply = Path(folder) / f"s{subdiv}.ply"
            ms.save_current_mesh(str(ply))
            c_load, _, _ = timed(lambda: pymeshlab.MeshSet().load_new_mesh(str(ply)))
            c_render, w_render, _ = timed(lambda: render_mesh(ms, Path(folder) / "r.png"))
            print(f"render_mesh 800x600, {faces:>9,} faces: {c_render:6.2f} s CPU (wall {w_render:6.2f}), "
                  f"{c_render / faces * 1e6:.2f} s per M faces; ratio to loading the PLY {c_render / c_load:.1f}")


if __name__ == "__main__":
    main()
