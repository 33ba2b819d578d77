"""A virtual range scanner: the clean mesh scanned on a sensor's pixel grid from N cameras,
with per-pixel sensor noise, the artefacts of real scans, and ground truth for every sample.

``generate_virtual_scan`` follows pymeshlab's ``generate_*`` convention: it adds meshes to
the MeshSet (the last one becomes current) and leaves the clean mesh as it is. The per-view
work is :func:`nm_filters.kernels.scan.scan_view` (pure numpy, drawn by the package's
one rasteriser); this module validates, places the cameras, fuses the views and adds the
outputs with their ground truth (``ground_truth(ms)`` fields ``scan_view``, ``scan_face``,
``scan_clean_point``, ``scan_distance``).
"""

from __future__ import annotations

import numpy as np

from .. import meshset, records
from ..errors import MeshError, ParameterError
from ..kernels import sensor_models
from ..kernels.sensor_camera import viewpoint_position
from ..kernels.scan_camera import focal_length, grid_triangles, image_size
from ..kernels.sensor_raster import unit_face_normals
from ..kernels.geometry import bbox_diagonal, mean_edge_length
from ..kernels.scan import MODELS, rigid_motion, scan_view
from ..lazy import lazy_import
from ..registry import GENERATED_MESHES, Choice, Float, Int, Point, Seed, Subset, register, shared_text
from .sensor import DEPTH_CAMERA_REFERENCES, MODEL_CONSTANTS, VIEWPOINTS, check_cameras

spatial = lazy_import("scipy.spatial")                        # imported when a scan runs
distances = lazy_import("nm_filters.kernels.distances")

__all__ = ["generate_virtual_scan", "OUTPUTS", "DEFAULT_FIELD_OF_VIEW", "evenly_spread_directions"]

OUTPUTS = ("points", "range_meshes", "mesh")
#: The sensors' own horizontal fields of view, degrees: Kinect v1 57° (f ≈ 585 px at 640),
#: Kinect v2 70.6° (f ≈ 365 px at 512), the PrimeSense-class structured-light and Redwood
#: sensors 57°, Azure Kinect NFOV 75°; 60° for ``ideal`` and ``lidar``.
DEFAULT_FIELD_OF_VIEW = {"ideal": 60.0, "kinect_v1": 57.0, "kinect_v2": 70.6, "structured_light": 57.0,
                         "redwood": 57.0, "tof": 75.0, "lidar": 60.0}
_TRUTH = "virtual_scan"
_MAX_PIXELS = 16_000_000   # 4096 × 4096: larger images are refused as absurd
_POISSON_DEPTH = (5, 10)


def evenly_spread_directions(count: int) -> np.ndarray:
    """``count`` unit directions spread evenly over the sphere (a Fibonacci lattice), (count, 3).

    The first points up-front (+z, the ``front`` viewpoint) when ``count`` is 1; for more
    the lattice runs from +y to −y with golden-angle steps about the y axis.

    Examples
    --------
    >>> d = evenly_spread_directions(6)
    >>> d.shape, bool(np.allclose(np.linalg.norm(d, axis=1), 1))
    ((6, 3), True)
    """
    if count == 1:
        return np.array([[0.0, 0.0, 1.0]])
    k = np.arange(count) + 0.5
    y = 1 - 2 * k / count
    radius = np.sqrt(1 - y ** 2)
    phi = np.pi * (3 - np.sqrt(5)) * k
    return np.column_stack([radius * np.sin(phi), y, radius * np.cos(phi)])


def _checks():
    def lidar_only(v):
        if v["model"] != "lidar" and (v["lidar_accuracy"] is not None or v["lidar_beam_jitter"] is not None):
            return "model", "lidar_accuracy / lidar_beam_jitter apply to model='lidar' only"
        return None

    def pixels(v):
        width, height = image_size(v["resolution"], v["aspect"])
        if width < 2 or height < 2:
            return "aspect", f"resolution {v['resolution']} and aspect {v['aspect']:g} give a " \
                             f"{width}×{height} image; both sides need 2 pixels or more"
        if width * height > _MAX_PIXELS:
            return "resolution", f"a {width}×{height} image is over {_MAX_PIXELS} pixels"
        return None
    return [lidar_only, pixels]


@register("generate_virtual_scan", category="scan", role="generator", requires_faces=True, checks=_checks(), params=[
    Choice("model", "kinect_v1", MODELS, "Per-pixel sensor model: 'ideal' (no noise), 'kinect_v1', "
           "'kinect_v2', 'structured_light', 'redwood', 'tof', 'lidar' (see the docstring)."),
    Subset("viewpoints", ("front",), VIEWPOINTS, "Named viewpoints (used when view_count and "
           "camera_position are None)."),
    Int("view_count", None, "N cameras spread evenly around the mesh; replaces viewpoints.",
        low=1, high=256, allow_none=True),
    Point("camera_position", None, "One camera in mesh units; replaces viewpoints and view_count."),
    Point("look_at", None, "The point every camera looks at; None: the bounding-box centre."),
    Float("distance", 1.5, "Distance of the cameras from look_at, in bounding-box diagonals "
          "(named viewpoints and view_count).", low=0.0, low_open=True),
    Int("resolution", 640, "Pixels along the longer image side.", low=2, high=4096),
    Float("aspect", 4 / 3, "Image width / height.", low=0.05, high=20.0),
    Float("field_of_view", None, "Horizontal full angle, degrees; None: the sensor's own (57° "
          "kinect_v1, structured_light, redwood; 70.6° kinect_v2; 75° tof; 60° ideal, lidar).",
          low=1.0, high=170.0, allow_none=True),
    Float("scene_scale", None, "Metres per mesh unit; None: chosen so that the first camera is "
          "working_distance metres from look_at.", low=0.0, low_open=True, allow_none=True),
    Float("working_distance", 1.5, "Camera-to-look_at distance in metres when scene_scale is None.",
          low=0.0, low_open=True),
    Choice("output", "points", OUTPUTS, "'points': one point cloud of every view's samples; "
           "'range_meshes': one triangulated range image per view; 'mesh': the views fused and "
           "reconstructed (screened Poisson, trimmed, cleaned)."),
    Float("grazing_limit", 80.0, "Dropout: pixels whose surface is seen more than this many degrees "
          "from its normal return nothing (90: none lost).", low=0.0, high=90.0, low_open=True),
    Float("max_angle", 85.0, "Incidence angles above this (degrees) are taken as this angle inside "
          "the noise models, which diverge at 90°.", low=0.0, high=90.0, high_open=True),
    Float("flying_pixels", 0.0, "Fraction of the pixels on the near side of a depth discontinuity "
          "that report a depth between both sides (0: off; 0.3 is typical).", low=0.0, high=1.0),
    Float("depth_jump", 0.03, "A depth discontinuity: neighbouring depths differing by more than "
          "this fraction; range meshes are cut there.", low=0.0, low_open=True),
    Float("misregistration_angle", 0.0, "Per view, a rotation of exactly this many degrees about a "
          "random axis through look_at (0: off; 0.1–0.5 is typical).", low=0.0, high=45.0),
    Float("misregistration_shift", 0.0, "Per view, a translation of exactly this length in a random "
          "direction, in misregistration_unit (0: off).", low=0.0),
    Choice("misregistration_unit", "mean_edge", ("mean_edge", "metres"),
           "Unit of misregistration_shift: ℓ (mean edge length) or metres."),
    *MODEL_CONSTANTS,
    Float("redwood_jitter", 0.25, "redwood: σ of the lateral pixel jitter, pixels.", low=0.0),
    Float("redwood_baseline", 35.130, "redwood: focal length × baseline, px·m.", low=0.0, low_open=True),
    Float("redwood_disparity_sigma", 0.027778, "redwood: σ of the disparity, pixels.", low=0.0),
    Float("redwood_disparity_step", 0.125, "redwood: disparity step, pixels.", low=0.0),
    Float("redwood_max_depth", 10.0, "redwood: no depth at or beyond this, metres.", low=0.0, low_open=True),
    Float("tof_sigma", 0.017, "tof: random error σ at tof_max_range, metres (linear in depth).", low=0.0),
    Float("tof_min_range", 0.5, "tof: no depth nearer than this, metres.", low=0.0),
    Float("tof_max_range", 3.86, "tof: the mode's far limit, metres (no depth beyond).",
          low=0.0, low_open=True),
    Float("tof_bias_base", 0.011, "tof: systematic error bound, constant part, metres.", low=0.0),
    Float("tof_bias_relative", 0.001, "tof: systematic error bound, fraction of the depth.", low=0.0),
    Choice("scanner", "riegl_vz400", tuple(sensor_models.LIDAR_SCANNERS),
           "lidar: preset from HELIOS++'s scanner table (accuracy, beam divergence)."),
    Float("lidar_accuracy", None, "lidar: range σ, metres; None: the scanner's (5 mm VZ-400, 30 mm "
          "VLP-16).", low=0.0, allow_none=True),
    Float("lidar_beam_jitter", None, "lidar: σ of the beam's angular jitter, radians; None: the "
          "scanner's beam divergence (0.3 mrad VZ-400, 0.7 mrad VLP-16).", low=0.0, high=0.1,
          allow_none=True),
    Float("lidar_ppm", 0.0, "lidar: distance-proportional range σ, parts per million of the range.",
          low=0.0),
    Int("poisson_depth", None, "mesh output: octree depth of the reconstruction; None: from the "
        "sample spacing (see the docstring).", low=3, high=12, allow_none=True),
    Float("trim_distance", 2.0, "mesh output: reconstructed faces farther than this many sample "
          "spacings from every sample are trimmed away (holes where no view sees).",
          low=0.0, low_open=True),
    Seed(),
])
@shared_text(DEPTH_CAMERA_REFERENCES=DEPTH_CAMERA_REFERENCES)
def generate_virtual_scan(ms, *, rng, model, viewpoints, view_count, camera_position, look_at,
                          distance, resolution, aspect, field_of_view, scene_scale, working_distance,
                          output, grazing_limit, max_angle, flying_pixels, depth_jump,
                          misregistration_angle, misregistration_shift, misregistration_unit,
                          scanner, lidar_accuracy, lidar_beam_jitter, poisson_depth, trim_distance,
                          **constants):
    """Scan the current mesh with a virtual range sensor; add the scan to the MeshSet.

    Every camera renders a depth image of the mesh (depth = distance along the optical
    axis), the chosen ``model`` measures every pixel, and the samples of all views make the
    ``output``. The clean mesh is not changed; the new mesh(es) are appended and the last
    becomes current (pymeshlab's ``generate_*`` convention). Each sample keeps its own
    camera: its noise is that of the view that saw it.

    Cameras: ``camera_position`` (one camera), else ``view_count`` (N cameras spread evenly,
    :func:`evenly_spread_directions`), else the named ``viewpoints``; all at ``distance``
    bounding-box diagonals from ``look_at``. The image is ``resolution`` pixels along its
    longer side with width / height = ``aspect`` (640 × 480 by default); the focal length in
    pixels is f = (width / 2) / tan(field_of_view / 2). ``scene_scale`` maps mesh units to
    metres (default: the first camera ``working_distance`` = 1.5 m from look_at).

    Per pixel (see :mod:`nm_filters.kernels.scan`): pixels seen more obliquely than
    ``grazing_limit`` drop out; the lateral noise moves the point where the pixel measures
    the surface; the model turns its depth z (range r for lidar), in metres, into the
    measured one. Models and their defaults (every constant a parameter):

    * ``ideal``: the exact clean surface point of the pixel ray.
    * ``kinect_v1`` [1]_, ``kinect_v2`` [2]_, ``structured_light`` [3]_: the formulas of
      :func:`apply_coord_noise_depth_sensor`, per pixel; f from the field of view.
    * ``redwood`` [4]_ [5]_: simdepth's model, as habitat-sim uses it: the pixel reads the
      depth of its neighbour at a jitter of σ 0.25 px rounded to a pixel, 2 × 2 downsampled;
      disparity 35.130 / z + N(0, 0.027778²) rounded to 1/8 px; depth 35.130 · 8 /
      round(8 · disparity); nothing at or beyond 10 m. Without simdepth's per-pixel
      distortion table (data we do not have).
    * ``tof`` [6]_: Azure Kinect NFOV-class time of flight: σ(z) = 17 mm · z / 3.86 m plus a
      bias smooth over the image and fixed per view, the bias at most 11 mm + 0.1 % z; nothing
      outside 0.5–3.86 m. Multipath interference is out of scope.
    * ``lidar`` [7]_: range r + N(0, σ²), σ = accuracy · (1 + r · ppm · 10⁻⁶ / accuracy);
      the beam direction jitters by N(0, beam_jitter²) per axis (the sample is reported
      along the nominal beam). Presets ``scanner`` from HELIOS++'s table: ``riegl_vz400``
      (5 mm, 0.3 mrad), ``velodyne_vlp16`` (30 mm, 0.7 mrad); their beam divergence is
      used as the jitter σ. The beams follow the pinhole grid, not the scanner's pattern.

    Artefacts: ``flying_pixels`` (default 0, off), ``grazing_limit`` (default 80°),
    ``misregistration_angle`` / ``_shift`` (default 0, off: each view's samples are moved
    by a rigid motion of exactly that size about look_at).

    Outputs:

    * ``points``: one point cloud of all samples, normals from pymeshlab's
      ``compute_normal_for_point_clouds`` (k = 10) turned towards each sample's camera,
      vertex quality = view index;
    * ``range_meshes``: one mesh per view, the pixel grid triangulated, cut where
      neighbouring depths differ by more than ``depth_jump``; vertex quality = view index;
    * ``mesh``: the points reconstructed by pymeshlab's screened Poisson, octree depth
      clip(ceil(log2(1.1 · L / (4 s))), 5, 10) (cells of about 4 pixel footprints; L the
      largest side of the samples' box, s the pixel footprint at the mean depth, one thread);
      faces with a vertex farther than ``trim_distance`` · s from every sample are trimmed
      (holes where no view sees), then pieces under 1 % of the faces, null faces and
      unreferenced vertices are removed.

    Ground truth, per output vertex (``nm_filters.ground_truth``, the batch's ``.npz``):
    ``scan_view`` (int), ``scan_face`` (the clean face the pixel ray met), ``scan_clean_point``
    (the exact clean point) and ``scan_distance`` (signed distance from it along the clean
    face normal). For ``mesh`` the clean point is the nearest one and ``scan_view`` is −1.

    References
    ----------
    {DEPTH_CAMERA_REFERENCES}
    .. [4] A. Teichman, S. Miller, S. Thrun, "Unsupervised Intrinsic Calibration of Depth
       Sensors via SLAM" (CLAMS), RSS 2013; S. Choi, Q.-Y. Zhou, V. Koltun, "Robust
       Reconstruction of Indoor Scenes", CVPR 2015 (redwood-data.org simdepth).
    .. [5] M. Savva et al., "Habitat: A Platform for Embodied AI Research", ICCV 2019
       (``RedwoodDepthNoiseModel``).
    .. [6] Microsoft, "Azure Kinect DK hardware specifications" (depth camera).
    .. [7] L. Winiwarter et al., "Virtual laser scanning with HELIOS++", Remote Sensing of
       Environment 269, 2022 (scanner table ``data/scanners_tls.xml``).

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> ms = nm_filters.generate_virtual_scan(ms, model="kinect_v2", view_count=2, resolution=64, seed=0)
    >>> ms.mesh_number(), ms.current_mesh().face_number()     # the clean mesh and a point cloud
    (2, 0)
    >>> len(nm_filters.ground_truth(ms)["scan_view"]) == ms.current_mesh().vertex_number()
    True
    """
    name = "generate_virtual_scan"
    clean_id = meshset.current_mesh_id(ms)
    vertices = meshset.vertex_matrix(ms)
    faces = meshset.face_matrix(ms)
    target = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0)) if look_at is None \
        else np.asarray(look_at, dtype=float)
    positions = _camera_positions(name, vertices, target, viewpoints, view_count, camera_position,
                                  distance)
    check_cameras(name, positions, target, vertices, faces)
    scale = scene_scale if scene_scale is not None else \
        working_distance / float(np.linalg.norm(positions[0] - target))
    if not (0.0 < scale < np.inf and 1.0 / scale < np.inf):   # metres per unit and units per metre
        which = "scene_scale" if scene_scale is not None else "working_distance"
        raise ParameterError(name, f"{which}={scene_scale if scene_scale is not None else working_distance!r} "
                             f"makes the scene {scale!r} metres per mesh unit, a scale that (or whose "
                             "inverse) is not finite in double precision", which)
    width, height = image_size(resolution, aspect)
    fov = field_of_view if field_of_view is not None else DEFAULT_FIELD_OF_VIEW[model]
    focal = focal_length(width, fov)
    if model == "lidar":
        preset = sensor_models.LIDAR_SCANNERS[scanner]
        constants["lidar_accuracy"] = preset["accuracy"] if lidar_accuracy is None else lidar_accuracy
        constants["lidar_beam_jitter"] = preset["beam_divergence"] if lidar_beam_jitter is None \
            else lidar_beam_jitter
    if model == "kinect_v2":
        _check_kinect_v2(name, constants)
    shift = misregistration_shift * (mean_edge_length(vertices, faces) if misregistration_unit == "mean_edge"
                                     else 1.0 / scale)
    views = []
    for position in positions:
        view = scan_view(rng, vertices, faces, position, target, width=width, height=height,
                         focal=focal, scale=scale, model=model, constants=constants,
                         grazing_limit=grazing_limit, max_angle=max_angle,
                         flying_pixels=flying_pixels, depth_jump=depth_jump)
        if misregistration_angle > 0 or shift > 0:
            rotation, translation = rigid_motion(rng, misregistration_angle, shift)
            view.points = (view.points - target) @ rotation.T + target + translation
        views.append(view)
    counts = [len(v.pixel) for v in views]
    if not sum(counts):
        raise MeshError(name, "no camera sees any of the mesh (check the cameras, the field of view "
                        "and the sensor's range)", "camera_position" if camera_position else "viewpoints")
    footprint = float(np.mean(np.concatenate([v.depth for v in views if len(v.depth)]))) / focal
    info = {"cameras": positions.tolist(), "look_at": target.tolist(), "scene_scale": float(scale),
            "width": width, "height": height, "field_of_view": float(fov), "focal_length": float(focal),
            "samples_per_view": counts, "pixel_footprint": footprint}
    if model == "lidar":
        info.update(lidar_accuracy=constants["lidar_accuracy"], lidar_beam_jitter=constants["lidar_beam_jitter"])
    if output == "range_meshes":
        ids = [_add_range_mesh(ms, k, view, depth_jump) for k, view in enumerate(views) if len(view.pixel)]
    else:
        points, truth, cameras = fused_samples(views)
        oriented = oriented_point_normals(ms, points, cameras)
        view_index = truth["scan_view"]
        if output == "points":
            ids = [_add_output(ms, f"virtual_scan_{model}", points, None, oriented, view_index, truth)]
        else:
            mesh_id, recon = _reconstruct(ms, points, oriented, footprint, poisson_depth, trim_distance,
                                          vertices, faces, model)
            ids = [mesh_id]
            info.update(recon)
    info[GENERATED_MESHES] = ids   # the further outputs, in order; the last is current
    info["clean_mesh"] = clean_id
    return info


def _camera_positions(name, vertices, target, viewpoints, view_count, camera_position, distance):
    if camera_position is not None:
        return np.asarray([camera_position], dtype=float)
    diagonal = bbox_diagonal(vertices)
    if not diagonal > 0:
        raise MeshError(name, "the mesh has a zero-size bounding box, so viewpoints are undefined; "
                        "give camera_position", "camera_position")
    with np.errstate(over="ignore", invalid="ignore"):   # overflow: refused by check_cameras
        if view_count is not None:
            return target + evenly_spread_directions(view_count) * (distance * diagonal)
        return np.array([viewpoint_position(v, target, diagonal, distance) for v in viewpoints])


def _check_kinect_v2(name, c):
    z = np.linspace(0.0, 20.0, 2001)   # c0 + c1 z + c2 z² must stay >= 0 where depths are
    if np.any(c["v2_axial_c0"] + c["v2_axial_c1"] * z + c["v2_axial_c2"] * z ** 2 < 0):
        raise ParameterError(name, "these kinect_v2 coefficients give a negative σ at some depth "
                             "below 20 m", "v2_axial_c0")


def _truth(view_index, samples, clean, face, normal) -> dict:
    return {"scan_view": np.asarray(view_index, dtype=np.int64), "scan_face": np.asarray(face, dtype=np.int64),
            "scan_clean_point": clean, "scan_distance": np.einsum("ij,ij->i", samples - clean, normal)}


def fused_samples(views) -> tuple[np.ndarray, dict, np.ndarray]:
    """All views' samples (k, 3), their ground truth and the camera of each sample (k, 3)."""
    points = np.concatenate([v.points for v in views])
    view_index = np.concatenate([np.full(len(v.pixel), k) for k, v in enumerate(views)])
    truth = _truth(view_index, points, np.concatenate([v.clean for v in views]),
                   np.concatenate([v.face for v in views]), np.concatenate([v.normal for v in views]))
    cameras = np.concatenate([np.repeat(v.position[None], len(v.pixel), axis=0) for v in views])
    return points, truth, cameras


def _add_output(ms, label, points, faces, normals, quality, truth) -> int:
    """Add one output mesh (current afterwards), stamp it and attach its ground truth."""
    meshset.add_mesh(ms, label, points, faces, vertex_normals=normals, vertex_quality=quality)
    return _stamp_with_truth(ms, truth)


def _stamp_with_truth(ms, truth: dict) -> int:
    """Stamp the current mesh (a new output of the scan) and keep its ground truth; its id."""
    records.stamp(ms)
    records.mesh_record(ms).extra[_TRUTH] = truth
    return meshset.current_mesh_id(ms)


def _add_range_mesh(ms, k, view, depth_jump) -> int:
    image = view.depth_image()
    triangles = grid_triangles(image, depth_jump)
    row = np.full(view.width * view.height, -1, dtype=np.int64)
    row[view.pixel] = np.arange(len(view.pixel))
    truth = _truth(np.full(len(view.pixel), k), view.points, view.clean, view.face, view.normal)
    return _add_output(ms, f"virtual_scan_view{k}", view.points, row[triangles], None,
                       np.full(len(view.pixel), float(k)), truth)


def oriented_point_normals(ms, points, cameras) -> np.ndarray:
    """Normals of the points as a scanner pipeline estimates them (pymeshlab, k = 10
    neighbours), each turned towards the camera that took its sample."""
    normals = meshset.point_cloud_normals(ms, points, k=10)
    flip = np.einsum("ij,ij->i", normals, cameras - points) < 0
    normals[flip] *= -1
    return normals


def _reconstruct(ms, points, normals, footprint, poisson_depth, trim_distance, vertices, faces, model):
    """Screened Poisson of the fused samples, trimmed where no sample is near, cleaned up;
    the result is added (current) with its ground truth."""
    depth = poisson_depth if poisson_depth is not None else poisson_depth_for(points, footprint)
    V, F = meshset.poisson_surface(ms, points, normals, depth)
    V, F = trimmed(V, F, points, trim_distance * footprint)
    if not len(F):
        raise MeshError("generate_virtual_scan", "the reconstruction kept no face; increase "
                        "trim_distance or use more views", "trim_distance")
    meshset.add_cleaned_mesh(ms, V, F, f"virtual_scan_{model}_mesh")
    mesh_id = _stamp_with_truth(ms, nearest_clean_truth(meshset.vertex_matrix(ms), vertices, faces))
    return mesh_id, {"poisson_depth": depth, "reconstructed_faces": meshset.counts(ms)[1]}


def poisson_depth_for(points: np.ndarray, footprint: float) -> int:
    """The octree depth whose cells are about 4 pixel footprints over the samples' box."""
    extent = float(np.max(points.max(axis=0) - points.min(axis=0)))
    depth = int(np.ceil(np.log2(max(1.1 * extent / (4 * footprint), 1.0))))
    return int(np.clip(depth, *_POISSON_DEPTH))


def trimmed(V, F, points, limit: float) -> tuple[np.ndarray, np.ndarray]:
    """The faces all of whose vertices lie within ``limit`` of a sample, compacted."""
    near = spatial.cKDTree(points).query(V, k=1)[0] <= limit
    F = F[near[F].all(axis=1)]
    used = np.zeros(len(V), dtype=bool)
    used[F.ravel()] = True
    return V[used], (np.cumsum(used) - 1)[F]


def nearest_clean_truth(V, vertices, faces) -> dict:
    """Ground truth of vertices without a ray: the nearest clean point and face, the signed
    distance to it (the sign of the clean face's normal), view −1."""
    nearest, bary, unsigned = distances.nearest_surface_points(V, vertices, faces)
    clean = np.einsum("pk,pkc->pc", bary, vertices[faces[nearest]])
    side = np.einsum("ij,ij->i", V - clean, unit_face_normals(vertices, faces[nearest]))
    return {"scan_view": np.full(len(V), -1, dtype=np.int64), "scan_face": nearest,
            "scan_clean_point": clean, "scan_distance": np.where(side < 0, -unsigned, unsigned)}


@records.register_ground_truth
def _scan_ground_truth(ms) -> dict:
    """``scan_*`` fields of a mesh made by generate_virtual_scan, for its surviving vertices
    (−1 / NaN for vertices made later)."""
    rec = records.mesh_record(ms)
    truth = rec.extra.get(_TRUTH) if rec else None
    if truth is None:
        return {}
    index = records.original_vertex_index(ms)
    ok = (index >= 0) & (index < len(truth["scan_view"]))
    out = {}
    for key, values in truth.items():
        fill = -1 if values.dtype.kind == "i" else np.nan
        column = np.full((len(index),) + values.shape[1:], fill, dtype=values.dtype)
        column[ok] = values[index[ok]]
        out[key] = column
    return out
