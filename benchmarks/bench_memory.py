"""Memory over long runs: one process calling filters, and the workers of a batch.

1. ``--calls`` consecutive nm filter calls in this process, each on a fresh MeshSet loaded
   from the same 70 000-face torus PLY, cycling through node, sensor, topology and patch
   filters (seed = call number), ground truth read after each; resident memory is printed
   every ``--every`` calls. Target: within +300 MB of its value after 100 calls.
2. A batch of ``--tasks`` tasks (``--meshes`` spheres × variants of node noise, holes with
   pymeshlab's unreferenced-vertex clean-up, and remeshing then noise — pymeshlab steps
   after nm filters, where the ground truth has to be written into the mesh) on ``--jobs``
   worker processes with the default options; the resident memory of every worker process
   is sampled five times a second. Printed: the largest worker RSS up to each count of
   finished tasks. Target: no worker's RSS, over the whole run, more than 150 MB above the
   largest after the first 100 tasks.

3. ``--sweep``: every filter of the node, topology, patch, sensor and denoise categories,
   each in a fresh child process: ``--sweep-calls`` calls on fresh MeshSets loaded from a
   PLY of ``create_sphere(subdiv=6)`` (40 962 vertices, 81 920 faces), resident memory
   (after ``malloc_trim``) after ``--sweep-warmup`` calls and at the end. Printed: the
   growth of each filter. Target: at most +10 MB over 100 calls; and ``--removals`` calls of
   ``meshing_remove_random_vertices`` on the same sphere, at most +30 MB over 2 000.

    python benchmarks/bench_memory.py [--calls 2000] [--tasks 2000] [--jobs 2] [--every 250]
                                      [--no-recycling]
    python benchmarks/bench_memory.py --sweep [--sweep-calls 100] [--sweep-warmup 10]
                                      [--removals 2000] [--only WORD ...]

4. ``--selection``: the time of writing a random selection (``meshset.set_vertex_selection``
   / ``set_face_selection``, which keep nothing) against the former way for masks of many
   runs, a fresh custom attribute (``meshset._select_by_attribute``, 8 B per element kept for
   the process's life), alternately, on ``create_sphere(subdiv=6)`` and ``(subdiv=8)``
   (40 962 and 655 362 vertices).

    python benchmarks/bench_memory.py --selection [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pymeshlab

import nm_filters
from nm_filters.pipelines.batch import MANIFEST, run_batch
from nm_filters.pipelines.pipeline import Pipeline, Step
from nm_filters.pipelines.workers import Limits, resident_bytes
from probe_leaks import rss_mb

MB = 2 ** 20
CYCLE = [("apply_coord_noise_gaussian", {}), ("apply_coord_noise_exponential", {}),
         ("apply_coord_noise_impulsive", {}), ("apply_coord_noise_depth_sensor", {}),
         ("meshing_remove_random_vertices", {}), ("meshing_remove_vertex_cluster_set", {}),
         ("meshing_remove_nvt_patches", {}), ("meshing_remove_occluded_faces", {})]


def one_process(source: Path, calls: int, every: int) -> None:
    print(f"one process: {calls} nm filter calls on fresh MeshSets "
          f"({', '.join(name for name, _ in CYCLE)} in turn)")
    at_100 = None
    start = time.perf_counter()
    for k in range(1, calls + 1):
        ms = pymeshlab.MeshSet()
        ms.load_new_mesh(str(source))
        name, params = CYCLE[k % len(CYCLE)]
        spec = nm_filters.get_spec(name)
        nm_filters.apply_filter(ms, name, **params, **({"seed": k} if spec.random else {}))
        nm_filters.ground_truth(ms)
        del ms
        if k == 100:
            at_100 = resident_bytes()
        if k in (1, 100) or k % every == 0:
            rss = resident_bytes()
            growth = f"  {(rss - at_100) / MB:+7.1f} MB since call 100" if at_100 else ""
            print(f"  call {k:5d}: RSS {rss / MB:7.1f} MB{growth}  ({time.perf_counter() - start:6.1f} s)",
                  flush=True)
    print(f"  end: {(resident_bytes() - at_100) / MB:+.1f} MB since call 100 (target <= +300)")


SWEEP_CATEGORIES = ("node", "topology", "patch", "sensor", "denoise")


def sweep_one(name: str, calls: int, warmup: int) -> dict:
    """``calls`` calls of the nm filter ``name`` in this process, each on a fresh MeshSet
    loaded from a PLY of ``create_sphere(subdiv=6)``; resident memory after ``warmup`` calls
    and at the end."""
    folder = Path(tempfile.mkdtemp(prefix="bench_memory_"))
    try:
        source = folder / "sphere.ply"
        ms = pymeshlab.MeshSet()
        ms.create_sphere(subdiv=6)
        ms.save_current_mesh(str(source))
        del ms
        spec = nm_filters.get_spec(name)
        start, at_warmup = time.perf_counter(), None
        for k in range(calls + warmup):
            if k == warmup:
                at_warmup, start = rss_mb(), time.perf_counter()
            ms = pymeshlab.MeshSet()
            ms.load_new_mesh(str(source))
            nm_filters.apply_filter(ms, name, **({"seed": k + 1} if spec.random else {}))
            del ms
        return {"name": name, "calls": calls, "before": at_warmup, "growth": rss_mb() - at_warmup,
                "seconds": (time.perf_counter() - start) / calls}
    finally:
        shutil.rmtree(folder)


def sweep(calls: int, warmup: int, removals: int, only: list[str] | None) -> None:
    names = [n for c in SWEEP_CATEGORIES for n in nm_filters.list_filters(c)]
    if only:
        names = [n for n in names if any(word in n for word in only)]
    runs = [(n, calls) for n in names] + ([("meshing_remove_random_vertices", removals)] if removals else [])
    print(f"sweep: fresh MeshSet per call, create_sphere(subdiv=6) (40 962 vertices) from PLY, "
          f"{warmup} warm-up calls, RSS after malloc_trim; one child process per row")
    print(f"| filter | calls | RSS after warm-up | growth | s/call |\n|---|---|---|---|---|")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).resolve().parents[1])] + sys.path))
    for name, count in runs:
        out = subprocess.run([sys.executable, __file__, "--sweep-one", name, "--sweep-calls", str(count),
                              "--sweep-warmup", str(warmup)], capture_output=True, text=True, env=env)
        if out.returncode:
            print(f"| `{name}` | {count} | failed: {out.stderr.strip().splitlines()[-1:]} | | |", flush=True)
            continue
        row = json.loads(out.stdout.strip().splitlines()[-1])
        target = 30 if count >= 2000 else 10 * max(1, count // 100)
        flag = "" if row["growth"] <= target else f" (over {target})"
        print(f"| `{name}` | {count} | {row['before']:.1f} MB | {row['growth']:+.1f} MB{flag} | "
              f"{row['seconds']:.3f} |", flush=True)


def selection_cost(repeat: int) -> None:
    from nm_filters import meshset
    print("selection write: new path / fresh attribute (the former path for masks of many runs), "
          f"alternately, best of {repeat}")
    print("| mesh | element | mask | runs | new (s) | attribute (s) | ratio |\n|---|---|---|---|---|---|---|")
    rng = np.random.default_rng(0)
    for subdiv in (6, 8):
        ms = pymeshlab.MeshSet()
        ms.create_sphere(subdiv=subdiv)
        mesh = ms.current_mesh()
        for element, count, write in (("vertex", mesh.vertex_number(), meshset.set_vertex_selection),
                                      ("face", mesh.face_number(), meshset.set_face_selection)):
            for fraction in (0.1, 0.5):
                mask = rng.random(count) < fraction
                new, old = [], []
                for _ in range(repeat):
                    for times, call in ((new, lambda: write(ms, mask)),
                                        (old, lambda: meshset._select_by_attribute(ms, mask, element[0]))):
                        start = time.perf_counter()
                        call()
                        times.append(time.perf_counter() - start)
                runs = len(meshset._run_bounds(mask)) // 2
                print(f"| {mesh.vertex_number()} vertices | {element} | random {fraction} | {runs} | "
                      f"{min(new):.3f} | {min(old):.3f} | {min(new) / min(old):.1f} |", flush=True)


def _workers() -> dict[int, int]:
    """RSS of this process's grandchildren (the batch workers, started by the fork server;
    with spawn they are children): pid -> bytes."""
    me = os.getpid()
    parents = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as handle:
                    parents[int(entry)] = int(handle.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                pass
    children = {pid for pid, ppid in parents.items() if ppid == me}
    grandchildren = {pid for pid, ppid in parents.items() if ppid in children}
    return {pid: resident_bytes(pid) for pid in (grandchildren or children)}


def batch(folder: Path, meshes: int, tasks: int, jobs: int, every: int, limits: Limits) -> None:
    inputs = folder / "inputs"
    inputs.mkdir()
    for i in range(meshes):
        ms = pymeshlab.MeshSet()
        ms.create_sphere(subdiv=5)
        ms.compute_matrix_from_scaling_or_normalization(axisx=1 + 0.01 * i, uniformflag=False)
        ms.save_current_mesh(str(inputs / f"sphere{i:03d}.ply"))
    per_mesh = max(1, tasks // meshes)
    variants = {}
    for v in range(per_mesh):
        kind = v % 3
        if kind == 0:
            variants[f"gauss{v}"] = [Step("apply_coord_noise_gaussian", {"sigma": 0.1 + 0.01 * v})]
        elif kind == 1:
            variants[f"holes{v}"] = [Step("meshing_remove_vertex_cluster_set", {"count": 2}),
                                     Step("meshing_remove_unreferenced_vertices")]
        else:
            variants[f"remesh{v}"] = [Step("apply_coord_noise_laplace", {"scale": 0.1}),
                                      Step("meshing_remove_duplicate_vertices"),
                                      Step("apply_coord_laplacian_smoothing", {"stepsmoothnum": 1}),
                                      Step("meshing_close_holes", {"maxholesize": 30})]
    pipeline = Pipeline(variants, seed=0, name="memory")
    total = per_mesh * meshes
    out = folder / "out"
    samples, stop = [], threading.Event()

    def sample():
        while not stop.is_set():
            manifest = out / MANIFEST
            done = manifest.read_text().count("\n") if manifest.exists() else 0
            rss = _workers()
            if rss:
                samples.append((done, max(rss.values())))
            stop.wait(0.2)

    print(f"batch: {total} tasks ({meshes} spheres of 20 480 faces × {per_mesh} variants), "
          f"jobs={jobs}, {limits}")
    sampler = threading.Thread(target=sample, daemon=True)
    start = time.perf_counter()
    sampler.start()
    summary = run_batch(pipeline, [inputs], out, jobs=jobs, show_progress=False, limits=limits)
    stop.set()
    sampler.join()
    print(f"  {summary.done} done, {summary.failed} failed in {time.perf_counter() - start:.0f} s")
    first_100 = max((r for d, r in samples if d <= 100), default=0)
    print(f"  largest worker RSS during the first 100 tasks: {first_100 / MB:.1f} MB")
    previous = 0
    for mark in list(range(every, total + 1, every)) + ([total] if total % every else []):
        here = max((r for d, r in samples if previous < d <= mark), default=0)
        print(f"  tasks {previous + 1:5d}-{mark:5d}: largest worker RSS {here / MB:7.1f} MB "
              f"({(here - first_100) / MB:+6.1f} MB)")
        previous = mark
    peak = max(r for _, r in samples)
    print(f"  whole run: largest worker RSS {peak / MB:.1f} MB ({(peak - first_100) / MB:+.1f} MB; target <= +150)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=2000)
    parser.add_argument("--tasks", type=int, default=2000)
    parser.add_argument("--meshes", type=int, default=40)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--every", type=int, default=250)
    parser.add_argument("--no-recycling", action="store_true",
                        help="workers never replaced (to see what recycling saves)")
    parser.add_argument("--sweep", action="store_true", help="the registry-wide one-process table")
    parser.add_argument("--sweep-calls", type=int, default=100)
    parser.add_argument("--sweep-warmup", type=int, default=10)
    parser.add_argument("--removals", type=int, default=2000)
    parser.add_argument("--only", nargs="*", help="sweep only filters whose name contains one of these")
    parser.add_argument("--sweep-one", help=argparse.SUPPRESS)   # the child's entry point
    parser.add_argument("--selection", action="store_true", help="the cost of a selection write")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    if args.selection:
        selection_cost(args.repeat)
        return
    if args.sweep_one:
        print(json.dumps(sweep_one(args.sweep_one, args.sweep_calls, args.sweep_warmup)))
        return
    if args.sweep:
        sweep(args.sweep_calls, args.sweep_warmup, args.removals, args.only)
        return
    limits = Limits(max_tasks=10 ** 9, recycle_growth=None) if args.no_recycling else Limits()
    folder = Path(tempfile.mkdtemp(prefix="bench_memory_"))
    try:
        source = folder / "torus.ply"
        ms = pymeshlab.MeshSet()
        ms.create_torus(hsubdiv=250, vsubdiv=140)    # 35 000 vertices, 70 000 faces
        ms.save_current_mesh(str(source))
        if args.tasks:
            batch(folder, args.meshes, args.tasks, args.jobs, args.every, limits)
        if args.calls:
            one_process(source, args.calls, args.every)
    finally:
        shutil.rmtree(folder)


if __name__ == "__main__":
    main()
