"""pymeshlab's pristine defaults come from the shipped table, whatever pymeshlab answers at run time.

The child processes of these tests get a ``sitecustomize`` that makes pymeshlab lie the way it
did in some fresh processes (``checksurfdist=False`` for isotropic remeshing), and worse: every
default ``filter_parameter_values`` reports is wrong (but lengths, which pymeshlab computes on
each mesh), and the filters named in ``NM_TEST_LIE_FILTERS`` run with their boolean defaults
flipped. The outputs must not change.
"""

from __future__ import annotations

import fnmatch
import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import pymeshlab
import pytest

from helpers import sphere
from nm_filters import pristine_defaults
from nm_filters.errors import NMFilterError
from nm_filters.pipelines.mlx import save_mlx
from nm_filters.pipelines.pipeline import Pipeline, Step, percent, pymeshlab_defaults
from nm_filters.pymeshlab_params import plain

ROOT = Path(__file__).resolve().parents[1]
REMESH = "meshing_isotropic_explicit_remeshing"

LIAR = '''
import os
import pymeshlab

_values, _apply = pymeshlab.MeshSet.filter_parameter_values, pymeshlab.MeshSet.apply_filter
_LIE_FILTERS = set(os.environ.get("NM_TEST_LIE_FILTERS", "").split(","))


def _wrong(value):
    if isinstance(value, bool):
        return not value
    if isinstance(value, int):
        return value + 1
    if isinstance(value, float):
        return value * 1.5 + 0.25
    return value


def _is_length(ms, filter_name, param):
    try:
        _values(ms, filter_name, **{param: pymeshlab.PercentageValue(0.0)})
        return True
    except Exception:
        return False


def filter_parameter_values(self, filter_name, **given):
    values = _values(self, filter_name, **given)   # lengths are computed on each mesh: no lie
    return {k: v if k in given or (isinstance(v, float) and _is_length(self, filter_name, k))
            else _wrong(v) for k, v in values.items()}


def apply_filter(self, filter_name, **given):
    if filter_name in _LIE_FILTERS:
        flipped = {k: not v for k, v in _values(self, filter_name, **given).items()
                   if k not in given and isinstance(v, bool)}
        given = {**given, **flipped}
    return _apply(self, filter_name, **given)


pymeshlab.MeshSet.filter_parameter_values = filter_parameter_values
pymeshlab.MeshSet.apply_filter = apply_filter
'''


@pytest.fixture(scope="module")
def liar(tmp_path_factory):
    folder = tmp_path_factory.mktemp("liar")
    (folder / "sitecustomize.py").write_text(LIAR, encoding="utf-8")
    return folder


def _python(args, *, lie_dir=None, lie_filters=(REMESH, "meshing_repair_non_manifold_edges")):
    env = dict(os.environ)
    path = [str(lie_dir)] if lie_dir else []
    env["PYTHONPATH"] = os.pathsep.join(path + [str(ROOT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    env["NM_TEST_LIE_FILTERS"] = ",".join(lie_filters)
    done = subprocess.run([sys.executable, *args], capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


def _files(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file() and not p.name.startswith(".")}


def test_the_liar_really_lies(liar):
    code = ("import pymeshlab; ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=1); "
            f"print(ms.filter_parameter_values('{REMESH}')['checksurfdist'])")
    assert _python(["-c", code]).strip() == "True"
    assert _python(["-c", code], lie_dir=liar).strip() == "False"


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("inputs")
    ms = sphere(2)
    ms.save_current_mesh(str(folder / "ball.ply"))
    return folder


@pytest.mark.slow
def test_a_pipeline_run_does_not_change_when_pymeshlab_lies(liar, meshes, tmp_path):
    outputs = []
    for lie_dir, out in ((None, tmp_path / "honest"), (liar, tmp_path / "lied")):
        _python(["-m", "nm_filters", "run", "remesh_then_noise", "--input", str(meshes),
                 "--output", str(out), "--jobs", "2", "--quiet"], lie_dir=lie_dir)
        outputs.append(_files(out))
    honest, lied = outputs
    assert len(honest) == 7 and honest == lied   # meshes, sidecars, ground truth, manifest
    sidecar = json.loads(honest["ball_gaussian_sigma0.2.ply.json"])
    remesh, = [s for s in sidecar["chain"] if s["filter"] == REMESH]
    assert remesh["resolved"]["checksurfdist"] is True and remesh["resolved"]["adaptive"] is False


@pytest.mark.slow
def test_an_mlx_run_does_not_change_when_pymeshlab_lies(liar, meshes, tmp_path):
    script = save_mlx(Pipeline.chain([Step("meshing_repair_non_manifold_edges"),
                                      Step(REMESH, {"iterations": 2, "targetlen": percent(3)})]),
                      tmp_path / "remesh.mlx")
    outputs = []
    for lie_dir, out in ((None, tmp_path / "honest"), (liar, tmp_path / "lied")):
        _python(["-m", "nm_filters", "run", str(script), "--input", str(meshes), "--output", str(out),
                 "--jobs", "1", "--quiet"], lie_dir=lie_dir)
        outputs.append(_files(out))
    assert len(outputs[0]) == 4 and outputs[0] == outputs[1]   # mesh, sidecar, .npz, manifest


APPLY = f"""
import hashlib, json, pymeshlab, nm_filters
ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
nm_filters.apply_filter(ms, "{REMESH}", iterations=2)
nm_filters.apply_filter(ms, "apply_coord_noise_gaussian", sigma=0.1, seed=1)
print(json.dumps({{"history": nm_filters.history(ms),
                  "coords": hashlib.sha256(ms.current_mesh().vertex_matrix().tobytes()).hexdigest()}},
                 sort_keys=True))
"""


def test_apply_filter_and_its_history_do_not_change_when_pymeshlab_lies(liar):
    honest, lied = (json.loads(_python(["-c", APPLY], lie_dir=d)) for d in (None, liar))
    assert honest == lied
    remesh = honest["history"][0]
    assert remesh["parameters"] == {"iterations": 2}   # what the caller gave
    assert remesh["info"]["resolved"]["checksurfdist"] is True


def test_the_defaults_the_benchmark_and_batches_hand_out_do_not_change_when_pymeshlab_lies(liar):
    code = ("import json; from nm_filters.pipelines.pipeline import pymeshlab_defaults; "
            f"print(json.dumps(pymeshlab_defaults(['{REMESH}', 'meshing_decimation_quadric_edge_collapse', "
            "'apply_coord_laplacian_smoothing']), sort_keys=True))")
    honest, lied = (json.loads(_python(["-c", code], lie_dir=d)) for d in (None, liar))
    assert honest == lied
    assert honest[REMESH]["checksurfdist"] is True


def test_a_remembered_call_does_not_leak_into_apply_filter():
    import nm_filters
    before = sphere(2)
    nm_filters.apply_filter(before, REMESH, iterations=1)
    other = sphere(2)
    other.meshing_isotropic_explicit_remeshing(iterations=1, adaptive=True, checksurfdist=False)
    after = sphere(2)
    nm_filters.apply_filter(after, REMESH, iterations=1)
    resolved = nm_filters.history(after)[0]["info"]["resolved"]
    assert resolved["adaptive"] is False and resolved["checksurfdist"] is True
    assert (after.current_mesh().vertex_matrix() == before.current_mesh().vertex_matrix()).all()
    other.meshing_isotropic_explicit_remeshing(iterations=1, targetlen=pymeshlab.PercentageValue(7))
    resolved = nm_filters.history(nm_filters.apply_filter(sphere(2), REMESH))[0]["info"]["resolved"]
    assert resolved["targetlen"] == sphere(2).filter_parameter_values(REMESH)["targetlen"]   # 1 %, not 7 %
    other.meshing_isotropic_explicit_remeshing(**pristine_defaults.complete(REMESH, {"iterations": 1}))


def test_the_shipped_table_is_what_pymeshlab_reads_now():
    """Two fresh processes (the table itself was read in 24), checked against the printed lists."""
    shipped = pristine_defaults.table(pristine_defaults.pymeshlab_version())
    assert shipped is not None, "no table for the installed pymeshlab: run tools/make_pymeshlab_defaults.py"
    assert sorted(shipped["filters"]) == sorted(pymeshlab.filter_list()) and shipped["processes"] >= 20
    assert pristine_defaults.table_text(shipped) == pristine_defaults.table_path().read_text(encoding="utf-8")
    out = _python([str(ROOT / "tools" / "make_pymeshlab_defaults.py"), "--processes", "2", "--check"])
    assert out.strip().endswith(": fresh")


@pytest.fixture(scope="module")
def one_read():
    return pristine_defaults.read_processes([REMESH], processes=1)[0]


def test_a_value_that_differs_between_processes_is_refused(one_read, monkeypatch):
    other = json.loads(json.dumps(one_read))
    other[REMESH]["probes"][1]["values"]["checksurfdist"] = False
    monkeypatch.setattr(pristine_defaults, "read_processes", lambda *a, **k: [one_read, one_read, other])
    with pytest.raises(NMFilterError, match=rf"{REMESH}: process 3 read other defaults than process 1 "
                                            r"\(checksurfdist\)"):
        pristine_defaults.build_table([REMESH], processes=3)


def test_a_value_that_differs_from_the_printed_list_is_refused(one_read, monkeypatch):
    printed = json.loads(json.dumps(one_read))
    printed[REMESH]["declared"]["checksurfdist"] = ["bool", "False"]
    printed[REMESH]["declared"]["targetlen"] = ["percent", "2%"]
    monkeypatch.setattr(pristine_defaults, "read_processes", lambda *a, **k: [printed, printed])
    with pytest.raises(NMFilterError) as error:
        pristine_defaults.build_table([REMESH], processes=2)
    assert "2 default(s) are not reliable, no table written" in str(error.value)
    assert "parameter 'checksurfdist': the table's True is not the printed default False" in str(error.value)
    assert "parameter 'targetlen': the table's {'percent': 1.0} is not the printed default 2%" in str(error.value)


def test_lengths_are_pymeshlab_percentages_of_each_parameters_own_range():
    """PercentageValue(p) is p % of a range of the parameter's own, not always the diagonal."""
    ms = sphere(2)
    diagonal = ms.current_mesh().bounding_box().diagonal()
    table = pymeshlab_defaults(["apply_coord_fractal_displacement", "meshing_merge_close_vertices",
                                "apply_coord_depth_smoothing"])
    assert table["apply_coord_fractal_displacement"]["maxheight"] == {"percent": 4.0}   # of D / 2
    assert table["meshing_merge_close_vertices"]["threshold"] == {"percent": 1.0}       # of D / 100
    assert table["apply_coord_depth_smoothing"]["delta"] == {"percent": 100.0}          # of [0, 1]
    record, = Pipeline.chain([Step("meshing_merge_close_vertices")]).apply(ms)
    assert record["resolved"]["threshold"] == pytest.approx(diagonal * 1e-4, rel=1e-6)  # pymeshlab's own


def test_defaults_that_depend_on_the_mesh_are_left_to_pymeshlab():
    entry = pristine_defaults.table(pristine_defaults.pymeshlab_version())["filters"]
    assert "targetfacenum" in entry["meshing_decimation_quadric_edge_collapse"]["from_mesh"]
    assert "targetmesh" in entry["compute_coord_linear_morphing"]["from_mesh"]   # the current mesh
    assert "newname" in entry["set_mesh_name"]["from_mesh"]                     # the mesh's own name
    assert "minval" in entry["compute_color_from_scalar_per_vertex"]["from_mesh"]  # its quality range
    ms = sphere(1)
    ms.set_mesh_name(newname="ball")
    Pipeline.chain([Step("set_mesh_name")]).apply(ms)
    assert ms.current_mesh().label() == "ball"


def test_another_pymeshlab_version_warns_once_and_reads_a_fresh_process(monkeypatch):
    monkeypatch.setattr(pristine_defaults, "pymeshlab_version", lambda: "0.0.test")
    monkeypatch.setattr(pristine_defaults, "_read_cache", {})
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        first = pristine_defaults.defaults([REMESH])
        second = pristine_defaults.defaults([REMESH, "compute_normal_per_vertex"])
    assert [issubclass(w.category, pristine_defaults.MissingTableWarning) for w in seen] == [True]
    assert str(seen[0].message).startswith("pymeshlab: version 0.0.test has no table of pristine defaults")
    shipped = pristine_defaults.table("2025.7.post1")["filters"]
    assert first == {REMESH: shipped[REMESH]["defaults"]}
    assert second == {name: shipped[name]["defaults"] for name in (REMESH, "compute_normal_per_vertex")}


def test_colours_are_plain_data_the_same_in_every_process():
    record, = Pipeline.chain([Step("compute_color_perlin_noise_per_vertex")]).apply(sphere(1))
    assert record["resolved"]["color1"] == {"color": [0, 0, 0, 255]}
    assert plain(pymeshlab.Color(1, 2, 3, 4)) == {"color": [1, 2, 3, 4]}


def test_the_table_is_shipped_as_package_data():
    from setuptools.config.pyprojecttoml import read_configuration
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # setuptools calls [tool.setuptools] "beta"
        config = read_configuration(ROOT / "pyproject.toml")
    patterns = config["tool"]["setuptools"]["package-data"]["nm_filters"]
    shipped = pristine_defaults.table_path("2025.7.post1").relative_to(ROOT / "nm_filters").as_posix()
    assert any(fnmatch.fnmatch(shipped, pattern) for pattern in patterns)
