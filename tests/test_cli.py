"""The command line: list, describe, apply (with sidecar and ground truth), and python -m nm_filters."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import nm_filters
from nm_filters.cli import main
from nm_filters.pipelines.outputs import file_sha256

from helpers import SAMPLE_MESHES, load


def test_list_prints_every_filter(capsys):
    assert main(["list"]) == 0
    printed = capsys.readouterr().out
    for name in nm_filters.list_filters():
        assert name in printed


def test_describe_shows_parameters_and_levels(capsys):
    assert main(["describe", "apply_coord_noise_gamma"]) == 0
    printed = capsys.readouterr().out
    assert "shape" in printed and "scale" in printed and "severity levels" in printed
    assert main(["describe", "apply_coord_noise_gamma", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["name"] == "apply_coord_noise_gamma"


def test_describe_aligns_its_columns_for_long_names_and_values(capsys):
    assert main(["describe", "generate_virtual_scan"]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if " allowed: " in line]
    assert len(lines) > 20 and any("misregistration_angle " in line for line in lines)
    assert len({line.index(" default ") for line in lines}) == 1
    assert len({line.index(" allowed: ") for line in lines}) == 1
    aspect = next(line for line in lines if line.split()[0] == "aspect")
    assert "default 1.33333 " in aspect and "1.3333333333333333" not in aspect


def test_describe_unknown_filter_is_a_clear_error(capsys):
    assert main(["describe", "apply_coord_noise_gausian"]) == 1
    assert "did you mean 'apply_coord_noise_gaussian'" in capsys.readouterr().err


def test_apply_writes_mesh_sidecar_and_ground_truth(tmp_path):
    source = tmp_path / "bunny.obj"
    source.write_bytes((SAMPLE_MESHES / "bunny.obj").read_bytes())
    before = file_sha256(source)
    output = tmp_path / "out" / "noisy.ply"
    assert main(["apply", "apply_coord_noise_laplace", str(source), str(output),
                 "--param", "scale=0.25", "--param", "direction=random", "--seed", "4"]) == 0
    assert file_sha256(source) == before                       # the input is never changed
    sidecar = json.loads(output.with_name("noisy.ply.json").read_text())
    step = sidecar["steps"][0]
    assert step["filter"] == "apply_coord_noise_laplace" and step["seed"] == 4
    assert step["parameters"]["scale"] == 0.25 and step["parameters"]["direction"] == "random"
    assert sidecar["input"]["sha256"] == before
    assert {"nm_filters", "pymeshlab", "numpy"} <= set(sidecar["versions"])
    truth = np.load(output.with_name("noisy.ply.npz"))
    # the written mesh is the clean one plus the recorded displacement
    written_ms, clean_ms = load(output), load(source)   # keep the MeshSets alive while reading
    written = written_ms.current_mesh().vertex_matrix()
    clean = clean_ms.current_mesh().vertex_matrix()
    assert np.allclose(written, clean + truth["displacement"], atol=1e-6)
    assert np.array_equal(truth["vertex_index"], np.arange(len(clean)))
    # the same call again gives the same bytes
    again = tmp_path / "again.ply"
    main(["apply", "apply_coord_noise_laplace", str(source), str(again),
          "--param", "scale=0.25", "--param", "direction=random", "--seed", "4"])
    assert file_sha256(again) == file_sha256(output)
    assert file_sha256(again.with_name("again.ply.npz")) == file_sha256(output.with_name("noisy.ply.npz"))


def test_apply_refuses_to_overwrite_without_flag(tmp_path, capsys):
    output = tmp_path / "noisy.obj"
    args = ["apply", "apply_coord_noise_gaussian", str(SAMPLE_MESHES / "bunny.obj"), str(output), "--seed", "1"]
    assert main(args) == 0
    first = file_sha256(output)
    assert main(args[:-1] + ["2"]) == 1
    assert "exists" in capsys.readouterr().err
    assert file_sha256(output) == first
    assert main(args[:-1] + ["2", "--overwrite"]) == 0
    assert file_sha256(output) != first


def test_apply_bad_parameter_and_missing_input(tmp_path, capsys):
    bunny = str(SAMPLE_MESHES / "bunny.obj")
    assert main(["apply", "apply_coord_noise_gaussian", bunny, str(tmp_path / "a.ply"),
                 "--param", "sigma=-1"]) == 1
    assert "parameter 'sigma'" in capsys.readouterr().err
    assert not (tmp_path / "a.ply").exists()
    assert main(["apply", "apply_coord_noise_gaussian", str(tmp_path / "missing.obj"), str(tmp_path / "b.ply")]) == 1
    assert "not found" in capsys.readouterr().err


def test_apply_runs_a_pymeshlab_filter_too(tmp_path):
    output = tmp_path / "smooth.ply"
    assert main(["apply", "apply_coord_laplacian_smoothing", str(SAMPLE_MESHES / "bunny.obj"), str(output),
                 "--param", "stepsmoothnum=2"]) == 0
    sidecar = json.loads(output.with_name("smooth.ply.json").read_text())
    assert sidecar["pymeshlab_filter"]["filter"] == "apply_coord_laplacian_smoothing"
    assert sidecar["ground_truth"] is None and not output.with_name("smooth.ply.npz").exists()


def test_apply_pymeshlab_filter_over_an_nm_output_removes_its_ground_truth(tmp_path):
    output = tmp_path / "out.ply"
    bunny = str(SAMPLE_MESHES / "bunny.obj")
    assert main(["apply", "apply_coord_noise_gaussian", bunny, str(output), "--seed", "0"]) == 0
    assert json.loads(output.with_name("out.ply.json").read_text())["ground_truth"] == "out.ply.npz"
    assert output.with_name("out.ply.npz").stat().st_size > 1000
    assert main(["apply", "meshing_remove_null_faces", bunny, str(output), "--overwrite"]) == 0
    assert not output.with_name("out.ply.npz").exists()    # no stale truth of another run


@pytest.mark.parametrize("args,message", [
    (["--param", "sigma=0.3", "--param", "sigma=0.4"], "sigma is given twice (0.3 and 0.4)"),
    (["--param", "seed=1", "--seed", "2"], "the seed is given twice (--seed 2 and --param seed=1)"),
])
def test_apply_refuses_a_parameter_given_twice(tmp_path, capsys, args, message):
    output = tmp_path / "out.ply"
    assert main(["apply", "apply_coord_noise_gaussian", str(SAMPLE_MESHES / "bunny.obj"), str(output)] + args) == 1
    assert message in capsys.readouterr().err and not output.exists()


def test_help_describes_list_describe_and_name(capsys):
    for command in ("list", "describe"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = capsys.readouterr().out
        assert text.split("\n\n")[1].strip(), f"{command} --help has no description"
    assert "an nm filter name" in text


def test_list_summaries_are_whole_sentences(capsys):
    """A summary is the docstring's first paragraph, never its first line cut mid-sentence."""
    assert main(["list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    nvt = next(line for line in lines if line.startswith("compute_scalar_nvt_class_per_face"))
    assert nvt.endswith("by its normal voting tensor, into the face quality.")
    assert all(line.rstrip().endswith((".", ")")) for line in lines)


def test_seed_range_is_printed_as_a_whole_number(capsys):
    assert main(["describe", "apply_coord_noise_gaussian"]) == 0
    assert "<= 9223372036854775807 or None" in capsys.readouterr().out


def test_python_dash_m_runs_the_cli():
    result = subprocess.run([sys.executable, "-m", "nm_filters", "list"], capture_output=True, text=True, check=True)
    assert "apply_coord_noise_gaussian" in result.stdout


@pytest.mark.parametrize("text,expected", [("sigma=0.3", ("sigma", 0.3)), ("classes=edge,corner", ("classes", "edge,corner")),
                                           ("center=null", ("center", None)), ("selected_only=true", ("selected_only", True))])
def test_parse_param(text, expected):
    from nm_filters.registry import parse_param
    assert parse_param(text) == expected


def test_apply_compress_writes_the_same_ground_truth_smaller(tmp_path):
    bunny = str(SAMPLE_MESHES / "bunny.obj")
    plain, packed = tmp_path / "plain.ply", tmp_path / "packed.ply"
    for output, extra in ((plain, []), (packed, ["--compress"])):
        assert main(["apply", "meshing_remove_random_vertices", bunny, str(output), "--seed", "4"] + extra) == 0
    first = packed.with_name("packed.ply.npz").read_bytes()
    with np.load(plain.with_name("plain.ply.npz")) as a, np.load(packed.with_name("packed.ply.npz")) as b:
        assert sorted(a.files) == sorted(b.files)
        for name in a.files:
            np.testing.assert_array_equal(a[name], b[name])
    assert len(first) < 0.7 * plain.with_name("plain.ply.npz").stat().st_size
    assert main(["apply", "meshing_remove_random_vertices", bunny, str(packed), "--seed", "4", "--compress",
                 "--overwrite"]) == 0
    assert packed.with_name("packed.ply.npz").read_bytes() == first        # same bytes again


def test_outputs_are_fsynced_together_before_any_rename_and_the_folder_after(tmp_path, monkeypatch):
    from nm_filters.pipelines import outputs
    events = []
    real_fsync, real_replace = outputs.os.fsync, outputs.os.replace

    def fsync(fd):
        events.append(("fsync", os.readlink(f"/proc/self/fd/{fd}")))
        real_fsync(fd)

    def replace(tmp, final):
        events.append(("rename", str(final)))
        real_replace(tmp, final)

    if not os.path.isdir("/proc/self/fd"):
        pytest.skip("needs /proc/self/fd to name the fsynced files")
    monkeypatch.setattr(outputs.os, "fsync", fsync)
    monkeypatch.setattr(outputs.os, "replace", replace)
    ms = load(SAMPLE_MESHES / "bunny10k_textured.obj")
    nm_filters.apply_coord_noise_gaussian(ms, seed=1)
    outputs.save_result(ms, tmp_path / "out.obj")
    kinds = [kind for kind, _ in events]
    renamed = [path for kind, path in events if kind == "rename"]
    assert [Path(p).name for p in renamed][-3:] == ["out.obj", "out.obj.npz", "out.obj.json"]
    synced_files = [path for kind, path in events[:kinds.index("rename")] if kind == "fsync"]
    assert len(synced_files) == len(renamed)          # every file, before the first rename
    assert events[-1] == ("fsync", str(tmp_path))      # then the folder, once
    assert kinds.count("fsync") == len(renamed) + 1


def test_a_sidecar_that_cannot_be_written_leaves_no_output_at_all(tmp_path):
    from nm_filters.pipelines import outputs
    ms = load(SAMPLE_MESHES / "bunny10k_textured.obj")
    nm_filters.apply_coord_noise_gaussian(ms, seed=1)
    with pytest.raises(nm_filters.NMFilterError, match="NaN or infinity"):
        outputs.save_result(ms, tmp_path / "out.obj", extra={"bad": float("nan")})
    assert list(tmp_path.iterdir()) == []


def test_nm_filters_save_writes_mesh_sidecar_and_ground_truth_and_replaces_like_pymeshlab(tmp_path):
    import pymeshlab
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=2)
    plain = tmp_path / "plain.ply"
    nm_filters.save(ms, plain)                       # nothing applied: no ground truth to write
    assert plain.is_file() and not (tmp_path / "plain.ply.npz").exists()
    nm_filters.meshing_remove_random_vertices(ms, probability=0.1, seed=0)
    out = tmp_path / "noisy.ply"
    for _ in range(2):                               # an existing file is replaced, as save_current_mesh does
        sidecar = nm_filters.save(ms, out)
    assert json.loads((tmp_path / "noisy.ply.json").read_text())["steps"][0]["seed"] == 0
    assert sidecar["ground_truth"] == "noisy.ply.npz"
    with np.load(tmp_path / "noisy.ply.npz") as truth:
        assert (~truth["removed_vertices"]).sum() == ms.current_mesh().vertex_number()
    with pytest.raises(FileExistsError):
        nm_filters.save(ms, out, overwrite=False)
