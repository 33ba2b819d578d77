"""pymeshlab's own filters through nm_filters: parameters checked against pymeshlab's
declarations, old filter names, and the history of pymeshlab steps.

The values that kill the interpreter (SIGBUS, SIGSEGV) are only handed to nm_filters, whose
checks refuse them before pymeshlab runs; the CLI cases run in a child process, so a crash
would show as its exit status.
"""

from __future__ import annotations

import json
import subprocess
import sys
import warnings

import numpy as np
import pymeshlab
import pytest

import nm_filters
from nm_filters import pymeshlab_params
from nm_filters.errors import ParameterError
from nm_filters.pipelines.pipeline import Pipeline, Step, percent
from nm_filters.pymeshlab_params import RenamedFilterWarning, check_parameters, declared_parameters

from helpers import SAMPLE_MESHES, sphere

DECIMATION = "meshing_decimation_quadric_edge_collapse"

REFUSED = [
    (DECIMATION, {"targetfacenum": -1}, "targetfacenum", "negative"),           # SIGBUS in pymeshlab
    (DECIMATION, {"targetperc": float("nan")}, "targetperc", "finite"),          # SIGBUS in pymeshlab
    (DECIMATION, {"targetfacenum": 2**31}, "targetfacenum", "32-bit"),
    (DECIMATION, {"targetfacenum": 10.5}, "targetfacenum", "whole number"),
    (DECIMATION, {"targetfacenum": True}, "targetfacenum", "whole number"),
    (DECIMATION, {"qualitythr": 10**400}, "qualitythr", "too large"),
    (DECIMATION, {"qualitythr": 1e39}, "qualitythr", "too large"),
    (DECIMATION, {"qualitythr": "0.3"}, "qualitythr", "expected a number"),
    (DECIMATION, {"preserveboundary": 1}, "preserveboundary", "True or False"),
    (DECIMATION, {"targetfacnum": 100}, "targetfacnum", "did you mean 'targetfacenum'"),
    ("apply_coord_taubin_smoothing", {"lambda_": float("inf")}, "lambda_", "finite"),
    ("meshing_isotropic_explicit_remeshing", {"targetlen": 0.01}, "targetlen", "PercentageValue"),
    ("meshing_isotropic_explicit_remeshing", {"targetlen": pymeshlab.PercentageValue(float("nan"))},
     "targetlen", "finite"),
    ("meshing_isotropic_explicit_remeshing", {"targetlen": pymeshlab.PureValue(float("inf"))},
     "targetlen", "finite"),
    ("meshing_isotropic_explicit_remeshing", {"iterations": -3}, "iterations", "negative"),
    ("compute_coord_linear_morphing", {"targetmesh": 99}, "targetmesh", "no mesh with id 99"),  # SIGSEGV
    ("compute_matrix_from_translation_rotation_scale", {"translationx": float("nan")}, "translationx", "finite"),
    ("apply_cameras_rotation", {"customaxis": [0, float("nan"), 1]}, "customaxis", "3 finite numbers"),
    ("compute_color_by_function_per_vertex", {"x": 3.5}, "x", "expected text"),
]


@pytest.mark.parametrize("name, params, parameter, words", REFUSED,
                         ids=[f"{n}-{next(iter(p))}" for n, p, _, _ in REFUSED])
def test_bad_pymeshlab_parameters_are_refused_before_pymeshlab_runs(name, params, parameter, words):
    ms = sphere(2)
    before = ms.current_mesh().vertex_matrix().copy()
    with pytest.raises(ParameterError) as caught:
        nm_filters.apply_filter(ms, name, **params)
    assert caught.value.filter_name == name and caught.value.parameter == parameter
    assert words in str(caught.value)
    np.testing.assert_array_equal(ms.current_mesh().vertex_matrix(), before)   # nothing ran
    assert nm_filters.history(ms) == []


def test_valid_values_of_every_declared_kind_pass():
    ms = sphere(2)
    nm_filters.apply_filter(ms, "meshing_isotropic_explicit_remeshing", iterations=1,
                            targetlen=pymeshlab.PercentageValue(5), featuredeg=30)
    nm_filters.apply_filter(ms, "compute_normal_per_vertex", weightmode=0)        # an enum by index
    nm_filters.apply_filter(ms, "compute_normal_per_vertex", weightmode="By Angle")
    nm_filters.apply_filter(ms, "apply_coord_laplacian_smoothing", stepsmoothnum=np.int64(1), boundary=np.bool_(True))
    nm_filters.apply_filter(ms, "compute_matrix_from_translation_rotation_scale", translationx=1)  # int for float
    nm_filters.apply_filter(ms, DECIMATION, targetfacenum=100, targetperc=0.0)
    assert ms.current_mesh().face_number() == 100


def test_declarations_come_from_pymeshlab_itself():
    declared = declared_parameters(DECIMATION)
    assert list(declared) == list(sphere(1).filter_parameter_values(DECIMATION))
    assert [declared[n].kind for n in ("targetfacenum", "targetperc", "preserveboundary")] == ["int", "float", "bool"]
    assert declared_parameters("meshing_isotropic_explicit_remeshing")["targetlen"].kind == "percent"
    assert declared_parameters("apply_cameras_extrinsics_transformation")["transformmatrix"].kind == "matrix44"


def test_every_pymeshlab_filter_has_readable_declarations():
    """The table is pymeshlab's own printout: each filter's names parse, with a known kind for
    every parameter pymeshlab accepts from Python."""
    names = nm_filters.registry.pymeshlab_filter_names()
    kinds = {d.kind for name in names for d in declared_parameters(name).values()}
    assert kinds <= {"int", "float", "bool", "str", "percent", "vector3", "matrix44", "color", "other"}
    assert sum(len(declared_parameters(name)) for name in names) > 900


def test_a_nan_percentage_is_refused_by_pipeline_validate_and_never_reaches_a_sidecar(tmp_path):
    pipeline = Pipeline.chain([Step("meshing_isotropic_explicit_remeshing", {"targetlen": percent(float("nan"))})])
    with pytest.raises(ParameterError, match="targetlen"):
        pipeline.validate()
    pipeline = Pipeline.chain([Step(DECIMATION, {"targetfacenum": -1})])
    with pytest.raises(ParameterError, match="targetfacenum"):
        pipeline.validate()


def test_a_sidecar_is_strict_json(tmp_path):
    from nm_filters.pipelines.outputs import write_json
    with pytest.raises(nm_filters.NMFilterError, match="NaN or infinity"):
        write_json(tmp_path / "x.json", {"value": float("nan")})
    assert not (tmp_path / "x.json").exists()


def test_history_records_pymeshlab_steps_and_sidecars_carry_them(tmp_path):
    ms = sphere(3)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.1, seed=2)
    nm_filters.apply_filter(ms, "meshing_isotropic_explicit_remeshing", iterations=1,
                            targetlen=pymeshlab.PercentageValue(4))
    nm_filters.meshing_remove_vertex_cluster(ms, seed=1)
    nm_filters.apply_filter(ms, "meshing_close_holes", maxholesize=30)
    steps = nm_filters.history(ms)
    assert [s["filter"] for s in steps] == ["apply_coord_noise_gaussian", "meshing_isotropic_explicit_remeshing",
                                            "meshing_remove_vertex_cluster", "meshing_close_holes"]
    remesh = steps[1]
    assert remesh["parameters"] == {"iterations": 1, "targetlen": {"percent": 4.0}}
    assert remesh["info"]["kind"] == "pymeshlab"
    diagonal = ms.current_mesh().bounding_box().diagonal()
    assert remesh["info"]["resolved"]["targetlen"] == pytest.approx(0.04 * diagonal, rel=0.05)
    assert set(remesh["info"]["resolved"]) == set(declared_parameters("meshing_isotropic_explicit_remeshing"))
    from nm_filters.pipelines.outputs import save_result, sidecar_path
    save_result(ms, tmp_path / "out.ply")
    sidecar = json.loads(sidecar_path(tmp_path / "out.ply").read_text())
    assert [s["filter"] for s in sidecar["steps"]] == [s["filter"] for s in steps]


def test_a_pymeshlab_step_first_stamps_the_mesh_so_its_ground_truth_follows():
    ms = sphere(3)
    nm_filters.apply_filter(ms, "compute_selection_by_condition_per_vertex", condselect="x > 0.5")
    nm_filters.apply_filter(ms, "meshing_remove_selected_vertices")
    truth = nm_filters.ground_truth(ms)
    clean = sphere(3)   # a mesh lives only as long as its MeshSet
    removed = clean.current_mesh().vertex_matrix()[:, 0] > 0.5
    np.testing.assert_array_equal(truth["removed_vertices"], removed)
    assert [s["filter"] for s in nm_filters.history(ms)] == ["compute_selection_by_condition_per_vertex",
                                                             "meshing_remove_selected_vertices"]


def test_a_filter_that_makes_a_new_mesh_gives_it_the_history_so_far():
    ms = sphere(3)
    nm_filters.apply_coord_noise_gaussian(ms, seed=1)
    nm_filters.apply_filter(ms, "generate_sampling_poisson_disk", samplenum=40)
    assert ms.mesh_number() == 2
    assert [s["filter"] for s in nm_filters.history(ms)] == ["apply_coord_noise_gaussian",
                                                             "generate_sampling_poisson_disk"]
    ms.set_current_mesh(0)
    assert [s["filter"] for s in nm_filters.history(ms)] == ["apply_coord_noise_gaussian"]


OLD_NAMES = [("laplacian_smooth", {"stepsmoothnum": 2}, "apply_coord_laplacian_smoothing"),
             ("transform_scale_normalize", {"axisx": 2.0}, "compute_matrix_from_scaling_or_normalization")]


@pytest.mark.parametrize("old, params, new", OLD_NAMES)
def test_names_from_before_pymeshlab_2022_2_work_with_a_deprecation_warning(old, params, new):
    ours, theirs = sphere(2), sphere(2)
    with pytest.warns(DeprecationWarning, match=repr(new)) as caught:
        nm_filters.apply_filter(ours, old, **params)
    assert issubclass(caught[0].category, RenamedFilterWarning) and old in str(caught[0].message)
    theirs.apply_filter(new, **params)
    np.testing.assert_array_equal(ours.current_mesh().vertex_matrix(), theirs.current_mesh().vertex_matrix())
    assert nm_filters.history(ours)[0]["filter"] == new


def test_old_names_in_pipelines_are_renamed_when_the_step_is_made(tmp_path):
    with pytest.warns(DeprecationWarning, match="apply_coord_laplacian_smoothing"):
        pipeline = Pipeline.from_dict({"schema": 1, "steps": [{"filter": "laplacian_smooth",
                                                                "params": {"stepsmoothnum": 1}}]})
    assert pipeline.filters() == ["apply_coord_laplacian_smoothing"] and pipeline.missing_filters() == []
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pipeline.validate()
        pipeline.apply(sphere(2))


def test_the_renames_table_is_pymeshlabs_own_and_never_shadows_a_current_name():
    table = pymeshlab_params.renames()
    assert len(table) > 200
    current = set(pymeshlab.filter_list())
    assert set(table).isdisjoint(current)
    # keys.txt of 2025.7 still names one filter by a spelling pymeshlab later fixed
    assert set(table.values()) - current == {"meshing_re_orient_faces_coherentely"}


def test_check_parameters_takes_pipeline_lengths():
    check_parameters("meshing_isotropic_explicit_remeshing", {"targetlen": percent(2)})
    with pytest.raises(ParameterError):
        check_parameters("meshing_isotropic_explicit_remeshing", {"targetlen": percent(float("inf"))})


CLI_CRASHERS = [
    ([DECIMATION, "--param", "targetfacenum=-1"], "targetfacenum"),
    ([DECIMATION, "--param", "targetperc=NaN"], "targetperc"),
    (["compute_coord_linear_morphing", "--param", "targetmesh=5"], "targetmesh"),
    (["meshing_isotropic_explicit_remeshing", "--param", "iteration=2"], "did you mean 'iterations'"),
]


def test_cli_refuses_crashing_parameters_with_one_line_and_exit_1(tmp_path):
    """One child process runs every case through the CLI: a crash would end it with 135/139."""
    script = ("import sys, json\nfrom nm_filters.cli import main\n"
              "print(json.dumps([main(['apply', *args]) for args in json.loads(sys.argv[1])]))\n")
    cases = [[name, str(SAMPLE_MESHES / "cube.obj"), str(tmp_path / f"o{i}.ply"), *rest]
             for i, ((name, *rest), _) in enumerate(CLI_CRASHERS)]
    done = subprocess.run([sys.executable, "-c", script, json.dumps(cases)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.strip().splitlines()[-1]) == [1] * len(cases)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == len(cases)
    for line, (_, words) in zip(lines, CLI_CRASHERS):
        assert line.startswith("nm-filters: error: ") and words in line
    assert not list(tmp_path.glob("o*.ply"))


def test_cli_old_filter_name_prints_a_one_line_warning(tmp_path):
    done = subprocess.run([sys.executable, "-m", "nm_filters", "apply", "laplacian_smooth",
                           str(SAMPLE_MESHES / "cube.obj"), str(tmp_path / "o.ply"), "--param", "stepsmoothnum=1"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stderr.strip().splitlines() == [
        "nm-filters: warning: laplacian_smooth: pymeshlab renamed this filter to "
        "'apply_coord_laplacian_smoothing' (2022.2); use the new name"]
    steps = json.loads((tmp_path / "o.ply.json").read_text())["steps"]
    assert [s["filter"] for s in steps] == ["apply_coord_laplacian_smoothing"]
