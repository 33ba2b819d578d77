"""Pipelines as data: file round-trips, .mlx import/export, relative lengths, derived seeds."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pymeshlab
import pytest

from helpers import SAMPLE_MESHES, coords, sphere
from nm_filters.errors import NMFilterError, ParameterError, UnknownFilterError
from nm_filters.kernels.geometry import bbox_diagonal, mean_edge_length
from nm_filters.pipelines.mlx import load_mlx, python_filter_name, save_mlx
from nm_filters.pipelines.pipeline import Absolute, Percent, Pipeline, Step, absolute, percent, pymeshlab_defaults
from nm_filters.pipelines.pipeline_files import SCRIPTS_DIR, load_pipeline
from nm_filters.randomness import child_seed

REMEMBERING = ("meshing_isotropic_explicit_remeshing", "meshing_decimation_quadric_edge_collapse")  # pymeshlab reuses their last values


@pytest.fixture(autouse=True)
def pristine_pymeshlab():
    """Give back pymeshlab's remembered defaults after each test, for the tests that follow
    (pymeshlab's remeshing reuses the last call's non-length values as its defaults)."""
    yield
    for name, values in pymeshlab_defaults(REMEMBERING).items():
        ms = sphere(1)
        ms.apply_filter(name, **{k: percent(v["percent"]).to_pymeshlab() if isinstance(v, dict) else v
                                 for k, v in values.items()})


MIXED = Pipeline(
    {
        "remeshed": [
            Step("meshing_remove_duplicate_vertices"),
            Step("meshing_isotropic_explicit_remeshing", {"iterations": 2, "targetlen": percent(4)}),
            Step("apply_coord_noise_gaussian", {"sigma": 0.2, "direction": "random"}),
        ],
        "jitter": [
            Step("apply_coord_random_displacement", {"displacement": absolute(0.01)}),
            Step("apply_coord_noise_student", {"df": 3.0, "scale": 0.1}),
        ],
    },
    seed=11, name="mixed", description="a test pipeline",
)

PURE_PYMESHLAB = Pipeline.chain([
    Step("meshing_remove_duplicate_vertices"),
    Step("meshing_isotropic_explicit_remeshing",
         {"iterations": 3, "targetlen": percent(1.234), "featuredeg": 33.3, "adaptive": True}),
    Step("apply_coord_laplacian_smoothing", {"stepsmoothnum": 2, "boundary": False}),
    Step("apply_coord_random_displacement", {"displacement": percent(0.25), "randomseed": 9}),
], name="pure")


def test_json_round_trip(tmp_path):
    path = MIXED.save(tmp_path / "mixed.json")
    data = json.loads(path.read_text())
    assert data["schema"] == 1
    assert data["variants"]["remeshed"][1]["params"]["targetlen"] == {"percent": 4.0}
    assert data["variants"]["jitter"][0]["params"]["displacement"] == {"absolute": 0.01}
    again = load_pipeline(path)
    assert again == MIXED
    assert again.to_json() == MIXED.to_json()


def test_toml_reads_the_same_pipeline(tmp_path):
    toml = tmp_path / "mixed.toml"
    toml.write_text('''
schema = 1
name = "mixed"
description = "a test pipeline"
seed = 11

[[variants.remeshed]]
filter = "meshing_remove_duplicate_vertices"

[[variants.remeshed]]
filter = "meshing_isotropic_explicit_remeshing"
params = { iterations = 2, targetlen = { percent = 4.0 } }

[[variants.remeshed]]
filter = "apply_coord_noise_gaussian"
params = { sigma = 0.2, direction = "random" }

[[variants.jitter]]
filter = "apply_coord_random_displacement"
params = { displacement = { absolute = 0.01 } }

[[variants.jitter]]
filter = "apply_coord_noise_student"
params = { df = 3.0, scale = 0.1 }
''')
    assert load_pipeline(toml) == MIXED


def test_single_chain_shorthand_and_bad_files(tmp_path):
    p = Pipeline.from_dict({"schema": 1, "steps": [{"filter": "apply_coord_noise_gaussian"}]})
    assert list(p.variants) == [""] and p.seed == 0
    with pytest.raises(ParameterError, match="schema"):
        Pipeline.from_dict({"schema": 2, "steps": [{"filter": "x"}]})
    with pytest.raises(ParameterError, match="exactly one"):
        Pipeline.from_dict({"schema": 1})
    with pytest.raises(ParameterError, match="unknown step keys"):
        Pipeline.from_dict({"schema": 1, "steps": [{"filter": "x", "sigma": 1}]})
    with pytest.raises(ParameterError, match="variant name"):
        Pipeline({"a b": [Step("x")]})
    with pytest.raises(ParameterError, match="seed"):
        Pipeline.chain([Step("x")], seed=-1)
    with pytest.raises(ParameterError, match=r"\.json"):
        MIXED.save(tmp_path / "p.toml")


def test_pymeshlab_value_objects_become_relative_lengths():
    step = Step("meshing_isotropic_explicit_remeshing",
                {"targetlen": pymeshlab.PercentageValue(2.5), "maxsurfdist": pymeshlab.PureValue(0.5)})
    assert step.params == {"targetlen": Percent(2.5), "maxsurfdist": Absolute(0.5)}


def test_mlx_round_trip(tmp_path):
    path = save_mlx(PURE_PYMESHLAB, tmp_path / "pure.mlx")
    text = path.read_text()
    assert "Remeshing: Isotropic Explicit Remeshing" in text and 'name="TargetLen"' in text
    assert load_mlx(path, name="pure").variants == PURE_PYMESHLAB.variants


def test_exported_mlx_runs_in_pymeshlab_with_frozen_lengths(tmp_path):
    path = save_mlx(PURE_PYMESHLAB, tmp_path / "pure.mlx")  # frozen on the default icosphere
    ms = sphere(3)
    ms.load_filter_script(str(path))
    ms.apply_filter_script()
    ours = sphere(3)
    PURE_PYMESHLAB.apply(ours)
    assert ms.current_mesh().vertex_number() == ours.current_mesh().vertex_number()
    # the mlx froze the last length on the icosphere; the pipeline resolves it on the remeshed
    # mesh, whose diagonal differs slightly: the same draws, scaled a hair differently
    diff = np.abs(coords(ms) - coords(ours)).max()
    assert 0 < diff < 1e-3 * bbox_diagonal(coords(ours))


def test_mlx_import_of_pymeshlab_sample_and_absolute_lengths():
    sample = SAMPLE_MESHES / "sample_filter_script.mlx"
    steps = load_mlx(sample).variants[""]
    assert [s.filter for s in steps] == ["create_cube", "meshing_surface_subdivision_catmull_clark",
                                        "meshing_surface_subdivision_butterfly"]
    assert steps[2].params["threshold"] == Percent(1.0)    # 0.034641 of max 3.4641
    frozen = load_mlx(sample, lengths="absolute").variants[""][2].params["threshold"]
    assert frozen == Absolute(0.034641)
    assert python_filter_name("Remove Duplicate Vertices") == "meshing_remove_duplicate_vertices"


def test_mlx_with_an_unknown_filter_is_rejected_whole(tmp_path):
    path = tmp_path / "bad.mlx"
    path.write_text('<!DOCTYPE FilterScript>\n<FilterScript>\n'
                    ' <filter name="Remove Duplicate Vertices"/>\n'
                    ' <filter name="Make It Beautiful"/>\n</FilterScript>\n')
    with pytest.raises(UnknownFilterError, match="Make It Beautiful"):
        load_mlx(path)
    with pytest.raises(UnknownFilterError):
        load_pipeline(path)
    (tmp_path / "junk.mlx").write_text("<FilterScript><filter")
    with pytest.raises(NMFilterError, match="not a readable"):
        load_mlx(tmp_path / "junk.mlx")


@pytest.mark.parametrize("attributes, message", [
    ('type="RichAbsPerc" value="inf" min="0" max="2"', "value 'inf': not a finite number"),
    ('type="RichAbsPerc" value="1" min="0" max="inf"', "range min='0' max='inf' is not finite"),
    ('type="RichFloat" value="nan"', "value 'nan': not a finite number"),
])
def test_mlx_with_a_number_that_is_not_finite_is_refused_naming_it(tmp_path, attributes, message):
    path = tmp_path / "inf.mlx"
    path.write_text('<!DOCTYPE FilterScript>\n<FilterScript>\n'
                    ' <filter name="Remeshing: Isotropic Explicit Remeshing">\n'
                    f'  <Param {attributes} name="TargetLen"/>\n </filter>\n</FilterScript>\n')
    with pytest.raises(ParameterError, match=f"'TargetLen'.*{message}"):
        load_mlx(path)


def _taubin_script(tmp_path, selected: str | None) -> Path:
    """Today's 'Taubin Smooth' step with its RichBool ``Selected`` written as ``selected``."""
    value = "" if selected is None else f' value="{selected}"'
    path = tmp_path / "taubin.mlx"
    path.write_text('<!DOCTYPE FilterScript>\n<FilterScript>\n <filter name="Taubin Smooth">\n'
                    '  <Param type="RichFloat" value="0.5" name="lambda"/>\n'
                    f'  <Param type="RichBool"{value} name="Selected"/>\n </filter>\n</FilterScript>\n')
    return path


@pytest.mark.parametrize("text, expected", [("true", True), ("false", False), ("TRUE", True),
                                            (" False ", False), ("1", True), ("0", False)])
def test_mlx_booleans_read_as_written(tmp_path, text, expected):
    step = load_mlx(_taubin_script(tmp_path, text)).variants[""][0]
    assert step.params == {"lambda_": 0.5, "selected": expected}


@pytest.mark.parametrize("text", ["yes", "", None])
def test_mlx_boolean_that_is_not_one_is_refused_in_one_line(tmp_path, text):
    with pytest.raises(ParameterError, match="'Selected': cannot read RichBool value .*expected true or false"):
        load_mlx(_taubin_script(tmp_path, text))


def test_mlx_export_refuses_nm_filters(tmp_path):
    with pytest.raises(NMFilterError, match="only pymeshlab filters"):
        save_mlx(MIXED, tmp_path / "x.mlx", variant="remeshed")


def test_relative_pymeshlab_lengths_follow_the_mesh_scale():
    relative = Pipeline.chain([Step("meshing_isotropic_explicit_remeshing",
                                    {"iterations": 4, "targetlen": percent(3)})])
    counts = []
    for scale in (1e-3, 1.0, 1e3):
        ms = sphere(3)
        ms.compute_matrix_from_scaling_or_normalization(axisx=scale, uniformflag=True)
        diagonal = bbox_diagonal(coords(ms))
        record, = relative.apply(ms)
        assert record["resolved"]["targetlen"] == pytest.approx(0.03 * diagonal, rel=1e-6)
        edge = mean_edge_length(coords(ms), np.asarray(ms.current_mesh().face_matrix()))
        assert edge / diagonal == pytest.approx(0.03, rel=0.25)
        counts.append(ms.current_mesh().vertex_number())
    assert max(counts) / min(counts) < 1.05, counts  # the same remeshing at every scale
    fixed = Pipeline.chain([Step("meshing_isotropic_explicit_remeshing",
                                 {"iterations": 4, "targetlen": absolute(0.06)})])
    small, large = sphere(3), sphere(3)
    large.compute_matrix_from_scaling_or_normalization(axisx=3.0, uniformflag=True)
    fixed.apply(small), fixed.apply(large)
    assert large.current_mesh().vertex_number() > 5 * small.current_mesh().vertex_number()


def test_step_seeds_are_derived_from_mesh_variant_and_index():
    runs = {}
    for key in ("mesh-a", "mesh-a", "mesh-b"):
        ms = sphere(3)
        records = MIXED.apply(ms, "jitter", key=key)
        runs.setdefault(key, []).append(coords(ms))
    assert [r["seed"] for r in records] == [child_seed(11, "mesh-b", "jitter", 0) % (2**31 - 1) + 1,
                                            child_seed(11, "mesh-b", "jitter", 1)]
    assert records[0]["resolved"]["randomseed"] == records[0]["seed"] != 0
    assert np.array_equal(*runs["mesh-a"])
    assert not np.array_equal(runs["mesh-a"][0], runs["mesh-b"][0])


def test_steps_ignore_the_values_pymeshlab_remembers_from_earlier_calls():
    step = Pipeline.chain([Step("meshing_isotropic_explicit_remeshing", {"targetlen": percent(4)})])
    before = sphere(3)
    step.apply(before)
    other = sphere(3)
    other.meshing_isotropic_explicit_remeshing(iterations=1, adaptive=True, featuredeg=60.0)
    assert sphere(3).filter_parameter_values("meshing_isotropic_explicit_remeshing")["iterations"] == 1
    after = sphere(3)
    record, = step.apply(after)
    assert record["resolved"]["iterations"] == 10 and record["resolved"]["adaptive"] is False
    assert np.array_equal(coords(after), coords(before))


def test_pymeshlab_defaults_keep_lengths_relative():
    defaults = pymeshlab_defaults(["meshing_isotropic_explicit_remeshing", "compute_normal_per_vertex"])
    assert defaults["meshing_isotropic_explicit_remeshing"]["targetlen"] == {"percent": 1.0}
    assert defaults["meshing_isotropic_explicit_remeshing"]["iterations"] == 10
    assert defaults["compute_normal_per_vertex"] == {"weightmode": 0}
    decimation = pymeshlab_defaults(["meshing_decimation_quadric_edge_collapse"])[
        "meshing_decimation_quadric_edge_collapse"]
    assert "targetfacenum" not in decimation  # half the faces of each mesh: left to pymeshlab
    assert decimation["qualitythr"] == pytest.approx(0.3) and decimation["preserveboundary"] is False


def test_pymeshlab_seed_zero_is_refused():
    p = Pipeline.chain([Step("apply_coord_random_displacement", {"randomseed": 0})])
    with pytest.raises(ParameterError, match="clock"):
        p.apply(sphere(2))


def test_validate_checks_names_and_parameters_before_running():
    MIXED.validate()
    with pytest.raises(UnknownFilterError):
        Pipeline.chain([Step("meshing_remove_duplicate_vertices"), Step("no_such_filter")]).validate()
    with pytest.raises(ParameterError, match="sigma"):
        Pipeline.chain([Step("apply_coord_noise_gaussian", {"sigma": -1})]).validate()
    with pytest.raises(ParameterError):
        Pipeline.chain([Step("meshing_isotropic_explicit_remeshing", {"targetlenght": 1.0})]).validate()
    with pytest.raises(ParameterError, match="unit"):
        Pipeline.chain([Step("apply_coord_noise_gaussian", {"sigma": percent(1)})]).validate()
    ms = sphere(2)
    before = coords(ms)
    with pytest.raises(UnknownFilterError):  # apply validates first: the good step does not run
        Pipeline.chain([Step("apply_coord_noise_gaussian"), Step("no_such_filter")]).apply(ms)
    assert np.array_equal(coords(ms), before)


@pytest.mark.parametrize("name", ["paper_table1", "topology_holes", "remesh_then_noise", "mixed_noise",
                                  "virtual_scan", "scan_then_denoise"])
def test_meshlab_scripts_define_valid_pipelines(name):
    pipeline = load_pipeline(name)
    assert pipeline.name == name and pipeline.variants
    if pipeline.missing_filters():
        pytest.skip(f"filters not written yet: {pipeline.missing_filters()}")
    pipeline.validate()
    assert load_pipeline(SCRIPTS_DIR / f"{name}.py") == pipeline
    assert Pipeline.from_dict(json.loads(pipeline.to_json())) == pipeline


def test_paper_table1_has_the_nine_variants_of_the_paper():
    variants = load_pipeline("paper_table1").variants
    law = {name: (steps[0].filter.rsplit("_", 1)[1],
                  {k: v for k, v in steps[0].params.items() if k not in ("direction", "unit")})
           for name, steps in variants.items()}
    assert law == {
        **{f"exponential_rate{r}": ("exponential", {"rate": r}) for r in (4, 7, 10)},
        **{f"gamma_shape0.1_scale{b}": ("gamma", {"shape": 0.1, "scale": b}) for b in (0.2, 0.3, 0.4)},
        **{f"weibull_shape1_scale{b}": ("weibull", {"shape": 1.0, "scale": b}) for b in (0.1, 0.2, 0.3)},
    }
    assert all(len(steps) == 1 and steps[0].params["direction"] == "normal"
               and steps[0].params["unit"] == "mean_edge" for steps in variants.values())


def test_remesh_then_noise_makes_uniform_edges_then_noise():
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(SAMPLE_MESHES / "cow.obj"))
    records = load_pipeline("remesh_then_noise").apply(ms, "gaussian_sigma0.2", key="cow")
    assert [r["kind"] for r in records][-1] == "nm"
    remeshed = [r for r in records if r["filter"] == "meshing_isotropic_explicit_remeshing"][0]
    assert remeshed["resolved"]["targetlen"] > 0


def test_a_script_runs_on_its_own(tmp_path):
    ms = sphere(3)
    ms.save_current_mesh(str(tmp_path / "ball.ply"))
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, str(SCRIPTS_DIR / "paper_table1.py"), str(tmp_path / "ball.ply"),
                           "--output", str(out), "--quiet"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "9 done, 0 skipped, 0 failed" in done.stdout
    assert len(list(out.glob("ball_*.ply"))) == 9
    assert Path(out / "manifest.jsonl").read_text().count("\n") == 9


def test_misspellings_in_pipeline_files_and_script_names_get_did_you_mean(tmp_path):
    with pytest.raises(ParameterError, match=r"no 'schema': add \"schema\": 1") as error:
        Pipeline.from_dict({"steps": [{"filter": "apply_coord_noise_gaussian"}]})
    assert "None" not in str(error.value)
    path = tmp_path / "typo.json"
    path.write_text('{"schema": 1, "steps": [{"filter": "apply_coord_noise_gausian"}]}')
    with pytest.raises(NMFilterError, match="did you mean 'apply_coord_noise_gaussian'"):
        load_pipeline(path).validate()
    smoothing = Pipeline.chain([Step("apply_coord_laplacian_smothing")])   # a pymeshlab name
    with pytest.raises(NMFilterError, match="did you mean 'apply_coord_laplacian_smoothing'"):
        smoothing.validate()
    with pytest.raises(FileNotFoundError, match=r"did you mean 'paper_table1'\? \(scripts: "):
        load_pipeline("paper_tabel1")
