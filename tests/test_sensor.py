"""Depth-sensor noise and occlusion from virtual cameras (nm_filters.filters.sensor)."""

from __future__ import annotations

import numpy as np
import pymeshlab
import pytest

import nm_filters
from nm_filters.kernels import sensor_models
from nm_filters.kernels.geometry import face_areas

from helpers import SAMPLE_MESHES, assert_refused_untouched, coords, load, sphere

F_V1 = 585.0


def plane(distance: float, tilt_deg: float = 0.0, size: float = 0.1, n: int = 101) -> pymeshlab.MeshSet:
    """An n×n grid of side ``size`` centred at the origin, normal +z tilted about x."""
    t = np.linspace(-size / 2, size / 2, n)
    x, y = np.meshgrid(t, t)
    V = np.column_stack([x.ravel(), y.ravel(), np.zeros(n * n)])
    a = np.radians(tilt_deg)
    rot = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    V = V @ rot.T
    idx = np.arange(n * n).reshape(n, n)
    q = np.column_stack([idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()])
    F = np.vstack([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(V, F))
    return ms


def kinect(ms, distance, **kw):
    return nm_filters.apply_coord_noise_depth_sensor(
        ms, model="kinect_v1", camera_position=[0, 0, distance], look_at=[0, 0, 0], scene_scale=1.0,
        seed=kw.pop("seed", 7), **kw)


def view_geometry(V, distance, tilt_deg):
    cam = np.array([0.0, 0.0, distance])
    rays = V - cam
    rays /= np.linalg.norm(rays, axis=1)[:, None]
    a = np.radians(tilt_deg)
    normal = np.array([0.0, -np.sin(a), np.cos(a)])
    theta = np.arccos(np.abs(rays @ normal))
    return cam, rays, theta


# ---------------------------------------------------------------- Kinect v1 axial / lateral

@pytest.mark.parametrize("distance", [1.0, 2.0, 3.0])
def test_kinect_v1_axial_sigma_facing_plane(distance):
    ms = plane(distance, size=0.2)
    before = coords(ms)
    kinect(ms, distance, components=["axial"])
    dz = -(coords(ms)[:, 2] - before[:, 2])  # depth is distance - z
    expected = 0.0012 + 0.0019 * (distance - 0.4) ** 2
    assert abs(dz.std() / expected - 1) < 0.10
    assert abs(dz.mean()) < 4 * expected / np.sqrt(dz.size)


def test_kinect_v1_axial_moves_along_the_ray():
    distance = 1.0
    ms = plane(distance, size=0.4)
    before = coords(ms)
    kinect(ms, distance, components=["axial"])
    shift = coords(ms) - before
    _, rays, _ = view_geometry(before, distance, 0.0)
    across = shift - np.einsum("ij,ij->i", shift, rays)[:, None] * rays
    assert np.abs(across).max() < 1e-9
    assert np.linalg.norm(shift, axis=1).max() > 1e-3


@pytest.mark.parametrize("component", ["axial", "lateral"])
def test_kinect_v1_grows_with_tilt_as_modelled(component):
    distance = 1.5
    measured = []
    for tilt in (0.0, 60.0, 80.0):
        ms = plane(distance, tilt)
        before = coords(ms)
        kinect(ms, distance, components=[component])
        shift = coords(ms) - before
        cam, rays, theta = view_geometry(before, distance, tilt)
        along = np.einsum("ij,ij->i", shift, rays)
        if component == "axial":
            depth = distance - before[:, 2]
            dz = along * np.abs(rays[:, 2])          # change of depth along the optical axis
            predicted = sensor_models.kinect_v1_axial(depth, theta)
            sigma = dz.std()
        else:
            across = shift - along[:, None] * rays
            depth = distance - before[:, 2]
            predicted = sensor_models.kinect_v1_lateral(theta) * depth / F_V1
            sigma = np.sqrt((across ** 2).sum(axis=1).mean() / 2)   # per axis
        rms = np.sqrt(np.mean(predicted ** 2))
        assert abs(sigma / rms - 1) < 0.05, (tilt, sigma, rms)
        measured.append(sigma)
    assert measured[0] < measured[1] < measured[2]


def test_models_kinect_v2_and_structured_light_facing_plane():
    distance = 2.0
    ms = plane(distance)
    before = coords(ms)
    nm_filters.apply_coord_noise_depth_sensor(ms, model="kinect_v2", camera_position=[0, 0, distance],
                                              look_at=[0, 0, 0], scene_scale=1.0,
                                              components=["axial"], seed=3)
    dz = before[:, 2] - coords(ms)[:, 2]
    assert abs(dz.std() / (1e-3 * (1.5 - 0.5 * 2 + 0.3 * 4)) - 1) < 0.10
    ms = plane(distance)
    nm_filters.apply_coord_noise_depth_sensor(ms, model="structured_light", camera_position=[0, 0, distance],
                                              look_at=[0, 0, 0], scene_scale=1.0,
                                              components=["axial"], sl_disparity_step=0.0, seed=3)
    dz = before[:, 2] - coords(ms)[:, 2]
    assert abs(dz.std() / sensor_models.structured_light_axial(distance) - 1) < 0.10
    ms = plane(distance)
    nm_filters.apply_coord_noise_depth_sensor(ms, model="structured_light", camera_position=[0, 0, distance],
                                              look_at=[0, 0, 0], scene_scale=1.0,
                                              components=["axial"], sl_disparity_sigma=0.0, seed=3)
    depths = np.unique(np.round(distance - coords(ms)[:, 2], 9))
    assert depths.size == 1                      # quantised to one disparity level
    assert abs(depths[0] - distance) < distance ** 2 * 0.125 / (580 * 0.075)


def test_scene_scale_default_fits_working_distance():
    ms = sphere(3)
    nm_filters.apply_coord_noise_depth_sensor(ms, working_distance=2.5, seed=1)
    info = nm_filters.history(ms)[-1]["info"]
    assert info["mean_depth_m"] == pytest.approx(2.5, rel=1e-9)
    assert info["scene_scale"] == pytest.approx(2.5 / (1.5 * 2 * np.sqrt(3)), rel=1e-3)


def test_same_seed_same_bytes():
    a, b = sphere(3), sphere(3)
    for ms in (a, b):
        nm_filters.apply_coord_noise_depth_sensor(ms, model="kinect_v1", viewpoint="front_left_top", seed=11)
    assert coords(a).tobytes() == coords(b).tobytes()


# ---------------------------------------------------------------- occlusion

def _cap_degrees(distance_over_radius):
    return np.degrees(np.arccos(1.0 / distance_over_radius))


@pytest.mark.parametrize("subdiv, resolution", [(4, 1024), (6, 256)])
def test_sphere_loses_far_half(subdiv, resolution):
    ms = sphere(subdiv)
    V0 = coords(ms)
    total_area = face_areas(V0, ms.current_mesh().face_matrix()).sum()
    nm_filters.meshing_remove_occluded_faces(ms, viewpoints=["front"], resolution=resolution)
    V, F = coords(ms), ms.current_mesh().face_matrix()
    centroids = V[F].mean(axis=1)
    unit = centroids / np.linalg.norm(centroids, axis=1)[:, None]
    assert (unit[:, 2] > 0).all()                # nothing of the far half is left
    cap = _cap_degrees(1.5 * 2 * np.sqrt(3))     # camera at 1.5 bbox diagonals
    kept_area = face_areas(V, F).sum() / total_area
    assert kept_area == pytest.approx((1 - np.cos(np.radians(cap))) / 2, abs=0.01)
    # every face well inside the visible cap is still there
    ms2 = sphere(subdiv)
    V2, F2 = coords(ms2), ms2.current_mesh().face_matrix()
    c2 = V2[F2].mean(axis=1)
    ang = np.degrees(np.arccos(c2[:, 2] / np.linalg.norm(c2, axis=1)))
    assert len(F) >= int((ang < cap - 3).sum())


def test_cube_face_on_keeps_exactly_the_visible_face():
    ms = pymeshlab.MeshSet()
    ms.create_cube()
    ms.meshing_surface_subdivision_midpoint(iterations=2, threshold=pymeshlab.PureValue(0))
    n_faces = ms.current_mesh().face_number()
    nm_filters.meshing_remove_occluded_faces(ms, viewpoints=["front"])
    V, F = coords(ms), ms.current_mesh().face_matrix()
    assert n_faces == 192
    assert len(F) == 32 and len(V) == 25
    assert np.allclose(V[:, 2], 0.5)


def test_cube_selection_marks_all_but_the_front_face():
    ms = pymeshlab.MeshSet()
    ms.create_cube()
    ms.meshing_surface_subdivision_midpoint(iterations=2, threshold=pymeshlab.PureValue(0))
    V = coords(ms)
    nm_filters.compute_selection_occluded_vertices(ms, viewpoints=["front"])
    selected = np.array(ms.current_mesh().vertex_selection_array())
    assert np.array_equal(selected, ~np.isclose(V[:, 2], 0.5))
    assert ms.current_mesh().face_number() == 192


@pytest.mark.parametrize("shape", ["create_cube", "create_octahedron"])
def test_two_opposite_viewpoints_see_a_convex_mesh_whole(shape):
    ms = pymeshlab.MeshSet()
    getattr(ms, shape)()
    n = ms.current_mesh().face_number()
    nm_filters.compute_selection_occluded_vertices(ms, viewpoints=["front_right_top", "back_left_bottom"])
    assert ms.current_mesh().selected_vertex_number() == 0
    nm_filters.meshing_remove_occluded_faces(ms, viewpoints=["front_right_top", "back_left_bottom"])
    assert ms.current_mesh().face_number() == n


def test_sphere_hidden_behind_another_sphere():
    front, back = sphere(4), sphere(4)
    Vf, Ff = coords(front), front.current_mesh().face_matrix()
    centre = np.array([0.0, 0.0, -5.0])
    Vb = 3.0 * coords(back) + centre
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(np.vstack([Vf, Vb]), np.vstack([Ff, Ff + len(Vf)])))
    camera = np.array([0.0, 0.0, 6.0])
    nm_filters.compute_selection_occluded_vertices(ms, camera_position=camera.tolist(), look_at=[0, 0, -2])
    selected = np.array(ms.current_mesh().vertex_selection_array())[len(Vf):]
    # analytic shadow: a rear vertex is hidden when its ray from the camera meets the front sphere
    rays = Vb - camera
    dist = np.linalg.norm(np.cross(rays, -camera), axis=1) / np.linalg.norm(rays, axis=1)
    cos_view = np.einsum("ij,ij->i", (Vb - centre) / 3.0, camera - Vb) / np.linalg.norm(camera - Vb, axis=1)
    hidden = dist < 0.85   # margin: a face straddling the shadow border is seen
    clear = (dist > 1.15) & (cos_view > 0.1)
    assert hidden.sum() > 50 and clear.sum() > 50
    assert selected[hidden].all()
    assert not selected[clear].any()


def test_grazing_angle_limit():
    ms = sphere(4)
    nm_filters.meshing_remove_occluded_faces(ms, viewpoints=["front"], max_angle=60)
    V, F = coords(ms), ms.current_mesh().face_matrix()
    centroids = V[F].mean(axis=1)
    normals = centroids / np.linalg.norm(centroids, axis=1)[:, None]
    camera = np.array([0, 0, 1.5 * 2 * np.sqrt(3)])
    to_cam = camera - centroids
    to_cam /= np.linalg.norm(to_cam, axis=1)[:, None]
    # face normals of the icosphere deviate from the radial direction by a few degrees
    assert np.degrees(np.arccos(np.einsum("ij,ij->i", normals, to_cam))).max() < 63
    full = sphere(4)
    nm_filters.meshing_remove_occluded_faces(full, viewpoints=["front"])
    assert len(F) < full.current_mesh().face_number()


def test_occlusion_on_bunny_keeps_a_plausible_part():
    ms = load(SAMPLE_MESHES / "bunny.obj")
    n = ms.current_mesh().face_number()
    nm_filters.meshing_remove_occluded_faces(ms, viewpoints=["front", "back"])
    kept = ms.current_mesh().face_number()
    assert 0.5 * n < kept < n


# ---------------------------------------------------------------- bad input

def _unchanged(ms, before):
    return np.array_equal(coords(ms), before)


def test_camera_inside_the_mesh_is_refused():
    ms = sphere(3)
    before = coords(ms)
    for fn in (nm_filters.apply_coord_noise_depth_sensor, nm_filters.meshing_remove_occluded_faces,
               nm_filters.compute_selection_occluded_vertices):
        with pytest.raises(nm_filters.MeshError) as err:
            fn(ms, camera_position=[0.1, 0, 0.2], look_at=[0, 0, -1])
        assert err.value.parameter == "camera_position" and "inside" in str(err.value)
    assert _unchanged(ms, before) and ms.current_mesh().face_number() == 1280


def test_camera_at_look_at_point_is_refused():
    ms = sphere(3)
    with pytest.raises(nm_filters.ParameterError) as err:
        nm_filters.apply_coord_noise_depth_sensor(ms, camera_position=[3, 0, 0], look_at=[3, 0, 0])
    assert err.value.parameter == "camera_position"
    with pytest.raises(nm_filters.ParameterError):
        nm_filters.meshing_remove_occluded_faces(ms, camera_position=[0, 0, 0])


@pytest.mark.parametrize("params, parameter", [
    ({"model": "kinect_v3"}, "model"),
    ({"scene_scale": 0.0}, "scene_scale"),
    ({"scene_scale": -1.0}, "scene_scale"),
    ({"working_distance": 0.0}, "working_distance"),
    ({"viewpoint": "frnt"}, "viewpoint"),
    ({"v2_axial_c0": -5.0, "model": "kinect_v2"}, "v2_axial_c0"),
])
def test_bad_parameters_are_refused(params, parameter):
    assert_refused_untouched(nm_filters.apply_coord_noise_depth_sensor, params, parameter,
                             nm_filters.ParameterError)


def test_vertices_behind_the_camera_are_refused():
    ms = sphere(3)
    with pytest.raises(nm_filters.MeshError) as err:
        nm_filters.apply_coord_noise_depth_sensor(ms, camera_position=[0, 0, 1.5], look_at=[0, 0, 3])
    assert err.value.parameter == "camera_position"


def test_nothing_visible_is_refused():
    ms = sphere(3)
    with pytest.raises(nm_filters.MeshError):
        nm_filters.meshing_remove_occluded_faces(ms, camera_position=[0, 0, 5], look_at=[0, 0, 10])
    assert ms.current_mesh().face_number() == 1280


def test_mesh_outside_a_narrow_field_of_view_is_not_seen():
    ms = sphere(3)
    nm_filters.compute_selection_occluded_vertices(ms, camera_position=[0, 0, 5], look_at=[5, 0, 5.5],
                                                   field_of_view=1.0)
    assert ms.current_mesh().selected_vertex_number() == 642


def test_selected_only_moves_just_the_seen_vertices_identically():
    full, part = sphere(3), sphere(3)
    before = coords(full)
    nm_filters.apply_coord_noise_depth_sensor(full, seed=4)
    nm_filters.compute_selection_occluded_vertices(part)
    part.apply_selection_inverse(invverts=True, invfaces=False)
    seen = np.array(part.current_mesh().vertex_selection_array())
    nm_filters.apply_coord_noise_depth_sensor(part, selected_only=True, seed=4)
    assert 0 < seen.sum() < 642
    assert np.array_equal(coords(part)[~seen], before[~seen])
    assert np.allclose(coords(part)[seen], coords(full)[seen], rtol=0, atol=1e-12)
