"""Batch throughput: 20 meshes of about 100 k faces through meshlab_scripts/paper_table1.py
(9 outputs each), in this process (1 worker), on a process pool of 2, and on a Dask
LocalCluster of 2 worker processes; prints meshes per second and the speed-ups, all
measured in this one run.

Each configuration runs ``--repeat`` times into a fresh folder and the best time counts
(other processes on the machine only ever slow a run down). Pool times include starting
the workers; the Dask cluster is started once, after the pool runs, its start-up time is
printed apart, and the first Dask run includes the workers' first import of the library.

    python benchmarks/bench_batch.py [--meshes 20] [--repeat 2] [--keep DIR]
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import tempfile
import time
from pathlib import Path

import pymeshlab

from nm_filters.pipelines.batch import run_batch
from nm_filters.pipelines.pipeline_files import load_pipeline


def make_meshes(folder: Path, count: int) -> list[Path]:
    """``count`` closed meshes of 80-100 k faces: stretched icospheres and tori of varied shape."""
    paths = []
    for i in range(count):
        ms = pymeshlab.MeshSet()
        if i % 2:
            ms.create_torus(hradius=2.0 + 0.2 * i, vradius=0.5 + 0.05 * i, hsubdiv=250, vsubdiv=200)
        else:
            ms.create_sphere(subdiv=6)
        ms.compute_matrix_from_scaling_or_normalization(
            axisx=1.0 + 0.1 * i, axisy=1.0 + 0.05 * (i % 5), axisz=0.5 + 0.07 * i, uniformflag=False)
        path = folder / f"mesh{i:02d}.ply"
        ms.save_current_mesh(str(path))
        paths.append(path)
    return paths


def _cpu_seconds() -> float:
    """CPU time of this process and of its finished children (pool workers, once they exit)."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _faces(path: Path) -> int:
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(path))
    return ms.current_mesh().face_number()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--meshes", type=int, default=20)
    parser.add_argument("--repeat", type=int, default=2, help="runs per configuration; the best counts")
    parser.add_argument("--keep", type=Path, help="keep inputs and outputs in this folder")
    args = parser.parse_args()
    from distributed import Client, LocalCluster
    import dask

    pipeline = load_pipeline("paper_table1")
    with tempfile.TemporaryDirectory() as tmp:
        root = args.keep or Path(tmp)
        (root / "inputs").mkdir(parents=True, exist_ok=True)
        inputs = make_meshes(root / "inputs", args.meshes)
        expected = len(inputs) * len(pipeline.variants)
        faces = sum(_faces(p) for p in inputs) / len(inputs)
        print(f"{len(inputs)} meshes, {faces:,.0f} faces on average, {len(pipeline.variants)} outputs each; "
              f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} before")

        best = {}

        def measure(label, options, attempt):
            out = root / f"out-{attempt}-{label.split()[0]}-{len(best)}"
            cpu0, start = _cpu_seconds(), time.perf_counter()
            summary = run_batch(pipeline, [root / "inputs"], out, show_progress=False, **options)
            seconds, cpu = time.perf_counter() - start, _cpu_seconds() - cpu0
            assert summary.done == expected, summary
            shutil.rmtree(out)
            note = "" if "scheduler" in options else f"  (CPU {cpu:5.1f} s, this process and workers)"
            print(f"run {attempt + 1}: {label:24s} {seconds:6.1f} s  {len(inputs) / seconds:6.3f} meshes/s  "
                  f"{summary.done / seconds:6.2f} outputs/s{note}")
            best[label] = min(best.get(label, float("inf")), seconds)

        # the pool first: it forks only from a single-threaded process, and a Dask client runs threads
        for attempt in range(args.repeat):
            measure("process, 1 worker", {"jobs": 1}, attempt)
            measure("process pool, 2 workers", {"jobs": 2}, attempt)
        start = time.perf_counter()
        with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
            cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
        print(f"Dask LocalCluster(2) started in {time.perf_counter() - start:.1f} s")
        try:
            for attempt in range(args.repeat):
                measure("Dask LocalCluster(2)", {"scheduler": cluster.scheduler_address}, attempt)
        finally:
            client.close()
            cluster.close()
        labels = ["process, 1 worker", "process pool, 2 workers", "Dask LocalCluster(2)"]
        print(f"load average {os.getloadavg()[0]:.1f} after (other processes share the cores)")
        one, pool, dask_time = (best[label] for label in labels)
        for label in labels:
            print(f"best: {label:24s} {best[label]:6.1f} s  {len(inputs) / best[label]:6.3f} meshes/s")
        print(f"speed-up, 2 workers vs 1:       {one / pool:.2f}x  (target >= 1.7x)")
        print(f"speed-up, Dask(2) vs 1:         {one / dask_time:.2f}x")
        print(f"Dask time / process-pool time:  {dask_time / pool:.2f}  (target <= 1.15)")


if __name__ == "__main__":
    main()
