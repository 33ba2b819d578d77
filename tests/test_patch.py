"""Patch noise: NVT face classes, patch selection and removal (issue 4)."""

from __future__ import annotations

import numpy as np
import pymeshlab
import pytest
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

import nm_filters
from nm_filters import meshset
from nm_filters.errors import MeshError, ParameterError
from nm_filters.kernels import patch as nvt
from nm_filters.kernels.geometry import mean_edge_length

from helpers import load, shared_file, sphere

CLASSIFY = nm_filters.compute_scalar_nvt_class_per_face
SELECT = nm_filters.compute_selection_patch_by_nvt_class
REMOVE = nm_filters.meshing_remove_nvt_patches


def cube(iterations: int = 4) -> pymeshlab.MeshSet:
    """The unit cube [-0.5, 0.5]³, midpoint-subdivided (iterations=4: 3072 faces)."""
    ms = pymeshlab.MeshSet()
    ms.create_cube()
    ms.meshing_surface_subdivision_midpoint(iterations=iterations, threshold=pymeshlab.PureValue(0))
    return ms


def from_arrays(vertices, faces) -> pymeshlab.MeshSet:
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=np.asarray(vertices, float), face_matrix=np.asarray(faces)))
    return ms


def grid(n: int = 30) -> tuple[np.ndarray, np.ndarray]:
    ms = pymeshlab.MeshSet()
    ms.create_grid(numvertx=n, numverty=n, absscalex=1.0, absscaley=1.0)
    return ms.current_mesh().vertex_matrix().copy(), ms.current_mesh().face_matrix().copy()


def classes(ms) -> np.ndarray:
    return nm_filters.ground_truth(ms)["nvt_class"]


def shares(codes) -> np.ndarray:
    return np.bincount(codes, minlength=5)[1:] / len(codes)


# --- classes on meshes whose answer is known -------------------------------------------

def test_flat_plane_is_all_plane():
    ms = from_arrays(*grid(30))
    CLASSIFY(ms)
    gt = nm_filters.ground_truth(ms)
    assert (gt["nvt_class"] == nvt.PLANE).all()
    np.testing.assert_allclose(gt["nvt_eigenvalues"], np.tile([1.0, 0, 0], (len(gt["nvt_class"]), 1)), atol=1e-9)


def test_fine_sphere_is_plane_and_class_goes_to_quality_and_ground_truth():
    ms = sphere(5)
    CLASSIFY(ms)
    mesh = ms.current_mesh()
    codes = classes(ms)
    assert codes.shape == (20480,) and (codes == nvt.PLANE).all()
    np.testing.assert_array_equal(mesh.face_scalar_array(), codes)
    ev = nm_filters.ground_truth(ms)["nvt_eigenvalues"]
    assert np.all(ev[:, 0] >= ev[:, 1]) and np.all(ev[:, 1] >= ev[:, 2]) and np.all(ev[:, 2] >= 0)
    np.testing.assert_allclose(np.linalg.norm(ev, axis=1), 1.0)
    info = nm_filters.history(ms)[-1]["info"]
    assert info["class_counts"] == {"plane": 20480, "edge": 0, "corner": 0, "transitional": 0}


NVT_ATTRIBUTES = ("nm_nvt_class", "nm_nvt_l1", "nm_nvt_l2", "nm_nvt_l3")


def test_classification_makes_no_attribute_and_the_opt_in_writes_the_four(bunny_path):
    """pymeshlab never frees a custom attribute: the classes stay in the record (exact face
    quality by selections, no attribute) until ``write_ground_truth_attributes`` asks."""
    ms = load(bunny_path)
    selected = np.zeros(ms.current_mesh().face_number(), dtype=bool)
    selected[::7] = True
    meshset.set_face_selection(ms, selected)
    normals = ms.current_mesh().vertex_normal_matrix().copy()
    CLASSIFY(ms)
    mesh = ms.current_mesh()
    assert all(meshset.face_attribute(ms, name) is None for name in NVT_ATTRIBUTES)
    gt = nm_filters.ground_truth(ms)
    assert set(np.unique(gt["nvt_class"]).tolist()) == {1, 2, 3, 4}   # every class: both selection bits
    np.testing.assert_array_equal(mesh.face_scalar_array(), gt["nvt_class"])
    np.testing.assert_array_equal(meshset.face_selection(ms), selected)   # given back as it was
    assert meshset.vertex_selection(ms).sum() == 0
    np.testing.assert_array_equal(mesh.vertex_normal_matrix(), normals)
    nm_filters.write_ground_truth_attributes(ms)
    np.testing.assert_array_equal(meshset.face_attribute(ms, "nm_nvt_class"), gt["nvt_class"])
    np.testing.assert_array_equal(np.column_stack([meshset.face_attribute(ms, n) for n in NVT_ATTRIBUTES[1:]]),
                                  gt["nvt_eigenvalues"])
    after = nm_filters.ground_truth(ms)
    for key in ("nvt_class", "nvt_eigenvalues"):
        np.testing.assert_array_equal(after[key], gt[key])


def test_classes_follow_removals_in_the_record_and_through_pymeshlab_steps(bunny_path):
    ms = load(bunny_path)
    CLASSIFY(ms)
    gt = nm_filters.ground_truth(ms)
    nm_filters.meshing_remove_random_faces(ms, probability=0.3, seed=3)
    kept = nm_filters.ground_truth(ms)
    survivors = kept["face_index"]
    np.testing.assert_array_equal(kept["nvt_class"], gt["nvt_class"][survivors])
    np.testing.assert_array_equal(kept["nvt_eigenvalues"], gt["nvt_eigenvalues"][survivors])
    assert meshset.face_attribute(ms, "nm_nvt_class") is None
    nm_filters.apply_filter(ms, "meshing_isotropic_explicit_remeshing", iterations=1)   # into attributes
    remeshed = nm_filters.ground_truth(ms)
    old = remeshed["face_index"] >= 0
    assert len(old) != len(survivors) and old.all()   # the remesher's faces inherit both
    np.testing.assert_array_equal(remeshed["nvt_class"][old], gt["nvt_class"][remeshed["face_index"][old]])
    CLASSIFY(ms, c1=0.0)   # classified again with the ground truth in the mesh: overwritten
    assert (classes(ms) != nvt.PLANE).all()
    np.testing.assert_array_equal(meshset.face_attribute(ms, "nm_nvt_class"), classes(ms))


def _cube_regions(ms):
    vertices = ms.current_mesh().vertex_matrix()
    faces = ms.current_mesh().face_matrix()
    length = mean_edge_length(vertices, faces)
    on_boundary = np.isclose(np.abs(vertices), 0.5).sum(axis=1)  # 1 face, 2 edge, 3 corner
    touches = on_boundary[faces].max(axis=1)
    gaps = np.sort(0.5 - np.abs(vertices[faces].mean(axis=1)), axis=1) / length
    return touches, gaps[:, 1], np.linalg.norm(gaps[:, 1:], axis=1)


def test_cube_corners_corner_flat_parts_plane_sharp_edges_not_plane():
    ms = cube(4)
    CLASSIFY(ms)
    gt = nm_filters.ground_truth(ms)
    codes, ev = gt["nvt_class"], gt["nvt_eigenvalues"]
    touches, to_edge, to_corner = _cube_regions(ms)
    corner_faces = touches == 3
    edge_faces = (touches == 2) & (to_corner > 4)
    far = to_edge > 3
    assert corner_faces.sum() == 36 and edge_faces.sum() == 336 and far.sum() == 972
    assert (codes[corner_faces] == nvt.CORNER).all()
    assert (codes[far] == nvt.PLANE).all()
    # A 90° crease has a strong second eigenvalue (λ2 > c3) as an Edge should, but the voted
    # normals of faces offset along the crease also give λ3 = 0.065-0.13 > c5: with the original's
    # voting and thresholds sharp creases are Corner (docs/patch_noise.md; checked by hand below).
    assert (ev[edge_faces, 1] > 0.01).all()
    assert (codes[edge_faces] == nvt.CORNER).all()


def _direct_eigenvalues(vertices, faces, face, sigma, rings=2):
    """The normalised NVT eigenvalues of one face, straight from the DESIGN.md formulas
    (independent of nm_filters.kernels.patch): ring = faces sharing a vertex, centre excluded,
    n′ = n − 2(n·ĉ′)ĉ′, μ = (a_j / a_max)·exp(−‖c′‖/σ)."""
    corners = vertices[faces]
    centroids = corners.mean(axis=1)
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    area = 0.5 * np.linalg.norm(cross, axis=1)
    normals = cross / np.linalg.norm(cross, axis=1, keepdims=True)
    patch = np.zeros(len(faces), dtype=bool)
    patch[face] = True
    for _ in range(rings):
        patch = np.isin(faces, faces[patch]).any(axis=1)
    patch[face] = False
    offset = centroids[patch] - centroids[face]
    distance = np.linalg.norm(offset, axis=1)
    direction = offset / distance[:, None]
    voted = normals[patch] - 2 * np.sum(normals[patch] * direction, axis=1)[:, None] * direction
    weight = area[patch] / area[patch].max() * np.exp(-distance / sigma)
    values = np.sort(np.linalg.eigvalsh((weight[:, None, None] * voted[:, :, None] * voted[:, None, :]).sum(0)))[::-1]
    return values / np.linalg.norm(values)


# The four kinds of face along a cube edge on a midpoint-subdivided cube, default σ = 0.5ℓ:
# (λ1, λ2, λ3) by hand; docs/patch_noise.md.
CUBE_EDGE_EIGENVALUES = [(0.954109, 0.268610, 0.132383), (0.958797, 0.276628, 0.064698),
                         (0.986694, 0.144034, 0.075425), (0.989483, 0.125194, 0.072462)]


def test_cube_edge_tensor_by_hand_equals_the_kernel_and_no_sigma_makes_all_of_it_edge():
    ms = cube(4)
    vertices, faces = ms.current_mesh().vertex_matrix(), ms.current_mesh().face_matrix()
    length = mean_edge_length(vertices, faces)
    touches, _, to_corner = _cube_regions(ms)
    edge_faces = np.flatnonzero((touches == 2) & (to_corner > 4))
    kernel = nvt.nvt_eigenvalues(vertices, faces, sigma=0.5 * length)
    kinds, first = np.unique(kernel[edge_faces].round(6), axis=0, return_index=True)
    np.testing.assert_allclose(kinds, sorted(CUBE_EDGE_EIGENVALUES), atol=1e-6)
    for face in edge_faces[first]:
        np.testing.assert_allclose(_direct_eigenvalues(vertices, faces, face, 0.5 * length), kernel[face],
                                   atol=1e-12)
    # no σ makes them all Edge: at most 3 of the 4 kinds (σ ≈ 0.1ℓ), below that they turn Plane
    edge_share = {sigma: np.mean(nvt.classify_eigenvalues(nvt.nvt_eigenvalues(
        vertices, faces, sigma=sigma * length))[edge_faces] == nvt.EDGE)
        for sigma in (0.05, 0.1, 0.12, 0.2, 0.5, 2.0, 20.0)}
    assert edge_share == {0.05: 0.25, 0.1: 0.75, 0.12: 0.75, 0.2: 0.0, 0.5: 0.0, 2.0: 0.0, 20.0: 0.0}


def test_mild_crease_is_edge():
    vertices, faces = grid(41)
    x0 = vertices[np.argmin(np.abs(vertices[:, 0] - vertices[:, 0].mean())), 0]
    vertices[:, 2] = np.tan(np.radians(13)) * np.abs(vertices[:, 0] - x0)  # 26° between the normals
    ms = from_arrays(vertices, faces)
    centroids = vertices[faces].mean(axis=1)
    length = mean_edge_length(vertices, faces)
    on_crease = np.isclose(vertices[faces][:, :, 0], x0).any(axis=1)
    on_crease &= (centroids[:, 1] > 3 * length) & (centroids[:, 1] < 1 - 3 * length)
    CLASSIFY(ms, sigma=1.0)
    codes = classes(ms)
    assert on_crease.sum() == 132 and (codes[on_crease] == nvt.EDGE).all()
    assert (codes[np.abs(centroids[:, 0] - x0) > 3 * length] == nvt.PLANE).all()
    CLASSIFY(ms)  # default σ = 0.5ℓ: λ3 is nearer c4, half the crease faces are Transitional
    codes = classes(ms)
    assert np.isin(codes[on_crease], [nvt.EDGE, nvt.TRANSITIONAL]).all()
    assert (codes[on_crease] == nvt.EDGE).mean() == pytest.approx(0.5, abs=0.05)


# --- real meshes -------------------------------------------------------------------------

# Class shares (plane, edge, corner, transitional) with the defaults; docs/patch_noise.md.
DOCUMENTED_SHARES = {
    "block": (0.5337, 0.0264, 0.2046, 0.2353),
    "fandisk": (0.5673, 0.0235, 0.2047, 0.2045),
}


@pytest.mark.parametrize("name", sorted(DOCUMENTED_SHARES))
def test_class_shares_on_real_meshes_are_documented_and_stable(name):
    path = shared_file(f"meshes/{name}.obj")
    first, second = load(path), load(path)
    CLASSIFY(first)
    CLASSIFY(second)
    codes = classes(first)
    np.testing.assert_array_equal(codes, classes(second))
    assert nm_filters.ground_truth(first)["nvt_eigenvalues"].tobytes() == \
        nm_filters.ground_truth(second)["nvt_eigenvalues"].tobytes()
    np.testing.assert_allclose(shares(codes), DOCUMENTED_SHARES[name], atol=5e-4)


def _cnr_transform(clean, reference):
    """Scale s and shift t with s·clean + t ≈ reference (bbox guess, then least squares)."""
    scale = np.median((np.ptp(reference, axis=0) / np.ptp(clean, axis=0)))
    shift = reference.min(axis=0) - scale * clean.min(axis=0)
    distance, index = cKDTree(reference).query(scale * clean + shift)
    ok = distance < 0.01 * np.ptp(reference)
    design = np.column_stack([clean[ok].ravel(), np.tile(np.eye(3), (ok.sum(), 1))])
    solution = np.linalg.lstsq(design, reference[index[ok]].ravel(), rcond=None)[0]
    return solution[0], solution[1:]


def test_overlap_with_the_originals_patch_noise_on_sharp_sphere():
    clean = load(shared_file("meshes/sharp_sphere.obj"))
    rnd = load(shared_file("noisemaker3d/sharp_sphere_topo_rnd.obj"))
    ptc = load(shared_file("noisemaker3d/sharp_sphere_topo_ptc.obj"))
    vc, fc = clean.current_mesh().vertex_matrix(), clean.current_mesh().face_matrix()
    vp, fp = ptc.current_mesh().vertex_matrix(), ptc.current_mesh().face_matrix()
    scale, shift = _cnr_transform(vc, rnd.current_mesh().vertex_matrix())
    distance, index = cKDTree(scale * vc + shift).query(vp)
    assert distance.max() < 1e-3  # CNR units, ℓ ≈ 0.47
    key = np.array([len(vc) ** 2, len(vc), 1])
    clean_keys, kept_keys = np.sort(fc, axis=1) @ key, np.sort(index[fp], axis=1) @ key
    assert np.isin(kept_keys, clean_keys).all()
    removed = ~np.isin(clean_keys, kept_keys)
    assert removed.sum() == 2972 and len(vc) - len(np.unique(index)) == 842

    # the original's weight exp(-3‖c′‖) in its own units, and our default
    ours = from_arrays(scale * vc + shift, fc)
    CLASSIFY(ours, unit="absolute", sigma=1 / 3)
    corner_abs = classes(ours) == nvt.CORNER
    CLASSIFY(clean)
    corner = classes(clean) == nvt.CORNER
    for mask in (corner_abs, corner):
        covered = nvt.grow_face_mask(fc, len(vc), mask, 4)
        assert covered[removed].mean() > 0.99   # measured 0.999 (abs 1/3) and 1.000 (default)
        assert covered.mean() < 0.55            # while covering about half of the mesh
        assert mask[removed].mean() > 0.44      # 0.47-0.48: removed faces are Corner 3x as
        assert mask.mean() < 0.16               # often as faces in general (0.143-0.145)
    fe = nvt.face_edge_incidence(fc, len(vc))
    adjacency = (fe @ fe.T).tocsr()[removed][:, removed]
    count, label = connected_components(adjacency, directed=False)
    assert count == 47 and len(np.unique(label[corner[removed]])) == 47  # every region has one


# --- selection and removal ---------------------------------------------------------------

def _selection(ms_factory, **params):
    ms = ms_factory()
    SELECT(ms, **params)
    return np.array(ms.current_mesh().face_selection_array(), dtype=bool)


def test_removed_faces_are_the_grown_selection_which_contains_the_seeds():
    params = dict(classes=["corner", "edge"], probability=0.3, seed=11)
    seeds = _selection(lambda: cube(4), grow_rings=0, **params)
    grown = _selection(lambda: cube(4), grow_rings=2, **params)
    ms = cube(4)
    original_faces = ms.current_mesh().face_matrix().copy()
    CLASSIFY(ms)
    codes = classes(ms)
    assert seeds.any() and np.isin(codes[seeds], [nvt.CORNER, nvt.EDGE]).all()
    assert grown[seeds].all() and grown.sum() > seeds.sum()
    REMOVE(ms, grow_rings=2, **params)
    gt = nm_filters.ground_truth(ms)
    np.testing.assert_array_equal(gt["removed_faces"], grown)
    assert ms.current_mesh().face_number() == 3072 - grown.sum()
    # exactly the vertices of the surviving faces survive (unreferenced ones are cleaned)
    np.testing.assert_array_equal(np.sort(gt["vertex_index"]), np.unique(original_faces[~grown]))


def vertex_rings(faces, n_vertices, mask, rings):
    """Reference growth by vertex-adjacent faces, written out here (independent of pymeshlab):
    a ring adds every face sharing a vertex with the set."""
    grown = mask.copy()
    for _ in range(rings):
        touched = np.zeros(n_vertices, dtype=bool)
        touched[faces[grown].ravel()] = True
        grown = touched[faces].any(axis=1)
    return grown


@pytest.mark.parametrize("rings", [1, 3])
def test_vertex_growth_by_pymeshlab_dilatation_is_the_vertex_ring_growth(bunny_path, rings):
    params = dict(classes=["corner", "transitional"], probability=0.05, seed=3, grow_mode="vertex")
    seeds = _selection(lambda: load(bunny_path), grow_rings=0, **params)
    ms = load(bunny_path)
    kept = np.zeros(ms.current_mesh().vertex_number(), dtype=bool)
    kept[::7] = True
    meshset.set_vertex_selection(ms, kept)
    SELECT(ms, grow_rings=rings, **params)
    grown = meshset.face_selection(ms)
    faces = ms.current_mesh().face_matrix()
    assert seeds.sum() < grown.sum()
    np.testing.assert_array_equal(grown, vertex_rings(faces, len(kept), seeds, rings))
    np.testing.assert_array_equal(meshset.vertex_selection(ms), kept)  # left as it was
    assert nm_filters.history(ms)[-1]["info"]["selected_faces"] == grown.sum()


def test_edge_growth_is_by_shared_edges(bunny_path):
    ms = load(bunny_path)
    faces = ms.current_mesh().face_matrix()
    seeds = np.zeros(len(faces), dtype=bool)
    seeds[[10, 5000]] = True
    one = nvt.grow_face_mask(faces, ms.current_mesh().vertex_number(), seeds, 1)
    assert one.sum() == 2 + 6  # a closed manifold: three edge neighbours each
    four = nvt.grow_face_mask(faces, ms.current_mesh().vertex_number(), seeds, 4)
    by_vertex = vertex_rings(faces, ms.current_mesh().vertex_number(), seeds, 4)
    assert one[seeds].all() and four[one].all() and by_vertex[four].all() and by_vertex.sum() > four.sum()


def test_same_seed_same_result_different_seed_different_result(bunny_path):
    def run(seed):
        ms = load(bunny_path)
        REMOVE(ms, classes="corner,transitional", seed=seed)
        return ms.current_mesh().face_matrix().tobytes(), ms.current_mesh().vertex_matrix().tobytes()

    assert run(5) == run(5)
    assert run(5) != run(6)


def test_probability_zero_changes_nothing_and_one_takes_every_class_face():
    ms = cube(3)
    REMOVE(ms, probability=0.0, seed=1)
    assert ms.current_mesh().face_number() == 768
    ms = cube(3)
    SELECT(ms, probability=1.0, grow_rings=0, seed=1)
    CLASSIFY(ms)
    np.testing.assert_array_equal(ms.current_mesh().face_selection_array(), classes(ms) == nvt.CORNER)


# --- robustness --------------------------------------------------------------------------

def test_degenerate_isolated_and_duplicated_faces_never_give_nan():
    vertices, faces = grid(8)
    extra = len(vertices)
    vertices = np.vstack([vertices, [[5, 5, 5], [6, 5, 5], [5, 6, 5], [9, 9, 9], [9, 9, 9],
                                     [8, 9, 9], [9, 8, 9]]])
    faces = np.vstack([faces, [[extra, extra + 1, extra + 2]],           # isolated triangle
                       [[0, 1, 1]], [[2, 2, 2]],                          # degenerate faces
                       faces[:3],                                         # duplicated faces
                       [[extra + 3, extra + 4, extra + 3]],               # degenerate, touching
                       [[extra + 3, extra + 5, extra + 6]]])              # a triangle: no weight
    ms = from_arrays(vertices, faces)
    CLASSIFY(ms)
    gt = nm_filters.ground_truth(ms)
    assert np.isfinite(gt["nvt_eigenvalues"]).all()
    isolated = len(faces) - 8
    for face in (isolated, len(faces) - 1):   # no neighbour / only a zero-area neighbour
        assert gt["nvt_class"][face] == nvt.TRANSITIONAL
        np.testing.assert_array_equal(gt["nvt_eigenvalues"][face], 0.0)
    assert (gt["nvt_class"][: isolated] == nvt.PLANE).all()
    assert (gt["nvt_class"][isolated + 1: -1] == nvt.PLANE).all()  # degenerate: from neighbours


def test_single_triangle_and_second_run_overwrites():
    ms = from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    CLASSIFY(ms)
    assert classes(ms).tolist() == [nvt.TRANSITIONAL]
    ms = sphere(3)
    CLASSIFY(ms, c1=0.0)  # nothing can be Plane: a sphere is then Transitional
    assert (classes(ms) == nvt.TRANSITIONAL).all()
    CLASSIFY(ms)
    assert (classes(ms) == nvt.PLANE).all() and (ms.current_mesh().face_scalar_array() == nvt.PLANE).all()


def test_chunking_and_scale_do_not_change_the_result(bunny_path):
    ms = load(bunny_path)
    vertices, faces = ms.current_mesh().vertex_matrix(), ms.current_mesh().face_matrix()
    length = mean_edge_length(vertices, faces)
    whole = nvt.nvt_eigenvalues(vertices, faces, sigma=0.5 * length)
    chunked = nvt.nvt_eigenvalues(vertices, faces, sigma=0.5 * length, pair_budget=5000)
    scaled = nvt.nvt_eigenvalues(vertices * 1e4, faces, sigma=0.5e4 * length)
    np.testing.assert_allclose(chunked, whole, atol=1e-12)
    np.testing.assert_allclose(scaled, whole, atol=1e-9)
    big = load(bunny_path)
    CLASSIFY(big, unit="absolute", sigma=0.5 * length)
    CLASSIFY(ms)
    np.testing.assert_array_equal(classes(big), classes(ms))


@pytest.mark.parametrize("params, parameter", [
    ({"classes": ["corner", "ridge"]}, "classes"),
    ({"classes": []}, "classes"),
    ({"c1": 1.5}, "c1"),
    ({"c5": -0.1}, "c5"),
    ({"rings": -1}, "rings"),
    ({"rings": 0}, "rings"),
    ({"grow_rings": -1}, "grow_rings"),
    ({"sigma": 0.0}, "sigma"),
    ({"probability": 1.2}, "probability"),
    ({"grow_mode": "face"}, "grow_mode"),
    ({"unit": "meters"}, "unit"),
])
def test_bad_parameters_are_refused_before_anything_changes(params, parameter):
    ms = sphere(2)
    before = ms.current_mesh().face_number()
    with pytest.raises(ParameterError) as error:
        REMOVE(ms, seed=0, **params)
    assert error.value.parameter == parameter and "meshing_remove_nvt_patches" in str(error.value)
    assert ms.current_mesh().face_number() == before


@pytest.mark.parametrize("fn", [CLASSIFY, SELECT, REMOVE])
def test_sigma_underflowing_to_zero_in_mesh_units_is_a_parameter_error(fn):
    source = cube(2)
    ms = from_arrays(source.current_mesh().vertex_matrix() * 1e-3, source.current_mesh().face_matrix())
    with pytest.raises(ParameterError) as error:
        fn(ms, sigma=5e-324)  # σ·ℓ = 0 in float64
    assert error.value.parameter == "sigma" and fn.__name__ in str(error.value)
    assert ms.current_mesh().selected_face_number() == 0 and ms.current_mesh().face_number() == 192
    assert nm_filters.ground_truth(ms).get("nvt_class") is None


def test_tiny_sigma_is_the_nearest_neighbour_limit():
    ms = cube(2)
    vertices, faces = ms.current_mesh().vertex_matrix(), ms.current_mesh().face_matrix()
    limit = nvt.nvt_eigenvalues(vertices, faces, sigma=1e-30)
    with np.errstate(all="raise"):  # 1/σ overflows: the nearest votes still count, no warning
        np.testing.assert_array_equal(nvt.nvt_eigenvalues(vertices, faces, sigma=5e-324), limit)
    assert np.isfinite(limit).all() and (np.linalg.norm(limit, axis=1) > 0.99).all()


@pytest.mark.parametrize("fn", [CLASSIFY, SELECT, REMOVE])
def test_a_mesh_without_faces_is_refused(fn):
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=np.random.default_rng(0).random((20, 3))))
    with pytest.raises(MeshError):
        fn(ms)
    with pytest.raises(ParameterError):
        CLASSIFY(sphere(2), c3=2)


def test_selection_replaces_only_the_face_selection():
    ms = cube(3)
    before = ms.current_mesh().vertex_matrix().copy()
    mask = np.zeros(ms.current_mesh().vertex_number(), dtype=bool)
    mask[:7] = True
    nm_filters.meshset.set_vertex_selection(ms, mask)
    SELECT(ms, grow_rings=1, seed=1)
    np.testing.assert_array_equal(nm_filters.meshset.vertex_selection(ms), mask)
    np.testing.assert_array_equal(ms.current_mesh().vertex_matrix(), before)
    assert ms.current_mesh().face_number() == 768 and 0 < ms.current_mesh().selected_face_number() < 768
    SELECT(ms, probability=0.0, seed=1)
    assert ms.current_mesh().selected_face_number() == 0
