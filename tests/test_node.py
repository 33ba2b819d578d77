"""Node noise: the 12 distributions, impulsive noise, and the original implementation's real outputs."""

from __future__ import annotations

import numpy as np
import pymeshlab
import pytest
from scipy import stats

import nm_filters
from nm_filters import meshset
from nm_filters.kernels.node import DISTRIBUTIONS, scipy_distribution
from nm_filters.kernels.geometry import mean_edge_length

from helpers import load, shared_file, sphere

# parameters with moderate tails for the statistical tests (units of ℓ)
TEST_PARAMS = {
    "apply_coord_noise_gaussian": dict(mean=0.05, sigma=0.2),
    "apply_coord_noise_laplace": dict(loc=0.02, scale=0.15),
    "apply_coord_noise_exponential": dict(rate=5.0),
    "apply_coord_noise_extreme_value": dict(loc=0.01, scale=0.2),
    "apply_coord_noise_gamma": dict(shape=2.0, scale=0.1),
    "apply_coord_noise_lognormal": dict(mean=-2.0, sigma=0.5),
    "apply_coord_noise_uniform": dict(low=-0.3, high=0.2),
    "apply_coord_noise_weibull": dict(shape=1.5, scale=0.2),
    "apply_coord_noise_cauchy": dict(loc=0.0, scale=0.05),
    "apply_coord_noise_fisher": dict(dfn=8.0, dfd=12.0, scale=0.1),
    "apply_coord_noise_student": dict(df=5.0, scale=0.2),
    "apply_coord_noise_chi_squared": dict(df=3.0, scale=0.05),
}


def law_of(filter_name):
    """The scipy law a distribution filter's samples follow, for TEST_PARAMS."""
    return scipy_distribution(filter_name.removeprefix("apply_coord_noise_"), **TEST_PARAMS[filter_name])


def clean_normals_and_unit(ms):
    vertices, faces = meshset.vertex_matrix(ms), meshset.face_matrix(ms)
    normals, _ = meshset.unit_vertex_normals(ms)
    return normals, mean_edge_length(vertices, faces)


def shifts_of_file(clean_path, noisy_path):
    """Shifts of a noisy file along the clean unit vertex normals, in units of ℓ, and the off-normal part."""
    clean = load(clean_path)
    normals, unit = clean_normals_and_unit(clean)
    delta = meshset.vertex_matrix(load(noisy_path)) - meshset.vertex_matrix(clean)
    along = np.einsum("ij,ij->i", delta, normals)
    off = np.linalg.norm(delta - along[:, None] * normals, axis=1)
    return along / unit, off / unit


def our_shifts(clean_path, filter_name, seeds, **params):
    """Our filter's shifts along the clean normals (units of ℓ), pooled over ``seeds``."""
    clean = load(clean_path)
    normals, unit = clean_normals_and_unit(clean)
    pooled = []
    for seed in seeds:
        ms = load(clean_path)
        nm_filters.apply_filter(ms, filter_name, seed=seed, **params)
        displacement = nm_filters.ground_truth(ms)["displacement"]
        pooled.append(np.einsum("ij,ij->i", displacement, normals) / unit)
    return np.concatenate(pooled)


def test_table_covers_the_twelve_distributions():
    assert set(TEST_PARAMS) == {f"apply_coord_noise_{d}" for d in DISTRIBUTIONS}
    assert len(DISTRIBUTIONS) == 12


@pytest.mark.parametrize("name", sorted(TEST_PARAMS))
def test_shifts_along_normal_follow_the_distribution(name):
    ms = sphere(5)
    normals, unit = clean_normals_and_unit(ms)
    nm_filters.apply_filter(ms, name, seed=11, **TEST_PARAMS[name])
    displacement = nm_filters.ground_truth(ms)["displacement"]
    along = np.einsum("ij,ij->i", displacement, normals)
    off = np.linalg.norm(displacement - along[:, None] * normals, axis=1)
    assert off.max() < 1e-9 * unit + 1e-12
    law = law_of(name)
    assert stats.kstest(along / unit, law.cdf).pvalue > 1e-3


@pytest.mark.parametrize("name", sorted(TEST_PARAMS))
def test_random_direction_magnitudes_follow_the_distribution(name):
    ms = sphere(5)
    _, unit = clean_normals_and_unit(ms)
    nm_filters.apply_filter(ms, name, direction="random", seed=12, **TEST_PARAMS[name])
    magnitude = np.linalg.norm(nm_filters.ground_truth(ms)["displacement"], axis=1) / unit
    law = law_of(name)
    # |x| for x ~ law has cdf F(t) - F(-t)
    assert stats.kstest(magnitude, lambda t: law.cdf(t) - law.cdf(-t)).pvalue > 1e-3


def test_random_directions_are_unit_and_isotropic():
    ms = sphere(6)
    nm_filters.apply_coord_noise_uniform(ms, low=1.0, high=2.0, direction="random", seed=3)
    d = nm_filters.ground_truth(ms)["displacement"]
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    n = len(u)
    assert np.allclose(np.linalg.norm(u, axis=1), 1.0)
    assert np.all(np.abs(u.mean(axis=0)) < 4 / np.sqrt(3 * n))      # mean 0, sd 1/sqrt(3n)
    assert np.allclose(np.cov(u.T), np.eye(3) / 3, atol=0.01)
    # each coordinate of a uniform unit vector is uniform on [-1, 1]
    assert stats.kstest(u[:, 2], stats.uniform(-1, 2).cdf).pvalue > 1e-3


def test_units_scale_the_displacement():
    sigma = 0.1
    results = {}
    for unit in ("mean_edge", "bbox_diag", "absolute"):
        ms = sphere(4)
        nm_filters.apply_coord_noise_gaussian(ms, sigma=sigma, unit=unit, seed=5)
        results[unit] = (nm_filters.ground_truth(ms)["displacement"], nm_filters.history(ms)[0]["info"]["unit_length"])
    vertices = meshset.vertex_matrix(sphere(4))
    assert results["absolute"][1] == 1.0
    assert np.isclose(results["bbox_diag"][1], np.linalg.norm(vertices.max(0) - vertices.min(0)))
    for unit, (displacement, length) in results.items():   # same draws, scaled by the unit
        assert np.allclose(displacement, results["absolute"][0] * length, rtol=1e-9, atol=1e-15)


def test_impulsive_moves_exactly_the_fraction():
    ms = sphere(5)
    n = ms.current_mesh().vertex_number()
    nm_filters.apply_coord_noise_impulsive(ms, sigma=0.3, fraction=0.25, seed=9)
    moved = np.linalg.norm(nm_filters.ground_truth(ms)["displacement"], axis=1) > 0
    assert moved.sum() == round(0.25 * n)
    assert nm_filters.history(ms)[0]["info"]["moved_vertices"] == round(0.25 * n)


def test_selected_only_moves_only_the_selection():
    ms = sphere(4)
    ms.compute_selection_by_condition_per_vertex(condselect="z > 0.3")
    selected = meshset.vertex_selection(ms)
    nm_filters.apply_coord_noise_gaussian(ms, selected_only=True, seed=2)
    moved = np.linalg.norm(nm_filters.ground_truth(ms)["displacement"], axis=1) > 0
    assert np.array_equal(moved, selected)
    assert np.array_equal(meshset.vertex_selection(ms), selected)   # selection kept


def test_vertices_without_a_normal_stay_put_and_never_get_nan():
    import pymeshlab
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5], [2, 2, 2], [3, 3, 3], [4, 4, 4]], float)
    faces = np.array([[0, 1, 2], [4, 5, 6]])   # vertex 3 unreferenced, face 1 degenerate (collinear)
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertices, faces))
    nm_filters.apply_coord_noise_gaussian(ms, seed=1)
    after = meshset.vertex_matrix(ms)
    assert np.all(np.isfinite(after))
    assert np.array_equal(after[3:], vertices[3:])
    assert not np.array_equal(after[:3], vertices[:3])
    assert nm_filters.history(ms)[0]["info"]["vertices_without_normal"] == 4


# --- against the original NoiseMaker3D's real outputs ---------------------------------------

ORIGINAL_NODE_FILES = [
    (model, kind, params)
    for model in ("block", "fertility")
    for kind, params in [
        ("Exponential_4.000000", dict(rate=4.0)), ("Exponential_7.000000", dict(rate=7.0)),
        ("Exponential_10.000000", dict(rate=10.0)),
        ("Weibull_1.000000_0.100000", dict(shape=1.0, scale=0.1)),
        ("Weibull_1.000000_0.200000", dict(shape=1.0, scale=0.2)),
        ("Weibull_1.000000_0.300000", dict(shape=1.0, scale=0.3)),
        ("Gamma_0.100000_0.200000", dict(shape=0.1, scale=0.2)),
        ("Gamma_0.100000_0.300000", dict(shape=0.1, scale=0.3)),
        ("Gamma_0.100000_0.400000", dict(shape=0.1, scale=0.4)),
    ]
]


@pytest.mark.parametrize("model,kind,params", ORIGINAL_NODE_FILES,
                         ids=[f"{m}-{k}" for m, k, _ in ORIGINAL_NODE_FILES])
def test_matches_noisemaker3d_outputs(model, kind, params):
    clean = shared_file(f"meshes/{model}.obj")
    theirs, off = shifts_of_file(clean, shared_file(f"noisemaker3d/{model}_noise_{kind}.obj"))
    assert off.max() < 1e-5          # only the OBJ writer's 6-decimal rounding is off the normal
    family = kind.split("_")[0].lower()
    if family in ("exponential", "weibull"):
        ours = our_shifts(clean, f"apply_coord_noise_{family}", [0], **params)
        assert stats.ks_2samp(theirs, ours).pvalue > 0.01
        return
    # Gamma, shape 0.1: most shifts are below the file's precision; compare mean and upper quantiles.
    # Our side pools 8 seeds; the original's single sample has its own sampling error, which at the
    # 90 % quantile of fertility (n = 13 971) is 5.3 % below the exact law: there the bound is the
    # sampling error (z < 2.5) instead of 5 %; see docs/noisemaker3d.md.
    ours = our_shifts(clean, "apply_coord_noise_gamma", range(8), **params)
    law = stats.gamma(params["shape"], scale=params["scale"])
    assert abs(theirs.mean() / ours.mean() - 1) < 0.05
    for q in (0.90, 0.99):
        rel = np.quantile(theirs, q) / np.quantile(ours, q) - 1
        sd = np.sqrt(q * (1 - q) / len(theirs)) / law.pdf(law.ppf(q)) / law.ppf(q)
        assert abs(rel) < 0.05 or abs(rel) < 2.5 * sd, (q, rel, sd)


@pytest.mark.parametrize("noisy,clean,filter_name,params", [
    ("pairs/igea_n3.off", "pairs/igea.off", "apply_coord_noise_gaussian", dict(sigma=0.3)),
    ("pairs/trim-star_gaus_n3.obj", "meshes/trim-star.obj", "apply_coord_noise_gaussian", dict(sigma=0.3)),
    ("pairs/pierrot_i3.off", "pairs/pierrot.off", "apply_coord_noise_impulsive", dict(sigma=0.2, fraction=0.3)),
])
def test_matches_other_projects_noisy_pairs(noisy, clean, filter_name, params):
    clean = shared_file(clean)
    theirs, _ = shifts_of_file(clean, shared_file(noisy))
    ours = our_shifts(clean, filter_name, [0], **params)
    if filter_name.endswith("impulsive"):
        # compare the moved fraction and the law of the moved vertices' shifts
        moved_theirs, moved_ours = theirs[np.abs(theirs) > 1e-4], ours[np.abs(ours) > 1e-4]
        assert abs(len(moved_theirs) / len(theirs) - params["fraction"]) < 0.01
        assert abs(len(moved_ours) / len(ours) - params["fraction"]) < 0.01
        theirs, ours = moved_theirs, moved_ours
    assert stats.ks_2samp(theirs, ours).pvalue > 0.01


def test_chained_noise_is_scaled_to_the_clean_surface():
    """The quickstart chain: the second noise uses the clean ℓ, not the ℓ of the first noise."""
    ms = load(nm_filters.sample_mesh("bunny"))
    clean_unit = mean_edge_length(meshset.vertex_matrix(ms), meshset.face_matrix(ms))
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.3, seed=1)
    noisy_unit = mean_edge_length(meshset.vertex_matrix(ms), meshset.face_matrix(ms))
    assert noisy_unit > clean_unit * 1.03          # the noise lengthens the edges: the drift to avoid
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.3, seed=2)
    nm_filters.apply_coord_noise_impulsive(ms, sigma=0.3, unit="bbox_diag", seed=3)
    used = [step["info"]["unit_length"] for step in nm_filters.history(ms)]
    assert used[0] == used[1] == pytest.approx(clean_unit, rel=1e-12)
    clean = nm_filters.ground_truth(ms)["clean_vertices"]
    assert used[2] == pytest.approx(np.linalg.norm(clean.max(0) - clean.min(0)), rel=1e-12)


def test_noise_after_remeshing_uses_clean_and_new_positions():
    """Vertices made by remeshing count with their current positions, the others with their clean ones."""
    ms = sphere(4)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.3, seed=1)
    nm_filters.apply_filter(ms, "meshing_isotropic_explicit_remeshing",   # the ground truth follows
                            targetlen=pymeshlab.PercentageValue(1.5), iterations=2)
    index = nm_filters.ground_truth(ms)["vertex_index"]
    assert 0 < np.count_nonzero(index < 0) < len(index)   # a mix of old and new vertices
    expected = mean_edge_length(nm_filters.records.clean_positions(ms), meshset.face_matrix(ms))
    current = mean_edge_length(meshset.vertex_matrix(ms), meshset.face_matrix(ms))
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.3, seed=2)
    used = nm_filters.history(ms)[-1]["info"]["unit_length"]
    assert used == pytest.approx(expected, rel=1e-12) and abs(used - current) > 1e-6 * current


@pytest.mark.parametrize("unit", ["mean_edge", "bbox_diag", "absolute"])
def test_coordinates_whose_lengths_overflow_are_a_mesh_error_before_anything_changes(tmp_path, unit, capsys):
    """A double-precision PLY with coordinates of 1e300: ℓ was inf and the noise "succeeded"
    moving no vertex."""
    import warnings

    from nm_filters.cli import main
    from nm_filters.errors import MeshError
    ms = sphere(2)
    huge = pymeshlab.MeshSet()
    huge.add_mesh(pymeshlab.Mesh(vertex_matrix=ms.current_mesh().vertex_matrix() * 1e300,
                                 face_matrix=ms.current_mesh().face_matrix()))
    before = huge.current_mesh().vertex_matrix().copy()
    with warnings.catch_warnings():
        warnings.simplefilter("error")   # no overflow warning on the way either
        with pytest.raises(MeshError, match=rf"parameter 'unit': unit='{unit}' cannot be used on this mesh: its "
                           r"coordinates reach 1e\+300, so its lengths and normals are infinite"):
            nm_filters.apply_coord_noise_gaussian(huge, unit=unit, seed=1)
    assert np.array_equal(huge.current_mesh().vertex_matrix(), before) and nm_filters.history(huge) == []
    huge.save_current_mesh(str(tmp_path / "huge.ply"), binary=False)
    assert main(["apply", "apply_coord_noise_gaussian", str(tmp_path / "huge.ply"), str(tmp_path / "o.ply"),
                 "--param", f"unit={unit}"]) == 1
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "cannot be used on this mesh" in err[0] and not (tmp_path / "o.ply").exists()
