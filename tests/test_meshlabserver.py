"""nm-meshlabserver: meshlabserver's command line on pymeshlab (nm_filters.pipelines.meshlabserver), and the
batch loop of docs/meshlabserver.md run verbatim by bash."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from nm_filters.cli import main as nm_filters_main
from nm_filters.pipelines.meshlabserver import FLAGS, MASK_ATTRIBUTES, main, parse_command_line

from helpers import SAMPLE_MESHES, load

ROOT = Path(__file__).resolve().parents[1]
BUNNY, COW = SAMPLE_MESHES / "bunny.obj", SAMPLE_MESHES / "cow.obj"
DOC = (ROOT / "docs" / "meshlabserver.md").read_text(encoding="utf-8")


def doc_file(name: str) -> str:
    """The xml block of the page saved as ``name``."""
    match = re.search(rf"```xml\n<!-- save as {re.escape(name)} -->\n(.*?)```", DOC, re.S)
    return match.group(1)


def stats(path) -> tuple[int, int, float, np.ndarray]:
    """(vertices, faces, bounding-box diagonal, coordinates) of a mesh file (its MeshSet kept
    alive while read: a mesh dies with its MeshSet)."""
    ms = load(path)
    mesh = ms.current_mesh()
    return mesh.vertex_number(), mesh.face_number(), mesh.bounding_box().diagonal(), np.array(mesh.vertex_matrix())


def ply_header(path) -> str:
    data = Path(path).read_bytes()
    return data[:data.index(b"end_header")].decode("ascii")


def test_console_script_is_declared():
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["scripts"]
    assert scripts["nm-meshlabserver"] == "nm_filters.pipelines.meshlabserver:main"


@pytest.mark.parametrize("argv, flag", [
    (["-i", "a.obj", "-p", "project.mlp"], "-p"), (["-i", "a.obj", "-w", "out.mlp", "-x"], "-w"),
    (["-d", "dump.txt"], "-d"), (["-i", "a.obj", "--input", "b.obj"], "--input"),
])
def test_unknown_flag_refused_in_one_line_listing_the_accepted_ones(argv, flag, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"unknown flag {flag!r}" in err
    assert "it accepts " + ", ".join(FLAGS) in err and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv, message", [
    (["-o", "out.ply"], "no input mesh"), (["-i"], "-i needs a value"),
    (["-i", "a.obj", "-m", "vn"], "-m must follow the -o"),
    (["-i", "a.obj", "-o", "b.ply", "-m", "vx"], "-m: unknown attribute 'vx'; the attributes are vc vf"),
    (["-i", "a.obj", "-s", "a.mlx", "b.mlx"], "-s takes one script"),
])
def test_bad_command_line_is_one_line(argv, message, capsys):
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_masks_follow_their_output_and_both_spellings_are_read():
    parsed = parse_command_line(["-i", "a.obj", "b.obj", "-o", "x.ply", "y.ply", "-om", "vc", "fq",
                                 "-o", "z.obj", "-m", "vn", "wt", "-s", "s1.mlx", "-s", "s2.json", "-l", "log"])
    assert parsed == {"inputs": ["a.obj", "b.obj"], "scripts": ["s1.mlx", "s2.json"], "log": "log",
                      "outputs": [("x.ply", ("vc", "fq")), ("y.ply", ("vc", "fq")), ("z.obj", ("vn", "wt"))]}


def test_without_a_mask_only_coordinates_and_faces_are_saved_and_with_one_what_it_names(tmp_path):
    ms = load(BUNNY)
    ms.compute_color_by_function_per_vertex()
    ms.compute_scalar_by_function_per_face(q="fi")
    ms.save_current_mesh(str(tmp_path / "in.ply"))
    plain, masked = tmp_path / "plain.ply", tmp_path / "masked.ply"
    assert main(["-i", str(tmp_path / "in.ply"), "-o", str(plain), "-o", str(masked), "-m", "vc", "fq"]) == 1
    assert main(["-i", str(tmp_path / "in.ply"), "-o", str(plain)]) == 0   # one layer, one output
    assert main(["-i", str(tmp_path / "in.ply"), "-o", str(masked), "-om", "vc", "fq"]) == 0
    assert not re.search(r"property \w+ (nx|red|quality)", ply_header(plain))
    header = ply_header(masked)
    assert "property uchar red" in header and re.search(r"property \w+ quality", header) and " nx" not in header
    assert np.allclose(stats(plain)[3], stats(tmp_path / "in.ply")[3])


def test_layers_in_order_the_last_is_current_output_k_is_layer_k(tmp_path):
    script = tmp_path / "half.mlx"
    script.write_text('<FilterScript><filter name="Quadric Edge Collapse Decimation">'
                      '<Param type="RichFloat" name="TargetPerc" value="0.5"/></filter></FilterScript>')
    a, b = tmp_path / "a.ply", tmp_path / "b.ply"
    assert main(["-i", str(BUNNY), str(COW), "-o", str(a), str(b), "-s", str(script)]) == 0
    assert stats(a)[1] == stats(BUNNY)[1]   # layer 0 as loaded
    assert abs(stats(b)[1] - stats(COW)[1] // 2) <= 1   # the current mesh, halved


def test_log_file_gets_meshlabservers_lines_appended(tmp_path):
    log = tmp_path / "log.txt"
    log.write_text("earlier run\n")
    script = tmp_path / "s.mlx"
    script.write_text('<FilterScript><filter name="Remove Unreferenced Vertex"/></FilterScript>')
    airplane = SAMPLE_MESHES / "airplane.obj"
    assert main(["-l", str(log), "-i", str(airplane), "-o", str(tmp_path / "o.ply"), "-s", str(script)]) == 0
    lines = log.read_text().splitlines()
    ms = load(airplane)
    referenced = len(np.unique(ms.current_mesh().face_matrix()))
    assert lines[0] == "earlier run"
    assert lines[1].startswith("warning: Remove Unreferenced Vertex: a MeshLab 1.2–1.3.3 filter name")
    assert re.fullmatch(r"Mesh .*airplane\.obj loaded has \d+ vn \d+ fn", lines[2])
    assert lines[3:5] == [f"Apply FilterScript: '{script}'", "filter: meshing_remove_unreferenced_vertices"]
    assert re.fullmatch(rf"Mesh airplane\.obj saved as .*o\.ply \({referenced} vn \d+ fn\)", lines[5])


def test_a_bad_script_runs_nothing_and_writes_nothing(tmp_path, capsys):
    good, bad = tmp_path / "good.mlx", tmp_path / "bad.mlx"
    good.write_text('<FilterScript><filter name="Laplacian Smooth"/></FilterScript>')
    bad.write_text('<FilterScript><filter name="Transform: Scale">'
                   '<Param type="RichDynamicFloat" name="axisX" value="two"/></filter></FilterScript>')
    assert main(["-i", str(BUNNY), "-o", str(tmp_path / "o.ply"), "-s", str(good), "-s", str(bad)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == ("nm-meshlabserver: error: Transform: Scale: parameter 'axisX': cannot read RichDynamicFloat "
                       "value 'two': could not convert string to float: 'two'")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.mlx", "good.mlx"]


def test_nm_filters_in_the_script_give_the_mesh_nm_filters_run_gives(tmp_path, capsys):
    (tmp_path / "noise.mlx").write_text(doc_file("clean_and_noise.mlx"))
    assert main(["-i", str(BUNNY), "-o", str(tmp_path / "server.ply"), "-s", str(tmp_path / "noise.mlx")]) == 0
    assert nm_filters_main(["run", str(tmp_path / "noise.mlx"), "--input", str(BUNNY),
                            "--output", str(tmp_path / "run")]) == 0
    assert "warning: Quadric Edge Collapse Decimation" in capsys.readouterr().err
    server, run = stats(tmp_path / "server.ply"), stats(tmp_path / "run" / "bunny.ply")
    assert server[1] == 14000 and np.array_equal(server[3], run[3])   # decimated, then the same noise
    without_noise = re.sub(r' <filter name="apply_coord_noise_gaussian">.*?</filter>\n', "",
                           doc_file("clean_and_noise.mlx"), flags=re.S)
    (tmp_path / "clean.mlx").write_text(without_noise)
    assert main(["-i", str(BUNNY), "-o", str(tmp_path / "clean.ply"), "-s", str(tmp_path / "clean.mlx")]) == 0
    moved = np.linalg.norm(server[3] - stats(tmp_path / "clean.ply")[3], axis=1)
    assert moved.min() > 0 and moved.mean() < 0.01 * server[2]   # every vertex moved, a little


def test_no_arguments_print_the_usage(capsys):
    assert main([]) == 1
    out = capsys.readouterr().out
    assert out.startswith("usage: nm-meshlabserver -i FILE...") and " ".join(MASK_ATTRIBUTES) in out


def test_the_batch_loop_of_the_docs_runs_verbatim_in_bash(tmp_path):
    bash = shutil.which("bash")
    if bash is None:
        pytest.skip("no bash")
    loop = re.findall(r"```sh\n(for f in .*?done\n)```", DOC, re.S)[-1]
    assert "nm-meshlabserver" in loop
    (tmp_path / "scans").mkdir()
    (tmp_path / "clean").mkdir()
    for name in ("bunny", "cow"):
        load(SAMPLE_MESHES / f"{name}.obj").save_current_mesh(str(tmp_path / "scans" / f"{name}.ply"))
    (tmp_path / "clean.mlx").write_text(doc_file("clean.mlx"))
    shim = tmp_path / "bin" / "nm-meshlabserver"   # the console script of this tree
    shim.parent.mkdir()
    shim.write_text(f'#!/bin/sh\nexec "{sys.executable}" -m nm_filters.pipelines.meshlabserver "$@"\n')
    shim.chmod(0o755)
    env = dict(os.environ, PATH=f"{shim.parent}{os.pathsep}{os.environ['PATH']}",
               PYTHONPATH=os.pathsep.join([str(ROOT)] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    done = subprocess.run([bash, "-e", "-c", loop], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr and done.stderr.count("warning: Quadric Edge Collapse Decimation") == 2
    for name in ("bunny", "cow"):
        out, scan = stats(tmp_path / "clean" / f"{name}.ply"), stats(tmp_path / "scans" / f"{name}.ply")
        assert out[1] == min(14000, scan[1]) and np.isclose(out[2], 2 * scan[2], rtol=0.02)   # halved, doubled
        assert " nx" in ply_header(tmp_path / "clean" / f"{name}.ply")


def test_mlx_lengths_are_the_absolute_values_the_script_holds_as_meshlabserver_took_them(tmp_path):
    import pymeshlab
    script = tmp_path / "cells.mlx"   # recorded on a mesh of diagonal 4: 0.02 would be 0.5 % of it
    script.write_text('<FilterScript><filter name="Clustering decimation">'
                      '<Param type="RichAbsPerc" name="Threshold" value="0.02" min="0" max="4"/>'
                      '<Param type="RichBool" name="Selected" value="false"/></filter></FilterScript>')
    assert main(["-i", str(BUNNY), "-o", str(tmp_path / "o.ply"), "-s", str(script)]) == 0
    faces = {}
    for name, value in (("absolute", pymeshlab.PureValue(0.02)), ("relative", pymeshlab.PercentageValue(0.5))):
        ms = load(BUNNY)
        ms.meshing_decimation_clustering(threshold=value)
        faces[name] = ms.current_mesh().face_number()
    assert stats(tmp_path / "o.ply")[1] == faces["absolute"] != faces["relative"]
