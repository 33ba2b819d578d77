"""The array filters (nm_filters.arrays) against their MeshSet twins and meshlib, in one run.

1. Gaussian noise along the normals (normals and ℓ computed) on the 1.31 M-face sphere
   (``create_sphere(subdiv=8)``): the array filter, meshlib's ``addNoise`` (C++, isotropic,
   no normals; on a meshlib mesh built beforehand, untimed) and the MeshSet filter (each
   call on a fresh copy of the sphere, loaded untimed), run in turn ``--repeat`` times; the
   ratios are of the best times. Targets: at most 1.5× meshlib, at least 4× faster than the
   MeshSet filter. The same on the 20 k-face sphere (``subdiv=5``): at least 8× faster.
2. Every array filter beside its MeshSet twin on the 20 k-face sphere (defaults, seed 1),
   the two in turn.
3. Memory (``--calls``, default 5000): RSS of this process before and after that many calls
   of every array filter on a small sphere (``subdiv=2``; the occlusion filters with a
   64-pixel z-buffer), every ground-truth field read, after 200 calls of warm-up; the target
   is at most 20 MB of growth.

meshlib is needed for part 1 only (``pip install meshlib``; it is no dependency of nm_filters).
Run: ``python benchmarks/bench_arrays.py [--repeat N] [--calls N] [--skip-memory] [--skip-table]``.
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pymeshlab

sys.path.insert(0, str(Path(__file__).parent))
import nm_filters  # noqa: E402
import nm_filters.arrays as na  # noqa: E402
from nm_filters import meshset  # noqa: E402

print = functools.partial(print, flush=True)   # noqa: A001  (progress shows in a log file)


def sphere(subdiv: int) -> pymeshlab.MeshSet:
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=subdiv)
    return ms


def timed(function) -> float:
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


def on_fresh_copy(source: Path, function) -> float:
    """Wall time of ``function(ms)`` on a fresh copy of ``source`` (loaded untimed)."""
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(source))
    return timed(lambda: function(ms))


def alternating(functions: dict, repeat: int) -> dict:
    """Best time of each function, the functions called in turn ``repeat`` times."""
    times = {name: [] for name in functions}
    for _ in range(repeat):
        for name, function in functions.items():
            times[name].append(function())
    return {name: min(values) for name, values in times.items()}


def rss_mb() -> float:
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def gaussian_race(folder: Path, subdiv: int, repeat: int, with_meshlib: bool) -> None:
    ms = sphere(subdiv)
    vertices, faces = meshset.vertex_matrix(ms), meshset.face_matrix(ms)
    source = folder / f"sphere{subdiv}.ply"
    ms.save_current_mesh(str(source), binary=True)
    na.apply_coord_noise_gaussian(vertices[:3], faces[:1], seed=0)   # compiled loops loaded
    functions = {
        "arrays": lambda: timed(lambda: na.apply_coord_noise_gaussian(vertices, faces, seed=1)),
        "MeshSet": lambda: on_fresh_copy(source, lambda m: nm_filters.apply_coord_noise_gaussian(m, seed=1)),
    }
    if with_meshlib:
        import meshlib.mrmeshnumpy as mn
        import meshlib.mrmeshpy as mr
        mesh = mn.meshFromFacesVerts(faces.astype(np.int32), vertices)
        settings = mr.NoiseSettings()
        settings.sigma = 0.2 * float(np.mean(np.linalg.norm(vertices[faces[:, 0]] - vertices[faces[:, 1]], axis=1)))
        settings.seed = 1
        functions["meshlib addNoise"] = lambda: timed(lambda: mr.addNoise(mesh, None, settings))
    best = alternating(functions, repeat)
    print(f"\nGaussian along the normals, create_sphere(subdiv={subdiv}): {len(vertices)} vertices, "
          f"{len(faces)} faces; best of {repeat}, run in turn")
    for name, seconds in best.items():
        print(f"  {name:18s} {seconds * 1e3:9.2f} ms")
    print(f"  MeshSet / arrays   {best['MeshSet'] / best['arrays']:9.2f}x   target >= "
          f"{4 if subdiv == 8 else 8}x")
    if with_meshlib:
        print(f"  arrays / meshlib   {best['arrays'] / best['meshlib addNoise']:9.2f}x   target <= 1.5x")


def table(folder: Path, repeat: int) -> None:
    ms = sphere(5)
    vertices, faces = meshset.vertex_matrix(ms), meshset.face_matrix(ms)
    source = folder / "sphere5.ply"
    ms.save_current_mesh(str(source), binary=True)
    print(f"\nevery array filter beside its MeshSet twin, create_sphere(subdiv=5) ({len(faces)} faces), "
          f"defaults, best of {repeat} in turn")
    print(f"  {'filter':40s} {'arrays ms':>10s} {'MeshSet ms':>11s} {'ratio':>7s}")
    for name in na.filter_names():
        seed = {"seed": 1} if nm_filters.filter_info(name)["random"] else {}
        array_filter = getattr(na, name)
        array_filter(vertices, faces, **seed)   # warm-up (compilation, caches)
        best = alternating({
            "arrays": lambda: timed(lambda: array_filter(vertices, faces, **seed)),
            "MeshSet": lambda: on_fresh_copy(source, lambda m: nm_filters.apply_filter(m, name, **seed)),
        }, repeat)
        print(f"  {name:40s} {best['arrays'] * 1e3:10.2f} {best['MeshSet'] * 1e3:11.2f} "
              f"{best['MeshSet'] / best['arrays']:6.1f}x")


def memory(calls: int) -> None:
    vertices, faces = meshset.vertex_matrix(sphere(2)), meshset.face_matrix(sphere(2))
    print(f"\nmemory: RSS growth over {calls} calls of each array filter after 200 of warm-up, "
          f"create_sphere(subdiv=2) ({len(faces)} faces); target <= 20 MB")
    for name in na.filter_names():
        random = nm_filters.filter_info(name)["random"]
        array_filter = getattr(na, name)
        # the occlusion filters on a 64-pixel z-buffer (the default 1024 costs 0.1 s a call)
        small = {"resolution": 64} if "occluded" in name else {}

        def call(k):
            result = array_filter(vertices, faces, **small, **({"seed": k} if random else {}))
            dict(result.truth)   # every ground-truth field made

        for k in range(200):
            call(k)
        before = rss_mb()
        start = time.perf_counter()
        for k in range(calls):
            call(k)
        print(f"  {name:40s} {rss_mb() - before:+7.2f} MB   ({(time.perf_counter() - start) / calls * 1e3:.2f} ms a call)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--calls", type=int, default=5000)
    parser.add_argument("--skip-table", action="store_true")
    parser.add_argument("--skip-memory", action="store_true")
    args = parser.parse_args()
    try:
        import meshlib.mrmeshpy  # noqa: F401
        with_meshlib = True
    except ImportError:
        with_meshlib = False
        print("meshlib is not installed: no meshlib figure (pip install meshlib)")
    with tempfile.TemporaryDirectory() as folder:
        gaussian_race(Path(folder), 8, args.repeat, with_meshlib)
        gaussian_race(Path(folder), 5, max(args.repeat, 20), False)
        if not args.skip_table:
            table(Path(folder), args.repeat)
    if not args.skip_memory:
        memory(args.calls)


if __name__ == "__main__":
    main()
