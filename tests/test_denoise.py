"""Denoisers: the paper's probe claims on real pairs, the in-place contract, the kernels."""

from __future__ import annotations

import numpy as np
import pymeshlab
import pytest

import nm_filters
from nm_filters.evaluation import metrics
from nm_filters.errors import MeshError
from nm_filters.kernels import denoise as kd

from helpers import SAMPLE_MESHES, load, shared_file, sphere

OURS = ["apply_coord_denoise_bilateral_normal", "apply_coord_denoise_guided_normal",
        "apply_coord_denoise_feature_preserving"]
PYMESHLAB = ["apply_coord_laplacian_smoothing", "apply_coord_taubin_smoothing",
             "apply_coord_hc_laplacian_smoothing", "apply_coord_two_steps_smoothing"]


@pytest.fixture(scope="module")
def igea():
    return metrics.as_arrays(shared_file("pairs/igea.off")), shared_file("pairs/igea_n3.off")


@pytest.mark.parametrize("name", OURS + PYMESHLAB)
def test_each_denoiser_lowers_the_angle_error_on_igea(igea, name):
    clean, noisy_path = igea
    ms = load(noisy_path)
    before = metrics.normal_angle(ms, clean)
    nm_filters.apply_filter(ms, name)
    after = metrics.normal_angle(ms, clean)
    assert after < (0.5 if name in OURS else 1.0) * before, (before, after)


@pytest.fixture(scope="module")
def block_exponential():
    path = shared_file("meshes/block.obj")
    clean = metrics.as_arrays(load(path))
    ms = load(path)
    nm_filters.apply_coord_noise_exponential(ms, rate=7.0, seed=11)
    return clean, metrics.as_arrays(ms)


def _denoised(arrays, name):
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(*arrays))
    nm_filters.apply_filter(ms, name)
    return ms


def test_bilateral_beats_laplacian_on_block_with_exponential_noise(block_exponential):
    clean, noisy = block_exponential
    bilateral = _denoised(noisy, "apply_coord_denoise_bilateral_normal")
    laplacian = _denoised(noisy, "apply_coord_laplacian_smoothing")
    assert metrics.normal_angle(bilateral, clean) < 0.5 * metrics.normal_angle(laplacian, clean)
    assert metrics.hausdorff_eq5(bilateral, clean, box=noisy) < metrics.hausdorff_eq5(laplacian, clean, box=noisy)


@pytest.mark.parametrize("name", ["apply_coord_denoise_guided_normal", "apply_coord_denoise_feature_preserving"])
def test_feature_preserving_denoisers_also_beat_laplacian_on_block(block_exponential, name):
    clean, noisy = block_exponential
    ours = _denoised(noisy, name)
    laplacian = _denoised(noisy, "apply_coord_laplacian_smoothing")
    assert metrics.normal_angle(ours, clean) < 0.5 * metrics.normal_angle(laplacian, clean)


@pytest.mark.parametrize("name", OURS)
def test_in_place_contract_and_determinism(name):
    ms = sphere(3)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.3, seed=2)
    faces = ms.current_mesh().face_matrix().copy()
    mesh_id = ms.current_mesh_id()
    copy = pymeshlab.MeshSet()
    copy.add_mesh(pymeshlab.Mesh(ms.current_mesh().vertex_matrix(), faces))
    out = nm_filters.apply_filter(ms, name)
    nm_filters.apply_filter(copy, name)
    assert out is ms and ms.current_mesh_id() == mesh_id and ms.mesh_number() == 1
    assert np.array_equal(ms.current_mesh().face_matrix(), faces)
    assert ms.current_mesh().vertex_matrix().tobytes() == copy.current_mesh().vertex_matrix().tobytes()
    assert nm_filters.history(ms)[-1]["filter"] == name
    assert nm_filters.history(ms)[-1]["info"]["unit_length"] > 0


@pytest.mark.parametrize("name", OURS)
def test_zero_iterations_leave_the_mesh_unchanged(name):
    ms = sphere(2)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.3, seed=4)
    before = ms.current_mesh().vertex_matrix().copy()
    nm_filters.apply_filter(ms, name, normal_iterations=0, vertex_iterations=0)
    assert np.allclose(ms.current_mesh().vertex_matrix(), before, atol=1e-12)


@pytest.mark.parametrize("name", OURS)
def test_messy_mesh_unreferenced_vertex_stays_and_output_is_finite(name):
    V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.2], [1, 0, 0], [5, 5, 5], [2, 2, 0]])
    F = np.array([[0, 1, 2], [1, 3, 2], [4, 3, 1], [0, 0, 2], [1, 6, 3]])  # duplicate vertex 4, degenerate face
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(V, F))
    nm_filters.apply_filter(ms, name)
    W = ms.current_mesh().vertex_matrix()
    assert np.all(np.isfinite(W))
    assert np.array_equal(W[5], V[5])


@pytest.mark.parametrize("name", OURS)
def test_point_cloud_is_refused(name):
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(np.random.default_rng(0).random((20, 3))))
    with pytest.raises(MeshError):
        nm_filters.apply_filter(ms, name)


def test_denoisers_flatten_a_noisy_plane():
    rng = np.random.default_rng(3)
    x, y = np.meshgrid(np.arange(20.0), np.arange(20.0))
    V = np.column_stack([x.ravel(), y.ravel(), np.zeros(400)])
    idx = np.arange(400).reshape(20, 20)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    F = np.vstack([np.column_stack([a, b, d]), np.column_stack([a, d, c])])
    noisy = V.copy()
    noisy[:, 2] += rng.normal(0, 0.1, 400)   # ≈ 0.09 ℓ: the fewest normal iterations (2) leave 0.16-0.18
    for name in OURS:
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(noisy, F))
        nm_filters.apply_filter(ms, name)
        assert metrics.normal_angle(ms, (V, F)) < 0.3 * metrics.normal_angle((noisy, F), (V, F)), name


def test_vertex_update_reaches_the_planes_of_the_target_normals():
    V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.3]])
    F = np.array([[0, 1, 2], [1, 3, 2]])
    W = kd.update_vertices(V, F, np.array([[0., 0, 1], [0, 0, 1]]), iterations=200)
    assert np.ptp(W[:, 2]) < 1e-6
    assert np.allclose(W[:, :2], V[:, :2])  # motion only along the target normals


def test_patch_consistency_is_zero_on_flat_patches_and_positive_across_a_crease():
    V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [2, 0, 1], [2, 1, 1]])
    F = np.array([[0, 1, 2], [1, 3, 2], [1, 4, 3], [4, 5, 3]])
    g = kd.face_geometry(V, F)
    patches = kd.vertex_ring_adjacency(F, len(V))
    pairs = kd.edge_adjacent_pairs(F, len(V))
    means = kd.normalize_rows(patches @ g.normals)
    H = kd.patch_consistency(g.normals, patches, pairs, kd.edges_inside_patches(patches, pairs), means)
    assert np.all(H > 0)  # every 1-ring patch here reaches across the crease
    up = np.tile([0.0, 0, 1], (4, 1))
    flat = kd.patch_consistency(up, patches, pairs, kd.edges_inside_patches(patches, pairs), up)
    assert np.all(flat == 0)


def test_patch_spread_lies_between_the_normal_diameter_and_twice_it():
    ms = sphere(2)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.5, seed=5)
    V, F = metrics.as_arrays(ms)
    n = kd.face_geometry(V, F).normals
    patches = kd.vertex_ring_adjacency(F, len(V))
    means = kd.normalize_rows(patches @ n)
    spread = kd._patch_spreads(n, patches, means)
    for row in range(0, len(F), 7):
        members = n[patches.indices[patches.indptr[row]:patches.indptr[row + 1]]]
        diameter = np.linalg.norm(members[:, None] - members[None], axis=2).max()
        assert diameter - 1e-12 <= spread[row] <= 2 * diameter + 1e-12


def test_sparse_neighbourhoods_match_their_definitions():
    F = np.array([[0, 1, 2], [2, 1, 3], [3, 4, 5], [6, 7, 8]])
    ring = kd.vertex_ring_adjacency(F, 9).toarray()
    expected = np.array([[len(set(f) & set(g)) > 0 for g in F] for f in F])
    assert np.array_equal(ring > 0, expected)
    assert kd.edge_adjacent_pairs(F, 9).tolist() == [[0, 1]]


def test_compiled_neighbourhoods_equal_a_plain_search_on_a_real_mesh():
    """The compiled face rings, ring-ball search and pairs inside patches against their
    definitions, on pymeshlab's bunny decimated to 3 000 faces (irregular valences) with a
    degenerate face listing a vertex twice added."""
    ms = load(SAMPLE_MESHES / "bunny.obj")
    ms.meshing_decimation_quadric_edge_collapse(targetfacenum=3000, qualitythr=0.3, preserveboundary=False,
                                                preservenormal=False, preservetopology=False,
                                                optimalplacement=True, planarquadric=False,
                                                qualityweight=False, autoclean=True, selected=False)
    V, F = metrics.as_arrays(ms)
    F = np.vstack([F, [F[0, 0], F[0, 0], F[0, 1]]])
    m = len(F)
    around = [set(np.flatnonzero((F == v).any(axis=1)).tolist()) for v in range(len(V))]
    rings = [set().union(*(around[v] for v in f)) for f in F]
    ring = kd.vertex_ring_adjacency(F, len(V))
    assert all(ring.indices[ring.indptr[i]:ring.indptr[i + 1]].tolist() == sorted(rings[i]) for i in range(m))
    g = kd.face_geometry(V, F)
    pairs = kd.edge_adjacent_pairs(F, len(V))
    radius = 2.0 * kd.mean_adjacent_centroid_distance(g.centroids, pairs)
    hood = kd.ring_ball_adjacency(F, len(V), g.centroids, radius)
    inside = kd.edges_inside_patches(ring, pairs).tocsc()
    for i in range(0, m, 7):
        inside_ball = lambda j: np.sum((g.centroids[j] - g.centroids[i]) ** 2) <= radius * radius  # noqa: E731
        reached, frontier = {i}, [i]
        while frontier:   # breadth-first through the rings, never leaving the ball
            frontier = [j for k in frontier for j in rings[k] if j not in reached and inside_ball(j)]
            reached.update(frontier)
        assert hood.indices[hood.indptr[i]:hood.indptr[i + 1]].tolist() == sorted(reached), i
        expected = [e for e, (a, b) in enumerate(pairs) if a in rings[i] and b in rings[i]]
        assert inside.indices[inside.indptr[i]:inside.indptr[i + 1]].tolist() == expected, i


def _two_sheets(gap: float):
    """A thin folded sheet: a 24 × 6 grid at z = 0 and another at z = gap, joined by one
    strip of quads at x = 24 (unit spacing), so the two sides are one connected surface."""
    nx, ny = 25, 7
    x, y = np.meshgrid(np.arange(nx, dtype=float), np.arange(ny, dtype=float), indexing="ij")
    bottom = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    top = bottom + [0.0, 0.0, gap]
    V = np.vstack([bottom, top])
    idx = np.arange(nx * ny).reshape(nx, ny)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel()
    lower = np.vstack([np.column_stack([a, b, d]), np.column_stack([a, d, c])])
    upper = lower[:, ::-1] + nx * ny                                  # facing the other way
    end_b, end_t = idx[-1], idx[-1] + nx * ny                         # the fold at x = 24
    strip = np.vstack([np.column_stack([end_b[:-1], end_b[1:], end_t[1:]]),
                       np.column_stack([end_b[:-1], end_t[1:], end_t[:-1]])])
    return V, np.vstack([lower, upper, strip]).astype(np.int64), len(lower)


def test_guided_neighbourhood_follows_face_rings_and_never_crosses_a_thin_sheet():
    V, F, per_sheet = _two_sheets(gap=0.3)
    g = kd.face_geometry(V, F)
    unit = kd.mean_adjacent_centroid_distance(g.centroids, kd.edge_adjacent_pairs(F, len(V)))
    radius = 2.0 * unit
    hood = kd.ring_ball_adjacency(F, len(V), g.centroids, radius)
    far_from_fold = np.flatnonzero(g.centroids[:per_sheet, 0] < 18)  # bottom faces away from the fold
    for row in far_from_fold:
        members = hood.indices[hood.indptr[row]:hood.indptr[row + 1]]
        assert row in members
        assert np.all(members < per_sheet), row                        # only its own sheet
        # exactly the bottom faces within the radius (a flat sheet: all of them are connected)
        d = np.linalg.norm(g.centroids[:per_sheet] - g.centroids[row], axis=1)
        assert set(members.tolist()) == set(np.flatnonzero(d <= radius).tolist())
        # while a Euclidean ball of the same radius would take faces of the other side
        other = np.linalg.norm(g.centroids[per_sheet:2 * per_sheet] - g.centroids[row], axis=1)
        assert np.any(other <= radius)



def _cad_cube():
    """pymeshlab's cube remeshed to 3 000 near-equilateral faces, its edges kept sharp."""
    ms = pymeshlab.MeshSet()
    ms.create_cube()
    ms.meshing_isotropic_explicit_remeshing(targetlen=pymeshlab.PercentageValue(4), iterations=6, featuredeg=30)
    return metrics.as_arrays(ms)


def _coarse_bunny():
    """pymeshlab's bundled bunny decimated to 12 000 faces (a smooth model with detail)."""
    ms = load(SAMPLE_MESHES / "bunny.obj")
    ms.meshing_decimation_quadric_edge_collapse(targetfacenum=12000, qualitythr=0.5, preserveboundary=True,
                                                preservenormal=True, preservetopology=True,
                                                optimalplacement=True, planarquadric=False,
                                                qualityweight=False, autoclean=True, selected=False)
    return metrics.as_arrays(ms)


def _angles(clean, noise, params, names):
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(*clean))
    nm_filters.apply_filter(ms, noise, seed=3, **params)
    noisy = metrics.as_arrays(ms)
    out = {}
    for name in names:
        out[name] = metrics.normal_angle(_denoised(noisy, name), clean)
    return out


@pytest.fixture(scope="module")
def cad_cube():
    return _cad_cube()


@pytest.mark.parametrize("noise, params", [("apply_coord_noise_gaussian", {"sigma": 0.3}),
                                           ("apply_coord_noise_gaussian", {"sigma": 0.5}),
                                           ("apply_coord_noise_impulsive", {"sigma": 0.5, "fraction": 0.5})])
def test_each_denoiser_beats_every_pymeshlab_smoother_on_a_sharp_model(cad_cube, noise, params):
    angles = _angles(cad_cube, noise, params, OURS + PYMESHLAB)
    best = min(angles[name] for name in PYMESHLAB)
    # measured: ours 2.7-7.2°, pymeshlab's best 10.3-13.3° (docs/denoising_and_metrics.md)
    for name in OURS:
        assert angles[name] < 0.7 * best, (name, angles)


def test_each_denoiser_is_within_ten_percent_of_pymeshlab_on_a_smooth_model_at_half_an_edge():
    angles = _angles(_coarse_bunny(), "apply_coord_noise_gaussian", {"sigma": 0.5}, OURS + PYMESHLAB)
    best = min(angles[name] for name in PYMESHLAB)
    # measured: 0.99 / 1.06 / 1.03 of pymeshlab's best (this 12 000-face decimated bunny is irregular:
    # at 0.2 ℓ bilateral and Sun are 1.14 / 1.20 of it, 1.05 at best whatever their iteration counts)
    for name in OURS:
        assert angles[name] < 1.1 * best, (name, angles)


@pytest.mark.parametrize("noise, params", [("apply_coord_noise_gaussian", {"sigma": 0.2}),
                                           ("apply_coord_noise_impulsive", {"sigma": 0.5, "fraction": 0.5})])
def test_each_denoiser_is_within_ten_percent_of_pymeshlab_on_fertility(noise, params):
    # the cases fixed defaults lost: bilateral / Sun with 20 / 10 normal iterations by 17-24 % at
    # 0.2 ℓ (the counts set from the noise level run 5 / 4 here), guided with σ_r 0.35 and 10
    # vertex iterations by 26-34 %; measured: 0.87 / 1.00 / 0.88 of Laplacian's error at 0.2 ℓ,
    # 0.93 / 1.05 / 0.91 on impulsive noise (bilateral / guided / Sun)
    clean = metrics.as_arrays(shared_file("meshes/fertility.obj"))
    angles = _angles(clean, noise, params, OURS + PYMESHLAB)
    best = min(angles[name] for name in PYMESHLAB)
    for name in OURS:
        assert angles[name] < 1.1 * best, (name, angles)


def _noise_level(arrays):
    vertices, faces = arrays
    return kd.normal_noise_level(kd.face_geometry(vertices, faces).normals, kd.edge_adjacent_pairs(faces, len(vertices)))


def test_noise_level_is_the_median_normal_difference_and_grows_with_the_noise(cad_cube):
    levels = []
    for sigma in (0.2, 0.3, 0.5, 0.7):
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(*cad_cube))
        nm_filters.apply_coord_noise_gaussian(ms, sigma=sigma, seed=3)
        levels.append(_noise_level(metrics.as_arrays(ms)))
    assert _noise_level(cad_cube) < 1e-6            # flat faces except along the 12 edges
    assert np.all(np.diff(levels) > 0), levels
    # the same figures as on block, fandisk, trim-star, fertility and the bunny (0.31-0.33,
    # 0.42-0.45, 0.58-0.62, 0.69-0.73): set by the noise in units of ℓ, not by the model
    assert np.allclose(levels, [0.32, 0.435, 0.60, 0.705], atol=0.03), levels
    # by hand: two faces at 90° (‖n_a − n_b‖ = √2), two parallel ones, a degenerate face left out
    n = np.array([[0., 0, 1], [1, 0, 0], [0, 0, 1], [0, 0, 0]])
    assert kd.normal_noise_level(n, np.array([[0, 1], [0, 2], [0, 1], [2, 3]])) == pytest.approx(np.sqrt(2))
    assert kd.normal_noise_level(n, np.zeros((0, 2), dtype=int)) == 0.0


@pytest.mark.parametrize("name, per_squared_level", [("apply_coord_denoise_bilateral_normal", 50.0),
                                                     ("apply_coord_denoise_feature_preserving", 40.0)])
def test_default_normal_iterations_follow_the_noise_level_and_are_recorded(cad_cube, name, per_squared_level):
    counts = []
    for sigma in (0.2, 0.7):
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(*cad_cube))
        nm_filters.apply_coord_noise_gaussian(ms, sigma=sigma, seed=5)
        level = _noise_level(metrics.as_arrays(ms))
        nm_filters.apply_filter(ms, name)
        record = nm_filters.history(ms)[-1]
        assert record["parameters"]["normal_iterations"] is None
        assert record["info"]["noise_level"] == level
        assert record["info"]["normal_iterations"] == min(max(round(per_squared_level * level ** 2), 2), 30)
        counts.append(record["info"]["normal_iterations"])
    assert 3 <= counts[0] < counts[1] <= 30, counts
    # a count given is used as it is, and recorded the same way; a clean mesh gets the fewest, two
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(*cad_cube))
    nm_filters.apply_filter(ms, name, normal_iterations=7)
    nm_filters.apply_filter(ms, name)
    first, second = nm_filters.history(ms)[-2:]
    assert (first["info"]["normal_iterations"], second["info"]["normal_iterations"]) == (7, 2)


@pytest.mark.parametrize("model", ["block", "fandisk", "trim-star"])
def test_each_denoiser_beats_pymeshlab_on_the_shared_cad_models(model):
    clean = metrics.as_arrays(shared_file(f"meshes/{model}.obj"))
    angles = _angles(clean, "apply_coord_noise_gaussian", {"sigma": 0.3}, OURS + PYMESHLAB)
    best = min(angles[name] for name in PYMESHLAB)
    for name in OURS:
        assert angles[name] < best, (name, angles)


def test_a_range_width_too_small_for_float32_keeps_each_normal():
    # 2σ² = 2e-320 is a float64 but 0 in float32, where the range weights are computed: the
    # kernel must keep d² = 0 (weight 1) rather than divide 0 by 0
    with np.errstate(all="raise"):
        assert kd._gaussian(np.array([0.0, 0.25], dtype=np.float32), 1e-160).tolist() == [1.0, 0.0]
    ms = sphere(3)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.3, seed=1)
    V, F = ms.current_mesh().vertex_matrix(), ms.current_mesh().face_matrix()
    geometry = kd.face_geometry(V, F)
    filtered = kd.bilateral_normals(geometry, kd.vertex_ring_adjacency(F, len(V)), sigma_s=1.0,
                                    sigma_r=1e-160, iterations=2)
    assert np.allclose(filtered, geometry.normals, atol=1e-6)


@pytest.mark.parametrize("name", ["apply_coord_denoise_bilateral_normal", "apply_coord_denoise_guided_normal",
                                  "apply_coord_denoise_feature_preserving"])
@pytest.mark.parametrize("count", ["normal_iterations", "vertex_iterations"])
def test_every_iteration_count_has_a_maximum_refused_before_any_work(name, count, tmp_path, capsys):
    from nm_filters.cli import main
    from nm_filters.errors import ParameterError
    from nm_filters.filters.denoise import MAX_ITERATIONS
    ms = sphere(2)
    before = ms.current_mesh().vertex_matrix().copy()
    with pytest.raises(ParameterError, match=rf"{name}: parameter '{count}': 2147483647 is out of range; "
                       rf"expected >= 0 and <= {MAX_ITERATIONS}"):
        getattr(nm_filters, name)(ms, **{count: 2 ** 31 - 1})
    assert np.array_equal(ms.current_mesh().vertex_matrix(), before) and nm_filters.history(ms) == []
    getattr(nm_filters, name)(ms, **{count: 1})   # the smallest counts that work are still taken
    ms.save_current_mesh(str(tmp_path / "in.ply"))
    assert main(["apply", name, str(tmp_path / "in.ply"), str(tmp_path / "out.ply"),
                 "--param", f"{count}={MAX_ITERATIONS + 1}"]) == 1
    assert f"<= {MAX_ITERATIONS}" in capsys.readouterr().err and not (tmp_path / "out.ply").exists()
