"""Properties every registered filter has, parametrised from the registry.

A new filter is covered by these tests without any change here; `test_every_filter_is_covered`
fails if the registry and the parametrisation ever disagree.
"""

from __future__ import annotations

import ast
import hashlib
import inspect
import json
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import numpy as np
import pymeshlab
import pytest

import nm_filters
from nm_filters import meshset, registry
from nm_filters.errors import MeshError, NMFilterError, ParameterError, UnknownFilterError
from nm_filters.registry import get_spec

from helpers import SAMPLE_MESHES, load, sphere

TESTS = Path(__file__).resolve().parent
FILTERS = nm_filters.list_filters()
RANDOM_FILTERS = [n for n in FILTERS if get_spec(n).random]
SELECTABLE = [n for n in FILTERS if any(p.name == "selected_only" for p in get_spec(n).params)]


@lru_cache(maxsize=None)
def names_used(path: Path) -> frozenset:
    """Every string literal and attribute name of a Python file (``"name"``, ``nm_filters.name``)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return frozenset([n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)]
                     + [n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)])


def bunny():
    return load(SAMPLE_MESHES / "bunny.obj")


def state(ms) -> tuple:
    """Everything a filter could change on the current mesh, as bytes."""
    mesh = ms.current_mesh()
    return (mesh.vertex_number(), mesh.face_number(),
            mesh.vertex_matrix().tobytes(), mesh.face_matrix().tobytes(),
            mesh.vertex_selection_array().tobytes(), mesh.face_selection_array().tobytes())


def digest(ms) -> str:
    mesh = ms.current_mesh()
    return hashlib.sha256(mesh.vertex_matrix().tobytes() + mesh.face_matrix().tobytes()).hexdigest()


def seeded(name, seed):
    return {"seed": seed} if get_spec(name).random else {}


def declared_filters():
    """The filters the package declares (not those a user or a doctest registers elsewhere)."""
    return [s for s in registry.specs() if s.impl.__module__.startswith(registry.FILTER_PACKAGE + ".")]


def test_every_filter_is_covered():
    """Each filter is declared in ``nm_filters/filters/<category>.py`` and used by name
    (``"name"`` or ``nm_filters.name``) in ``tests/test_<category>.py``, where its own behaviour
    is tested: a new filter without tests of its own fails here. (The tests below are
    parametrised over every filter.)"""
    specs = declared_filters()
    assert len(specs) >= 30 and {s.name for s in specs} <= set(FILTERS)
    uncovered = []
    for spec in specs:
        assert spec.impl.__module__ == f"{registry.FILTER_PACKAGE}.{spec.category}", spec.name
        assert getattr(nm_filters, spec.name) is spec.function
        assert spec.summary
        test_file = TESTS / f"test_{spec.category}.py"
        if not test_file.is_file() or spec.name not in names_used(test_file):
            uncovered.append(f"{spec.name} (tests/test_{spec.category}.py)")
    assert not uncovered, "filters without tests of their own: " + ", ".join(uncovered)


def test_no_filter_docstring_writes_its_parameters_by_hand():
    """The Parameters section is generated from the declarations (registry.parameters_section)."""
    for spec in declared_filters():
        assert spec.doc.count("\nParameters\n----------\n") == 1, spec.name
        assert "\nParameters\n" not in (inspect.getdoc(spec.impl) or ""), spec.name
        for param in spec.params:
            assert f"\n{param.name} : " in spec.doc, (spec.name, param.name)


@pytest.mark.parametrize("name", FILTERS)
def test_contract_in_place_same_meshset_current_mesh_kept(name):
    ms = pymeshlab.MeshSet()
    ms.create_cube()                           # another mesh in the set, not current
    other = state(ms)
    ms.load_new_mesh(str(SAMPLE_MESHES / "bunny.obj"))
    current_id, label = ms.current_mesh_id(), ms.current_mesh().label()
    clean = state(ms)
    result = nm_filters.apply_filter(ms, name, **seeded(name, 1))
    assert result is ms
    if name.startswith("generate_"):     # pymeshlab's convention: new meshes, the input kept
        assert ms.mesh_number() > 2 and ms.current_mesh_id() not in (0, current_id)
        assert nm_filters.history(ms)[-1]["filter"] == name
        ms.set_current_mesh(current_id)
        assert state(ms) == clean and nm_filters.history(ms) == []
        ms.set_current_mesh(0)
        assert state(ms) == other
        return
    assert ms.mesh_number() == 2
    assert ms.current_mesh_id() == current_id and ms.current_mesh().label() == label
    ms.set_current_mesh(0)
    assert state(ms) == other
    ms.set_current_mesh(current_id)
    assert nm_filters.history(ms)[-1]["filter"] == name
    mesh = ms.current_mesh()
    assert np.all(np.isfinite(mesh.vertex_matrix()))
    if mesh.face_number():
        faces = mesh.face_matrix()
        assert faces.min() >= 0 and faces.max() < mesh.vertex_number()


@pytest.mark.parametrize("name", FILTERS)
def test_deterministic_for_a_seed(name):
    first, second = bunny(), bunny()
    nm_filters.apply_filter(first, name, **seeded(name, 7))
    nm_filters.apply_filter(second, name, **seeded(name, 7))
    assert state(first) == state(second)
    assert nm_filters.history(first) == nm_filters.history(second)


@pytest.mark.parametrize("name", RANDOM_FILTERS)
def test_different_for_another_seed(name):
    first, second = bunny(), bunny()
    nm_filters.apply_filter(first, name, seed=1)
    nm_filters.apply_filter(second, name, seed=2)
    assert state(first) != state(second)


@pytest.mark.parametrize("name", RANDOM_FILTERS)
def test_seed_none_draws_fresh_entropy_and_records_it(name):
    ms = bunny()
    nm_filters.apply_filter(ms, name)
    seed = nm_filters.history(ms)[-1]["seed"]
    assert isinstance(seed, int) and seed >= 0
    replay = bunny()
    nm_filters.apply_filter(replay, name, seed=seed)
    assert state(replay) == state(ms)


def test_identical_bytes_in_another_process():
    script = (
        "import hashlib, json, pymeshlab, nm_filters\n"
        "from nm_filters.registry import get_spec\n"
        f"path = {str(SAMPLE_MESHES / 'bunny.obj')!r}\n"
        "out = {}\n"
        "for name in nm_filters.list_filters():\n"
        "    ms = pymeshlab.MeshSet(); ms.load_new_mesh(path)\n"
        "    nm_filters.apply_filter(ms, name, **({'seed': 7} if get_spec(name).random else {}))\n"
        "    m = ms.current_mesh()\n"
        "    out[name] = hashlib.sha256(m.vertex_matrix().tobytes() + m.face_matrix().tobytes()).hexdigest()\n"
        "print(json.dumps(out))\n")
    other = json.loads(subprocess.run([sys.executable, "-c", script], check=True, capture_output=True,
                                      text=True).stdout)
    for name in FILTERS:
        ms = bunny()
        nm_filters.apply_filter(ms, name, **seeded(name, 7))
        assert other[name] == digest(ms), name


@pytest.mark.parametrize("name", SELECTABLE)
def test_empty_selection_with_selected_only_changes_nothing(name):
    ms = bunny()
    ms.set_selection_none()
    before = state(ms)
    nm_filters.apply_filter(ms, name, selected_only=True, **seeded(name, 3))
    assert state(ms) == before


@pytest.mark.parametrize("name", FILTERS)
def test_install_makes_meshset_methods(name):
    nm_filters.install()
    nm_filters.install()                        # idempotent
    by_method, by_function = bunny(), bunny()
    getattr(by_method, name)(**seeded(name, 5))
    nm_filters.apply_filter(by_function, name, **seeded(name, 5))
    assert state(by_method) == state(by_function)


# --- bad input ---------------------------------------------------------------------------

def wrong_type_values(param):
    return {"float": ["abc", [1.0], True], "int": ["abc", 1.5, True], "bool": ["yes", 1],
            "choice": [42, "no_such_choice"], "subset": [42, ["no_such_choice"], []],
            "point": ["abc", [1.0, 2.0]]}[param.kind]


def out_of_range_values(param):
    values = []
    if param.kind in ("float", "int"):
        if param.low is not None:
            values.append(param.low if param.low_open else param.low - 1)
        if param.high is not None:
            values.append(param.high if param.high_open else param.high + 1)
        if param.kind == "float":
            values += [float("nan"), float("inf")]
    return values


def bad_parameter_cases():
    for name in FILTERS:
        for param in get_spec(name).params:
            for value in wrong_type_values(param) + out_of_range_values(param):
                yield pytest.param(name, param.name, value, id=f"{name}-{param.name}-{value!r}")


@pytest.mark.parametrize("name,param,value", list(bad_parameter_cases()))
def test_bad_parameter_is_rejected_and_mesh_untouched(name, param, value):
    ms = sphere(2)
    before = (ms.mesh_number(), state(ms))
    with pytest.raises(ParameterError) as info:
        nm_filters.apply_filter(ms, name, **{param: value})
    assert info.value.filter_name == name and info.value.parameter == param
    assert name in str(info.value) and param in str(info.value)
    assert (ms.mesh_number(), state(ms)) == before


@pytest.mark.parametrize("name", FILTERS)
def test_unknown_parameter_is_rejected_with_a_suggestion(name):
    ms = sphere(2)
    before = state(ms)
    first = get_spec(name).params[0].name
    with pytest.raises(ParameterError, match="did you mean") as info:
        nm_filters.apply_filter(ms, name, **{first + "x": 1})
    assert info.value.parameter == first + "x"
    assert state(ms) == before


@pytest.mark.parametrize("name", FILTERS)
def test_empty_meshset_and_non_meshset_are_rejected(name):
    with pytest.raises(MeshError, match="empty"):
        nm_filters.apply_filter(pymeshlab.MeshSet(), name)
    with pytest.raises(MeshError, match="MeshSet"):
        get_spec(name).function("not a meshset")


@pytest.mark.parametrize("name", FILTERS)
def test_nan_coordinates_are_rejected(name):
    vertices = meshset.vertex_matrix(sphere(2))
    faces = meshset.face_matrix(sphere(2))
    vertices[5, 1] = np.nan
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertices, faces))
    before = ms.current_mesh().vertex_matrix().copy()
    with pytest.raises(MeshError, match="NaN"):
        nm_filters.apply_filter(ms, name)
    assert np.array_equal(ms.current_mesh().vertex_matrix(), before, equal_nan=True)


@pytest.mark.parametrize("name", FILTERS)
def test_point_cloud_gets_a_result_or_a_clear_error(name):
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(meshset.vertex_matrix(sphere(2))))   # no faces, no normals
    before = state(ms)
    try:
        nm_filters.apply_filter(ms, name, **seeded(name, 1))
    except NMFilterError as error:
        assert name in str(error)
        assert state(ms) == before
    else:
        assert not get_spec(name).requires_faces
        assert np.all(np.isfinite(ms.current_mesh().vertex_matrix()))


def test_point_cloud_without_normals_and_direction_normal():
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(meshset.vertex_matrix(sphere(2))))
    with pytest.raises(MeshError, match="direction") as info:
        nm_filters.apply_coord_noise_gaussian(ms, seed=1)
    assert info.value.parameter == "direction"
    nm_filters.apply_coord_noise_gaussian(ms, direction="random", unit="bbox_diag", seed=1)


def test_invalid_distribution_parameters():
    ms = sphere(2)
    cases = [("apply_coord_noise_gaussian", {"sigma": 0}), ("apply_coord_noise_gamma", {"shape": -1}),
             ("apply_coord_noise_uniform", {"low": 0.4, "high": 0.2}),
             ("apply_coord_noise_uniform", {"low": 0.2, "high": 0.2}),
             ("apply_coord_noise_impulsive", {"fraction": 1.5}), ("apply_coord_noise_student", {"df": 0}),
             ("apply_coord_noise_chi_squared", {"df": -2}), ("apply_coord_noise_fisher", {"dfd": 0}),
             ("apply_coord_noise_weibull", {"scale": -0.1}), ("apply_coord_noise_exponential", {"rate": 0})]
    for name, params in cases:
        with pytest.raises(ParameterError) as info:
            nm_filters.apply_filter(ms, name, **params)
        assert info.value.parameter in params


def test_unknown_filter_suggests_the_nearest_names():
    with pytest.raises(UnknownFilterError, match="apply_coord_noise_gaussian"):
        nm_filters.apply_filter(sphere(2), "apply_coord_noise_gausian")
    with pytest.raises(UnknownFilterError):
        nm_filters.filter_info("no_such_filter")


def test_pymeshlab_filters_run_through_apply_filter():
    ms = sphere(3)
    nm_filters.apply_filter(ms, "meshing_surface_subdivision_midpoint", iterations=1,
                            threshold=pymeshlab.PureValue(0))
    assert ms.current_mesh().face_number() == 4 * 1280
    with pytest.raises(ParameterError, match="no_such_parameter"):
        nm_filters.apply_filter(ms, "meshing_surface_subdivision_midpoint", no_such_parameter=1)


# ------------------------------------------------------------------ declared roles and levels

EXPECTED_ROLES = {"apply_coord_denoise_": "denoiser", "apply_coord_noise_": "noise",
                  "compute_scalar_": "classification", "compute_selection_": "selection",
                  "generate_": "generator", "meshing_remove_": "removal"}


@pytest.mark.parametrize("name", FILTERS)
def test_every_filter_declares_its_role_and_the_noise_roles_their_levels(name):
    spec = get_spec(name)
    assert spec.role in registry.ROLES
    assert nm_filters.filter_info(name)["role"] == spec.role
    # today's filters follow pymeshlab's naming; the role is declared, not read from it
    assert spec.role == next(role for prefix, role in EXPECTED_ROLES.items() if name.startswith(prefix))
    assert (spec.levels is not None) == (spec.role in registry.NOISE_ROLES)


def test_the_noise_and_removal_questions_read_the_declared_role(monkeypatch):
    from nm_filters import severity
    spec = get_spec("meshing_remove_random_faces")
    monkeypatch.setattr(spec, "role", "selection")
    assert not severity.is_noise_filter(spec.name) and not severity.is_removal_filter(spec.name)
    monkeypatch.setattr(get_spec("compute_selection_random_faces"), "role", "removal")
    assert severity.is_removal_filter("compute_selection_random_faces")


@pytest.mark.parametrize("role, levels, message", [
    ("noisy", None, "role 'noisy' is not one of noise, removal"),
    ("noise", None, "a noise filter needs severity levels"),
    ("selection", registry.Levels(amount=[1, 2, 3, 4, 5]), "a selection filter has no severity levels"),
    ("removal", {1: {}, 2: {}}, "severity levels must be 1 to 5"),
])
def test_register_refuses_a_wrong_role_or_levels(role, levels, message):
    with pytest.raises(ValueError, match=message):
        registry.register("meshing_remove_example_wrong", category="example", role=role, levels=levels,
                          params=[registry.Float("amount", 1.0, "Amount.", low=0)])
    assert not registry.is_nm_filter("meshing_remove_example_wrong")


def test_register_refuses_a_level_that_is_no_valid_parameter_set():
    declare = registry.register("apply_coord_noise_example_wrong", category="example", role="noise",
                                levels=registry.Levels(amount=[1, 2, 3, 4, -5]),
                                params=[registry.Float("amount", 1.0, "Amount.", low=0)])
    with pytest.raises(ParameterError, match="parameter 'amount': -5.0 is out of range"):
        declare(lambda ms, *, amount: None)
    assert not registry.is_nm_filter("apply_coord_noise_example_wrong")


def test_only_a_generator_spreads_its_record_over_the_meshes_it_names(monkeypatch):
    """The further outputs (registry.GENERATED_MESHES) belong to the generator role."""
    spec = get_spec("apply_coord_noise_gaussian")
    impl = spec.impl
    monkeypatch.setattr(spec, "impl", lambda ms, **call: {**(impl(ms, **call) or {}),
                                                          registry.GENERATED_MESHES: [0, 1]})
    ms = sphere(2)
    ms.create_sphere(subdiv=1)   # mesh 1, current
    nm_filters.apply_coord_noise_gaussian(ms, seed=1)
    assert len(nm_filters.history(ms)) == 1
    ms.set_current_mesh(0)
    assert nm_filters.history(ms) == []


@pytest.mark.parametrize("name", FILTERS)
def test_parameter_help_carries_no_benchmark_figures(name):
    """``describe`` shows what a parameter means; the measurements behind a default (ratios
    such as 1.26×, series such as 5 / 9 / 18) belong in the docs the text points to."""
    import re
    for p in get_spec(name).params:
        assert not re.search(r"\d×|\d+ / \d+ / \d", p.doc), (p.name, p.doc)


#: the categories whose filters must be flat in memory in one process (issue 19)
FLAT_CATEGORIES = ("node", "topology", "patch", "sensor", "denoise")


def flat_cases():
    for name in [n for c in FLAT_CATEGORIES for n in nm_filters.list_filters(c)]:
        has_probability = any(p.name == "probability" for p in get_spec(name).params)
        yield from ((name, p) for p in ((0.05, 0.5) if has_probability else (None,)))


@pytest.mark.parametrize("name,probability", list(flat_cases()))
def test_no_custom_attribute_is_made_on_the_users_mesh(name, probability, monkeypatch):
    """pymeshlab never frees a custom attribute: a filter that made one would grow a process
    that loops over fresh meshes. Every call that makes one is watched while the filter runs
    on the bunny with masks of thousands of runs (random probabilities, several seeds)."""
    made = []
    for method in ("add_vertex_custom_scalar_attribute", "add_face_custom_scalar_attribute",
                   "add_vertex_custom_point_attribute", "add_face_custom_point_attribute"):
        original = getattr(pymeshlab.Mesh, method)
        monkeypatch.setattr(pymeshlab.Mesh, method, lambda self, *a, _o=original, _m=method, **k:
                            (made.append(_m), _o(self, *a, **k))[1])
    for method in [m for m in dir(pymeshlab.MeshSet) if m.startswith("compute_new_custom_")]:
        original = getattr(pymeshlab.MeshSet, method)
        monkeypatch.setattr(pymeshlab.MeshSet, method, lambda self, *a, _o=original, _m=method, **k:
                            (made.append(_m), _o(self, *a, **k))[1])
    params = {} if probability is None else {"probability": probability}
    for seed in (1, 2):
        ms = bunny()
        nm_filters.apply_filter(ms, name, **params, **seeded(name, seed))
        nm_filters.ground_truth(ms)
    assert made == []


def test_the_discovery_skips_the_filters_helper_modules(tmp_path, monkeypatch):
    """Helpers of the filters sit beside them in filters/ as ``_name.py``: the discovery
    imports the filter modules only (a filter module imports the helpers it uses)."""
    from nm_filters.registry import catalogue
    package = tmp_path / "nm_test_discovered_filters"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "shift.py").write_text("")
    (package / "_helpers.py").write_text("raise ImportError('the discovery imported a helper module')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(catalogue, "FILTER_PACKAGE", package.name)
    monkeypatch.setattr(catalogue, "_loaded", False)
    catalogue._load_filters()
    assert f"{package.name}.shift" in sys.modules and f"{package.name}._helpers" not in sys.modules
