"""The denoiser robustness benchmark: mCE arithmetic, one real run on small meshes (baseline
100, `none` growing with severity, failures isolated, resume, identical results with 1 or 2
jobs), the report's pictures, and the report pages in headless Chromium."""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pymeshlab
import pytest

from browser import find_chromium, visit
from nm_filters.pipelines.batch import run_batch
from nm_filters.evaluation.benchmark import read_results, run
from nm_filters.cli import main
from nm_filters.errors import NMFilterError
from nm_filters.evaluation.mce import corruption_errors, mean_errors
from nm_filters.pipelines.pipeline import Pipeline, Step
from nm_filters.evaluation.report import run_page

GAUSS, HOLES = "apply_coord_noise_gaussian", "meshing_remove_random_faces"
LAPLACE = "apply_coord_laplacian_smoothing:stepsmoothnum=2"
FAILING = "broken=false {input} {output}"


# -- the arithmetic -----------------------------------------------------------------------

def test_mce_arithmetic_on_a_hand_made_table():
    # E(method, family, severity) after averaging the meshes; severity 0 is the clean mesh
    E = {("base", "g", 0): 1.0, ("base", "g", 1): 3.0, ("base", "g", 2): 5.0,
         ("base", "i", 0): 1.0, ("base", "i", 1): 2.0, ("base", "i", 2): 6.0,
         ("good", "g", 0): 0.5, ("good", "g", 1): 1.0, ("good", "g", 2): 3.0,
         ("good", "i", 0): 0.5, ("good", "i", 1): 2.5, ("good", "i", 2): 5.5,
         ("none", "g", 0): 0.0, ("none", "g", 1): 6.0, ("none", "g", 2): 10.0,
         ("none", "i", 0): 0.0, ("none", "i", 1): 4.0}                 # ("none", "i", 2) missing
    out = corruption_errors(E, baseline="base", families=["g", "i"], severities=[1, 2])
    assert out["base"]["CE"] == {"g": 100.0, "i": 100.0}
    assert out["base"]["mCE"] == 100.0 and out["base"]["relative_mCE"] == 100.0
    # CE_g = (1 + 3) / (3 + 5) = 50 %, CE_i = (2.5 + 5.5) / (2 + 6) = 100 %
    assert out["good"]["CE"] == pytest.approx({"g": 50.0, "i": 100.0})
    assert out["good"]["mCE"] == pytest.approx(75.0)
    # relCE_g = (0.5 + 2.5) / (2 + 4) = 50 %, relCE_i = (2 + 5) / (1 + 5) = 116.67 %
    assert out["good"]["relative_CE"] == pytest.approx({"g": 50.0, "i": 700 / 6})
    assert out["good"]["relative_mCE"] == pytest.approx((50 + 700 / 6) / 2)
    # a missing error leaves that CE and the means undefined, never a partial sum
    assert out["none"]["CE"]["g"] == pytest.approx(200.0)
    assert math.isnan(out["none"]["CE"]["i"]) and math.isnan(out["none"]["mCE"])
    with pytest.raises(ValueError, match="baseline"):
        corruption_errors(E, baseline="other", families=["g"], severities=[1])


def test_mean_errors_average_the_meshes_first_and_refuse_partial_means():
    rows = [{"mesh": m, "family": "g", "severity": 1, "method": "x", "angle_deg": a}
            for m, a in (("a", 2.0), ("b", 6.0))]
    rows += [{"mesh": "a", "family": "g", "severity": 2, "method": "x", "angle_deg": 1.0},
             {"mesh": "a", "family": "g", "severity": 3, "method": "x", "angle_deg": ""},
             {"mesh": "b", "family": "g", "severity": 3, "method": "x", "angle_deg": 1.0}]
    E = mean_errors(rows)
    assert E[("x", "g", 1)] == 4.0
    assert math.isnan(E[("x", "g", 2)])   # mesh b has no row
    assert math.isnan(E[("x", "g", 3)])   # mesh a's error is undefined


# -- one real run -------------------------------------------------------------------------

def _inputs(folder: Path) -> list[Path]:
    folder.mkdir()
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=3)
    ms.save_current_mesh(str(folder / "ball.ply"))
    ms = pymeshlab.MeshSet()
    ms.create_torus(hsubdiv=30, vsubdiv=20)
    ms.save_current_mesh(str(folder / "torus.ply"))
    (folder / "bad.obj").write_text("this is not a mesh\n")
    return [folder / "ball.ply", folder / "torus.ply", folder / "bad.obj"]


def _run(inputs, out, jobs):
    return run(inputs, out, families=[GAUSS, HOLES], severities=[1, 2, 3],
               denoisers=[LAPLACE], commands=[FAILING], baseline=LAPLACE, jobs=jobs, show_progress=False)


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    root = tmp_path_factory.mktemp("bench")
    inputs = _inputs(root / "in")
    summary = _run(inputs, root / "two", jobs=2)
    return root, inputs, summary


def test_the_baseline_scores_exactly_100_and_the_summary_follows_the_results(bench):
    root, _, _ = bench
    summary = {r["method"]: r for r in read_results(root / "two" / "summary.csv")}
    assert list(summary) == ["none", LAPLACE, "broken"]
    assert list(summary[LAPLACE]) == ["method", f"CE_{GAUSS}", "mCE", "relative_mCE"]
    assert all(summary[LAPLACE][k] == "100" for k in list(summary[LAPLACE])[1:])
    # the noisy mesh is far worse than light smoothing; the failing command has no score
    assert float(summary["none"]["mCE"]) > 150
    assert all(v == "" for k, v in summary["broken"].items() if k != "method")
    # recomputed from results.csv by hand: E over the two good meshes, then CE
    rows = [r for r in read_results(root / "two" / "results.csv") if r["mesh"] != "bad.obj"]

    def E(method, s):
        values = [float(r["angle_deg"]) for r in rows
                  if r["method"] == method and r["family"] == GAUSS and int(r["severity"]) == s]
        assert len(values) == 2
        return sum(values) / 2
    ce = 100 * sum(E("none", s) for s in (1, 2, 3)) / sum(E(LAPLACE, s) for s in (1, 2, 3))
    assert float(summary["none"][f"CE_{GAUSS}"]) == pytest.approx(ce, rel=1e-8)
    described = {r["path"]: r for r in json.loads((root / "two" / "datapackage.json").read_text())["resources"]}
    assert "2 of 3 meshes" in described["summary.csv"]["description"]
    assert "bad.obj" in described["summary.csv"]["description"]


def test_none_errors_grow_strictly_with_severity(bench):
    root, _, _ = bench
    rows = read_results(root / "two" / "results.csv")
    for mesh in ("ball.ply", "torus.ply"):
        for family in (GAUSS,):
            angles = [float(r["angle_deg"]) for r in rows if r["mesh"] == mesh and r["family"] == family
                      and r["method"] == "none"]
            assert len(angles) == 4 and angles[0] == 0.0
            assert all(b > a for a, b in zip(angles, angles[1:])), (mesh, family, angles)
        removed = [float(r["removed_area"]) for r in rows if r["mesh"] == mesh and r["family"] == HOLES
                   and r["method"] == "none"]
        assert all(b > a for a, b in zip(removed, removed[1:])), removed


def test_the_tables_are_plain_csv_with_a_data_dictionary_beside_them(bench):
    import csv
    root, _, _ = bench
    package = json.loads((root / "two" / "datapackage.json").read_text())
    assert "minimal oriented bounding box" in package["description"]
    assert [r["path"] for r in package["resources"]] == ["results.csv", "summary.csv", "removal.csv"]
    for resource in package["resources"]:
        with open(root / "two" / resource["path"], newline="") as handle:
            header = next(csv.reader(handle))               # the header on line 1, no comments
        fields = resource["schema"]["fields"]
        assert header == [f["name"] for f in fields]
        assert all(f["type"] in ("string", "integer", "number") and f["description"] for f in fields)
    meaning = {f["name"]: f["description"] for f in package["resources"][0]["schema"]["fields"]}
    assert "Eq. 6" in meaning["angle_deg"] and "/ D^2" in meaning["chamfer"]
    with open(root / "two" / "summary.csv", newline="") as handle:    # what a spreadsheet sees
        assert [r["method"] for r in csv.DictReader(handle)] == ["none", LAPLACE, "broken"]


def test_results_csv_columns_conventions_and_removal_table(bench):
    root, _, _ = bench
    rows = read_results(root / "two" / "results.csv")
    assert {"mesh", "family", "severity", "method", "angle_deg", "hausdorff_eq5", "chamfer",
            "seconds"} <= set(rows[0])
    # 3 meshes × 2 families × (clean + 3 levels) × 3 methods
    assert len(rows) == 3 * 2 * 4 * 3
    holes = [r for r in rows if r["family"] == HOLES and r["status"] == "done" and r["severity"] != "0"]
    assert holes and all(r["angle_deg"] == "" and r["hausdorff_eq5"] != "" for r in holes)
    # every noisy input was made once per (mesh, family, level), with its seed recorded
    noisy = [r for r in rows if r["method"] == "none" and r["severity"] != "0" and r["status"] == "done"]
    seeds = {(r["mesh"], r["family"], r["severity"]): r["seed"] for r in noisy}
    assert len(seeds) == 2 * 2 * 3 and len(set(seeds.values())) == len(seeds)
    assert all(r["seed"] == seeds[(r["mesh"], r["family"], r["severity"])] for r in rows
               if r["status"] == "done" and r["severity"] != "0")
    # the mesh-unit columns are the normalised ones times D and D², with D the noisy mesh's
    done = [r for r in rows if r["status"] == "done" and float(r["hausdorff_eq5"]) > 0]
    assert done
    for r in done:
        d = float(r["hausdorff_mesh"]) / float(r["hausdorff_eq5"])
        assert float(r["chamfer_mesh"]) == pytest.approx(float(r["chamfer"]) * d * d, rel=1e-7)
    removal = read_results(root / "two" / "removal.csv")
    assert {r["family"] for r in removal} == {HOLES} and len(removal) == 4 * 3


def test_a_failing_method_or_mesh_is_a_failed_row_and_the_rest_is_done(bench):
    root, _, summary = bench
    rows = read_results(root / "two" / "results.csv")
    failed = [r for r in rows if r["status"] == "failed"]
    assert {r["method"] for r in failed if r["mesh"] != "bad.obj"} == {"broken"}
    assert all("command failed" in r["error"] for r in failed if r["mesh"] != "bad.obj")
    assert all(str(root) not in r["error"] for r in failed)  # names, not the machine's paths
    assert {r["mesh"] for r in failed if r["method"] != "broken"} == {"bad.obj"}
    assert all(r["status"] == "done" for r in rows if r["mesh"] != "bad.obj" and r["method"] != "broken")
    assert len(failed) == 2 * 2 * 4 + 2 * 4 * 3      # rows of results.csv
    # computed rows: a method on a clean mesh once, not once per family
    assert summary.failed == 2 * (2 * 3 + 1) + (2 * 3 + 1) * 3 and summary.done == 2 * (2 * 3 + 1) * 2
    clean = [r for r in rows if r["severity"] == "0" and r["mesh"] == "ball.ply" and r["method"] == "none"]
    assert len(clean) == 2 and clean[0]["angle_deg"] == clean[1]["angle_deg"] == "0"


def _without_seconds(path):
    """The lines of a results CSV without its `seconds` column (the only value that may differ)."""
    lines = path.read_text().splitlines()
    header = next(i for i, line in enumerate(lines) if not line.startswith("#"))
    column = lines[header].split(",").index("seconds")
    return [",".join(c for i, c in enumerate(line.split(",")) if i != column) if n >= header else line
            for n, line in enumerate(lines)]


def test_same_bytes_with_one_or_two_jobs_and_a_rerun_resumes(bench, tmp_path):
    root, inputs, _ = bench
    one = tmp_path / "one"
    _run(inputs, one, jobs=1)

    assert _without_seconds(one / "results.csv") == _without_seconds(root / "two" / "results.csv")
    for name in ("summary.csv", "removal.csv"):
        assert (one / name).read_bytes() == (root / "two" / name).read_bytes()
    for noisy in (root / "two" / "noisy").glob("*.ply"):
        assert (one / "noisy" / noisy.name).read_bytes() == noisy.read_bytes()
    # a rerun skips every finished row and redoes a lost one (and the failed ones), same results
    lost = next((one / "rows").glob("ball*_s2_apply-coord-laplacian*.json"))
    lost.unlink()
    again = _run(inputs, one, jobs=2)
    assert (again.done, again.skipped, again.failed) == (1, 3 * 7 * 3 - 35 - 1, 35)
    assert lost.is_file()
    assert _without_seconds(one / "results.csv") == _without_seconds(root / "two" / "results.csv")
    assert (one / "summary.csv").read_bytes() == (root / "two" / "summary.csv").read_bytes()


@pytest.mark.slow
def test_a_dask_cluster_gives_the_same_results_as_one_job(bench, tmp_path):
    distributed = pytest.importorskip("distributed")
    root, inputs, _ = bench
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        summary = run(inputs, tmp_path / "dask", families=[GAUSS, HOLES], severities=[1, 2, 3],
                      denoisers=[LAPLACE], commands=[FAILING], baseline=LAPLACE,
                      scheduler=cluster.scheduler_address, show_progress=False)
    assert (summary.done, summary.failed) == (3 * 7 * 3 - 35, 35)
    assert _without_seconds(tmp_path / "dask" / "results.csv") == _without_seconds(root / "two" / "results.csv")
    for name in ("summary.csv", "removal.csv"):
        assert (tmp_path / "dask" / name).read_bytes() == (root / "two" / name).read_bytes()
    for noisy in (root / "two" / "noisy").glob("*.ply"):
        assert (tmp_path / "dask" / "noisy" / noisy.name).read_bytes() == noisy.read_bytes()


def test_each_filter_method_is_warmed_up_once_per_worker_untimed(monkeypatch):
    import nm_filters.evaluation.benchmark as bench_module
    calls = []
    monkeypatch.setattr(bench_module, "_WARMED_UP", set())
    monkeypatch.setattr(bench_module, "_apply_method", lambda ms, method, key, defaults: calls.append(
        (method["label"], key, ms.current_mesh().face_number())))
    laplace = bench_module.parse_method(LAPLACE)
    other = bench_module.parse_method("apply_coord_laplacian_smoothing:stepsmoothnum=3")
    for method in (laplace, laplace, other, {"label": "cmd", "command": FAILING}, laplace):
        bench_module._warm_up(method, {})
    # once per filter method, on the 320-face sphere, never for an external command
    assert calls == [(laplace["label"], "warm-up", 320), (other["label"], "warm-up", 320)]


def test_the_report_has_its_tables_plots_and_every_picture(bench):
    root, _, _ = bench
    page = (root / "two" / "report.html").read_text()
    for family in (GAUSS, HOLES):
        assert (root / "two" / "plots" / f"{family}.png").stat().st_size > 5000
    sources = re.findall(r'<img src="([^"]+)"', page)
    # the plots, then clean + none + laplace per (good mesh, family, level); failed rows have no picture
    assert len(sources) == 2 + 2 * 2 * 3 * 3
    for source in sources:
        data = (root / "two" / source).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert page.count('loading="lazy"') == 2 * 2 * 3 * 3
    assert "mCE" in page and "failed" in page and "http" not in page.replace("http-equiv", "")
    # in a removal strip the clean mesh is drawn from the noisy one's viewpoint (its holes'
    # side): the torus's silhouettes coincide
    from matplotlib.image import imread

    def silhouette(source):
        image = imread(root / "two" / source)[..., :3]
        return np.abs(image - image[0, 0]).sum(axis=2) > 0.05
    strips = [re.findall(r'<img src="([^"]+)"', strip) for strip in page.split('<div class="strip">')[1:]]
    removal = [s for s in strips if len(s) == 3 and "torus" in s[0] and HOLES in s[1]]
    assert len(removal) == 3
    for clean, noisy, _ in removal:
        assert clean.endswith("-clean.png")
        a, b = silhouette(clean), silhouette(noisy)
        assert (a & b).sum() / (a | b).sum() > 0.98
    # a thumbnail coloured by error is not the plain grey of the clean mesh
    clean = imread(root / "two" / sources[2])
    noisy = imread(root / "two" / sources[3])
    assert np.abs(clean - noisy).max() > 0.2


def test_the_progress_bar_counts_rows(tmp_path, capsys):
    pytest.importorskip("tqdm")
    ball = _inputs(tmp_path / "in")[0]
    run([ball], tmp_path / "out", families=[GAUSS], severities=[1], show_progress=True)
    bar = [line for line in re.split(r"[\r\n]", capsys.readouterr().err) if line.startswith("benchmark:")]
    assert bar and all("row" in line and "mesh" not in line for line in bar), bar[-1:]


def test_vertices_no_face_uses_are_left_out_of_the_errors_with_a_warning(tmp_path):
    from nm_filters.errors import NMFilterWarning
    sphere = pymeshlab.MeshSet()
    sphere.create_sphere(subdiv=3)
    vertices, faces = sphere.current_mesh().vertex_matrix(), sphere.current_mesh().face_matrix()
    stray = np.array([[3.0, 0, 0], [0, -4.0, 1], [2, 2, 2]])       # used by no face, off the surface
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(np.vstack([vertices, stray]), faces))
    (tmp_path / "in").mkdir()
    ms.save_current_mesh(str(tmp_path / "in" / "loose.ply"))
    with pytest.warns(NMFilterWarning, match="loose.ply has 3 vertices that no face uses"):
        run([tmp_path / "in" / "loose.ply"], tmp_path / "out", families=[GAUSS], severities=[1],
            show_progress=False)
    rows = read_results(tmp_path / "out" / "results.csv")
    clean = next(r for r in rows if r["severity"] == "0")
    assert float(clean["hausdorff_eq5"]) == 0.0 and float(clean["chamfer"]) == 0.0
    noisy = next(r for r in rows if r["severity"] == "1")
    # D is that of the 642 vertices on the sphere (diameter 2), not of the stray ones' box
    assert float(noisy["hausdorff_mesh"]) / float(noisy["hausdorff_eq5"]) < 3.6


def test_refusals_before_anything_runs(tmp_path):
    ball = _inputs(tmp_path / "in")[0]
    for kwargs, parameter in [({"families": ["apply_coord_laplacian_smoothing"]}, "families"),
                              ({"families": [GAUSS], "severities": [6]}, "severities"),
                              ({"families": [GAUSS], "baseline": "nothing"}, "baseline"),
                              ({"families": [GAUSS], "denoisers": ["no_such_filter"]}, None)]:
        with pytest.raises(NMFilterError) as error:
            run([ball], tmp_path / "out", show_progress=False, **kwargs)
        assert error.value.parameter == parameter if parameter else "no_such_filter" in str(error.value)
    assert not (tmp_path / "out").exists()


def test_command_line_exit_status(bench, tmp_path, capsys):
    _, inputs, _ = bench
    good = ["benchmark", "--input", str(inputs[0]), "--output", str(tmp_path / "b"), "--families", GAUSS,
            "--severities", "1", "--denoisers", LAPLACE, "--quiet"]
    assert main(good) == 0
    assert main(good + ["--denoiser-cmd", FAILING]) == 1
    assert "2 failed" in capsys.readouterr().out  # the command on the clean and the noisy mesh
    assert main(["benchmark", "--input", str(inputs[0]), "--output", str(tmp_path / "c"),
                 "--families", "nope", "--quiet"]) == 1
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("nm-filters: error: benchmark")


def test_run_report_cards_say_remeshed_where_faces_were_replaced_not_removed(tmp_path):
    from nm_filters.pipelines.pipeline import percent
    folder = tmp_path / "in"
    folder.mkdir()
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=3)
    ms.save_current_mesh(str(folder / "ball.ply"))
    pipeline = Pipeline({
        "remesh": [Step("meshing_isotropic_explicit_remeshing", {"iterations": 2, "targetlen": percent(2)}),
                   Step(GAUSS, {"sigma": 0.2})],
        "holes": [Step("meshing_remove_vertex_cluster", {"radius": 0.2})],
        "holes_closed": [Step("meshing_remove_vertex_cluster", {"radius": 0.2}),
                         Step("meshing_close_holes", {"maxholesize": 1000})]}, seed=3)
    run_batch(pipeline, [folder], tmp_path / "run", show_progress=False)
    run_page(tmp_path / "run", inputs=[folder], show_progress=False)
    page = (tmp_path / "run" / "report.html").read_text().replace("<wbr>", "")
    cards = {re.search(r"<b>([^<]+)</b>", card).group(1): card for card in page.split('<div class="card"')[1:]}
    remeshed = cards["ball_remesh.ply"]
    faces = json.loads((tmp_path / "run" / "ball_remesh.ply.json").read_text())["faces"]
    assert faces > 2000
    assert f"remeshed: faces 1,280 → {faces:,}" in remeshed
    assert "removed faces" not in remeshed and "removed area" not in remeshed
    holes = cards["ball_holes.ply"]
    assert re.search(r"removed faces \d+ of 1,280<br>", holes) and "removed area" in holes
    assert "remeshed" not in holes
    closed = cards["ball_holes_closed.ply"]    # removed on purpose, then filled: both said
    assert re.search(r"removed faces \d+ of 1,280, \d+ new<br>", closed) and "removed area" in closed


# -- the pages in a real browser ------------------------------------------------------------

def _chromium():
    binary = find_chromium()
    if binary is None:
        pytest.skip("headless Chromium not installed (Debian: apt-get install chromium; .ci/run does it)")
    return binary


def _looks_right(visit_result):
    assert visit_result.errors == []
    assert visit_result.images > 0 and visit_result.broken == []
    from matplotlib.image import imread
    import io
    shot = imread(io.BytesIO(visit_result.screenshot), format="png")[..., :3]
    assert shot.shape[0] > 500 and shot.std() > 0.05          # not blank
    assert (np.abs(shot - shot[0, 0]).sum(axis=2) > 0.3).mean() > 0.05


# the captions whose lines break inside a word: a line that starts after a character that is
# neither a separator ("_", ":", ",", space) nor the end of a word
_BROKEN_WORDS = """
JSON.stringify([...document.querySelectorAll('figcaption b, .card .meta b, .card .meta .chain')]
  .filter(element => {
    let top = null, before = '', broken = false;
    const walker = document.createTreeWalker(element, NodeFilter.SHOW_TEXT);
    for (let node = walker.nextNode(); node; node = walker.nextNode()) {
      for (let i = 0; i < node.length; i++) {
        const range = document.createRange(); range.setStart(node, i); range.setEnd(node, i + 1);
        const box = range.getClientRects()[0];
        if (!box) { continue; }
        if (top !== null && box.top > top + 1 && !/[_:,\\s]/.test(before)) { broken = true; }
        top = box.top; before = node.data[i];
      }
    }
    return broken;
  }).map(element => element.textContent))
"""


def test_the_benchmark_report_in_headless_chromium(bench):
    root, _, _ = bench
    seen = visit(root / "two" / "report.html", binary=_chromium(), evaluate=_BROKEN_WORDS)
    _looks_right(seen)
    assert seen.value == []       # apply_coord_laplacian_smoothing wraps at its underscores
    page = (root / "two" / "report.html").read_text()
    assert "apply_<wbr>coord_<wbr>laplacian_<wbr>smoothing:<wbr>stepsmoothnum=2" in page


def test_the_run_report_in_headless_chromium(bench, tmp_path, capsys):
    binary = _chromium()
    _, inputs, _ = bench
    pipeline = Pipeline({"gauss": [Step(GAUSS, {"sigma": 0.3})],
                         "holes": [Step("meshing_remove_vertex_cluster_set", {"count": 2})]}, seed=1)
    run_batch(pipeline, inputs, tmp_path / "run", show_progress=False)
    assert main(["report", str(tmp_path / "run"), "--inputs", str(inputs[0].parent), "--quiet"]) == 0
    page = (tmp_path / "run" / "report.html").read_text()
    assert page.count('class="card"') == 6 and page.count("<img ") == 4
    assert "moved vertices 642 of 642" in page and "removed area" in page and "seed " in page
    assert "failed" in page  # bad.obj's two outputs
    seen = visit(tmp_path / "run" / "report.html", binary=binary, evaluate=_BROKEN_WORDS)
    _looks_right(seen)
    assert seen.value == []
    shutil.rmtree(tmp_path / "run" / "report_files")
    assert main(["report", str(tmp_path), "--quiet"]) == 1  # not a run folder
