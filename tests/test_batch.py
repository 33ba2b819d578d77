"""Batch runs: the paper's dataset through the runner, identical bytes on every executor,
kill-and-resume, bad inputs, reruns."""

from __future__ import annotations

import json
import multiprocessing
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pymeshlab
import pytest
from scipy import stats

from helpers import load, shared_file
from nm_filters.pipelines import batch, workers
from nm_filters import meshset
from nm_filters.pipelines.batch import MANIFEST, find_inputs, read_manifest, run_batch
from nm_filters.cli import main
from nm_filters.errors import NMFilterError, ParameterError
from nm_filters.kernels.geometry import mean_edge_length
from nm_filters.kernels.shifts import vertex_shifts
from nm_filters.pipelines.outputs import file_sha256
from nm_filters.pipelines.pipeline import Pipeline, Step, percent
from nm_filters.pipelines.workers import Limits
from test_pipeline import pristine_pymeshlab  # noqa: F401  (autouse: undo pymeshlab's remembered values)

# nm and pymeshlab steps, a pymeshlab random filter, a removal: everything seeds touch
SMALL = Pipeline({
    "gauss": [Step("apply_coord_noise_gaussian", {"sigma": 0.3})],
    "jitter_remesh": [
        Step("apply_coord_random_displacement", {"displacement": percent(0.2)}),
        Step("meshing_isotropic_explicit_remeshing", {"iterations": 1, "targetlen": percent(3)}),
        Step("apply_coord_noise_laplace", {"scale": 0.1, "direction": "random"}),
    ],
    "holes": [Step("meshing_remove_random_vertices", {"probability": 0.05}),
              Step("meshing_remove_unreferenced_vertices")],
}, seed=5, name="small")


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("inputs")
    for name, make in [("ball.ply", lambda ms: ms.create_sphere(subdiv=3)),
                       ("ring.obj", lambda ms: ms.create_torus(hsubdiv=40, vsubdiv=20)),
                       ("sub/cone.off", lambda ms: ms.create_cone(subdiv=48))]:
        ms = pymeshlab.MeshSet()
        make(ms)
        (folder / name).parent.mkdir(exist_ok=True)
        ms.save_current_mesh(str(folder / name))
    return folder


def snapshot(folder: Path) -> dict:
    """Every file below ``folder`` (hidden ones too) by relative path -> SHA-256."""
    return {p.relative_to(folder).as_posix(): file_sha256(p) for p in sorted(folder.rglob("*")) if p.is_file()}


def test_outputs_names_sidecars_and_manifest(inputs, tmp_path):
    summary = run_batch(SMALL, [inputs], tmp_path / "out", show_progress=False)
    assert (summary.done, summary.skipped, summary.failed) == (9, 0, 0)
    rows = [json.loads(line) for line in (tmp_path / "out" / MANIFEST).read_text().splitlines()]
    assert [r["output"] for r in rows] == sorted(r["output"] for r in rows)
    assert {r["output"] for r in rows} == {f"{stem}_{v}.ply" for stem in ("ball", "ring", "sub-cone")
                                          for v in SMALL.variants}
    sidecar = json.loads((tmp_path / "out" / "ring_jitter_remesh.ply.json").read_text())
    assert sidecar["input"] == {"name": "ring.obj", "sha256": file_sha256(inputs / "ring.obj")}
    assert [c["kind"] for c in sidecar["chain"]] == ["pymeshlab", "pymeshlab", "nm"]
    assert sidecar["chain"][0]["resolved"]["randomseed"] == sidecar["chain"][0]["seed"] > 0
    assert sidecar["pipeline"]["steps"][1]["params"]["targetlen"] == {"percent": 3.0}
    # the history holds the pymeshlab steps too, in order
    assert [s["filter"] for s in sidecar["steps"]] == [c["filter"] for c in sidecar["chain"]]
    assert sidecar["steps"][-1]["filter"] == "apply_coord_noise_laplace"
    truth = np.load(tmp_path / "out" / "ball_holes.ply.npz")
    assert truth["removed_vertices"].sum() == 642 - load(tmp_path / "out" / "ball_holes.ply").current_mesh().vertex_number()


@pytest.mark.slow
def test_same_bytes_with_one_or_two_processes_and_dask(inputs, tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    run_batch(SMALL, [inputs], tmp_path / "j1", jobs=1, show_progress=False)
    run_batch(SMALL, [inputs], tmp_path / "j2", jobs=2, show_progress=False)
    # a fresh worker for every task, spawned as on platforms without a fork server
    monkeypatch.setattr(workers, "_context", lambda preload: multiprocessing.get_context("spawn"))
    run_batch(SMALL, [inputs], tmp_path / "spawn", jobs=2, show_progress=False, limits=Limits(max_tasks=1))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        run_batch(SMALL, [inputs], tmp_path / "dask", scheduler=cluster.scheduler_address,
                  show_progress=False)
    reference = snapshot(tmp_path / "j1")
    assert len(reference) == 9 * 3 + 1
    assert snapshot(tmp_path / "j2") == reference
    assert snapshot(tmp_path / "spawn") == reference
    assert snapshot(tmp_path / "dask") == reference


def test_an_output_does_not_depend_on_the_other_inputs(inputs, tmp_path):
    run_batch(SMALL, [inputs / "ball.ply"], tmp_path / "alone", show_progress=False)
    run_batch(SMALL, [inputs], tmp_path / "all", show_progress=False)
    alone, together = snapshot(tmp_path / "alone"), snapshot(tmp_path / "all")
    assert all(together[name] == digest for name, digest in alone.items() if name != MANIFEST)


KILLED_RUN = """
import os, sys
import nm_filters.pipelines.batch as batch
from nm_filters.cli import main
calls = []
original = batch._append_row
def append_then_die(handle, row):
    calls.append(row)
    if len(calls) == {kill_at}:  # the output's files are written, its row is not: as if killed
        os._exit(9)
    original(handle, row)
batch._append_row = append_then_die
sys.exit(main(sys.argv[1:]))
"""


def test_a_killed_run_resumes_to_exactly_the_uninterrupted_result(inputs, tmp_path):
    pipeline = SMALL.save(tmp_path / "small.json")
    args = ["run", str(pipeline), "--input", str(inputs), "--output", str(tmp_path / "resumed"), "--quiet"]
    killed = subprocess.run([sys.executable, "-c", KILLED_RUN.replace("{kill_at}", "4"), *args],
                            capture_output=True, text=True, timeout=120)
    assert killed.returncode == 9, killed.stderr
    assert len(read_manifest(tmp_path / "resumed")) == 3
    assert (tmp_path / "resumed" / ".nm-run.lock").exists()  # a dead run's lock is taken over
    assert main(args) == 0
    assert main(["run", str(pipeline), "--input", str(inputs), "--output", str(tmp_path / "whole"), "--quiet"]) == 0
    assert snapshot(tmp_path / "resumed") == snapshot(tmp_path / "whole")


def test_a_rerun_skips_complete_outputs_and_redoes_the_rest(inputs, tmp_path):
    out = tmp_path / "out"
    first = run_batch(SMALL, [inputs], out, show_progress=False)
    before = snapshot(out)
    again = run_batch(SMALL, [inputs], out, show_progress=False)
    assert (again.done, again.skipped) == (0, 9) and snapshot(out) == before
    (out / "ball_gauss.ply").write_bytes(b"tampered")
    (out / "ring_holes.ply.npz").unlink()
    redo = run_batch(SMALL, [inputs], out, show_progress=False)
    assert (redo.done, redo.skipped, first.done) == (2, 7, 9)
    assert snapshot(out) == before
    with pytest.raises(NMFilterError, match=r"ball_gauss\.ply exists and was not made by this recipe.*--overwrite"):
        run_batch(SMALL, [inputs], out, seed=6, show_progress=False)
    assert snapshot(out) == before                       # refused before anything was written
    reseeded = run_batch(SMALL, [inputs], out, seed=6, show_progress=False, overwrite=True)
    assert reseeded.done == 9 and snapshot(out)["ball_gauss.ply"] != before["ball_gauss.ply"]


def test_a_file_the_run_did_not_make_is_never_replaced(inputs, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "ball_gauss.ply").write_bytes(b"the user's own mesh")
    with pytest.raises(NMFilterError, match="ball_gauss.ply exists"):
        run_batch(SMALL, [inputs / "ball.ply"], out, show_progress=False)
    assert (out / "ball_gauss.ply").read_bytes() == b"the user's own mesh"
    assert main(["run", str(SMALL.save(tmp_path / "p.json")), "-i", str(inputs / "ball.ply"),
                 "-o", str(out), "--quiet"]) == 1      # one line, no traceback
    # killed between the rename of the files and the row: the sidecar shows the same recipe and input
    (out / "ball_gauss.ply").unlink()
    run_batch(SMALL, [inputs / "ball.ply"], tmp_path / "whole", show_progress=False)
    for name in ("ball_gauss.ply", "ball_gauss.ply.npz", "ball_gauss.ply.json"):
        (out / name).write_bytes((tmp_path / "whole" / name).read_bytes())
    assert run_batch(SMALL, [inputs / "ball.ply"], out, show_progress=False).done == 3
    assert snapshot(out) == snapshot(tmp_path / "whole")


def test_only_this_runs_own_temporary_names_are_cleaned(inputs, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    ours = [".ball_gauss.partial-123.ply", ".ball_gauss.ply.partial-77.json", ".ball_holes.ply.partial-9.npz"]
    theirs = [".video.partial", ".ball_gauss.partial-x.ply", ".other.ply.partial-1.json", ".notes.partial-2"]
    for name in ours + theirs:
        (out / name).write_text("left over")
    (out / ".nm-partial-55-ball_gauss.ply").mkdir()
    (out / ".nm-partial-55-other.ply").mkdir()
    run_batch(SMALL, [inputs / "ball.ply"], out, show_progress=False)
    left = {p.name for p in out.iterdir()}
    assert not left & set(ours) and ".nm-partial-55-ball_gauss.ply" not in left
    assert set(theirs) | {".nm-partial-55-other.ply"} <= left


def test_an_output_name_too_long_is_a_failed_row(inputs, tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    long = "m" * 230 + ".ply"
    (folder / long).write_bytes((inputs / "ball.ply").read_bytes())
    (folder / "ok.ply").write_bytes((inputs / "ball.ply").read_bytes())
    pipeline = Pipeline({"g": [Step("apply_coord_noise_gaussian")]}, seed=1)
    for _ in range(2):   # and on every rerun
        summary = run_batch(pipeline, [folder], tmp_path / "out", show_progress=False)
        assert summary.failed == 1 and "too long" in summary.failures[0][1]
    rows = read_manifest(tmp_path / "out")
    assert rows["ok_g.ply"]["status"] == "done" and rows["m" * 230 + "_g.ply"]["status"] == "failed"


def test_bad_inputs_are_reported_and_the_rest_is_done(inputs, tmp_path, capsys):
    folder = tmp_path / "in"
    folder.mkdir()
    (folder / "good.ply").write_bytes((inputs / "ball.ply").read_bytes())
    (folder / "corrupt.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 99\n\x00\x13garbage")
    (folder / "empty.obj").write_text("")
    (folder / "cloud.xyz").write_text("0 0 0\n1 0 0\n0 1 0\n")  # no faces, no normals: refused by a step
    hashes = snapshot(folder)
    code = main(["run", "paper_table1", "--input", str(folder),
                 "--output", str(tmp_path / "out"), "--quiet"])
    printed = capsys.readouterr().out
    assert code == 1
    assert "9 done, 0 skipped, 27 failed" in printed and "failed: corrupt_exponential_rate10.ply" in printed
    rows = read_manifest(tmp_path / "out")
    assert {r["status"] for n, r in rows.items() if n.startswith("good_")} == {"done"}
    failed = {n: r for n, r in rows.items() if r["status"] == "failed"}
    assert len(failed) == 27 and all(r["error"] for r in failed.values())
    assert "normal" in failed["cloud_weibull_shape1_scale0.1.ply"]["error"]
    error = failed["empty_gamma_shape0.1_scale0.2.ply"]["error"]
    assert "empty.obj" in error and str(folder) not in error
    assert not [p for p in (tmp_path / "out").iterdir() if not p.name.startswith(("good_", MANIFEST))]
    assert snapshot(folder) == hashes  # inputs are never written


def test_outputs_inside_the_input_folder_are_never_taken_as_inputs(inputs, tmp_path):
    folder = tmp_path / "data"
    folder.mkdir()
    (folder / "ball.ply").write_bytes((inputs / "ball.ply").read_bytes())
    run_batch(SMALL, [folder], folder / "noisy", show_progress=False)
    assert [name for _, name in find_inputs([folder], folder / "noisy")] == ["ball.ply"]
    again = run_batch(SMALL, [folder], folder / "noisy", show_progress=False)
    assert (again.done, again.skipped) == (0, 3)


def test_refusals_before_anything_runs(inputs, tmp_path):
    with pytest.raises(ParameterError, match="format"):
        run_batch(SMALL, [inputs], tmp_path / "o", fmt="stl", show_progress=False)
    with pytest.raises(ParameterError, match="jobs"):
        run_batch(SMALL, [inputs], tmp_path / "o", jobs=0, show_progress=False)
    with pytest.raises(ParameterError, match="scheduler"):
        run_batch(SMALL, [inputs], tmp_path / "o", scheduler="nowhere", show_progress=False)
    twins = tmp_path / "twins"
    (twins / "a").mkdir(parents=True)
    (twins / "a" / "ball.ply").write_bytes(b"x")
    (twins / "ball.ply").write_bytes(b"x")
    with pytest.raises(ParameterError, match="would both write"):
        run_batch(SMALL, [twins / "ball.ply", twins / "a"], tmp_path / "o", show_progress=False)
    with pytest.raises(FileNotFoundError):
        run_batch(SMALL, [tmp_path / "missing.ply"], tmp_path / "o", show_progress=False)
    (tmp_path / "nothing").mkdir()
    with pytest.raises(ParameterError, match="no mesh files"):
        run_batch(SMALL, [tmp_path / "nothing"], tmp_path / "o", show_progress=False)
    bad = Pipeline.chain([Step("apply_coord_noise_gaussian", {"sigma": -1.0})])
    with pytest.raises(ParameterError, match="sigma"):
        run_batch(bad, [inputs], tmp_path / "o", show_progress=False)
    assert not (tmp_path / "o").exists()


def test_another_live_run_in_the_same_folder_is_refused(inputs, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    with batch.run_lock(out), pytest.raises(NMFilterError, match=f"another run .pid {os.getpid()}. is writing into"):
        run_batch(SMALL, [inputs], out, show_progress=False)


def test_other_formats(inputs, tmp_path):
    for fmt in ("obj", "off"):
        run_batch(SMALL, [inputs / "ball.ply"], tmp_path / fmt, fmt=fmt, show_progress=False)
        assert load(tmp_path / fmt / f"ball_gauss.{fmt}").current_mesh().vertex_number() == 642


# --- the paper's dataset through the pipeline, against the original's files ---------------

ORIGINAL = {
    "exponential_rate4": "Exponential_4.000000", "exponential_rate7": "Exponential_7.000000",
    "exponential_rate10": "Exponential_10.000000",
    "gamma_shape0.1_scale0.2": "Gamma_0.100000_0.200000", "gamma_shape0.1_scale0.3": "Gamma_0.100000_0.300000",
    "gamma_shape0.1_scale0.4": "Gamma_0.100000_0.400000",
    "weibull_shape1_scale0.1": "Weibull_1.000000_0.100000", "weibull_shape1_scale0.2": "Weibull_1.000000_0.200000",
    "weibull_shape1_scale0.3": "Weibull_1.000000_0.300000",
}


def shifts(clean: Path, noisy: Path) -> np.ndarray:
    """Per-vertex shifts of ``noisy`` along the clean unit vertex normals, in units of ℓ."""
    ms = load(clean)
    normals, _ = meshset.unit_vertex_normals(ms)
    vertices = meshset.vertex_matrix(ms)
    ell = mean_edge_length(vertices, meshset.face_matrix(ms))
    along, _ = vertex_shifts(vertices, meshset.vertex_matrix(load(noisy)), normals)
    return along / ell


@pytest.mark.slow
def test_paper_table1_reproduces_the_noisemaker3d_dataset(tmp_path):
    """The 18 files of the paper's dataset, made by the runner, against the original's.

    Our side pools the runs with seeds 0 and 1: one sample of 8 771 vertices is, by chance, a
    1-in-100 draw under the exact law now and then (seed 0 alone: block, λ = 7 gives KS p = 0.007
    against the original and p = 0.009 against Exp(7) itself), so a single seed would test luck.
    """
    models = {m: shared_file(f"meshes/{m}.obj") for m in ("block", "fertility")}
    for seed in (0, 1):
        assert main(["run", "paper_table1", "--input", *map(str, models.values()), "--seed", str(seed),
                     "--output", str(tmp_path / f"seed{seed}"), "--quiet"]) == 0
        assert len(list((tmp_path / f"seed{seed}").glob("*.ply"))) == 18
    for model, clean in models.items():
        for variant, original in ORIGINAL.items():
            ours = np.concatenate([shifts(clean, tmp_path / f"seed{s}" / f"{model}_{variant}.ply") for s in (0, 1)])
            theirs = shifts(clean, shared_file(f"noisemaker3d/{model}_noise_{original}.obj"))
            if not variant.startswith("gamma"):
                assert stats.ks_2samp(theirs, ours).pvalue > 0.01, (model, variant)
                continue
            # Gamma, shape 0.1: most shifts are below the OBJ's 6 decimals: compare the mean and
            # the upper quantiles, within 5 % or 2.5 standard errors of the relative difference
            # (the original's sample of n vertices against our 2n), whichever is larger.
            shape, scale = 0.1, float(variant.rsplit("scale", 1)[1])
            law, n = stats.gamma(shape, scale=scale), len(theirs)
            mean_se = np.sqrt(1.5 / (shape * n))
            assert abs(theirs.mean() / ours.mean() - 1) < max(0.05, 2.5 * mean_se), (model, variant)
            for q in (0.90, 0.99):
                se = np.sqrt(1.5 * q * (1 - q) / n) / law.pdf(law.ppf(q)) / law.ppf(q)
                rel = np.quantile(theirs, q) / np.quantile(ours, q) - 1
                assert abs(rel) < max(0.05, 2.5 * se), (model, variant, q, rel, se)


def test_dask_is_an_optional_extra_with_a_clear_message(inputs, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed
    with pytest.raises(NMFilterError, match=r"nm-filters\[dask\]"):
        run_batch(SMALL, [inputs], tmp_path / "o", scheduler="local-dask", show_progress=False)
    assert not (tmp_path / "o").exists()


_run_task = batch.run_task


def _abort_on_crash_inputs(task):
    """run_task, except that its process dies on inputs named crash*, as when pymeshlab's OBJ
    reader aborts on a corrupt file (no exception to catch; _exit avoids the crash dump)."""
    if task["input_name"].startswith("crash"):
        os._exit(134)
    return _run_task(task)


@pytest.mark.parametrize("jobs", [1, 2])
def test_an_input_that_kills_its_worker_fails_alone(inputs, tmp_path, monkeypatch, jobs):
    monkeypatch.setattr(batch, "run_task", _abort_on_crash_inputs)   # sent to the workers by name
    folder = tmp_path / "in"
    folder.mkdir()
    for name in ("crash.ply", "good.ply", "other.ply"):
        (folder / name).write_bytes((inputs / "ball.ply").read_bytes())
    summary = run_batch(SMALL, [folder], tmp_path / "out", jobs=jobs, show_progress=False)
    assert (summary.done, summary.failed) == (6, 3)
    rows = read_manifest(tmp_path / "out")
    assert {n: r["status"] for n, r in rows.items()} == {
        **{f"{m}_{v}.ply": "done" for m in ("good", "other") for v in SMALL.variants},
        **{f"crash_{v}.ply": "failed" for v in SMALL.variants}}
    assert all(rows[f"crash_{v}.ply"]["error"].startswith("WorkerDied") for v in SMALL.variants)
    monkeypatch.undo()
    reference = run_batch(SMALL, [folder / "good.ply", folder / "other.ply"], tmp_path / "ref",
                          show_progress=False)
    assert reference.done == 6
    ours, theirs = snapshot(tmp_path / "out"), snapshot(tmp_path / "ref")
    assert all(ours[name] == digest for name, digest in theirs.items() if name != MANIFEST)


@pytest.mark.parametrize("step, limits, error", [
    (Step("meshing_isotropic_explicit_remeshing", {"iterations": 2 ** 31 - 1}),
     Limits(task_timeout=10), "TaskTimeout"),   # far above the good task, even on a busy machine
    (Step("meshing_surface_subdivision_midpoint", {"iterations": 12, "threshold": {"absolute": 0.0}}),
     Limits(max_memory=700 << 20), "MemoryLimit"),
])
def test_a_step_that_hangs_or_eats_memory_is_a_failed_row_and_the_rest_is_done(inputs, tmp_path, step,
                                                                                 limits, error):
    pipeline = Pipeline({"ok": [Step("apply_coord_noise_gaussian")], "bad": [step]}, seed=3)
    summary = run_batch(pipeline, [inputs / "ball.ply"], tmp_path / "out", show_progress=False,
                        limits=limits, jobs=2)
    rows = read_manifest(tmp_path / "out")
    assert rows["ball_ok.ply"]["status"] == "done" and summary.failed == 1
    assert rows["ball_bad.ply"]["error"].startswith(error)
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "ball_ok.ply", "ball_ok.ply.json", "ball_ok.ply.npz", MANIFEST]   # nothing left of the killed one


def test_recycled_workers_give_the_same_bytes(inputs, tmp_path):
    run_batch(SMALL, [inputs], tmp_path / "long", show_progress=False)
    run_batch(SMALL, [inputs], tmp_path / "short", show_progress=False, limits=Limits(max_tasks=2))
    assert snapshot(tmp_path / "short") == snapshot(tmp_path / "long")


def _free_port() -> int:
    import socket
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.mark.slow
def test_a_separate_dask_cluster_losing_a_worker_gives_the_same_bytes(inputs, tmp_path):
    """`dask scheduler` and two `dask worker` processes started with Dask's own CLIs, as on
    a real cluster; one worker is killed during the run."""
    distributed = pytest.importorskip("distributed")
    import signal
    import threading
    reference = tmp_path / "j1"
    run_batch(SMALL, [inputs], reference, jobs=1, show_progress=False)
    address = f"tcp://127.0.0.1:{_free_port()}"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    dask_cli = [sys.executable, "-m", "dask"]
    processes = []
    try:
        processes.append(subprocess.Popen(
            dask_cli + ["scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1],
                        "--no-dashboard"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        for _ in range(2):   # --no-nanny: one process per worker, so a kill is a lost worker
            processes.append(subprocess.Popen(
                dask_cli + ["worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard"],
                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        with distributed.Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
        out = tmp_path / "cluster"
        killed = threading.Event()

        def kill_a_worker_mid_run():
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline and not (out / MANIFEST).exists():
                time.sleep(0.05)
            while time.monotonic() < deadline and not (out / MANIFEST).read_text():
                time.sleep(0.05)      # the first task is done, the others are not
            processes[1].send_signal(signal.SIGKILL)
            killed.set()

        killer = threading.Thread(target=kill_a_worker_mid_run, daemon=True)
        killer.start()
        summary = run_batch(SMALL, [inputs], out, scheduler=address, show_progress=False)
        killer.join()
        assert killed.is_set() and processes[1].wait(10) == -signal.SIGKILL
        assert (summary.done, summary.failed) == (9, 0)
        assert snapshot(out) == snapshot(reference)
    finally:
        for process in processes:
            process.kill()
            process.wait()


def test_a_textured_input_keeps_its_texture_and_the_rows_own_it(tmp_path):
    """bunny10k's TextureDouble_A.png is written beside its outputs, as pymeshlab's
    save_current_mesh does, and each row that refers to it owns it (and the OBJ's .mtl): the
    manifest has their hashes, so a resume checks them and redoes the rows when one is lost."""
    from nm_filters import sample_mesh
    from nm_filters.evaluation.report import run_page
    textured = Path(sample_mesh("bunny10k"))
    pipeline = Pipeline({"a": [Step("apply_coord_noise_gaussian", {"sigma": 0.1})],
                         "b": [Step("apply_coord_noise_laplace", {"scale": 0.1})]}, seed=0)
    run_batch(pipeline, [textured], tmp_path / "out", fmt="obj", show_progress=False)
    rows = read_manifest(tmp_path / "out")
    texture = tmp_path / "out" / "TextureDouble_A.png"
    assert texture.is_file()
    for name, row in rows.items():
        assert row["files"]["TextureDouble_A.png"] == file_sha256(texture)
        assert row["files"][name + ".mtl"] == file_sha256(tmp_path / "out" / (name + ".mtl"))
        sidecar = json.loads((tmp_path / "out" / (name + ".json")).read_text())
        assert sidecar["companions"] == ["TextureDouble_A.png", name + ".mtl"]
    listed = {n for row in rows.values() for n in row["files"]} | {MANIFEST}
    assert listed == {p.name for p in (tmp_path / "out").iterdir()}     # no file nobody owns
    again = run_batch(pipeline, [textured], tmp_path / "out", fmt="obj", show_progress=False)
    assert (again.done, again.skipped) == (0, 2)
    texture.unlink()
    again = run_batch(pipeline, [textured], tmp_path / "out", fmt="obj", show_progress=False)
    assert (again.done, again.skipped) == (2, 0) and texture.is_file()
    run_page(tmp_path / "out", show_progress=False)   # the texture and .mtl are no outputs of their own
    assert (tmp_path / "out" / "report.html").read_text().count('class="card"') == 2
