"""The run report page with 1 000 outputs: how long it takes to write and to open.

Makes a run folder of 1 000 outputs (100 small meshes × 10 variants, ``nm-filters run``), writes
its page with ``nm-filters report`` (thumbnails on 2 processes), then opens it in headless
Chromium (the DevTools helper of the tests): time to first contentful paint, to the load event,
and to every thumbnail after scrolling to the bottom, beside the same for an empty page in the
same browser. Needs Debian's ``chromium``.

    python benchmarks/bench_report.py [--outputs 1000] [--folder DIR]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import pymeshlab

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from browser import find_chromium, visit  # noqa: E402
from nm_filters.pipelines.batch import run_batch
from nm_filters.pipelines.pipeline import Pipeline, Step
from nm_filters.evaluation.report import run_page

VARIANTS = {
    **{f"gauss{k}": [Step("apply_coord_noise_gaussian", {"sigma": round(0.1 * k, 1)})] for k in range(1, 5)},
    **{f"holes{k}": [Step("meshing_remove_vertex_cluster_set", {"count": k})] for k in range(1, 4)},
    "faces": [Step("meshing_remove_random_faces", {"probability": 0.05})],
    "impulse": [Step("apply_coord_noise_impulsive", {"fraction": 0.2})],
    "both": [Step("apply_coord_noise_laplace", {"scale": 0.1}), Step("meshing_remove_random_vertices")],
}


def _ms(value) -> str:
    return "–" if value is None else f"{value:.0f} ms"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--outputs", type=int, default=1000, help="outputs in the run (multiple of 10)")
    parser.add_argument("--folder", type=Path, help="work folder (default: a temporary one)")
    args = parser.parse_args()
    if find_chromium() is None:
        sys.exit("bench_report: needs chromium (apt-get install chromium)")
    folder = args.folder or Path(tempfile.mkdtemp(prefix="nm_bench_report_"))
    inputs = folder / "in"
    inputs.mkdir(parents=True, exist_ok=True)
    for i in range(args.outputs // len(VARIANTS)):
        ms = pymeshlab.MeshSet()
        ms.create_sphere(subdiv=3)
        ms.compute_matrix_from_scaling_or_normalization(axisx=1 + i / 100, axisy=1, axisz=1, uniformflag=False)
        ms.save_current_mesh(str(inputs / f"ball{i:03d}.ply"))
    start = time.perf_counter()
    summary = run_batch(Pipeline(VARIANTS, seed=0, name="bench"), [inputs], folder / "run", jobs=2,
                        show_progress=False)
    print(f"run: {summary.done + summary.skipped} outputs in {time.perf_counter() - start:.1f} s")
    start = time.perf_counter()
    page = run_page(folder / "run", inputs=[inputs], jobs=2, show_progress=False)
    written = time.perf_counter() - start
    print(f"report: written in {written:.1f} s ({written / args.outputs * 1e3:.0f} ms per output, "
          f"2 processes), page {page.stat().st_size / 1e3:.0f} kB")
    blank = folder / "blank.html"
    blank.write_text("<!DOCTYPE html><html><body><p>blank</p></body></html>\n")
    empty = visit(blank, load_all_images=False)
    ours = visit(page, load_all_images=False)
    start = time.perf_counter()
    full = visit(page, load_all_images=True)
    every = time.perf_counter() - start
    print(f"blank page: first paint {_ms(empty.times['first_paint_ms'])}, load {_ms(empty.times['load_ms'])}")
    print(f"report ({ours.times['images']} thumbnails, lazy): DOM ready {ours.times['dom_ready_ms']:.0f} ms, "
          f"first paint {_ms(ours.times['first_paint_ms'])}, load event {_ms(ours.times['load_ms'])} "
          f"(navigation to load event, wall: {ours.wall_load_s:.2f} s); console errors {len(ours.errors)}")
    print(f"every thumbnail loaded (forced, {full.images} images, {len(full.broken)} broken): "
          f"{every:.1f} s for the whole visit including browser start")
    print(f"ratio load event report / blank: {ours.times['load_ms'] / max(empty.times['load_ms'], 1):.1f}×")


if __name__ == "__main__":
    main()
