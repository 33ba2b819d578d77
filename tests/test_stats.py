"""Noise statistics: shift extraction, histogram distances, noise fitting, compare-noise."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pymeshlab
import pytest
from scipy import stats as sps

import nm_filters
from nm_filters import meshset
from nm_filters.cli import main as cli_main
from nm_filters.errors import MeshError, ParameterError
from nm_filters.kernels import histogram_distances as hd
from nm_filters.kernels.node import DISTRIBUTIONS, sample
from nm_filters.kernels.noise_fit import CANDIDATES, ImpulsiveLaw, parameter_names
from nm_filters.kernels.shifts import surface_shifts
from nm_filters.evaluation.stats import compare_noise, fit_noise, fit_sample, noise_shifts

from helpers import load, shared_file, sphere

ROOT = Path(__file__).resolve().parents[1]


def noisy_sphere(filter_name="apply_coord_noise_gaussian", subdiv=4, **params):
    ms = sphere(subdiv)
    nm_filters.apply_filter(ms, filter_name, **params)
    return ms


# --- shift extraction ---------------------------------------------------------------------

@pytest.mark.parametrize("direction", ["normal", "random"])
def test_vertex_shifts_match_ground_truth(direction):
    clean = sphere(4)
    noisy = noisy_sphere(sigma=0.3, direction=direction, seed=11)
    gt = nm_filters.ground_truth(noisy)["displacement"]
    normals, _ = meshset.unit_vertex_normals(sphere(4))
    s = noise_shifts(clean, noisy)
    assert s.correspondence == "vertex" and s.valid.all()
    along = np.einsum("ij,ij->i", gt, normals)
    np.testing.assert_allclose(s.along * s.unit_length, along, atol=1e-12)
    off = np.linalg.norm(gt - along[:, None] * normals, axis=1)
    np.testing.assert_allclose(s.off * s.unit_length, off, atol=1e-12)
    if direction == "normal":
        assert s.off.max() < 1e-9
        # the samples the filter drew, in units of ℓ, come back exactly
        np.testing.assert_allclose(s.along * s.unit_length, np.linalg.norm(gt, axis=1) * np.sign(along), atol=1e-12)


def test_unit_length_is_mean_edge_of_clean():
    clean, noisy = sphere(3), noisy_sphere(subdiv=3, sigma=0.1, seed=1)
    s = noise_shifts(clean, noisy)
    assert s.unit_length == pytest.approx(nm_filters.history(noisy)[0]["info"]["unit_length"])
    absolute = noise_shifts(clean, noisy, unit="absolute")
    np.testing.assert_allclose(absolute.along, s.along * s.unit_length)


def test_surface_shifts_exact_on_a_plane():
    # a flat 6 x 6 grid in z = 0, points at known heights over its interior
    g = np.linspace(0.0, 1.0, 6)
    xx, yy = np.meshgrid(g, g)
    V = np.column_stack([xx.ravel(), yy.ravel(), np.zeros(36)])
    idx = np.arange(36).reshape(6, 6)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    F = np.concatenate([np.column_stack([a, b, d]), np.column_stack([a, d, c])])
    clean = pymeshlab.MeshSet()
    clean.add_mesh(pymeshlab.Mesh(V, F))
    rng = np.random.default_rng(0)
    P = np.column_stack([rng.uniform(0.05, 0.95, (500, 2)), rng.normal(0.0, 0.01, 500)])
    noisy = pymeshlab.MeshSet()
    noisy.add_mesh(pymeshlab.Mesh(vertex_matrix=P))
    s = noise_shifts(clean, noisy, unit="absolute")
    assert s.correspondence == "surface"
    # flat mesh: the clean normal is ±z everywhere
    np.testing.assert_allclose(np.abs(s.along), np.abs(P[:, 2]), atol=1e-12)
    assert abs(np.corrcoef(s.along, P[:, 2])[0, 1]) == pytest.approx(1.0)
    assert s.off.max() < 1e-12


def test_surface_agrees_with_vertex_correspondence_on_small_noise():
    clean = sphere(4)
    noisy = noisy_sphere(sigma=0.2, seed=3)
    by_vertex = noise_shifts(clean, noisy)
    by_surface = noise_shifts(clean, noisy, correspondence="surface")
    assert np.median(np.abs(by_vertex.along - by_surface.along)) < 1e-9
    assert np.abs(by_vertex.along - by_surface.along).max() < 0.01


def test_surface_shifts_kernel_finds_the_face():
    V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0], [10, 10, 0]])
    F = np.array([[0, 1, 2], [1, 3, 2]])
    N = np.tile([0., 0, 1], (4, 1))
    out = surface_shifts(V, F, N, N[:2], np.array([[0.1, 0.1, 0.3], [5.0, 5.0, -0.2]]))
    assert out["face"].tolist() == [0, 1]
    np.testing.assert_allclose(out["along"], [0.3, -0.2])


def test_shift_errors():
    clean, noisy = sphere(3), sphere(2)
    with pytest.raises(MeshError, match="correspondence"):
        noise_shifts(clean, noisy, correspondence="vertex")
    with pytest.raises(ParameterError, match="correspondence"):
        noise_shifts(clean, noisy, correspondence="nearest")
    with pytest.raises(ParameterError, match="unit"):
        noise_shifts(clean, noisy, unit="inch")
    with pytest.raises(MeshError, match="not found"):
        noise_shifts("no/such/mesh.obj", noisy)
    cloud = pymeshlab.MeshSet()
    cloud.add_mesh(pymeshlab.Mesh(vertex_matrix=np.eye(3)))
    with pytest.raises(MeshError, match="no faces"):
        noise_shifts(cloud, noisy)


# --- histogram distances ------------------------------------------------------------------

def test_kl_and_chi2_properties():
    p = np.array([0.25, 0.75])
    q = np.array([0.5, 0.5])
    assert hd.kl_divergence(p, p) == 0.0 and hd.chi2_distance(p, p) == 0.0
    assert hd.kl_divergence(p, q) > 0 and hd.kl_divergence(q, p) > 0
    assert hd.kl_divergence(p, q, epsilon=0) == pytest.approx(0.25 * np.log(0.5) + 0.75 * np.log(1.5))
    assert hd.chi2_distance(p, q) == pytest.approx(0.0625 / 0.75 + 0.0625 / 1.25)
    assert hd.chi2_distance(p, q) == hd.chi2_distance(q, p)
    assert hd.chi2_distance([1, 0], [0, 1]) == 2.0
    # smoothing keeps an empty bin finite: (p + ε) / (1 + Bε)
    eps = 1e-3
    ps, qs = (np.array([1.0, 0.0]) + eps) / (1 + 2 * eps), (np.array([0.0, 1.0]) + eps) / (1 + 2 * eps)
    assert hd.kl_divergence([1, 0], [0, 1], epsilon=eps) == pytest.approx(np.sum(ps * np.log(ps / qs)))


def test_histograms_keep_all_mass():
    x = np.random.default_rng(1).standard_cauchy(10_000)
    edges = hd.common_edges(x, bins=50)
    assert len(edges) == 51
    assert hd.histogram(x, edges).sum() == pytest.approx(1.0)
    assert hd.distribution_histogram(sps.cauchy(), edges).sum() == pytest.approx(1.0)


def test_ks_statistic():
    x = np.random.default_rng(4).normal(size=2000)
    assert hd.ks_statistic(x, x) == 0.0
    assert hd.ks_statistic(x, sps.norm()) == pytest.approx(sps.kstest(x, "norm").statistic)
    # a law with an atom (impulsive noise): exact zeros must not count as a gap
    rng = np.random.default_rng(5)
    y = np.where(rng.random(5000) < 0.3, rng.normal(0, 0.2, 5000), 0.0)
    assert hd.ks_statistic(y, ImpulsiveLaw(0.3, 0.2)) < 0.03
    assert hd.ks_statistic(y, sps.norm(0, 0.2)) > 0.2


# --- fitting --------------------------------------------------------------------------------

def test_every_law_has_a_fitter_and_candidate():
    assert set(CANDIDATES) == set(DISTRIBUTIONS) | {"impulsive"}
    for name in DISTRIBUTIONS:
        spec = nm_filters.filter_info(f"apply_coord_noise_{name}")
        assert set(parameter_names(name)) <= {p["name"] for p in spec["parameters"]}


def test_fit_sample_recovers_every_law():
    n = 5000
    for name, dist in DISTRIBUTIONS.items():
        truth = dist.defaults()
        x = sample(name, np.random.default_rng(7), n, **truth)
        fits = fit_sample(x)
        mine = next(f for f in fits if f.distribution == name)
        assert mine.error is None, name
        # the true law is tied with the best one (within the sampling noise of KL)
        assert mine.kl <= fits[0].kl + (hd.DEFAULT_BINS - 1) / (2 * n), name
        law = dist.scipy(**truth)
        spread = law.ppf(0.75) - law.ppf(0.25)
        for key, value in truth.items():
            got = mine.parameters[key]
            rel = 0.12 if key in ("df", "dfn", "dfd") else 0.05
            tol = rel * abs(value) + 4 * spread / np.sqrt(n)
            assert abs(got - value) <= tol, (name, key, got, value)
        assert mine.parameters["direction"] == "normal" and mine.parameters["unit"] == "mean_edge"


def test_ties_prefer_fewer_parameters():
    x = sample("weibull", np.random.default_rng(3), 8000, shape=1.0, scale=0.2)
    best = fit_sample(x)[0]
    assert best.distribution == "exponential"
    assert best.parameters["rate"] == pytest.approx(5.0, rel=0.05)


def test_fit_noise_gives_a_runnable_call():
    fits = fit_noise(sphere(4), noisy_sphere(sigma=0.25, seed=9))
    best = fits[0]
    assert best.filter == "apply_coord_noise_gaussian"
    assert best.parameters["sigma"] == pytest.approx(0.25, rel=0.08)
    assert best.call().startswith("nm_filters.apply_coord_noise_gaussian(ms, mean=")
    assert [f.kl for f in fits if f.error is None][0] == best.kl
    ms = best.apply(sphere(3), seed=1)
    assert nm_filters.history(ms)[-1]["filter"] == "apply_coord_noise_gaussian"


def test_fit_noise_with_different_vertex_counts():
    noisy = noisy_sphere(sigma=0.3, seed=21)
    noisy.compute_selection_by_condition_per_vertex(condselect="x > 0.6")
    noisy.meshing_remove_selected_vertices()
    assert noisy.current_mesh().vertex_number() < sphere(4).current_mesh().vertex_number()
    best = fit_noise(sphere(4), noisy)[0]
    assert best.distribution in ("gaussian", "student")
    assert best.parameters.get("sigma", best.parameters.get("scale")) == pytest.approx(0.3, rel=0.1)


def test_fit_rejects_bad_arguments():
    with pytest.raises(ParameterError, match="rank_by"):
        fit_sample(np.arange(10.0), rank_by="aic")
    with pytest.raises(ParameterError, match="bins"):
        fit_sample(np.arange(10.0), bins=1)
    with pytest.raises(ParameterError, match="sample"):
        fit_sample([1.0])


def test_constant_sample_does_not_crash():
    fits = fit_sample(np.zeros(100))
    assert len(fits) == len(CANDIDATES)
    assert all(np.isnan(f.kl) or np.isfinite(f.kl) for f in fits)


# --- real pairs ---------------------------------------------------------------------------

def test_igea_gaussian_sigma_03():
    best = fit_noise(shared_file("pairs/igea.off"), shared_file("pairs/igea_n3.off"))[0]
    assert best.filter == "apply_coord_noise_gaussian"
    assert best.parameters["sigma"] == pytest.approx(0.30, abs=0.01)
    assert abs(best.parameters["mean"]) < 0.01


def test_trim_star_gaussian():
    best = fit_noise(shared_file("meshes/trim-star.obj"), shared_file("pairs/trim-star_gaus_n3.obj"))[0]
    assert best.filter == "apply_coord_noise_gaussian"
    assert best.parameters["sigma"] == pytest.approx(0.30, abs=0.01)


def test_pierrot_impulsive():
    best = fit_noise(shared_file("pairs/pierrot.off"), shared_file("pairs/pierrot_i3.off"))[0]
    assert best.filter == "apply_coord_noise_impulsive"
    assert best.parameters["fraction"] == pytest.approx(0.30, abs=0.01)
    assert best.parameters["sigma"] == pytest.approx(0.20, abs=0.01)


@pytest.mark.parametrize("rate", [4, 7, 10])
def test_noisemaker3d_exponential_rate(rate):
    clean = load(shared_file("meshes/block.obj"))
    best = fit_noise(clean, shared_file(f"noisemaker3d/block_noise_Exponential_{rate}.000000.obj"))[0]
    assert best.filter == "apply_coord_noise_exponential"
    assert best.parameters["rate"] == pytest.approx(rate, rel=0.03)
    assert best.ks < 0.02


def test_noisemaker3d_weibull_shape_one_is_exponential():
    best = fit_noise(shared_file("meshes/fertility.obj"),
                     shared_file("noisemaker3d/fertility_noise_Weibull_1.000000_0.200000.obj"))[0]
    assert best.filter == "apply_coord_noise_exponential"
    assert best.parameters["rate"] == pytest.approx(5.0, rel=0.04)


# --- Table 2: compare-noise ---------------------------------------------------------------

def _write_pairs(tmp_path, count=2):
    paths = []
    for i in range(count):
        clean, noisy = sphere(3), noisy_sphere(subdiv=3, sigma=0.2 + 0.1 * i, seed=i + 1)
        c, n = tmp_path / f"clean{i}.ply", tmp_path / f"noisy{i}.ply"
        clean.save_current_mesh(str(c))
        noisy.save_current_mesh(str(n))
        paths += [str(c), str(n)]
    return paths


def test_compare_noise_table():
    cmp = compare_noise([(sphere(3), noisy_sphere(subdiv=3, sigma=0.2, seed=1)),
                         (sphere(3), noisy_sphere(subdiv=3, sigma=0.2, seed=2))])
    assert len(cmp.rows) == 2 and [r["best_fit"] for r in cmp.rows] == ["gaussian", "gaussian"]
    np.testing.assert_allclose(cmp.mean_histogram, cmp.histograms.mean(0))
    assert cmp.histograms.sum(1) == pytest.approx([1, 1])
    for row in cmp.rows:
        assert row["kl_mean"] >= 0 and row["kl_fit"] >= 0 and row["chi2_fit"] >= 0
    assert "kl_mean" in cmp.table().splitlines()[0]


def test_compare_noise_cli_writes_csv_and_png(tmp_path, capsys):
    paths = _write_pairs(tmp_path)
    out = tmp_path / "out"
    assert cli_main(["compare-noise", *paths, "--output", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "apply_coord_noise_gaussian" in printed
    with open(out / "noise_comparison.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [r["pair"] for r in rows] == ["noisy0.ply", "noisy1.ply"]
    assert {"kl_mean", "chi2_mean", "kl_fit", "chi2_fit", "ks_fit", "fit_call"} <= set(rows[0])
    png = (out / "noise_comparison.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    first = (out / "noise_comparison.csv").read_bytes()
    assert cli_main(["compare-noise", *paths, "--output", str(out)]) == 0
    assert (out / "noise_comparison.csv").read_bytes() == first  # reproducible


def _mirrored_bunny(path):
    """The bunny mirrored in its own bounding box: same box, same counts, another surface."""
    ms = load(nm_filters.sample_mesh("bunny"))
    V = meshset.vertex_matrix(ms)
    ms.compute_coord_by_function(x=f"{float(V[:, 0].max() + V[:, 0].min())!r} - x", y="y", z="z")
    ms.save_current_mesh(str(path))
    return str(path)


def test_compare_noise_refuses_two_surfaces_by_their_boxes(tmp_path, capsys):
    """Bundled pair: bunny against cube is refused at once (exit 1), or compared with a warning."""
    bunny, cube = nm_filters.sample_mesh("bunny"), nm_filters.sample_mesh("cube")
    assert cli_main(["compare-noise", bunny, cube, "--output", str(tmp_path), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "error: compare_noise: parameter 'pairs': cube.obj: the clean and noisy meshes are not one " \
           "surface: the noisy bounding box" in err and "--force" in err
    assert not list(tmp_path.iterdir())
    assert cli_main(["compare-noise", bunny, cube, "--output", str(tmp_path), "--quiet", "--force"]) == 0
    warning, = [line for line in capsys.readouterr().err.splitlines() if line.startswith("warning:")]
    assert warning.startswith("warning: cube.obj: the clean and noisy meshes are not one surface")


def test_compare_noise_refuses_two_surfaces_by_their_shifts(tmp_path):
    """Same box, same vertex count, another surface: the median shift gives it away."""
    clean = load(nm_filters.sample_mesh("bunny"))
    with pytest.raises(MeshError, match=r"not one surface: the median vertex is \d+(\.\d)? ℓ from"):
        compare_noise([(clean, load(_mirrored_bunny(tmp_path / "mirrored.ply")))])
    cmp = compare_noise([(clean, load(tmp_path / "mirrored.ply"))], mismatch="record")
    assert cmp.mismatches[0].startswith("the median vertex is")


def test_compare_noise_accepts_strong_noise_and_holes():
    """The strongest severity and a mesh with big holes are still one surface with their clean mesh."""
    bunny = nm_filters.sample_mesh("bunny")
    strong = nm_filters.corrupt(load(bunny), "apply_coord_noise_gaussian", 5, seed=1)
    holed = nm_filters.meshing_remove_vertex_cluster_set(load(bunny), count=6, seed=2)
    cmp = compare_noise([(load(bunny), strong), (load(bunny), holed)])
    assert cmp.mismatches == [None, None] and [s.correspondence for s in cmp.shifts] == ["vertex", "index"]


def test_compare_noise_refuses_fandisk_against_a_noisy_block(tmp_path, capsys):
    paths = [str(shared_file("meshes/fandisk.obj")), str(shared_file("noisemaker3d/block_noise_Exponential_4.000000.obj"))]
    assert cli_main(["compare-noise", *paths, "--output", str(tmp_path), "--quiet"]) == 1
    assert "not one surface: the noisy bounding box" in capsys.readouterr().err


def test_compare_noise_cli_rejects_odd_paths(tmp_path, capsys):
    paths = _write_pairs(tmp_path, 1)
    assert cli_main(["compare-noise", paths[0], "--output", str(tmp_path)]) == 1
    assert "pairs" in capsys.readouterr().err


def test_noise_verification_script_runs_on_its_own(tmp_path):
    paths = _write_pairs(tmp_path, 1)
    result = subprocess.run([sys.executable, str(ROOT / "meshlab_scripts" / "noise_verification.py"),
                             *paths, "--output", str(tmp_path / "v")], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "v" / "noise_comparison.csv").is_file()
    assert (tmp_path / "v" / "noise_comparison.png").stat().st_size > 0


def test_compare_noise_cli_on_the_real_pairs(tmp_path, capsys):
    D = "noisemaker3d/block_noise_Exponential_7.000000.obj"
    paths = [shared_file("pairs/igea.off"), shared_file("pairs/igea_n3.off"),
             shared_file("meshes/block.obj"), shared_file(D),
             shared_file("pairs/pierrot.off"), shared_file("pairs/pierrot_i3.off")]
    assert cli_main(["compare-noise", *map(str, paths), "--output", str(tmp_path)]) == 0
    with open(tmp_path / "noise_comparison.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [r["filter"] for r in rows] == ["apply_coord_noise_gaussian", "apply_coord_noise_exponential",
                                           "apply_coord_noise_impulsive"]
    params = [json.loads(r["parameters"]) for r in rows]
    assert params[0]["sigma"] == pytest.approx(0.30, abs=0.01)
    assert params[1]["rate"] == pytest.approx(7.0, rel=0.03)
    assert params[2]["fraction"] == pytest.approx(0.30, abs=0.01)
    # each pair is much closer to its own fitted law than to the mean of three different noises
    for row in rows:
        assert float(row["kl_fit"]) < 0.02 < float(row["kl_mean"])


def test_messy_meshes_give_finite_shifts():
    # pymeshlab's airplane has unreferenced vertices, face000 is non-manifold
    from helpers import SAMPLE_MESHES
    for name in ("airplane.obj", "rangemaps/face000.ply"):
        clean = load(SAMPLE_MESHES / name)
        noisy = load(SAMPLE_MESHES / name)
        nm_filters.apply_coord_noise_gaussian(noisy, sigma=0.2, seed=1)
        for correspondence in ("vertex", "surface"):
            s = noise_shifts(clean, noisy, correspondence=correspondence)
            assert np.all(np.isfinite(s.sample)) and s.sample.size > 0


def test_index_correspondence_after_removals_is_exact():
    noisy = sphere(4)
    nm_filters.apply_filter(noisy, "meshing_remove_random_vertices", probability=0.1, seed=3)
    nm_filters.apply_coord_noise_gaussian(noisy, sigma=0.3, seed=4)
    gt = nm_filters.ground_truth(noisy)
    clean = sphere(4)
    s = noise_shifts(clean, noisy)                     # auto: the counts differ, indices known
    assert s.correspondence == "index"
    normals, _ = meshset.unit_vertex_normals(sphere(4))
    expected = np.einsum("ij,ij->i", gt["displacement"], normals[gt["vertex_index"]])
    np.testing.assert_allclose(s.along * s.unit_length, expected, atol=1e-12)
    # the surface correspondence agrees closely (next to the holes the noise moved along
    # the holed mesh's normals, not the clean ones, so the two differ a little there)
    surface = noise_shifts(clean, noisy, correspondence="surface")
    assert np.median(np.abs(surface.along - s.along)) < 1e-4
    with pytest.raises(MeshError, match="nm_vertex_index"):
        noise_shifts(clean, sphere(3), correspondence="index")
    with pytest.raises(MeshError, match="made from"):
        noise_shifts(sphere(2), noisy, correspondence="index")
