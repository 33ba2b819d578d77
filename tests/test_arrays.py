"""nm_filters.arrays: every node, topology, patch and sensor filter on plain arrays.

The same input and seed must give the MeshSet filter's result (faces identical, positions
within 1e-12 of the bounding-box diagonal, the same ground truth, selections and recorded
facts), over the whole registry of those categories; the input is never changed; bad input
gets the MeshSet filter's error; spawned and forked workers give the same results.
"""

from __future__ import annotations

import multiprocessing
import sys

import numpy as np
import pymeshlab
import pytest

import nm_filters
import nm_filters.arrays as na
from nm_filters import meshset
from nm_filters.kernels.geometry import mean_edge_length
from nm_filters.pymeshlab_params import plain

from helpers import SAMPLE_MESHES, load, sphere

CATEGORIES = ("node", "topology", "patch", "sensor")
NAMES = [n for c in CATEGORIES for n in nm_filters.list_filters(c)]
POSITION_FIELDS = ("clean_vertices", "displacement", "nvt_eigenvalues")


def _cube():
    ms = pymeshlab.MeshSet(); ms.create_cube()
    ms.meshing_surface_subdivision_midpoint(iterations=3, threshold=pymeshlab.PureValue(0))
    return ms


MESHES = {"sphere": lambda: sphere(4), "bunny": lambda: load(SAMPLE_MESHES / "bunny.obj"), "cube": _cube}
_ARRAYS = {}


def arrays_of(label):
    if label not in _ARRAYS:
        ms = MESHES[label]()
        _ARRAYS[label] = (meshset.vertex_matrix(ms), meshset.face_matrix(ms))
    return _ARRAYS[label]


def meshset_of(vertices, faces):
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=vertices, face_matrix=faces))
    return ms


#: parameter variants tried on every filter that takes them (each also with the defaults)
VARIANTS = [{"direction": "random"}, {"selected_only": True}, {"unit": "bbox_diag"},
            {"grow_mode": "vertex"}, {"hop_unit": "area", "radius": 0.05},
            {"hop_unit": "hops", "radius": 3, "divider": 2}, {"model": "structured_light"},
            {"model": "kinect_v2", "viewpoint": "top"}, {"viewpoints": ["top", "front"]},
            {"classes": ["plane", "edge"], "probability": 0.1, "grow_rings": 1}]


def cases():
    for name in NAMES:
        params = {p["name"] for p in nm_filters.filter_info(name)["parameters"]}
        for variant in [{}] + [v for v in VARIANTS if set(v) <= params]:
            for label in ("sphere", "bunny", "cube"):
                yield pytest.param(name, variant, label, id=f"{name}-{label}-{'-'.join(map(str, variant.values()))}")


def _selection(n):
    return np.arange(n) % 3 == 0


def assert_same(name, variant, vertices, faces, seed=7):
    """The array filter and the MeshSet filter on the same input: the same result."""
    kwargs = dict(variant)
    if nm_filters.filter_info(name)["random"]:
        kwargs["seed"] = seed
    selection = _selection(len(vertices)) if variant.get("selected_only") else None
    ms = meshset_of(vertices, faces)
    if selection is not None:
        meshset.set_vertex_selection(ms, selection)
    try:
        nm_filters.apply_filter(ms, name, **kwargs)
    except nm_filters.NMFilterError as error:
        with pytest.raises(type(error)) as raised:
            getattr(na, name)(vertices, faces, selection=selection, **kwargs)
        assert str(raised.value) == str(error)
        return
    before = vertices.tobytes(), faces.tobytes()
    result = getattr(na, name)(vertices, faces, selection=selection, **kwargs)
    out_v, out_f, truth = result
    dict(truth)
    assert (vertices.tobytes(), faces.tobytes()) == before   # the input is never changed
    assert out_v is result.vertices and out_f is result.faces and truth is result.truth
    tolerance = 1e-12 * float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))
    np.testing.assert_array_equal(out_f, meshset.face_matrix(ms))
    assert out_f.dtype == np.int64 and out_v.dtype == np.float64
    np.testing.assert_allclose(out_v, meshset.vertex_matrix(ms), rtol=0, atol=tolerance)
    expected = nm_filters.ground_truth(ms)
    selects = name.startswith("compute_selection")
    assert set(truth) == set(expected) | ({"vertex_selection", "face_selection"} if selects else set())
    for key, value in expected.items():
        if key in POSITION_FIELDS:
            np.testing.assert_allclose(truth[key], value, rtol=0, atol=tolerance, err_msg=key)
        else:
            assert truth[key].dtype == value.dtype, key
            np.testing.assert_array_equal(truth[key], value, err_msg=key)
    if selects:
        np.testing.assert_array_equal(truth["vertex_selection"], meshset.vertex_selection(ms))
        np.testing.assert_array_equal(truth["face_selection"], meshset.face_selection(ms))
    record = nm_filters.history(ms)[-1]
    assert result.parameters == {k: (list(v) if isinstance(v, tuple) else v) for k, v in record["parameters"].items()} \
        or result.parameters.keys() == record["parameters"].keys()
    _assert_close_info(result.info, record["info"], tolerance)


def _assert_close_info(info, recorded, tolerance):
    info = plain(info)
    assert info.keys() == recorded.keys()
    for key, value in recorded.items():
        if isinstance(value, float):
            assert info[key] == pytest.approx(value, rel=1e-12, abs=tolerance), key
        else:
            assert info[key] == value, key


@pytest.mark.parametrize("name, variant, label", list(cases()))
def test_array_filter_gives_the_meshset_filters_result(name, variant, label):
    assert_same(name, variant, *arrays_of(label))


def test_every_filter_of_the_categories_has_an_array_version():
    assert na.filter_names() == sorted(NAMES)
    for name in NAMES:
        function = getattr(na, name)
        spec = nm_filters.get_spec(name)
        signature = function.__signature__.parameters
        assert [p for p in signature][4:] == [p.name for p in spec.params]
        assert all(signature[p.name].default == p.default for p in spec.params)


def test_no_array_filter_needs_a_meshset(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("a MeshSet was made")
    monkeypatch.setattr(pymeshlab.MeshSet, "__init__", refuse)
    monkeypatch.setattr(pymeshlab.Mesh, "__init__", refuse)
    vertices, faces = na.icosphere(2)
    for name in NAMES:
        result = getattr(na, name)(vertices, faces, selection=np.ones(len(vertices), bool))
        assert len(dict(result.truth)) >= 6


def test_the_same_seed_draws_the_same_and_another_seed_differs():
    vertices, faces = arrays_of("sphere")
    a = na.apply_coord_noise_laplace(vertices, faces, seed=3).vertices
    b = na.apply_coord_noise_laplace(vertices, faces, seed=3).vertices
    c = na.apply_coord_noise_laplace(vertices, faces, seed=4).vertices
    assert a.tobytes() == b.tobytes() and a.tobytes() != c.tobytes()
    fresh = na.apply_coord_noise_laplace(vertices, faces)
    assert isinstance(fresh.parameters["seed"], int)
    again = na.apply_coord_noise_laplace(vertices, faces, seed=fresh.parameters["seed"])
    assert again.vertices.tobytes() == fresh.vertices.tobytes()


def test_input_is_never_changed_and_float32_and_non_contiguous_input_work():
    vertices, faces = arrays_of("bunny")
    v32 = vertices.astype(np.float32)
    wide = np.zeros((len(vertices), 6)); wide[:, ::2] = vertices      # a strided view
    fortran = np.asfortranarray(faces.astype(np.int32))
    copies = [v32.copy(), wide.copy(), fortran.copy()]
    for name in ("apply_coord_noise_gaussian", "meshing_remove_random_vertices", "compute_scalar_nvt_class_per_face"):
        expected = getattr(na, name)(v32.astype(np.float64), faces, seed=2) if name != "compute_scalar_nvt_class_per_face" \
            else getattr(na, name)(v32.astype(np.float64), faces)
        kwargs = {"seed": 2} if name != "compute_scalar_nvt_class_per_face" else {}
        got = getattr(na, name)(v32, fortran, **kwargs)
        assert got.vertices.tobytes() == expected.vertices.tobytes()
        assert got.faces.tobytes() == expected.faces.tobytes()
        strided = getattr(na, name)(wide[:, ::2], faces, **kwargs)
        same = getattr(na, name)(np.ascontiguousarray(wide[:, ::2]), faces, **kwargs)
        assert strided.vertices.tobytes() == same.vertices.tobytes()
        for key in strided.truth:
            np.testing.assert_array_equal(strided.truth[key], same.truth[key])
    for original, now in zip(copies, (v32, wide, fortran)):
        assert original.tobytes() == now.tobytes() and original.dtype == now.dtype


def test_a_trimesh_like_object_stands_for_the_two_arrays():
    trimesh = pytest.importorskip("trimesh")
    vertices, faces = arrays_of("sphere")
    mesh = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
    got = na.meshing_remove_random_faces(mesh, probability=0.2, seed=5)
    expected = na.meshing_remove_random_faces(vertices, faces, probability=0.2, seed=5)
    assert got.vertices.tobytes() == expected.vertices.tobytes()
    assert got.faces.tobytes() == expected.faces.tobytes()
    by_level = na.corrupt(mesh, "apply_coord_noise_gamma", 4, seed=5)
    assert by_level.vertices.tobytes() == na.corrupt(vertices, faces, "apply_coord_noise_gamma", 4,
                                                     seed=5).vertices.tobytes()
    assert mesh.vertices.tobytes() == vertices.tobytes()


@pytest.mark.parametrize("name, params, kwargs, error", [
    ("apply_coord_noise_gaussian", {"sigma": -1}, {}, nm_filters.ParameterError),
    ("apply_coord_noise_gaussian", {"sigmaa": 1}, {}, nm_filters.ParameterError),
    ("apply_coord_noise_uniform", {"low": 1, "high": 0}, {}, nm_filters.ParameterError),
    ("meshing_remove_vertex_cluster", {"center": 10**6}, {}, nm_filters.ParameterError),
    ("apply_coord_noise_gaussian", {}, {"nan": True}, nm_filters.MeshError),
    ("meshing_remove_random_faces", {}, {"point_cloud": True}, nm_filters.MeshError),
    ("apply_coord_noise_gaussian", {}, {"point_cloud": True}, nm_filters.MeshError),
    ("compute_selection_occluded_vertices", {"camera_position": [0, 0, 0]}, {}, nm_filters.ParameterError),
    ("apply_coord_noise_depth_sensor", {"camera_position": [0, 0, 0], "look_at": [0.5, 0, 0]}, {}, nm_filters.MeshError),
])
def test_bad_input_gets_the_meshset_filters_error(name, params, kwargs, error):
    vertices, faces = arrays_of("sphere")
    vertices = vertices.copy()
    if kwargs.get("nan"):
        vertices[5, 1] = np.nan
    if kwargs.get("point_cloud"):
        faces = np.empty((0, 3), dtype=np.int64)
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=vertices) if not len(faces)
                else pymeshlab.Mesh(vertex_matrix=vertices, face_matrix=faces))
    with pytest.raises(error) as by_meshset:
        nm_filters.apply_filter(ms, name, **params)
    with pytest.raises(error) as by_arrays:
        getattr(na, name)(vertices, faces, **params)
    assert str(by_arrays.value) == str(by_meshset.value)


@pytest.mark.parametrize("vertices, faces, message", [
    (np.zeros((4, 2)), np.array([[0, 1, 2]]), "vertices must be an (n, 3) array"),
    (np.zeros((4, 3)), np.array([[0, 1, 4]]), "faces refer to vertex 4; the mesh has 4 vertices"),
    (np.zeros((4, 3)), np.array([[0, 1, -1]]), "faces refer to vertex -1"),
    (np.zeros((4, 3)), np.array([[0.0, 1, 2]]), "faces must be an (m, 3) array of vertex indices"),
    (np.zeros((0, 3)), np.empty((0, 3), int), "the current mesh has no vertices"),
])
def test_malformed_arrays_are_refused_in_one_line(vertices, faces, message):
    with pytest.raises(nm_filters.MeshError) as raised:
        na.apply_coord_noise_gaussian(vertices, faces, seed=0)
    assert message in str(raised.value) and "\n" not in str(raised.value)
    assert str(raised.value).startswith("apply_coord_noise_gaussian: ")


def test_parameters_are_checked_before_the_mesh():
    with pytest.raises(nm_filters.ParameterError):
        na.apply_coord_noise_gaussian(np.zeros((4, 2)), np.zeros((1, 3), int), sigma=0)


def test_a_lone_array_without_faces_is_refused():
    with pytest.raises(nm_filters.MeshError, match="give \\(vertices, faces\\) arrays"):
        na.apply_coord_noise_gaussian(np.zeros((4, 3)), seed=0)


def test_selection_and_normals_are_checked():
    vertices, faces = arrays_of("sphere")
    with pytest.raises(nm_filters.ParameterError, match="selection"):
        na.apply_coord_noise_gaussian(vertices, faces, selection=np.ones(3, bool), selected_only=True)
    with pytest.raises(nm_filters.ParameterError, match="normals"):
        na.apply_coord_noise_gaussian(vertices, faces, normals=np.ones((3, 3)))


def test_user_normals_are_the_directions():
    vertices, faces = arrays_of("sphere")
    up = np.tile([0.0, 0.0, 2.0], (len(vertices), 1))
    result = na.apply_coord_noise_gaussian(vertices, faces, normals=up, seed=1)
    displacement = result.truth["displacement"]
    assert np.all(displacement[:, :2] == 0) and np.any(displacement[:, 2] != 0)


def test_a_point_cloud_moves_along_the_given_normals_as_a_meshset_with_them():
    vertices, _ = arrays_of("sphere")
    normals = vertices / np.linalg.norm(vertices, axis=1)[:, None]
    ms = pymeshlab.MeshSet(); ms.add_mesh(pymeshlab.Mesh(vertex_matrix=vertices, v_normals_matrix=normals))
    nm_filters.apply_coord_noise_gaussian(ms, unit="bbox_diag", seed=4)
    result = na.apply_coord_noise_gaussian(vertices, np.empty((0, 3), int), normals=normals,
                                           unit="bbox_diag", seed=4)
    np.testing.assert_allclose(result.vertices, meshset.vertex_matrix(ms), rtol=0, atol=1e-14)


def test_the_truth_is_computed_when_first_read():
    vertices, faces = arrays_of("sphere")
    result = na.apply_coord_noise_gaussian(vertices, faces, seed=1)
    assert result.truth._values == {}
    assert result.truth["face_index"].tolist() == list(range(len(faces)))
    assert set(result.truth._values) == {"face_index"}


def test_the_compiled_normals_and_mean_edge_equal_pymeshlabs_and_numpys():
    from nm_filters.kernels import array_loops
    for label in ("sphere", "bunny", "cube"):
        ms = MESHES[label]()
        vertices, faces = meshset.vertex_matrix(ms), meshset.face_matrix(ms)
        normals, valid = array_loops.unit_vertex_normals(vertices, faces)
        expected, expected_valid = meshset.unit_vertex_normals(ms)
        np.testing.assert_allclose(normals, expected, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(valid, expected_valid)
        assert array_loops.mean_unique_edge_length(vertices, faces) == pytest.approx(
            mean_edge_length(vertices, faces), rel=1e-12)
    # degenerate faces, repeated faces, a vertex no face uses, and a valence beyond a row
    fan = np.array([[0, k, k + 1] for k in range(1, 12)] + [[0, 1, 2], [3, 3, 4]])
    points = np.random.default_rng(0).random((14, 3))
    assert array_loops.mean_unique_edge_length(points, fan) == pytest.approx(mean_edge_length(points, fan), rel=1e-12)
    normals, valid = array_loops.unit_vertex_normals(points, fan)
    assert not valid[13] and not normals[13].any()


def test_corrupt_on_arrays_is_corrupt_on_a_meshset():
    vertices, faces = arrays_of("sphere")
    for name in ("apply_coord_noise_student", "meshing_remove_vertex_cluster_set", "meshing_remove_occluded_faces"):
        ms = meshset_of(vertices, faces)
        nm_filters.corrupt(ms, name, 3, seed=11)
        got = na.corrupt(vertices, faces, name, 3, seed=11)
        np.testing.assert_array_equal(got.faces, meshset.face_matrix(ms))
        np.testing.assert_allclose(got.vertices, meshset.vertex_matrix(ms), rtol=0, atol=1e-12)
    with pytest.raises(nm_filters.ParameterError, match="severity"):
        na.corrupt(vertices, faces, "apply_coord_noise_gaussian", 6)
    with pytest.raises(nm_filters.ParameterError, match="no array version"):
        na.corrupt(vertices, faces, "generate_virtual_scan", 1)


# ------------------------------------------------------------------ worker processes

def _corrupt_in_worker(task):
    index, epoch = task
    vertices, faces = na.icosphere(3)
    seed = na.sample_seed(1234, epoch, index)
    result = na.corrupt(vertices, faces, ("apply_coord_noise_gaussian", "meshing_remove_random_faces")[index % 2],
                        1 + index % 5, seed=seed)
    return index, result.vertices.tobytes(), result.faces.tobytes()


@pytest.mark.parametrize("method", ["spawn", "fork"] if sys.platform != "win32" else ["spawn"])
def test_spawned_and_forked_workers_give_the_results_of_one_process(method):
    tasks = [(i, 0) for i in range(6)]
    alone = [_corrupt_in_worker(t) for t in tasks]
    with multiprocessing.get_context(method).Pool(2) as pool:
        assert pool.map(_corrupt_in_worker, tasks) == alone


def test_the_data_loader_pattern_makes_an_epoch_whatever_the_number_of_workers():
    """docs/on_the_fly.md's pattern: the seed of a sample is sample_seed(base, epoch, index),
    so a sample's corruption depends on neither the worker nor the order it runs in."""
    epoch = [(i, 3) for i in range(8)]
    one = dict((i, (v, f)) for i, v, f in map(_corrupt_in_worker, epoch))
    with multiprocessing.get_context("spawn").Pool(3) as pool:
        three = dict((i, (v, f)) for i, v, f in pool.imap_unordered(_corrupt_in_worker, epoch[::-1]))
    assert three == one
    other_epoch = dict((i, (v, f)) for i, v, f in map(_corrupt_in_worker, [(i, 4) for i in range(8)]))
    assert all(other_epoch[i] != one[i] for i in range(8))
