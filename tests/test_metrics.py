"""Metrics: exact distances cross-checked against pymeshlab, Eq. 5-7, topology measures, probes."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pymeshlab
import pytest
from scipy.spatial.transform import Rotation

import nm_filters
from nm_filters.evaluation import metrics
from nm_filters.cli import main as cli_main
from nm_filters.kernels import distances as kdist

from helpers import SAMPLE_MESHES, load, shared_file, sphere

ROOT = Path(__file__).resolve().parents[1]


def _pymeshlab_one_sided(sampled, target):
    """pymeshlab's vertex-sampled Hausdorff from ``sampled`` to ``target`` (mean, max)."""
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(*metrics.as_arrays(target)))
    ms.add_mesh(pymeshlab.Mesh(*metrics.as_arrays(sampled)))
    n = ms.current_mesh().vertex_number()
    r = ms.get_hausdorff_distance(sampledmesh=1, targetmesh=0, samplevert=True, sampleface=False,
                                  sampleedge=False, samplenum=n, maxdist=pymeshlab.PercentageValue(100))
    assert r["n_samples"] == n
    return r["mean"], r["max"]


@pytest.fixture(scope="module")
def noisy_bunny():
    clean = load(SAMPLE_MESHES / "bunny.obj")
    noisy = load(SAMPLE_MESHES / "bunny.obj")
    nm_filters.apply_coord_noise_gaussian(noisy, sigma=0.5, direction="random", seed=7)
    return metrics.as_arrays(clean), metrics.as_arrays(noisy)


def test_vertex_distances_match_pymeshlab(noisy_bunny):
    clean, noisy = noisy_bunny
    d = metrics.vertex_distances(noisy, clean)
    mean, top = _pymeshlab_one_sided(noisy, clean)
    assert d.mean() == pytest.approx(mean, rel=1e-5)
    assert d.max() == pytest.approx(top, rel=1e-5)


def test_symmetric_hausdorff_on_vertices_matches_pymeshlab_both_ways(noisy_bunny):
    clean, noisy = noisy_bunny
    expected = max(_pymeshlab_one_sided(noisy, clean)[1], _pymeshlab_one_sided(clean, noisy)[1])
    assert metrics.hausdorff(noisy, clean, samples=0) == pytest.approx(expected, rel=1e-5)
    with_samples = metrics.hausdorff(noisy, clean, samples=3000, seed=3)
    assert with_samples >= expected * (1 - 1e-5)
    assert with_samples == metrics.hausdorff(noisy, clean, samples=3000, seed=3)  # seeded: same number


def test_hausdorff_eq5_on_the_igea_pair_matches_pymeshlab_mean_over_the_box():
    clean = metrics.as_arrays(shared_file("pairs/igea.off"))
    noisy = metrics.as_arrays(shared_file("pairs/igea_n3.off"))
    mean, _ = _pymeshlab_one_sided(noisy, clean)
    diagonal = metrics.obb_diagonal(noisy)
    aabb = np.linalg.norm(np.ptp(noisy[0], axis=0))
    assert diagonal <= aabb + 1e-12
    assert metrics.hausdorff_eq5(noisy, clean) == pytest.approx(mean / diagonal, rel=1e-5)
    assert metrics.hausdorff_eq5(noisy, clean, box=diagonal) == metrics.hausdorff_eq5(noisy, clean)


def _dense_triangle_points(tri: np.ndarray, steps: int) -> np.ndarray:
    u, v = np.meshgrid(np.linspace(0, 1, steps + 1), np.linspace(0, 1, steps + 1))
    keep = u + v <= 1
    u, v = u[keep], v[keep]
    return (tri[:, None, 0] + u[None, :, None] * (tri[:, None, 1] - tri[:, None, 0])
            + v[None, :, None] * (tri[:, None, 2] - tri[:, None, 0])).reshape(-1, 3)


def test_point_surface_distance_against_dense_sampling_with_uneven_and_degenerate_triangles():
    rng = np.random.default_rng(2)
    x, y = np.meshgrid(np.linspace(0, 1, 12), np.linspace(0, 1, 12))
    V = np.column_stack([x.ravel(), y.ravel(), np.zeros(144)])
    idx = np.arange(144).reshape(12, 12)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    F = np.vstack([np.column_stack([a, b, d]), np.column_stack([a, d, c])])
    extra = np.array([[-50., -50, 3], [60, -50, 3], [0, 80, 3],     # one huge triangle above the grid
                      [2., 2, -1], [3, 3, -1], [4, 4, -1]])          # and a collinear (degenerate) one
    V = np.vstack([V, extra])
    F = np.vstack([F, [[144, 145, 146], [147, 148, 149]]])
    points = rng.uniform(-3, 4, size=(200, 3))
    exact = kdist.point_surface_distance(points, V, F)
    small = _dense_triangle_points(V[F[:-2]], 20)                  # spacing 1/220
    line = V[147] + np.linspace(0, 1, 2001)[:, None] * (V[149] - V[147])
    dense = np.linalg.norm(points[:, None] - np.vstack([small, line])[None], axis=2).min(axis=1)
    dense = np.minimum(dense, np.abs(points[:, 2] - 3.0))          # the huge one covers the box at z = 3
    assert np.all(exact <= dense + 1e-12)
    assert np.all(dense - exact <= 0.01)


def test_nearest_surface_points_barycentric_coordinates_give_the_nearest_point():
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=3)
    V, F = metrics.as_arrays(ms)
    points = np.random.default_rng(4).normal(size=(300, 3)) * 1.5
    face, bary, dist = kdist.nearest_surface_points(points, V, F)
    assert np.all(bary >= 0) and np.allclose(bary.sum(axis=1), 1.0)
    q = np.einsum("pj,pjd->pd", bary, V[F[face]])
    np.testing.assert_allclose(np.linalg.norm(points - q, axis=1), dist, rtol=0, atol=1e-12)
    on_surface = kdist.nearest_surface_points(q, V, F)[2]
    assert on_surface.max() < 1e-12


def test_min_obb_diagonal_of_a_rotated_box():
    box = np.array([[x, y, z] for x in (0., 4) for y in (0., 2) for z in (0., 1)])
    points = np.vstack([box, np.random.default_rng(0).uniform([0, 0, 0], [4, 2, 1], size=(500, 3))])
    rotated = points @ Rotation.from_rotvec([0.4, -0.7, 0.2]).as_matrix().T
    assert kdist.min_obb_diagonal(rotated) == pytest.approx(np.sqrt(21), rel=1e-9)
    assert kdist.min_obb_diagonal(rotated) < np.linalg.norm(np.ptp(rotated, axis=0))


def test_normal_angle_of_a_rotated_mesh_is_the_rotation_angle():
    V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [2, 0.5, 0]])
    F = np.array([[0, 1, 2], [1, 3, 2], [1, 4, 3]])  # flat: every normal is +z
    turned = V @ Rotation.from_rotvec([np.radians(12.5), 0, 0]).as_matrix().T
    assert metrics.normal_angle((turned, F), (V, F)) == pytest.approx(12.5, abs=1e-9)
    S, G = metrics.as_arrays(sphere(3))
    with pytest.raises(nm_filters.MeshError):
        metrics.normal_angle((S, G[:-1]), (S, G))


def test_chamfer_and_eq5_share_the_papers_normalisation_by_the_box_diagonal():
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=3)
    clean = metrics.as_arrays(ms)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.3, seed=3)
    noisy = metrics.as_arrays(ms)
    D = metrics.obb_diagonal(noisy)
    mesh_units = metrics.chamfer(noisy, clean, box=1.0)
    assert metrics.chamfer(noisy, clean) == pytest.approx(mesh_units / D ** 2, rel=1e-12)
    assert metrics.chamfer(noisy, clean, box=clean) == pytest.approx(
        mesh_units / metrics.obb_diagonal(clean) ** 2, rel=1e-12)
    assert metrics.hausdorff_eq5(noisy, clean) == pytest.approx(
        metrics.hausdorff_eq5(noisy, clean, box=1.0) / D, rel=1e-12)
    # invariant under scaling the whole scene, the point of normalising (to the precision of
    # the box search, a local optimisation)
    scaled = [(v * 7.5, f) for v, f in (noisy, clean)]
    assert metrics.chamfer(*scaled) == pytest.approx(metrics.chamfer(noisy, clean), rel=1e-4)
    assert metrics.chamfer(*scaled, box=1.0) == pytest.approx(7.5 ** 2 * mesh_units, rel=1e-12)
    errors = metrics.paper_errors(noisy, clean, box=noisy)
    assert errors["chamfer"] == metrics.chamfer(noisy, clean, box=D)
    assert errors["hausdorff_eq5"] == metrics.hausdorff_eq5(noisy, clean, box=D)


def test_chamfer_of_a_small_translation_and_its_seeding():
    V, F = metrics.as_arrays(sphere(3))
    shift = np.array([1e-3, 0, 0])
    assert metrics.chamfer((V + shift, F), (V, F), box=1.0) == pytest.approx(2 * 1e-6, rel=1e-9)
    sampled = metrics.chamfer((V + shift, F), (V, F), samples=2000, seed=5)
    assert sampled == metrics.chamfer((V + shift, F), (V, F), samples=2000, seed=5)
    assert sampled != metrics.chamfer((V + shift, F), (V, F), samples=2000, seed=6)


def _remove_faces(ms, faces):
    mask = np.zeros(ms.current_mesh().face_number(), dtype=bool)
    mask[faces] = True
    nm_filters.meshset.set_face_selection(ms, mask)
    ms.meshing_remove_selected_faces()


def test_holes_boundary_and_removed_area_after_pymeshlab_face_removal():
    ms = sphere(4)
    clean = metrics.as_arrays(ms)
    V, F = clean
    centroids = V[F].mean(axis=1)
    picks = [int(np.argmax(centroids @ d)) for d in np.eye(3)]  # three faces far apart
    _remove_faces(ms, picks)
    measures = metrics.topology_measures(ms, clean)
    assert measures["holes"] == 3 and measures["new_holes"] == 3
    perimeter = sum(np.linalg.norm(V[F[f]] - V[np.roll(F[f], 1)], axis=1).sum() for f in picks)
    assert measures["boundary_length"] == pytest.approx(perimeter, rel=1e-9)
    areas = kdist.face_areas(V, F)
    assert measures["removed_area"] == pytest.approx(areas[picks].sum(), rel=1e-6)


def test_hole_count_of_pymeshlab_bunny10k():
    assert metrics.hole_count(SAMPLE_MESHES / "bunny10k_textured.obj") == 5


def test_hole_count_after_our_cluster_removal_counts_each_region():
    if "meshing_remove_vertex_cluster" not in nm_filters.list_filters():
        pytest.skip("topology filters not registered")
    ms = sphere(4)
    nm_filters.meshing_remove_vertex_cluster(ms, center=0, seed=3)
    assert metrics.hole_count(ms) >= 1
    assert metrics.removed_area(ms, sphere(4)) > 0


def test_denoising_probe_cli_writes_the_tables(tmp_path):
    ms = sphere(3)
    ms.save_current_mesh(str(tmp_path / "ball.ply"))
    out = tmp_path / "out"
    status = cli_main(["probe", str(tmp_path / "ball.ply"), "--output", str(out),
                       "--noise", "apply_coord_noise_gaussian:sigma=0.3",
                       "--denoiser", "apply_coord_denoise_bilateral_normal",
                       "--denoiser", "apply_coord_laplacian_smoothing",
                       "--denoiser-cmd", f"copy={sys.executable} -c \"import shutil,sys; shutil.copy(sys.argv[1], sys.argv[2])\" {{input}} {{output}}",
                       "--family", "ball=spheres"])
    assert status == 0
    rows = list(csv.DictReader(open(out / "probe.csv")))
    assert [r["method"] for r in rows] == ["noisy", "apply_coord_denoise_bilateral_normal",
                                           "apply_coord_laplacian_smoothing", "copy"]
    by = {r["method"]: r for r in rows}
    assert float(by["apply_coord_denoise_bilateral_normal"]["angle_deg"]) < float(by["noisy"]["angle_deg"])
    assert by["copy"]["hausdorff_e3"] == by["noisy"]["hausdorff_e3"]  # the copy changes nothing
    assert "spheres Hausdorff ×10⁻³" in (out / "probe.md").read_text()
    first = (out / "probe.csv").read_bytes()
    assert cli_main(["probe", str(tmp_path / "ball.ply"), "--output", str(out), "--noise",
                     "apply_coord_noise_gaussian:sigma=0.3", "--denoiser", "apply_coord_denoise_bilateral_normal",
                     "--denoiser", "apply_coord_laplacian_smoothing", "--denoiser-cmd",
                     f"copy={sys.executable} -c \"import shutil,sys; shutil.copy(sys.argv[1], sys.argv[2])\" {{input}} {{output}}",
                     "--family", "ball=spheres"]) == 0
    assert (out / "probe.csv").read_bytes() == first  # same seed, same bytes


def test_probe_measures_premade_noisy_files_against_their_clean_mesh(tmp_path):
    ms = sphere(3)
    ms.save_current_mesh(str(tmp_path / "ball.ply"))
    for sigma in (0.2, 0.4):
        noisy = sphere(3)
        nm_filters.apply_coord_noise_gaussian(noisy, sigma=sigma, seed=1)
        noisy.save_current_mesh(str(tmp_path / f"ball_noise_{sigma}.ply"))
    out = tmp_path / "out"
    assert cli_main(["probe", str(tmp_path / "ball.ply"), "--output", str(out),
                     "--noisy", str(tmp_path / "ball_noise_0.2.ply"), "--noisy", str(tmp_path / "ball_noise_0.4.ply"),
                     "--denoiser", "apply_coord_laplacian_smoothing", "--family", "ball=spheres"]) == 0
    rows = list(csv.DictReader(open(out / "probe.csv")))
    assert [(r["noise"], r["method"]) for r in rows] == [
        ("noise_0.2", "noisy"), ("noise_0.2", "apply_coord_laplacian_smoothing"),
        ("noise_0.4", "noisy"), ("noise_0.4", "apply_coord_laplacian_smoothing")]
    noisy = metrics.as_arrays(tmp_path / "ball_noise_0.4.ply")
    clean = metrics.as_arrays(tmp_path / "ball.ply")
    D = metrics.obb_diagonal(noisy)
    row = rows[2]
    assert float(row["hausdorff_mesh"]) == pytest.approx(metrics.hausdorff_eq5(noisy, clean, box=1.0), rel=1e-5)
    assert float(row["chamfer_mesh"]) == pytest.approx(metrics.chamfer(noisy, clean, box=1.0), rel=1e-5)
    assert float(row["chamfer_e4"]) == pytest.approx(1e4 * float(row["chamfer_mesh"]) / D ** 2, rel=1e-5)
    assert float(row["hausdorff_e3"]) > float(rows[0]["hausdorff_e3"])  # more noise, more error
    text = (out / "probe.md").read_text()
    assert "Mean over all 2 noises" in text and "spheres Eq. 7 (mesh units²)" in text
    assert cli_main(["probe", str(tmp_path / "ball.ply"), "--output", str(out),
                     "--noisy", str(tmp_path / "ball.ply")]) == 1  # no clean mesh starts "ball" + "_"


def test_probe_reports_a_failing_external_denoiser_and_goes_on(tmp_path):
    ms = sphere(2)
    ms.save_current_mesh(str(tmp_path / "ball.ply"))
    from nm_filters.evaluation.probe import Method, command_method, probe
    rows = probe([tmp_path / "ball.ply"], noises=["apply_coord_noise_gaussian:sigma=0.2"],
                 methods=[command_method("false {input} {output}"),
                          Method("apply_coord_taubin_smoothing", "apply_coord_taubin_smoothing")])
    assert rows[1]["method"] == "false" and "command failed" in rows[1]["error"]
    assert rows[2]["error"] == "" and rows[2]["angle_deg"] is not None


def test_denoising_probe_script_runs(tmp_path):
    ms = sphere(2)
    ms.save_current_mesh(str(tmp_path / "ball.ply"))
    done = subprocess.run([sys.executable, str(ROOT / "meshlab_scripts" / "denoising_probe.py"),
                           str(tmp_path / "ball.ply"), "--output", str(tmp_path / "o"), "--noise",
                           "apply_coord_noise_impulsive", "--denoiser", "apply_coord_denoise_feature_preserving"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "o" / "probe.md").is_file()


def test_hole_filling_probe_script_runs_and_fills(tmp_path):
    if "meshing_remove_vertex_cluster" not in nm_filters.list_filters():
        pytest.skip("topology filters not registered")
    ms = sphere(4)
    ms.save_current_mesh(str(tmp_path / "ball.ply"))
    done = subprocess.run([sys.executable, str(ROOT / "meshlab_scripts" / "hole_filling_probe.py"),
                           str(tmp_path / "ball.ply"), "--output", str(tmp_path / "o"), "--samples", "2000",
                           "--damage", "meshing_remove_vertex_cluster:center=0"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    row = next(csv.DictReader(open(tmp_path / "o" / "hole_filling.csv")))
    assert int(row["holes_before"]) >= 1 and int(row["holes_after"]) <= int(row["holes_before"])
    assert float(row["fill_to_clean_mean"]) < 1.0  # the patch lies within one edge length of the sphere
