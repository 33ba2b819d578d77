"""Screen-space triangle rasterisation (one vectorised z-buffer) and camera visibility.

:func:`rasterize_triangles` is the package's one rasteriser: triangles given by screen
coordinates in pixels and a per-vertex depth are scan-converted, the nearest triangle per
pixel centre wins. Callers project first: :func:`zbuffer` with a pinhole camera (depth
1/z, which is linear in screen space), :mod:`nm_filters.evaluation.render` orthographically (depth
the view-space z). :func:`pixel_barycentrics` gives the weights for interpolating vertex
values over the pixels.

Visibility (:func:`visible_faces`): every face in front of the camera is rasterised; a
face is seen when it wins a pixel, or — for faces smaller than a pixel, which may cover no
pixel centre — when the ray through its centroid meets the plane of the pixel's winner no
nearer than the centroid (within a relative depth tolerance). It must also face the camera
(unless ``backface_culling`` is off) and be seen at most ``max_angle`` away from its normal
(the grazing-angle limit of real scanners). Faces that cross the camera's image plane or
lie outside its field of view are not seen and do not occlude.
"""

from __future__ import annotations

import numpy as np

from .sensor_camera import camera_frame, incidence_cosines, to_camera

__all__ = ["rasterize_triangles", "pixel_barycentrics", "zbuffer", "visible_faces", "unit_face_normals"]

_ROW_CHUNK = 1_000_000   # (face, pixel row) spans processed at once
_PIXEL_CHUNK = 2_000_000  # candidate pixels processed at once
_MIN_AREA = 1e-12        # pixels²: flatter triangles are not rasterised
_LOW = np.int64(0xFFFFFFFF)
_EMPTY = np.iinfo(np.int64).min
SLOPE_BIAS = 2.0     # pixels of slope-scaled depth bias for sub-pixel faces
EDGE_SLACK = 1e-7    # pixels: pixel centres this close outside a triangle still count as inside


def _offsets(counts: np.ndarray) -> np.ndarray:
    """0, 1, …, counts[0] - 1, 0, 1, …, counts[1] - 1, … (position inside each group)."""
    return np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)


def _chunks(counts: np.ndarray, budget: int):
    """Consecutive (start, stop) groups whose counts add up to about ``budget`` (at least one item)."""
    cumulative = np.cumsum(counts)
    start = 0
    while start < len(counts):
        base = cumulative[start - 1] if start else 0
        stop = max(int(np.searchsorted(cumulative, base + budget, side="right")), start + 1)
        yield start, stop
        start = stop


def _edge_planes(xs: np.ndarray, ys: np.ndarray, area: np.ndarray) -> np.ndarray:
    """(3, 3, k): the barycentric weight of corner v as the plane planes[v, 0]·x + planes[v, 1]·y
    + planes[v, 2] over the screen (``xs``, ``ys``: (3, k) corner coordinates)."""
    planes = np.empty((3, 3, xs.shape[1]))
    for v, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):   # the edge opposite corner v
        planes[v, 0] = -(ys[j] - ys[i]) / area
        planes[v, 1] = (xs[j] - xs[i]) / area
        planes[v, 2] = -(planes[v, 0] * xs[i] + planes[v, 1] * ys[i])
    return planes


def _signed_area(xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    return (xs[1] - xs[0]) * (ys[2] - ys[0]) - (xs[2] - xs[0]) * (ys[1] - ys[0])


def _order_keys(depth: np.ndarray, face: np.ndarray) -> np.ndarray:
    """int64 keys ordered by float32 depth, then by smaller face index (one maximum finds both)."""
    bits = (depth.astype(np.float32) + np.float32(0)).view(np.int32)   # + 0 turns -0 into +0
    bits = np.where(bits < 0, bits ^ np.int32(0x7FFFFFFF), bits).astype(np.int64)
    return (bits << 32) | (_LOW - face)


def rasterize_triangles(x: np.ndarray, y: np.ndarray, depth: np.ndarray, faces: np.ndarray,
                        width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """Nearest triangle per pixel centre of a ``width`` × ``height`` image.

    Scanline rasterisation, vectorised: every (face, pixel row) pair gets the span of pixel
    centres inside the closed triangle on that row, so thin slanted triangles (common in
    noisy meshes) cost their covered pixels, not their bounding boxes.

    Parameters
    ----------
    x, y : (n,) float
        Screen coordinates of the vertices in pixels; pixel (column i, row j) has its
        centre at (i + 0.5, j + 0.5).
    depth : (n,) float
        Per-vertex depth, interpolated linearly over the screen and compared in float32;
        the LARGEST value is the nearest (orthographic: view-space z towards the viewer;
        perspective: 1 / distance along the view axis).
    faces : (m, 3) int
        Triangles (fewer than 2³² of them). Triangles with a non-finite corner or with a
        screen area below 1e-12 pixels² are not drawn.
    width, height : int
        Image size in pixels.

    Returns
    -------
    depth_buffer : (height, width) float32
        Depth of the nearest triangle, -inf where none covers the pixel centre.
    face_buffer : (height, width) int64
        Index of that triangle (row of ``faces``), -1 where none; equal depths go to the
        smaller index, so the result does not depend on how the work is chunked.

    Examples
    --------
    >>> x, y = np.array([0., 8, 0]), np.array([0., 0, 8])
    >>> depth, face = rasterize_triangles(x, y, np.zeros(3), np.array([[0, 1, 2]]), 8, 8)
    >>> int((face == 0).sum()), float(depth[0, 0]), int(face[7, 7])
    (36, 0.0, -1)
    """
    corners = np.ascontiguousarray(np.asarray(faces, dtype=np.int64).reshape(-1, 3).T)   # (3, m)
    keys = np.full(width * height, _EMPTY, dtype=np.int64)
    xs, ys, zs = (np.asarray(a, dtype=np.float64)[corners] for a in (x, y, depth))   # (3, m) each
    with np.errstate(all="ignore"):   # faces with non-finite values are dropped just below
        area = _signed_area(xs, ys)
        planes = _edge_planes(xs, ys, area)
        depth_planes = np.einsum("vck,vk->ck", planes, zs)       # depth = a·x + b·y + c
        drawable = (np.isfinite(xs).all(0) & np.isfinite(ys).all(0) & (np.abs(area) > _MIN_AREA)
                    & np.isfinite(planes).all(axis=(0, 1)) & np.isfinite(depth_planes).all(0))
        rows_lo = np.maximum(np.ceil(np.clip(ys.min(0), -1.0, height + 1.0) - 0.5).astype(np.int64), 0)
        rows_hi = np.minimum(np.floor(np.clip(ys.max(0), -1.0, height + 1.0) - 0.5).astype(np.int64),
                             height - 1)
    on_screen = (xs.max(0) >= 0.5) & (xs.min(0) <= width - 0.5) & (rows_hi >= rows_lo)
    ids = np.flatnonzero(drawable & on_screen)
    planes, depth_planes = np.take(planes, ids, axis=2), np.take(depth_planes, ids, axis=1)
    heights = rows_hi[ids] - rows_lo[ids] + 1
    for f0, f1 in _chunks(heights, _ROW_CHUNK):
        row_face = np.repeat(np.arange(f0, f1), heights[f0:f1])
        row_id = ids[row_face]
        row_y = rows_lo[row_id] + _offsets(heights[f0:f1])
        qy = row_y + 0.5
        left = np.zeros(row_face.size)
        right = np.full(row_face.size, float(width))
        for v in range(3):
            a = planes[v, 0][row_face]
            rest = planes[v, 1][row_face] * qy + planes[v, 2][row_face]
            with np.errstate(all="ignore"):
                bound = -rest / a     # weight v >= 0 right (a > 0) or left (a < 0) of this x
            left = np.where(a > 0, np.maximum(left, bound), left)
            right = np.where(a < 0, np.minimum(right, bound), right)
            right = np.where((a == 0) & (rest < 0), -1.0, right)
        # spans widened by EDGE_SLACK: a centre on an edge shared by two triangles, which
        # rounding may place outside both, is covered by both (the nearer one wins)
        x0 = np.ceil(np.minimum(left, width) - 0.5 - EDGE_SLACK).astype(np.int64)   # left >= 0
        counts = np.maximum(np.floor(np.maximum(right, -1.0) - 0.5 + EDGE_SLACK).astype(np.int64)
                            - x0 + 1, 0)
        slope = depth_planes[0][row_face]
        row_depth = slope * (x0 + 0.5) + depth_planes[1][row_face] * qy + depth_planes[2][row_face]
        row_pixel = row_y * width + x0
        for r0, r1 in _chunks(counts, _PIXEL_CHUNK):
            c = counts[r0:r1]
            dx = _offsets(c)
            pixel = np.repeat(row_pixel[r0:r1], c) + dx
            fragment = np.repeat(row_depth[r0:r1], c) + np.repeat(slope[r0:r1], c) * dx
            np.maximum.at(keys, pixel, _order_keys(fragment, np.repeat(row_id[r0:r1], c)))
    # unpack in place: these buffers are the largest arrays of a high-resolution camera
    empty = keys == _EMPTY
    face = np.bitwise_and(keys, _LOW)
    np.subtract(_LOW, face, out=face)
    face[empty] = -1
    np.right_shift(keys, 32, out=keys)
    bits = keys.astype(np.int32)
    del keys
    np.bitwise_xor(bits, np.int32(0x7FFFFFFF), out=bits, where=bits < 0)
    nearest = bits.view(np.float32)
    nearest[empty] = -np.inf
    return nearest.reshape(height, width), face.reshape(height, width)


def pixel_barycentrics(x: np.ndarray, y: np.ndarray, faces: np.ndarray,
                       face_buffer: np.ndarray) -> np.ndarray:
    """Barycentric weights of the covered pixel centres in their triangles.

    Parameters
    ----------
    x, y : (n,) float
        The screen coordinates given to :func:`rasterize_triangles`.
    faces : (m, 3) int
    face_buffer : (height, width) int
        Its face buffer.

    Returns
    -------
    (k, 3) float
        One row per pixel with ``face_buffer >= 0``, in the order of
        ``face_buffer[face_buffer >= 0]``: the weights of the triangle's three corners.

    Examples
    --------
    >>> x, y, F = np.array([0., 8, 0]), np.array([0., 0, 8]), np.array([[0, 1, 2]])
    >>> _, face = rasterize_triangles(x, y, np.zeros(3), F, 8, 8)
    >>> w = pixel_barycentrics(x, y, F, face)
    >>> w.shape, bool(np.allclose(w.sum(axis=1), 1)), w[0].round(4).tolist()
    ((36, 3), True, [0.875, 0.0625, 0.0625])
    """
    rows, cols = np.nonzero(face_buffer >= 0)
    corners = np.ascontiguousarray(np.asarray(faces, dtype=np.int64)[face_buffer[rows, cols]].T)
    xs, ys = np.asarray(x, dtype=np.float64)[corners], np.asarray(y, dtype=np.float64)[corners]
    planes = _edge_planes(xs, ys, _signed_area(xs, ys))
    return (planes[:, 0] * (cols + 0.5) + planes[:, 1] * (rows + 0.5) + planes[:, 2]).T


def _screen(cam: np.ndarray, faces: np.ndarray, resolution: int, fov_tan: float, near: float):
    """Pixel coordinates and 1/z of the vertices, the usable faces and the image window."""
    z = cam[:, 2]
    usable = (z[faces] > near).all(axis=1)
    safe_z = np.where(z > near, z, 1.0)
    uv = cam[:, :2] / safe_z[:, None]
    if not usable.any():
        return None
    used = np.zeros(len(cam), dtype=bool)
    used[faces[usable]] = True
    lo = np.maximum(uv[used].min(axis=0), -fov_tan)
    hi = np.minimum(uv[used].max(axis=0), fov_tan)
    if np.any(hi < lo):  # the projected mesh lies outside the field of view
        return None
    extent = float(np.max(hi - lo))
    scale = resolution / extent if extent > 0 else 1.0
    width, height = (np.minimum(np.ceil((hi - lo) * scale), resolution).astype(int) + 1)
    pix = (uv - lo) * scale
    return pix, 1.0 / safe_z, usable, int(width), int(height), lo, scale


def zbuffer(cam: np.ndarray, faces: np.ndarray, *, resolution: int = 1024,
            field_of_view: float = 120.0, near: float = 0.0):
    """Rasterise the faces seen from the origin of camera coordinates.

    Parameters
    ----------
    cam : (n, 3) float
        Vertices in camera coordinates (see :func:`nm_filters.kernels.sensor_camera.to_camera`).
    faces : (m, 3) int
    resolution : int
        Pixels along the longer side of the image window, which is fitted to the projected
        mesh (and clipped to the field of view).
    field_of_view : float
        Full opening angle of the camera in degrees (square image).
    near : float
        Faces with a vertex at depth <= ``near`` are not rasterised.

    Returns
    -------
    dict or None
        ``face`` (H·W,) int64 winning face per pixel (-1: empty), ``width``, ``height``,
        ``lo`` (2,) and ``scale`` (pixel (i, j) has its centre at x/z = lo[0] + (i + 0.5) /
        scale, y/z = lo[1] + (j + 0.5) / scale); None when no face is in view.

    Examples
    --------
    >>> cam = np.array([[-1., -1, 5], [1, -1, 5], [0, 1, 5]])
    >>> buf = zbuffer(cam, np.array([[0, 1, 2]]), resolution=16)
    >>> int((buf["face"] == 0).sum()) > 50
    True
    """
    fov_tan = float(np.tan(np.radians(field_of_view) / 2))
    screen = _screen(cam, faces, resolution, fov_tan, near)
    if screen is None:
        return None
    pix, inv_z, usable, width, height, lo, scale = screen
    ids = np.flatnonzero(usable)
    _, winner = rasterize_triangles(pix[:, 0], pix[:, 1], inv_z, faces[ids], width, height)
    winner = winner.ravel()
    hit = winner >= 0
    winner[hit] = ids[winner[hit]]      # back to indices of ``faces``
    return {"face": winner, "width": width, "height": height, "lo": lo, "scale": scale}


def unit_face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit normals (m, 3) of the faces, right-handed in the corner order; zero for degenerate faces.

    Examples
    --------
    >>> unit_face_normals(np.array([[0., 0, 0], [2, 0, 0], [0, 2, 0]]), np.array([[0, 1, 2]])).tolist()
    [[0.0, 0.0, 1.0]]
    """
    a = vertices[faces[:, 0]]
    cross = np.cross(vertices[faces[:, 1]] - a, vertices[faces[:, 2]] - a)
    norm = np.linalg.norm(cross, axis=1)
    return np.divide(cross, norm[:, None], out=np.zeros_like(cross), where=norm[:, None] > 0)


def _seen_from(vertices, faces, normals, valid, position, target, *, resolution, field_of_view,
               max_angle, backface_culling, depth_tolerance):
    frame = camera_frame(position, target)
    cam = to_camera(vertices, position, frame)
    scale_len = float(np.max(np.abs(cam))) if cam.size else 1.0
    buf = zbuffer(cam, faces, resolution=resolution, field_of_view=field_of_view,
                  near=1e-9 * scale_len)
    seen = np.zeros(len(faces), dtype=bool)
    if buf is None:
        return seen
    centroids = vertices[faces].mean(axis=1)
    cosines = incidence_cosines(centroids, normals, position)
    if not backface_culling:
        cosines = np.abs(cosines)
    facing = valid & (cosines > 0) & (cosines >= np.cos(np.radians(max_angle)) - 1e-12)
    winners = buf["face"][buf["face"] >= 0]
    seen[winners] = True
    # faces that won no pixel: test the ray through the centroid against the pixel's winner
    rest = np.flatnonzero(facing & ~seen)
    cam_c = cam[faces[rest]].mean(axis=1)
    in_front = cam_c[:, 2] > 0
    rest, cam_c = rest[in_front], cam_c[in_front]
    pix = (cam_c[:, :2] / cam_c[:, 2:3] - buf["lo"]) * buf["scale"]
    ix = np.floor(pix[:, 0]).astype(np.int64)
    iy = np.floor(pix[:, 1]).astype(np.int64)
    inside = (ix >= 0) & (ix < buf["width"]) & (iy >= 0) & (iy < buf["height"])
    rest, cam_c, ix, iy = rest[inside], cam_c[inside], ix[inside], iy[inside]
    other = buf["face"][iy * buf["width"] + ix]
    empty = other < 0
    g = np.where(empty, 0, other)
    cam_n = np.cross(cam[faces[g, 1]] - cam[faces[g, 0]], cam[faces[g, 2]] - cam[faces[g, 0]])
    num = np.einsum("ij,ij->i", cam_n, cam[faces[g, 0]])
    den = np.einsum("ij,ij->i", cam_n, cam_c)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = num / den
    # slope-scaled bias: within one pixel the surface's depth along the ray spans about
    # footprint / cos(angle); the plane of a neighbour may pass that much in front
    footprint = cam_c[:, 2] / buf["scale"]
    slope = footprint / (np.maximum(cosines[rest], 0.02) * np.linalg.norm(cam_c, axis=1))
    unblocked = empty | (den == 0) | ~np.isfinite(t) | (t >= 1.0 - depth_tolerance - SLOPE_BIAS * slope)
    seen[rest[unblocked]] = True
    return seen & facing


def visible_faces(vertices: np.ndarray, faces: np.ndarray, positions, target, *,
                  resolution: int = 1024, field_of_view: float = 120.0, max_angle: float = 90.0,
                  backface_culling: bool = True, depth_tolerance: float = 1e-3) -> np.ndarray:
    """Which faces at least one of the cameras sees.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
    positions : (k, 3) array_like
        Camera positions.
    target : (3,) array_like
        The point every camera looks at.
    resolution : int
        Pixels along the longer side of each camera's image window.
    field_of_view : float
        Full opening angle of the cameras, degrees.
    max_angle : float
        Grazing-angle limit in degrees: a face seen more than this far from its normal is
        lost (90: no limit beyond facing the camera).
    backface_culling : bool
        Faces whose normal points away from the camera are not seen (they still occlude).
    depth_tolerance : float
        Relative depth within which a sub-pixel face counts as not hidden by the pixel's
        winner.

    Returns
    -------
    (m,) bool
        Degenerate (zero-area) faces are never seen.

    Examples
    --------
    >>> V = np.array([[-1., -1, 0], [1, -1, 0], [0, 1, 0], [-1, -1, -1], [1, -1, -1], [0, 1, -1]])
    >>> F = np.array([[0, 1, 2], [3, 4, 5]])       # two stacked triangles facing +z
    >>> visible_faces(V, F, [[0, 0, 5]], [0, 0, 0]).tolist()
    [True, False]
    """
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    normals = unit_face_normals(vertices, faces)
    valid = normals.any(axis=1)   # zero for a degenerate face
    seen = np.zeros(len(faces), dtype=bool)
    for position in np.atleast_2d(np.asarray(positions, dtype=float)):
        seen |= _seen_from(vertices, faces, normals, valid, position, np.asarray(target, dtype=float),
                           resolution=resolution, field_of_view=field_of_view, max_angle=max_angle,
                           backface_culling=backface_culling, depth_tolerance=depth_tolerance)
    return seen
