"""The virtual range scanner (nm_filters.filters.scan.generate_virtual_scan)."""

from __future__ import annotations

import numpy as np
import pymeshlab
import pytest
from scipy.spatial import cKDTree

import nm_filters
from nm_filters.kernels import sensor_models
from nm_filters.kernels.scan_camera import focal_length
from nm_filters.kernels.distances import boundary_edges, boundary_loop_count, point_surface_distance
from nm_filters.kernels.geometry import bbox_diagonal, mean_edge_length, unique_edges

from helpers import SAMPLE_MESHES, assert_refused_untouched, coords, load, sphere
from test_sensor import plane

def scan(ms, distance, **kw):
    """A scan of a plane at the origin from (0, 0, distance), scene scale 1."""
    kw.setdefault("seed", 5)
    return nm_filters.generate_virtual_scan(ms, camera_position=[0, 0, distance], look_at=[0, 0, 0],
                                            scene_scale=1.0, **kw)


def depth_errors(ms, distance):
    """Measured depth minus the facing plane's depth, per sample (the plane is z = 0)."""
    return distance - coords(ms)[:, 2] - distance


def no_lateral(**kw):
    return dict(v1_lateral_base=0.0, v1_lateral_angle=0.0, v2_lateral=0.0, sl_lateral=0.0, **kw)


# ---------------------------------------------------------------- exactness and the pixel grid

def test_ideal_samples_lie_on_a_facing_plane_one_per_covered_pixel():
    distance, size = 1.0, 0.3013
    ms = plane(distance, size=size, n=11)
    clean = coords(ms)
    scan(ms, distance, model="ideal", resolution=320, field_of_view=40.0)
    points = coords(ms)
    assert np.abs(points[:, 2]).max() <= 1e-9 * distance
    width, height = 320, 240
    f = focal_length(width, 40.0)
    cols = np.abs((np.arange(width) + 0.5 - width / 2) / f * distance) <= size / 2
    rows = np.abs((np.arange(height) + 0.5 - height / 2) / f * distance) <= size / 2
    assert len(points) == cols.sum() * rows.sum()
    assert ms.mesh_number() == 2 and np.array_equal(clean, coords_of(ms, 0))


def coords_of(ms, mesh_id):
    return np.array(ms.mesh(mesh_id).vertex_matrix())


@pytest.mark.parametrize("distance", [1.0, 2.0, 3.0])
def test_kinect_v1_per_pixel_axial_sigma_on_a_facing_plane(distance):
    ms = plane(distance, size=0.2 * distance)
    scan(ms, distance, model="kinect_v1", resolution=320)
    dz = depth_errors(ms, distance)
    expected = sensor_models.kinect_v1_axial(distance, 0.0)
    assert dz.size > 2000
    assert abs(dz.std() / expected - 1) < 0.10
    assert abs(dz.mean()) < 4 * expected / np.sqrt(dz.size)


@pytest.mark.parametrize("model, expected", [
    ("kinect_v2", lambda z: sensor_models.kinect_v2_axial(z, 0.0)),
    ("structured_light", lambda z: sensor_models.structured_light_axial(z, focal_length=focal_length(320, 57.0))),
    ("tof", lambda z: sensor_models.tof_sigma(z)),
])
def test_depth_camera_models_match_their_formulas(model, expected):
    distance = 2.0
    ms = plane(distance, size=0.4)
    scan(ms, distance, model=model, resolution=320, sl_disparity_step=0.0, tof_bias_base=0.0,
         tof_bias_relative=0.0)
    dz = depth_errors(ms, distance)
    assert abs(dz.std() / expected(distance) - 1) < 0.10


@pytest.mark.parametrize("scanner, ppm", [("riegl_vz400", 0.0), ("velodyne_vlp16", 0.0), ("riegl_vz400", 2000.0)])
def test_lidar_range_sigma_matches_helios(scanner, ppm):
    distance = 3.0
    ms = plane(distance, size=0.6)
    scan(ms, distance, model="lidar", scanner=scanner, lidar_ppm=ppm, resolution=320)
    points = coords(ms)
    camera = np.array([0.0, 0.0, distance])
    rays = points - camera
    true_range = distance / np.abs(rays[:, 2] / np.linalg.norm(rays, axis=1))  # the plane along the ray
    error = np.linalg.norm(rays, axis=1) - true_range
    accuracy = sensor_models.LIDAR_SCANNERS[scanner]["accuracy"]
    expected = np.sqrt(np.mean(sensor_models.lidar_range_sigma(true_range, accuracy=accuracy, ppm=ppm) ** 2))
    assert abs(error.std() / expected - 1) < 0.10


def test_tof_bias_is_smooth_bounded_and_fixed_per_view():
    distance = 2.0
    ms = plane(distance, size=0.8)
    scan(ms, distance, model="tof", resolution=160, tof_sigma=0.0)
    dz = depth_errors(ms, distance)
    assert np.abs(dz).max() <= 0.011 + 0.001 * (distance + 0.02) + 1e-12
    assert dz.std() > 1e-4
    # neighbouring pixels (in row order) differ by far less than the bias: smooth over the image
    assert np.median(np.abs(np.diff(dz))) < 0.02 * np.abs(dz).mean()
    other = plane(distance, size=0.8)
    scan(other, distance, model="tof", resolution=160, tof_sigma=0.0, seed=6)
    assert np.abs(depth_errors(other, distance) - dz).max() > 1e-3     # each view its own bias


def test_redwood_depths_lie_on_disparity_levels():
    distance = 1.7
    ms = plane(distance, size=0.6)
    scan(ms, distance, model="redwood", resolution=320)
    depth = distance - coords(ms)[:, 2]
    k = 35.130 * 8 / depth
    assert np.abs(k - np.round(k)).max() < 1e-6
    assert set(np.unique(np.round(k))) == {165, 166}     # 8 · 35.130 / 1.7 = 165.3, σ 0.22


def test_sampling_follows_the_pixel_grid_not_the_vertices():
    counts, sigmas = [], []
    for subdiv in (4, 7):
        ms = sphere(subdiv)
        nm_filters.generate_virtual_scan(ms, model="kinect_v1", viewpoints=["front"], resolution=320,
                                         seed=2, **no_lateral())
        truth = nm_filters.ground_truth(ms)
        counts.append(len(truth["scan_view"]))
        sigmas.append(truth["scan_distance"].std())
    assert abs(counts[1] / counts[0] - 1) < 0.03
    assert abs(sigmas[1] / sigmas[0] - 1) < 0.10
    # the fine mesh has more vertices in view than pixels: each sample (one error) covers a
    # pixel footprint, shared by the vertices in it
    assert counts[1] < 0.6 * (163842 / 2)


def test_a_fine_mesh_error_is_correlated_over_a_pixel_footprint_not_per_vertex():
    ms = sphere(7)
    V, F = coords(ms), np.array(ms.current_mesh().face_matrix())
    nm_filters.generate_virtual_scan(ms, model="kinect_v1", viewpoints=["front"], resolution=160, seed=2)
    truth = nm_filters.ground_truth(ms)
    footprint = nm_filters.history(ms)[0]["info"]["pixel_footprint"]   # ≈ 3 edge lengths
    gap, nearest = cKDTree(truth["scan_clean_point"]).query(V)
    error = truth["scan_distance"][nearest]          # each clean vertex: the error of its pixel
    edges = unique_edges(F, len(V))
    seen = (gap[edges] < footprint).all(axis=1)
    assert seen.sum() > 50000
    assert np.corrcoef(error[edges[seen, 0]], error[edges[seen, 1]])[0, 1] > 0.6
    per_vertex = sphere(7)                           # the per-vertex filter: independent errors
    nm_filters.apply_coord_noise_depth_sensor(per_vertex, components=["axial"], seed=2)
    shift = np.einsum("ij,ij->i", coords(per_vertex) - V, V)
    assert abs(np.corrcoef(shift[edges[seen, 0]], shift[edges[seen, 1]])[0, 1]) < 0.05


# ---------------------------------------------------------------- artefacts

def test_misregistration_is_a_rigid_motion_of_the_asked_size():
    ms = sphere(4)
    angle, shift = 1.5, 3.0
    nm_filters.generate_virtual_scan(ms, model="ideal", view_count=3, resolution=128,
                                     misregistration_angle=angle, misregistration_shift=shift, seed=9)
    truth = nm_filters.ground_truth(ms)
    points = coords(ms)
    ms.set_current_mesh(0)
    ell = mean_edge_length(coords(ms), np.array(ms.current_mesh().face_matrix()))
    for k in range(3):
        mine = truth["scan_view"] == k
        a, b = truth["scan_clean_point"][mine], points[mine]       # look_at is the origin
        ca, cb = a.mean(axis=0), b.mean(axis=0)
        u, _, vt = np.linalg.svd((a - ca).T @ (b - cb))
        d = np.sign(np.linalg.det(vt.T @ u.T))
        rotation = vt.T @ np.diag([1, 1, d]) @ u.T
        translation = cb - ca @ rotation.T
        assert np.abs(a @ rotation.T + translation - b).max() < 1e-9
        assert np.degrees(np.arccos((np.trace(rotation) - 1) / 2)) == pytest.approx(angle, rel=1e-6)
        assert np.linalg.norm(translation) == pytest.approx(shift * ell, rel=1e-6)


def two_planes():
    """A small plane 0.5 in front of a large one (both facing +z)."""
    front, back = plane(0, size=0.3, n=11), plane(0, size=1.0, n=11)
    V = np.vstack([coords(front) + [0, 0, 0.5], coords(back)])
    F = np.vstack([front.current_mesh().face_matrix(), back.current_mesh().face_matrix() + 121])
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(V, F))
    return ms


@pytest.mark.parametrize("fraction", [0.0, 1.0])
def test_flying_pixels_appear_only_when_asked_between_the_two_depths(fraction):
    ms = two_planes()
    scan(ms, 3.0, model="ideal", resolution=200, flying_pixels=fraction)
    z = coords(ms)[:, 2]
    between = (z > 1e-6) & (z < 0.5 - 1e-6)
    if fraction == 0:
        assert not between.any()
    else:   # about one ring of edge pixels around the front plane
        assert 40 < between.sum() < 400


def test_range_meshes_are_cut_at_depth_jumps_and_grazing_pixels_drop_out():
    ms = two_planes()
    scan(ms, 3.0, model="ideal", resolution=200, output="range_meshes")
    V, F = coords(ms), np.array(ms.current_mesh().face_matrix())
    assert ms.mesh_number() == 2 and len(F) > 1000
    z = V[F][:, :, 2]
    assert np.all(np.ptp(z, axis=1) < 1e-9)         # no triangle bridges the two planes
    tilted = plane(0, tilt_deg=70.0, size=0.5)
    with pytest.raises(nm_filters.MeshError):
        scan(tilted, 3.0, model="ideal", resolution=100, grazing_limit=60.0)
    assert tilted.mesh_number() == 1
    scan(tilted, 3.0, model="ideal", resolution=100, grazing_limit=80.0)
    assert tilted.current_mesh().vertex_number() > 50


# ---------------------------------------------------------------- outputs and ground truth

def test_range_meshes_one_per_view_each_with_its_own_ground_truth():
    ms = sphere(4)
    nm_filters.generate_virtual_scan(ms, model="kinect_v2", view_count=3, resolution=96,
                                     output="range_meshes", seed=1)
    assert ms.mesh_number() == 4 and ms.current_mesh_id() == 3
    for mesh_id, view in zip((1, 2, 3), range(3)):
        ms.set_current_mesh(mesh_id)
        truth = nm_filters.ground_truth(ms)
        assert np.all(truth["scan_view"] == view)
        assert ms.current_mesh().face_number() > 0
        assert np.array_equal(np.array(ms.current_mesh().vertex_scalar_array()), np.full(len(truth["scan_view"]), view))
        assert nm_filters.history(ms)[0]["filter"] == "generate_virtual_scan"


def test_points_output_has_normals_towards_the_cameras_and_view_quality():
    ms = sphere(4)
    nm_filters.generate_virtual_scan(ms, model="kinect_v1", view_count=4, resolution=96, seed=1)
    mesh = ms.current_mesh()
    truth = nm_filters.ground_truth(ms)
    cameras = np.array(nm_filters.history(ms)[0]["info"]["cameras"])
    normals = np.array(mesh.vertex_normal_matrix())
    points = coords(ms)
    facing = np.einsum("ij,ij->i", normals, cameras[truth["scan_view"]] - points)
    assert np.all(facing >= 0)
    outward = np.einsum("ij,ij->i", normals, points) / np.linalg.norm(points, axis=1)
    assert np.median(outward) > 0.95      # a sphere's normals, estimated from the samples
    assert np.array_equal(np.array(mesh.vertex_scalar_array()), truth["scan_view"].astype(float))


@pytest.mark.parametrize("model", ["ideal", "kinect_v1", "tof", "lidar"])
def test_ground_truth_reproduces_every_sample(model):
    ms = sphere(4)
    nm_filters.generate_virtual_scan(ms, model=model, view_count=2, resolution=128, seed=3,
                                     lidar_beam_jitter=0.0 if model == "lidar" else None, **no_lateral())
    truth = nm_filters.ground_truth(ms)
    points = coords(ms)
    clean_ms = pymeshlab.MeshSet()
    clean_ms.create_sphere(subdiv=4)
    V, F = coords(clean_ms), np.array(clean_ms.current_mesh().face_matrix())
    tri = V[F[truth["scan_face"]]]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1)[:, None]
    clean = truth["scan_clean_point"]
    assert np.abs(np.einsum("ij,ij->i", clean - tri[:, 0], n)).max() < 1e-12   # in the face's plane
    weights = [np.einsum("ij,ij->i", np.cross(tri[:, (k + 1) % 3] - clean, tri[:, (k + 2) % 3] - clean), n)
               for k in range(3)]
    assert np.min(weights) > -1e-12                                              # inside the face
    offset = points - truth["scan_clean_point"]
    assert np.allclose(np.einsum("ij,ij->i", offset, n), truth["scan_distance"], rtol=0, atol=1e-12)
    cameras = np.array(nm_filters.history(ms)[0]["info"]["cameras"])[truth["scan_view"]]
    rays = points - cameras
    rays /= np.linalg.norm(rays, axis=1)[:, None]
    across = offset - np.einsum("ij,ij->i", offset, rays)[:, None] * rays   # moves along the ray only
    assert np.abs(across).max() < 1e-9
    if model == "ideal":
        assert np.abs(truth["scan_distance"]).max() < 1e-12
    else:
        assert truth["scan_distance"].std() > 1e-4


def test_mesh_output_of_six_views_of_the_bunny_is_close_and_has_holes_where_unseen():
    ms = load(SAMPLE_MESHES / "bunny.obj")
    V, F = coords(ms), np.array(ms.current_mesh().face_matrix())
    nm_filters.generate_virtual_scan(ms, view_count=6, output="mesh", seed=0)
    recon = ms.current_mesh()
    R, RF = coords(ms), np.array(recon.face_matrix())
    diagonal = bbox_diagonal(V)
    assert point_surface_distance(R, V, F).mean() < 0.01 * diagonal
    truth = nm_filters.ground_truth(ms)
    assert np.all(truth["scan_view"] == -1)
    assert np.allclose(np.abs(truth["scan_distance"]), np.linalg.norm(R - truth["scan_clean_point"], axis=1))
    assert boundary_loop_count(boundary_edges(RF, len(R)), len(R)) >= 1             # holes
    # the holes are where no view sees: clean vertices farther than two pixel footprints
    # from every sample (same seed, same samples) are far from the reconstruction
    points = load(SAMPLE_MESHES / "bunny.obj")
    nm_filters.generate_virtual_scan(points, view_count=6, seed=0)
    footprint = nm_filters.history(ms)[0]["info"]["pixel_footprint"]
    unseen = cKDTree(coords(points)).query(V)[0] > 2 * footprint
    gap = point_surface_distance(V, R, RF)
    assert 0 < unseen.sum() < 0.01 * len(V)
    assert np.median(gap[unseen]) > 5 * np.median(gap[~unseen])


# ---------------------------------------------------------------- seeds, history, bad input

def test_same_seed_same_bytes_and_the_clean_mesh_is_untouched():
    runs = []
    for seed in (4, 4, 5):
        ms = sphere(3)
        nm_filters.generate_virtual_scan(ms, view_count=2, resolution=64, flying_pixels=0.3,
                                         misregistration_angle=0.2, seed=seed)
        runs.append(coords(ms).tobytes())
        assert nm_filters.history(ms)[0]["seed"] == seed
        ms.set_current_mesh(0)
        assert nm_filters.history(ms) == [] and nm_filters.ground_truth(ms) == {}
    assert runs[0] == runs[1] != runs[2]


@pytest.mark.parametrize("params, parameter", [
    ({"camera_position": [0.1, 0, 0.2], "look_at": [0, 0, -1]}, "camera_position"),   # inside
    ({"camera_position": [3, 0, 0], "look_at": [3, 0, 0]}, "camera_position"),
    ({"camera_position": [0, 0, 5], "look_at": [0, 0, 10]}, "camera_position"),      # nothing seen
    ({"resolution": 0}, "resolution"),
    ({"resolution": 100000}, "resolution"),
    ({"resolution": 20, "aspect": 0.05}, "aspect"),
    ({"model": "kinect_v3"}, "model"),
    ({"view_count": 0}, "view_count"),
    ({"lidar_accuracy": 0.01}, "model"),
    ({"model": "kinect_v2", "v2_axial_c0": -5.0}, "v2_axial_c0"),
    ({"working_distance": 5e-324}, "working_distance"),   # 0 metres per unit (found by test_robustness)
    ({"scene_scale": 1e-310}, "scene_scale"),             # its inverse overflows
])
def test_bad_input_is_refused_with_the_meshset_unchanged(params, parameter):
    assert_refused_untouched(nm_filters.generate_virtual_scan, params, parameter)


# ---------------------------------------------------------------- scripts and batches

def test_virtual_scan_script_reconstructs_from_n_views():
    from nm_filters.pipelines.pipeline_files import load_pipeline
    pipeline = load_pipeline("virtual_scan")
    pipeline.validate()
    assert len(pipeline.variants) == 10
    ms = sphere(3)
    records = pipeline.apply(ms, "tof_3views", key="sphere")
    assert [r["filter"] for r in records] == ["generate_virtual_scan"]
    assert ms.mesh_number() == 2 and ms.current_mesh().face_number() > 1000
    info = nm_filters.history(ms)[-1]["info"]
    assert len(info["cameras"]) == 3 and len(info["samples_per_view"]) == 3
    assert np.all(nm_filters.ground_truth(ms)["scan_view"] == -1)


def test_scan_then_denoise_script_denoises_the_reconstruction():
    from nm_filters.pipelines.pipeline_files import load_pipeline
    pipeline = load_pipeline("scan_then_denoise")
    pipeline.validate()
    assert set(pipeline.variants) == {"scan", "scan_bilateral_normal", "scan_guided_normal",
                                      "scan_feature_preserving"}
    ms = sphere(3)
    pipeline.apply(ms, "scan_bilateral_normal", key="sphere")
    assert [h["filter"] for h in nm_filters.history(ms)] == ["generate_virtual_scan",
                                                            "apply_coord_denoise_bilateral_normal"]
    truth = nm_filters.ground_truth(ms)
    moved = np.linalg.norm(truth["displacement"], axis=1)
    assert moved.max() > 0 and np.isfinite(truth["scan_clean_point"]).all()


def test_a_batch_never_replaces_a_file_of_yours_at_a_range_mesh_name(tmp_path):
    from nm_filters.pipelines.batch import run_batch
    from nm_filters.pipelines.pipeline import Pipeline, Step
    sphere(3).save_current_mesh(str(tmp_path / "ball.ply"))
    pipeline = Pipeline({"range": [Step("generate_virtual_scan", {"view_count": 2, "resolution": 64,
                                                                  "output": "range_meshes"})]})
    out = tmp_path / "out"
    out.mkdir()
    mine = out / "ball_range-virtual_scan_view0.ply"
    mine.write_bytes(b"my own mesh")
    summary = run_batch(pipeline, [tmp_path / "ball.ply"], out, show_progress=False)
    assert summary.failed == 1 and "ball_range-virtual_scan_view0.ply exists" in summary.failures[0][1]
    assert mine.read_bytes() == b"my own mesh" and not (out / "ball_range.ply").exists()
    summary = run_batch(pipeline, [tmp_path / "ball.ply"], out, show_progress=False, overwrite=True)
    assert summary.done == 1 and mine.read_bytes() != b"my own mesh"
    again = run_batch(pipeline, [tmp_path / "ball.ply"], out, show_progress=False)
    assert again.skipped == 1


def test_apply_saves_each_range_mesh_and_refuses_before_writing_over_one(tmp_path, capsys):
    from nm_filters.cli import main
    sphere(3).save_current_mesh(str(tmp_path / "ball.ply"))
    argv = ["apply", "generate_virtual_scan", str(tmp_path / "ball.ply"), str(tmp_path / "scan.ply"),
            "--param", "view_count=3", "--param", "resolution=64", "--param", "output=range_meshes"]
    assert main(argv) == 0
    names = ["scan-virtual_scan_view0.ply", "scan-virtual_scan_view1.ply", "scan.ply"]
    assert sorted(p.name for p in tmp_path.glob("scan*.ply")) == names
    for name, view in zip(names, (0, 1, 2)):
        assert np.all(np.load(tmp_path / f"{name}.npz")["scan_view"] == view)
    for name in ("scan.ply", "scan.ply.json", "scan.ply.npz"):
        (tmp_path / name).unlink()              # only a further output is in the way now
    before = (tmp_path / names[0]).read_bytes()
    capsys.readouterr()
    assert main(argv) == 1
    assert "scan-virtual_scan_view0.ply exists" in capsys.readouterr().err
    assert not (tmp_path / "scan.ply").exists() and (tmp_path / names[0]).read_bytes() == before


def test_a_batch_saves_each_range_mesh_as_its_own_output(tmp_path):
    from nm_filters.pipelines.batch import read_manifest, run_batch
    from nm_filters.pipelines.pipeline import Pipeline, Step
    ms = sphere(3)
    ms.save_current_mesh(str(tmp_path / "ball.ply"))
    pipeline = Pipeline({"range": [Step("generate_virtual_scan", {"view_count": 3, "resolution": 64,
                                                                  "output": "range_meshes"})]})
    out = tmp_path / "out"
    summary = run_batch(pipeline, [tmp_path / "ball.ply"], out, show_progress=False)
    assert summary.done == 1
    names = sorted(p.name for p in out.glob("*.ply"))
    assert names == ["ball_range-virtual_scan_view0.ply", "ball_range-virtual_scan_view1.ply", "ball_range.ply"]
    for name, view in zip(names, (0, 1, 2)):
        truth = np.load(out / f"{name}.npz")
        assert np.all(truth["scan_view"] == view) and len(truth["scan_face"]) > 100
    row = read_manifest(out)["ball_range.ply"]
    assert len(row["files"]) == 9
    again = run_batch(pipeline, [tmp_path / "ball.ply"], out, show_progress=False)
    assert again.skipped == 1 and again.done == 0
