"""Scanner imitation from a virtual camera: depth-sensor noise and occlusion holes.

The paper's reasons for noise are sensor precision and what the sensor cannot see; these
filters model both causes from a pinhole camera placed around the mesh:

* ``apply_coord_noise_depth_sensor`` moves every vertex along its viewing ray (axial noise)
  and across it (lateral noise) by the published noise model of a depth sensor;
* ``compute_selection_occluded_vertices`` / ``meshing_remove_occluded_faces`` select or
  remove what no camera sees (self-occlusion by a z-buffer, back faces, grazing angles).

A camera is ``camera_position`` (mesh units) or, when that is None, one of the named
viewpoints of :data:`nm_filters.kernels.sensor_camera.NAMED_VIEWPOINTS` at ``distance`` bounding-box
diagonals from ``look_at`` (default: the bounding-box centre). A camera inside the mesh
(generalised winding number above 1/2) or at the look-at point is refused.
"""

from __future__ import annotations

import numpy as np

from ..errors import MeshError, ParameterError
from ..kernels import sensor_models as models
from ..kernels.sensor_camera import (NAMED_VIEWPOINTS, camera_frame, incidence_cosines, to_camera,
                              viewpoint_position, winding_number)
from ..kernels.geometry import bbox_diagonal
from ..kernels.sensor_raster import visible_faces
from ..registry import Bool, Choice, Float, Int, Levels, Point, Seed, Subset, shared_text
from ._targets import register_on_target

__all__ = ["apply_coord_noise_depth_sensor", "compute_selection_occluded_vertices",
           "meshing_remove_occluded_faces"]

MODELS = ("kinect_v1", "kinect_v2", "structured_light")
VIEWPOINTS = tuple(NAMED_VIEWPOINTS)
_AXES = ("front", "back", "left", "right", "top", "bottom")   # severity levels: fewer viewpoints
_CORNERS = ("front_left_top", "front_right_top", "back_left_top", "back_right_top",
            "front_left_bottom", "front_right_bottom", "back_left_bottom", "back_right_bottom")
_FOCAL_LENGTH = {"kinect_v1": 585.0, "kinect_v2": 365.0, "structured_light": 580.0}
#: The papers of the depth-camera models, cited as [1]–[3] by every filter that uses them.
DEPTH_CAMERA_REFERENCES = """\
.. [1] C. V. Nguyen, S. Izadi, D. Lovell, "Modeling Kinect Sensor Noise for Improved 3D
   Reconstruction and Tracking", 3DIMPVT 2012.
.. [2] P. Fankhauser et al., "Kinect v2 for Mobile Robot Navigation: Evaluation and
   Modeling", ICAR 2015.
.. [3] K. Khoshelham, S. O. Elberink, "Accuracy and Resolution of Kinect Depth Data for
   Indoor Mapping Applications", Sensors 12(2), 2012."""


#: The constants of the depth-camera models, shared by every sensor filter (defaults: the
#: published values, see the docstrings).
MODEL_CONSTANTS = [
    Float("v1_axial_base", 0.0012, "kinect_v1: constant axial σ term, metres.", low=0.0),
    Float("v1_axial_quadratic", 0.0019, "kinect_v1: coefficient of (z − offset)², metres⁻¹.", low=0.0),
    Float("v1_axial_offset", 0.4, "kinect_v1: depth offset of the quadratic term, metres."),
    Float("v1_axial_angle", 0.0001, "kinect_v1: coefficient of θ²/(π/2 − θ)²/√z, metres^1.5.", low=0.0),
    Float("v1_lateral_base", 0.8, "kinect_v1: constant lateral σ, pixels.", low=0.0),
    Float("v1_lateral_angle", 0.035, "kinect_v1: coefficient of θ/(π/2 − θ), pixels.", low=0.0),
    Float("v2_axial_c0", 1.5, "kinect_v2: constant axial term, mm."),
    Float("v2_axial_c1", -0.5, "kinect_v2: coefficient of z (metres), mm."),
    Float("v2_axial_c2", 0.3, "kinect_v2: coefficient of z², mm."),
    Float("v2_axial_angle", 0.1, "kinect_v2: coefficient of z^1.5·θ²/(π/2 − θ)², mm.", low=0.0),
    Float("v2_lateral", 0.8, "kinect_v2: lateral σ, pixels (assumed, see the docstring).", low=0.0),
    Float("sl_baseline", 0.075, "structured_light: projector-camera baseline, metres.",
          low=0.0, low_open=True),
    Float("sl_disparity_sigma", 0.07, "structured_light: σ of the disparity, pixels.", low=0.0),
    Float("sl_disparity_step", 0.125, "structured_light: disparity quantisation step, pixels "
          "(0: none).", low=0.0),
    Float("sl_lateral", 0.8, "structured_light: lateral σ, pixels (assumed, see the docstring).",
          low=0.0),
]


def _camera_params(single: bool):
    views = (Choice("viewpoint", "front", VIEWPOINTS,
                    "Named viewpoint (used when camera_position is None): 'front' is +z, 'top' +y, "
                    "'right' +x, corners such as 'front_right_top'.") if single else
             Subset("viewpoints", ("front",), VIEWPOINTS,
                    "Named viewpoints (used when camera_position is None); a face is seen if any "
                    "camera sees it."))
    return [
        views,
        Point("camera_position", None, "Camera position in mesh units; None: the named viewpoint(s)."),
        Point("look_at", None, "The point the camera looks at; None: the bounding-box centre."),
        Float("distance", 1.5, "Distance of named viewpoints from look_at, in bounding-box diagonals.",
              low=0.0, low_open=True),
    ]


def _cameras(name, vertices, faces, *, views, camera_position, look_at, distance):
    """Validated camera positions (k, 3) and the look-at point (3,)."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    target = 0.5 * (lo + hi) if look_at is None else np.asarray(look_at, dtype=float)
    diagonal = bbox_diagonal(vertices)
    if camera_position is not None:
        positions = np.asarray([camera_position], dtype=float)
    else:
        if not diagonal > 0:
            raise MeshError(name, "the mesh has a zero-size bounding box, so named viewpoints are "
                            "undefined; give camera_position", "camera_position")
        with np.errstate(over="ignore", invalid="ignore"):   # overflow: refused by check_cameras
            positions = np.array([viewpoint_position(v, target, diagonal, distance) for v in views])
    check_cameras(name, positions, target, vertices, faces)
    return positions, target


def check_cameras(name, positions, target, vertices, faces) -> None:
    """Refuse a camera at the look-at point or inside the mesh (winding number above ½), and
    positions that overflowed (a huge ``distance`` × the bounding-box diagonal)."""
    if not np.all(np.isfinite(positions)):
        raise ParameterError(name, "the camera position overflows a float (distance × the "
                             "bounding-box diagonal); give a smaller distance", "distance")
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    size = max(bbox_diagonal(vertices), float(np.max(np.abs(vertices))), 1e-300)
    for position in positions:
        if np.linalg.norm(position - target) <= 1e-12 * size:
            raise ParameterError(name, f"the camera at {position.tolist()} coincides with the "
                                 "look-at point; it has no viewing direction", "camera_position")
        if len(faces) and np.all(position >= lo) and np.all(position <= hi):
            w = winding_number(position, vertices, faces)
            if abs(w) > 0.5:
                raise MeshError(name, f"the camera at {position.tolist()} is inside the mesh "
                                f"(winding number {w:.2f}); place it outside", "camera_position")


# ---------------------------------------------------------------- sensor noise

@register_on_target("apply_coord_noise_depth_sensor", category="sensor", role="noise", requires_faces=True,
                    levels=Levels(model="kinect_v1", max_angle=70.0, working_distance=[1.0, 2.0, 3.0, 4.0, 5.0]), params=[
    Choice("model", "kinect_v1", MODELS, "Sensor noise model: 'kinect_v1' (Nguyen et al. 2012), "
           "'kinect_v2' (Fankhauser et al. 2015), 'structured_light' (Khoshelham and Elberink 2012)."),
    *_camera_params(single=True),
    Float("scene_scale", None, "Metres per mesh unit; None: chosen so that the camera is "
          "working_distance metres from look_at.", low=0.0, low_open=True, allow_none=True),
    Float("working_distance", 1.5, "Camera-to-look_at distance in metres when scene_scale is None.",
          low=0.0, low_open=True),
    Subset("components", ("axial", "lateral"), ("axial", "lateral"),
           "'axial': along the viewing ray; 'lateral': across it."),
    Float("max_angle", 85.0, "Incidence angles above this (degrees) are taken as this angle; the "
          "models diverge at 90°.", low=0.0, high=90.0, high_open=True),
    Float("focal_length", None, "Focal length in pixels; None: the model's (585 kinect_v1, 365 "
          "kinect_v2, 580 structured_light).", low=0.0, low_open=True, allow_none=True),
    *MODEL_CONSTANTS,
    Bool("selected_only", False, "Move only the vertices in the current vertex selection (e.g. "
         "the inverse of compute_selection_occluded_vertices); the draws are the same as "
         "without it, so a vertex moves identically whether or not the others are selected."),
    Seed(),
])
@shared_text(DEPTH_CAMERA_REFERENCES=DEPTH_CAMERA_REFERENCES)
def apply_coord_noise_depth_sensor(mesh, *, rng, model, viewpoint, camera_position, look_at, distance,
                                   scene_scale, working_distance, components, max_angle,
                                   focal_length, selected_only, **constants):
    """Move every vertex as a depth sensor at a virtual camera would misplace it.

    For vertex p at depth z (along the optical axis, metres) seen at incidence angle θ
    (between its unit vertex normal and the viewing ray, folded into [0°, 90°) and capped at
    ``max_angle``), the axial error changes the depth to z + δ, δ ~ N(0, σ_z(z, θ)²), moving
    p along its ray; the lateral error adds an isotropic Gaussian shift across the ray with
    σ_L(θ)·z/f metres per axis. Acts on the current mesh in place (normals are recomputed)
    and returns the same MeshSet.

    Models (every constant is a parameter; defaults are the papers' values):

    * ``kinect_v1`` [1]_: σ_z = 0.0012 + 0.0019 (z − 0.4)² + 0.0001/√z · θ²/(π/2 − θ)² m
      (the angle term, fitted for θ > 60°, is applied at every angle); σ_L = 0.8 + 0.035
      θ/(π/2 − θ) px; f = 585 px.
    * ``kinect_v2`` [2]_: σ_z = 1.5 − 0.5 z + 0.3 z² + 0.1 z^1.5 θ²/(π/2 − θ)² mm; f = 365 px.
      The lateral σ (0.8 px) is our assumption, not a fitted value of [2].
    * ``structured_light`` [3]_: the disparity d = f b / z gets N(0, σ_d²) noise and is
      quantised to steps of 1/8 px, z' = f b / d'; σ_z ≈ z² σ_d / (f b) with b = 0.075 m,
      f = 580 px and σ_d = 0.07 px (4 cm at 5 m, as measured in [3]). Lateral σ 0.8 px
      (assumed).

    ``scene_scale`` maps mesh units to metres; by default the mesh is placed so that the
    camera is ``working_distance`` (1.5 m) from ``look_at``: with a named viewpoint at the
    default distance of 1.5 diagonals, the bounding-box diagonal is then 1 m.

    References
    ----------
    {DEPTH_CAMERA_REFERENCES}

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> ms = nm_filters.apply_coord_noise_depth_sensor(ms, model="kinect_v2", viewpoint="top", seed=0)
    """
    name = "apply_coord_noise_depth_sensor"
    vertices = np.ascontiguousarray(mesh.vertices)
    faces = mesh.faces()
    positions, target = _cameras(name, vertices, faces, views=(viewpoint,),
                                 camera_position=camera_position, look_at=look_at, distance=distance)
    position = positions[0]
    cam = to_camera(vertices, position, camera_frame(position, target))
    behind = int((cam[:, 2] <= 0).sum())
    if behind:
        raise MeshError(name, f"{behind} vertices are not in front of the camera (depth <= 0); "
                        "place the camera farther away", "camera_position")
    scale = scene_scale if scene_scale is not None else \
        working_distance / float(np.linalg.norm(position - target))
    depth = cam[:, 2] * scale
    normals, valid = mesh.unit_vertex_normals()
    cosines = np.clip(np.abs(incidence_cosines(vertices, normals, position)), 0.0, 1.0)
    theta = np.where(valid, np.arccos(cosines), 0.0)
    theta = np.minimum(theta, np.radians(max_angle))
    f = focal_length if focal_length is not None else _FOCAL_LENGTH[model]
    c = constants

    # a degenerate depth (0 after scaling) gives inf/NaN here: refused by the check below
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        new_depth = depth
        sigma_axial = np.zeros_like(depth)
        if "axial" in components:
            if model == "structured_light":
                kw = dict(focal_length=f, baseline=c["sl_baseline"],
                          disparity_sigma=c["sl_disparity_sigma"])
                sigma_axial = models.structured_light_axial(depth, **kw)
                new_depth = models.structured_light_depth(rng, depth, disparity_step=c["sl_disparity_step"], **kw)
                if not np.all(np.isfinite(new_depth)):
                    raise MeshError(name, "the scene is too far for the disparity model (a quantised "
                                    "disparity fell to 0); use a smaller scene_scale or working_distance",
                                    "scene_scale")
            else:
                if model == "kinect_v1":
                    sigma_axial = models.kinect_v1_axial(
                        depth, theta, base=c["v1_axial_base"], quadratic=c["v1_axial_quadratic"],
                        offset=c["v1_axial_offset"], angle=c["v1_axial_angle"])
                else:
                    sigma_axial = models.kinect_v2_axial(
                        depth, theta, c0=c["v2_axial_c0"], c1=c["v2_axial_c1"], c2=c["v2_axial_c2"],
                        angle=c["v2_axial_angle"])
                    if np.any(sigma_axial < 0):
                        raise ParameterError(name, "these kinect_v2 coefficients give a negative σ at "
                                             f"depth {depth[np.argmin(sigma_axial)]:.3g} m", "v2_axial_c0")
                new_depth = depth + rng.standard_normal(depth.size) * sigma_axial
        offsets = vertices - position
        moved = position + offsets * (new_depth / depth)[:, None]
        sigma_lateral = np.zeros_like(depth)
        if "lateral" in components:
            pixels = {"kinect_v1": lambda: models.kinect_v1_lateral(
                          theta, base=c["v1_lateral_base"], angle=c["v1_lateral_angle"]),
                      "kinect_v2": lambda: np.full_like(theta, c["v2_lateral"]),
                      "structured_light": lambda: np.full_like(theta, c["sl_lateral"])}[model]()
            sigma_lateral = pixels * depth / f
            rays = offsets / np.linalg.norm(offsets, axis=1)[:, None]
            shift = rng.standard_normal((depth.size, 3)) * (sigma_lateral / scale)[:, None]
            shift -= np.einsum("ij,ij->i", shift, rays)[:, None] * rays
            moved += shift
    if selected_only:
        moved = np.where(mesh.vertex_selection()[:, None], moved, vertices)
    if not np.all(np.isfinite(moved)):
        raise MeshError(name, "the modelled displacements are not finite; check the model constants")
    mesh.write_vertex_coordinates(moved)
    return {"camera_position": position.tolist(), "look_at": target.tolist(),
            "scene_scale": float(scale), "focal_length": float(f),
            "mean_depth_m": float(depth.mean()),
            "mean_axial_sigma_m": float(sigma_axial.mean()),
            "mean_lateral_sigma_m": float(sigma_lateral.mean()),
            "vertices_without_normal": int((~valid).sum())}


# ---------------------------------------------------------------- occlusion

def _occlusion_params():
    return _camera_params(single=False) + [
        Int("resolution", 1024, "Pixels along the longer side of each camera's z-buffer.",
            low=16, high=16384),
        Float("field_of_view", 120.0, "Full opening angle of the cameras, degrees; outside it "
              "nothing is seen.", low=1.0, high=179.0),
        Float("max_angle", 90.0, "Grazing-angle limit, degrees: faces seen more obliquely than this "
              "from every camera are lost (90: only faces turned away are lost).",
              low=0.0, high=90.0, low_open=True),
        Bool("backface_culling", True, "Faces whose normal points away from a camera are not "
             "seen by it (they still occlude)."),
    ]


def _seen_faces(name, mesh, *, viewpoints, camera_position, look_at, distance, resolution,
                field_of_view, max_angle, backface_culling):
    vertices = np.ascontiguousarray(mesh.vertices)
    faces = mesh.faces()
    positions, target = _cameras(name, vertices, faces, views=viewpoints,
                                 camera_position=camera_position, look_at=look_at, distance=distance)
    seen = visible_faces(vertices, faces, positions, target, resolution=resolution,
                         field_of_view=field_of_view, max_angle=max_angle,
                         backface_culling=backface_culling)
    return vertices, faces, positions, seen


def _seen_vertices(n_vertices: int, faces: np.ndarray, seen: np.ndarray) -> np.ndarray:
    mask = np.zeros(n_vertices, dtype=bool)
    mask[faces[seen].ravel()] = True
    return mask


@register_on_target("compute_selection_occluded_vertices", category="sensor", role="selection",
                    requires_faces=True, params=_occlusion_params())
def compute_selection_occluded_vertices(mesh, **params):
    """Select the vertices that no camera sees: those on no face any camera sees.

    A face is seen by a camera when a z-buffer of the whole mesh shows it (self-occlusion),
    it faces the camera (``backface_culling``), it is within the field of view and seen at
    most ``max_angle`` from its normal. Unreferenced vertices are selected too (no camera
    sees a surface there). The face selection is left as it is; the mesh itself is not
    changed.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> ms = nm_filters.compute_selection_occluded_vertices(ms, viewpoints=["front", "back"])
    >>> 0 < ms.current_mesh().selected_vertex_number() < 642
    True
    """
    vertices, faces, positions, seen = _seen_faces("compute_selection_occluded_vertices", mesh, **params)
    occluded = ~_seen_vertices(len(vertices), faces, seen)
    mesh.set_vertex_selection(occluded)
    return {"cameras": positions.tolist(), "occluded_vertices": int(occluded.sum())}


@register_on_target("meshing_remove_occluded_faces", category="sensor", role="removal", requires_faces=True,
                    params=_occlusion_params(), levels=Levels(viewpoints=[_AXES + _CORNERS, _AXES + _CORNERS[:4], _AXES,
                                                                          _AXES[:5], ("front", "right", "top")],
                                                              max_angle=40.0))
def meshing_remove_occluded_faces(mesh, **params):
    """Remove the faces that no camera sees, then the vertices left unreferenced.

    Holes from occlusion and unreachable angles (see
    :func:`compute_selection_occluded_vertices` for when a face is seen). A degenerate
    (zero-area) face is kept when all its vertices lie on seen faces. Refuses (before
    touching the mesh) when no face would remain. Acts on the current mesh in place.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> ms = nm_filters.meshing_remove_occluded_faces(ms, viewpoints=["top"], max_angle=80)
    >>> ms.current_mesh().face_number() < 1280
    True
    """
    name = "meshing_remove_occluded_faces"
    vertices, faces, positions, seen = _seen_faces(name, mesh, **params)
    if not seen.any():
        raise MeshError(name, "no face is seen from the chosen cameras; nothing would remain",
                        "viewpoints" if params["camera_position"] is None else "camera_position")
    on_seen = _seen_vertices(len(vertices), faces, seen)
    corners = vertices[faces]
    degenerate = np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]),
                                axis=1) == 0
    keep = seen | (degenerate & on_seen[faces].all(axis=1))
    mesh.remove_faces(~keep)
    return {"cameras": positions.tolist(), "removed_faces": int((~keep).sum())}
