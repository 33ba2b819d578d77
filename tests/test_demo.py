"""``nm-filters demo``: the paper's dataset and topological holes from the bundled bunny."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from helpers import load
from nm_filters.pipelines.batch import read_manifest
from nm_filters.cli import main
from nm_filters.pipelines.demo import DEMO_PIPELINES, LIGHT_FACES, noise_panels, run_demo
from nm_filters.pipelines.pipeline_files import load_pipeline

pytestmark = pytest.mark.slow  # one demo run with pictures, about 20 s, shared by the module


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    missing = [f for name in DEMO_PIPELINES for f in load_pipeline(name).missing_filters()]
    if missing:
        pytest.skip(f"filters not written yet: {missing}")
    out = tmp_path_factory.mktemp("demo")
    assert main(["demo", "--output", str(out), "--quiet"]) == 0
    return out


def test_demo_writes_the_two_datasets_with_manifests(demo):
    table = read_manifest(demo / "paper_table1")
    holes = read_manifest(demo / "topology_holes")
    assert len(table) == 9 and len(holes) == 5
    assert {r["status"] for r in [*table.values(), *holes.values()]} == {"done"}
    assert {r["input"] for r in table.values()} == {"bunny.ply"}   # the light bunny, input/bunny.ply
    sidecar = json.loads((demo / "paper_table1" / "bunny_exponential_rate4.ply.json").read_text())
    assert sidecar["pipeline"]["seed"] == 2024 and sidecar["chain"][0]["seed"] is not None


def test_demo_holes_remove_faces_and_node_noise_keeps_them(demo):
    bunny = load(demo / "input" / "bunny.ply")
    clean = bunny.current_mesh()
    assert clean.face_number() == LIGHT_FACES
    for name in read_manifest(demo / "topology_holes"):
        with np.load(demo / "topology_holes" / f"{name}.npz") as truth:
            assert 0 < truth["removed_faces"].sum() < clean.face_number(), name
    noisy_ms = load(demo / "paper_table1" / "bunny_gamma_shape0.1_scale0.3.ply")
    noisy = noisy_ms.current_mesh()
    assert (noisy.vertex_number(), noisy.face_number()) == (clean.vertex_number(), clean.face_number())


def test_demo_applies_every_registered_filter(demo):
    import nm_filters
    rows = read_manifest(demo / "every_filter")
    assert sorted(r["variant"] for r in rows.values()) == nm_filters.list_filters()
    assert {r["status"] for r in rows.values()} == {"done"}


def test_demo_draws_pictures(demo):
    matplotlib_image = pytest.importorskip("matplotlib.image")
    for name in DEMO_PIPELINES:
        png = demo / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    table = matplotlib_image.imread(str(demo / "paper_table1.png"))
    holes = matplotlib_image.imread(str(demo / "topology_holes.png"))
    assert table.shape[:2] == (3 * 330 + 33, 4 * 360)     # 3 rows of clean + 3 outputs, a caption
    assert holes.shape[:2] == (330 + 2 * 33, 5 * 360)     # one row, a legend and a caption
    red = (holes[..., 0] > 0.6) & (holes[..., 1] < 0.3) & (holes[..., 2] < 0.3)
    for panel in range(5):                                # every panel shows its removed faces
        assert red[:330, panel * 360:(panel + 1) * 360].sum() > 150, panel


def test_paper_table1_panels_are_ordered_by_parameter(demo):
    pipeline = load_pipeline("paper_table1")
    rows = list(read_manifest(demo / "paper_table1").values())
    _, titles, columns = noise_panels(pipeline, rows, demo / "paper_table1", demo / "input" / "bunny.ply")
    assert columns == 4 and titles[::4] == ["clean"] * 3
    assert titles[1:4] == ["exponential: rate 4", "exponential: rate 7", "exponential: rate 10"]
    assert titles[9:12] == [f"weibull: shape 1, scale {s}" for s in ("0.1", "0.2", "0.3")]


def test_demo_is_small_and_the_docs_say_its_size(demo):
    size = sum(p.stat().st_size for p in demo.rglob("*") if p.is_file())
    assert size < 40e6, f"the demo wrote {size / 1e6:.0f} MB"
    root = Path(__file__).resolve().parents[1]
    for page in (root / "README.md", root / "docs" / "quickstart.md"):
        said = [float(m) for m in re.findall(r"nm-demo`? \(about (\d+) MB", page.read_text())]
        assert said and all(abs(s * 1e6 - size) < 0.1 * size for s in said), (page.name, said, size)


def test_demo_rerun_skips_everything(demo):
    result = run_demo(demo, pictures=False, show_progress=False)
    assert [(result[n].done, result[n].skipped) for n in DEMO_PIPELINES] == [(0, 9), (0, 5)]
    assert result["every_filter"].done == 0 and result["every_filter"].skipped == len(read_manifest(demo / "every_filter"))
