"""The batch engine and the one-mesh commands at their edges (issue 19, item 4): links out of
the output folder, names two outputs share, the run lock, a dead coordinator, SIGTERM, a full
disk, crashes in pymeshlab, files ``apply`` did not make, and what is reported."""

from __future__ import annotations

import argparse
from pathlib import Path

import pymeshlab
import pytest

from nm_filters.pipelines.batch import MANIFEST, run_batch
from nm_filters.pipelines.batch_options import add_limit_arguments, limits_from_args
from nm_filters.errors import NMFilterError, ParameterError
from nm_filters.pipelines.pipeline import Pipeline, Step
from nm_filters.pipelines.workers import Limits, lost_error

NOISE = Pipeline({"g": [Step("apply_coord_noise_gaussian", {"sigma": 0.3})]}, seed=5, name="noise")


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("inputs")
    for name, subdiv in [("ball.ply", 2), ("orb.ply", 1)]:
        ms = pymeshlab.MeshSet()
        ms.create_sphere(subdiv=subdiv)
        ms.save_current_mesh(str(folder / name))
    return folder


# --- what is reported ---------------------------------------------------------------------

def test_a_memory_limit_is_reported_in_the_unit_it_was_given():
    assert "(--max-memory 1.5 GB)" in lost_error("memory", Limits(max_memory=1536 << 20))
    assert "(--max-memory 700 MB)" in lost_error("memory", Limits(max_memory=700 << 20))


def test_a_memory_limit_below_what_a_worker_needs_is_refused_saying_so(capsys):
    parser = argparse.ArgumentParser()
    add_limit_arguments(parser)
    with pytest.raises(SystemExit):
        parser.parse_args(["--max-memory", "1K"])
    assert "'1K' is 1 KB, below what a worker process holds" in capsys.readouterr().err
    assert limits_from_args(parser.parse_args(["--max-memory", "500M"])).max_memory == 500 << 20


def test_an_output_folder_that_is_the_input_folder_is_named_as_the_fault(inputs, tmp_path):
    with pytest.raises(ParameterError, match=r"the input folder .* is the output folder .*choose another --output"):
        run_batch(NOISE, [inputs], inputs, show_progress=False)
    with pytest.raises(ParameterError, match="is inside the output folder"):
        run_batch(NOISE, [inputs], inputs.parent, show_progress=False)
    assert sorted(p.name for p in inputs.iterdir()) == ["ball.ply", "orb.ply"]


# --- the run lock -------------------------------------------------------------------------

def _contend(folder: str, barrier, results) -> None:
    """One of several runs starting at once: take the lock, and while holding it, make sure
    nobody else holds it (an exclusive marker file), then let go."""
    import os
    import time
    from nm_filters.pipelines.batch import run_lock
    from nm_filters.errors import NMFilterError
    barrier.wait()
    try:
        with run_lock(folder):
            try:
                marker = os.open(os.path.join(folder, "holder"), os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                results.put("two holders")
                return
            time.sleep(0.02)    # others try now; the check does not depend on how long
            os.close(marker)
            os.unlink(os.path.join(folder, "holder"))
            results.put("held")
    except NMFilterError as error:
        results.put("refused" if str(error).startswith("run: another run") and str(error).endswith(f"is writing into {folder}")
                    else str(error))


def test_runs_starting_at_once_over_a_dead_runs_lock_never_hold_it_together(tmp_path):
    import multiprocessing
    context = multiprocessing.get_context("fork")
    seen = []
    for trial in range(15):
        folder = tmp_path / f"t{trial}"
        folder.mkdir()
        (folder / ".nm-run.lock").write_text("999999999")   # left by a process that is gone
        barrier, results = context.Barrier(4), context.Queue()
        runs = [context.Process(target=_contend, args=(str(folder), barrier, results)) for _ in range(4)]
        for run in runs:
            run.start()
        outcome = sorted(results.get(timeout=60) for _ in runs)
        for run in runs:
            run.join()
        seen.append(outcome)
        assert set(outcome) <= {"held", "refused"} and "held" in outcome, outcome
        assert sorted(p.name for p in folder.iterdir()) == []   # the holder took its lock file away
    assert any("refused" in outcome for outcome in seen)   # they did start together


def test_the_lock_file_is_never_followed_out_of_the_folder(tmp_path):
    from nm_filters.pipelines.batch import run_lock
    outside = tmp_path / "outside.txt"
    outside.write_text("mine\n")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / ".nm-run.lock").symlink_to(outside)
    with pytest.raises(NMFilterError, match="lock file .* symbolic link"):
        with run_lock(tmp_path / "out"):
            pass
    assert outside.read_text() == "mine\n"


# --- links out of the output folder -------------------------------------------------------

def test_a_manifest_that_links_out_of_the_folder_is_refused_and_never_written(inputs, tmp_path):
    outside = tmp_path / "notes.txt"
    outside.write_text("one line of mine\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / MANIFEST).symlink_to(outside)
    with pytest.raises(NMFilterError, match=r"manifest.jsonl is a symbolic link .*never writes through one"):
        run_batch(NOISE, [inputs], out, show_progress=False)
    assert outside.read_text() == "one line of mine\n"
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST]


def test_links_at_the_temporary_names_are_removed_not_written_through(tmp_path):
    """Links planted at every temporary name save_result uses (this process's PID is in them)
    and at the manifest's: what they point to is untouched, the outputs are as without them."""
    import os

    import nm_filters
    from nm_filters.pipelines.batch import _write_manifest
    from nm_filters.pipelines.outputs import save_result
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "file").write_text("mine\n")
    out = tmp_path / "out"
    out.mkdir()
    pid = os.getpid()
    for name in (f".ball.ply.partial-{pid}.npz", f".ball.ply.partial-{pid}.json", f".{MANIFEST}.partial"):
        (out / name).symlink_to(outside / "file")
    (out / f".nm-partial-{pid}-ball.ply").symlink_to(outside, target_is_directory=True)
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=1)
    nm_filters.apply_coord_noise_gaussian(ms, seed=1)
    save_result(ms, out / "ball.ply")
    _write_manifest(out, [{"output": "ball.ply"}])
    assert sorted(p.name for p in outside.iterdir()) == ["file"] and (outside / "file").read_text() == "mine\n"
    assert sorted(p.name for p in out.iterdir()) == ["ball.ply", "ball.ply.json", "ball.ply.npz", MANIFEST]
    assert not any(p.is_symlink() for p in out.iterdir())


# --- names two outputs would share --------------------------------------------------------

RANGE = Step("generate_virtual_scan", {"model": "kinect_v2", "output": "range_meshes",
                                       "viewpoints": ["front", "back"], "resolution": 48})


@pytest.mark.parametrize("jobs, scheduler", [(1, None), (2, None), (1, "local-dask")])
def test_a_variant_named_like_another_variants_range_meshes_is_refused_before_anything_runs(
        inputs, tmp_path, jobs, scheduler):
    pytest.importorskip("distributed") if scheduler else None
    pipeline = Pipeline({"rangem": [RANGE], "rangem-virtual_scan_view0": [Step("apply_coord_noise_gaussian")]},
                        seed=2)
    with pytest.raises(ParameterError, match=r"ball_rangem-virtual_scan_view0.ply would be written twice, as "
                       r"the output ball_rangem-virtual_scan_view0.ply and as a mesh the steps of "
                       r"ball_rangem.ply add: rename a variant"):
        run_batch(pipeline, [inputs / "ball.ply"], tmp_path / "out", jobs=jobs, scheduler=scheduler,
                  show_progress=False)
    assert not (tmp_path / "out").exists()


def test_range_meshes_of_different_outputs_run_as_planned(inputs, tmp_path):
    """The names the planner reserves are the names the run writes."""
    pipeline = Pipeline({"rangem": [RANGE], "rangem-2": [RANGE]}, seed=2)
    summary = run_batch(pipeline, [inputs / "ball.ply"], tmp_path / "out", jobs=2, show_progress=False)
    assert (summary.done, summary.failed) == (2, 0)
    meshes = sorted(p.name for p in (tmp_path / "out").glob("*.ply"))
    assert meshes == ["ball_rangem-2-virtual_scan_view0.ply", "ball_rangem-2.ply",
                      "ball_rangem-virtual_scan_view0.ply", "ball_rangem.ply"]


# --- the run's process ending: kill -9, SIGTERM -------------------------------------------

def _children(pid: int) -> set[int]:
    """The live descendants of ``pid`` (from /proc)."""
    import os
    parents = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as handle:
                    fields = handle.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z":
                parents[int(entry)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {child for child, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def _workers(pid: int) -> set[int]:
    """The worker processes of the run ``pid``: its descendants running a task (the fork
    server's children)."""
    import os
    found = set()
    for child in _children(pid):
        try:
            with open(f"/proc/{child}/stat") as handle:
                parent = int(handle.read().rsplit(")", 1)[1].split()[1])
        except OSError:
            continue
        if parent != pid and os.path.exists(f"/proc/{parent}"):
            found.add(child)
    return found


def _start_run(pipeline: Pipeline, inputs: Path, out: Path, tmp_path: Path):
    import json
    import os
    import subprocess
    import sys
    import time
    path = tmp_path / "pipeline.json"
    path.write_text(json.dumps(pipeline.to_dict()))
    run = subprocess.Popen([sys.executable, "-m", "nm_filters", "run", str(path), "--input", str(inputs),
                            "--output", str(out), "--jobs", "2", "--quiet"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])})
    deadline = time.monotonic() + 300
    while len(_workers(run.pid)) < 2:   # both workers inside a task
        assert run.poll() is None and time.monotonic() < deadline, run.communicate()
        time.sleep(0.1)
    return run


@pytest.mark.slow
def test_workers_end_with_a_run_killed_by_sigkill_and_leave_no_files(inputs, tmp_path):
    import os
    import signal
    import time
    endless = Pipeline({"x": [Step("meshing_isotropic_explicit_remeshing", {"iterations": 2 ** 31 - 1})]},
                       seed=1, name="endless")
    out = tmp_path / "out"
    run = _start_run(endless, inputs, out, tmp_path)
    workers = _workers(run.pid)
    os.kill(run.pid, signal.SIGKILL)
    run.communicate(timeout=60)   # its stderr closes when every process holding it has ended
    deadline = time.monotonic() + 10
    while any(os.path.exists(f"/proc/{w}") for w in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [w for w in workers if os.path.exists(f"/proc/{w}")]
    assert sorted(p.name for p in out.iterdir()) == [".nm-run.lock", MANIFEST]
    assert (out / MANIFEST).read_text() == ""
    summary = run_batch(NOISE, [inputs], out, show_progress=False)   # the resumed run takes the lock over
    assert (summary.done, summary.failed) == (2, 0)


@pytest.mark.slow
def test_sigterm_to_a_run_ends_it_without_a_traceback_from_its_workers(inputs, tmp_path):
    import signal
    # a few seconds a task: a worker that outlived the run would finish it and fail to report it
    slow = Pipeline({"x": [Step("meshing_isotropic_explicit_remeshing", {"iterations": 8})]},
                    seed=1, name="slow")
    run = _start_run(slow, inputs, tmp_path / "out", tmp_path)
    run.send_signal(signal.SIGTERM)
    _, err = run.communicate(timeout=60)
    assert run.returncode == -signal.SIGTERM
    assert "Traceback" not in err and "Error" not in err, err


# --- apply, corrupt, render, probe: crashes and files they did not make -------------------

COINCIDENT = "v 0 0 0\nv 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\nf 2 3 4\n"


def test_a_pymeshlab_crash_in_apply_is_one_line_and_exit_1(tmp_path):
    """generate_sampling_poisson_disk on coincident vertices kills pymeshlab's process (SIGSEGV)."""
    import os
    import subprocess
    import sys
    source = tmp_path / "same.obj"
    source.write_text(COINCIDENT)
    out = tmp_path / "out"
    out.mkdir()
    done = subprocess.run([sys.executable, "-m", "nm_filters", "apply", "generate_sampling_poisson_disk",
                           str(source), str(out / "o.ply")], capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])})
    assert done.returncode == 1, done
    assert done.stderr.splitlines() == [
        "nm-filters: error: generate_sampling_poisson_disk: pymeshlab crashed (SIGSEGV) on this input (a "
        "degenerate mesh, such as coincident vertices or collinear faces, does that to some of its filters)"]
    assert sorted(p.name for p in out.iterdir()) == []


def _crash(*args, **kwargs):
    import os
    import signal
    os.kill(os.getpid(), signal.SIGSEGV)


@pytest.mark.parametrize("command, target", [
    (["corrupt", "apply_coord_noise_gaussian", "2", "{ball}", "{out}/o.ply"], "nm_filters.commands.corrupt:corrupt"),
    (["render", "{ball}", "--output", "{out}/o.png"], "nm_filters.evaluation.render:render_meshes"),
    (["probe", "{ball}", "--output", "{out}", "--quiet"], "nm_filters.commands.probe:probe"),
])
def test_a_crash_in_corrupt_render_or_probe_is_one_line_and_exit_1(inputs, tmp_path, capsys, monkeypatch,
                                                                    command, target):
    import importlib

    from nm_filters.cli import main
    module, name = target.split(":")
    monkeypatch.setattr(importlib.import_module(module), name, _crash)
    out = tmp_path / "out"
    out.mkdir()
    assert main([a.format(ball=inputs / "ball.ply", out=out) for a in command]) == 1
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "pymeshlab crashed (SIGSEGV) on this input" in err[0], err
    assert sorted(p.name for p in out.iterdir()) == []


@pytest.mark.parametrize("companion", [".json", ".npz"])
@pytest.mark.parametrize("command", [["apply", "apply_coord_noise_gaussian"], ["corrupt", "apply_coord_noise_gaussian", "2"]])
def test_apply_and_corrupt_never_replace_a_sidecar_or_ground_truth_they_did_not_make(inputs, tmp_path, capsys,
                                                                                     command, companion):
    from nm_filters.cli import main
    out = tmp_path / "out.ply"
    notes = tmp_path / f"out.ply{companion}"
    notes.write_text("my notes\n")
    assert main([*command, str(inputs / "ball.ply"), str(out), "--seed", "1"]) == 1
    assert f"{notes} exists (use --overwrite to replace it)" in capsys.readouterr().err
    assert notes.read_text() == "my notes\n" and not out.exists()
    assert main([*command, str(inputs / "ball.ply"), str(out), "--seed", "1", "--overwrite"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.ply", "out.ply.json", "out.ply.npz"]


def test_apply_refuses_a_further_outputs_sidecar_it_did_not_make(inputs, tmp_path, capsys):
    from nm_filters.cli import main
    (tmp_path / "scan-virtual_scan_view0.ply.json").write_text("my notes\n")
    args = ["apply", "generate_virtual_scan", str(inputs / "ball.ply"), str(tmp_path / "scan.ply"), "--seed", "1",
            "--param", "output=range_meshes", "--param", 'viewpoints=["front", "back"]', "--param", "resolution=48"]
    assert main(args) == 1
    assert "scan-virtual_scan_view0.ply.json exists (use --overwrite" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scan-virtual_scan_view0.ply.json"]


# --- a full disk --------------------------------------------------------------------------

@pytest.fixture
def small_disk(tmp_path):
    """A 3 MB file system (tmpfs), or skip where mounting is not permitted."""
    import subprocess
    folder = tmp_path / "disk"
    folder.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", str(folder)],
                      capture_output=True).returncode:
        pytest.skip("mounting a tmpfs is not permitted here")
    yield folder
    subprocess.run(["umount", "-l", str(folder)], check=False)


@pytest.mark.slow
def test_a_disk_that_fills_up_gives_failed_rows_naming_the_path_and_nothing_temporary(tmp_path, small_disk):
    import subprocess

    from test_batch import snapshot
    big = tmp_path / "big"
    big.mkdir()
    for i, subdiv in enumerate([4, 4, 4, 5]):
        ms = pymeshlab.MeshSet()
        ms.create_sphere(subdiv=subdiv)
        ms.save_current_mesh(str(big / f"s{i}.ply"))
    two = Pipeline({"a": [Step("apply_coord_noise_gaussian")], "b": [Step("apply_coord_noise_laplace")]}, seed=3)
    out = small_disk / "out"
    summary = run_batch(two, [big], out, jobs=2, show_progress=False)
    assert summary.failed and summary.done + summary.failed == 8
    for name, error in summary.failures:
        assert "No space left on device" in error or "0 bytes free" in error, error
        assert str(out / name) in error, error
    assert "failed: " in str(summary)
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == []   # nothing temporary
    subprocess.run(["mount", "-o", "remount,size=50m", str(small_disk)], check=True)
    resumed = run_batch(two, [big], out, jobs=2, show_progress=False)
    assert (resumed.skipped, resumed.done, resumed.failed) == (summary.done, summary.failed, 0)
    run_batch(two, [big], tmp_path / "reference", show_progress=False)
    assert snapshot(out) == snapshot(tmp_path / "reference")


def test_a_manifest_that_cannot_be_written_is_in_the_summary_and_leaves_nothing_temporary(inputs, tmp_path,
                                                                                          monkeypatch):
    import errno

    from nm_filters.pipelines import batch
    real = batch.open_new

    def full(path, *args, **kwargs):
        handle = real(path, *args, **kwargs)
        handle.write = lambda text: (_ for _ in ()).throw(OSError(errno.ENOSPC, "No space left on device"))
        return handle

    def append(handle, row):
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(batch, "_append_row", append)
    monkeypatch.setattr(batch, "open_new", full)
    out = tmp_path / "out"
    summary = run_batch(NOISE, [inputs], out, show_progress=False)
    assert (summary.done, summary.failed) == (2, 0)
    assert summary.manifest_error == (f"{out / MANIFEST}: No space left on device: rows not recorded; "
                                      "a rerun redoes the outputs they stand for")
    assert str(summary).endswith("manifest not written: " + summary.manifest_error)
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == []
    monkeypatch.undo()
    assert run_batch(NOISE, [inputs], out, show_progress=False).done == 2   # redone, as said
