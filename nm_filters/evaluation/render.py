"""Pictures, headless: shaded mesh renders, the cluster-probability curves and the shift
histograms (the analogues of the paper's Figures 1–3, 5 and 6).

Meshes are drawn by :func:`rasterize`: orthographic projection, then the package's one
numpy z-buffer (:func:`nm_filters.kernels.sensor_raster.rasterize_triangles`, shared with the
occlusion filters), flat Lambert shading with a two-sided light from the viewer's upper
left, per-face or per-vertex colours (to show removed faces, face classes, selections), 2×2
supersampling against jagged edges. A mesh of 100 k faces renders in under a second.
Figures are written with matplotlib's Agg canvas (no display, no pyplot state); matplotlib
is the ``render`` extra (``pip install nm-filters[render]``) and is imported only here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import meshset
from ..errors import MeshError, ParameterError
from ..kernels.sensor_raster import pixel_barycentrics, rasterize_triangles

__all__ = ["rasterize", "view_rotation", "view_towards", "best_view", "CANDIDATE_VIEWS", "label_colors",
           "value_colors", "save_image", "save_thumbnail", "THUMBNAIL_SIZE", "render_mesh",
           "render_meshes", "picture_format", "plot_cluster_probability", "plot_shift_histograms",
           "plot_severity_curves", "BASE_COLOR", "HIGHLIGHT_COLOR", "ERROR_COLORS", "INSIDE_COLOR"]

BASE_COLOR = (0.78, 0.80, 0.86)
HIGHLIGHT_COLOR = (0.84, 0.15, 0.16)
_LIGHT = np.array([-0.35, 0.45, 1.0]) / np.linalg.norm([-0.35, 0.45, 1.0])
_AMBIENT = 0.25
#: colour of the inside of a mesh seen through its holes, in thumbnails (``back_color``)
INSIDE_COLOR = (0.36, 0.33, 0.40)
#: (width, height) in pixels of the thumbnails of report pages (``nm-filters report``, the benchmark)
THUMBNAIL_SIZE = (200, 160)
#: colour ramp of :func:`value_colors`, from no error (the plain mesh colour) to the top of the scale
ERROR_COLORS = ("#c7ccdb", "#fdd49e", "#fc8d59", "#d7301f", "#7f0000")
_PALETTE = ["#c8ccd8", "#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2"]


def _referenced(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """The vertices some face uses (all of them for a point cloud), in index order."""
    if len(F) == 0:
        return V
    return V[np.bincount(np.asarray(F).ravel(), minlength=len(V)) > 0]


def _figure_class():
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:  # pragma: no cover - matplotlib is installed with the 'render' extra
        raise ImportError("pictures need matplotlib: pip install nm-filters[render]") from None
    return Figure, FigureCanvasAgg


#: Picture formats by file extension: PNG (lossless, the default everywhere) and JPEG.
PICTURE_FORMATS = {".png": "png", ".jpg": "jpeg", ".jpeg": "jpeg"}


def picture_format(path, what: str = "png_path") -> str:
    """The format a picture is written in, from its extension: 'png' or 'jpeg'.

    Any other extension (or none) is refused before anything is drawn, so a file never
    holds bytes of another format than its name says.

    Examples
    --------
    >>> picture_format("a.PNG"), picture_format("b.jpg")
    ('png', 'jpeg')
    >>> picture_format("c.gif")
    Traceback (most recent call last):
    ...
    nm_filters.errors.ParameterError: render: parameter 'png_path': cannot write c.gif: a picture is written as .png or .jpg (.jpeg)
    """
    suffix = Path(path).suffix.lower()
    if suffix not in PICTURE_FORMATS:
        raise ParameterError("render", f"cannot write {Path(path).name}: a picture is written as .png "
                             "or .jpg (.jpeg)", what)
    return PICTURE_FORMATS[suffix]


def _save(fig, path) -> Path:
    _, canvas_class = _figure_class()
    canvas_class(fig)
    path = Path(path)
    if picture_format(path) == "jpeg":
        options = {"format": "jpeg", "pil_kwargs": {"quality": 92}}
    else:  # no time stamp or version: the same picture gives the same bytes
        options = {"format": "png", "metadata": {"Software": None}}
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, **options)
    return path


def view_rotation(azimuth: float, elevation: float) -> np.ndarray:
    """Rotation into view space: turn by ``azimuth`` degrees about +y, then tilt by
    ``elevation`` degrees about +x; the viewer looks down -z with +y up.

    Examples
    --------
    >>> view_rotation(0, 0).tolist() == np.eye(3).tolist()
    True
    """
    a, e = np.radians(azimuth), np.radians(elevation)
    ry = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    rx = np.array([[1, 0, 0], [0, np.cos(e), -np.sin(e)], [0, np.sin(e), np.cos(e)]])
    return rx @ ry


def view_towards(vertices: np.ndarray, faces: np.ndarray, *, default=(35.0, 25.0)) -> tuple[float, float]:
    """``(azimuth, elevation)`` that turn the mesh's boundary towards the viewer.

    The direction from the middle of the mesh's box to the mean of its boundary vertices (the
    rims of its holes) is turned to face the viewer, so that a picture shows the holes a
    removal made rather than the far side; ``default`` for a mesh without boundary (or with
    its boundary all around).

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> V, F = meshset.vertex_matrix(ms), meshset.face_matrix(ms)
    >>> open_at_x = F[V[F].mean(axis=1)[:, 0] < 0.9]          # a hole where x is largest
    >>> azimuth, elevation = view_towards(V, open_at_x)
    >>> (view_rotation(azimuth, elevation) @ [1.0, 0, 0]).round(3).tolist()  # +x now faces the viewer
    [0.0, 0.0, 1.0]
    """
    from ..kernels.distances import boundary_edges
    V = np.asarray(vertices, dtype=np.float64)
    edges = boundary_edges(np.asarray(faces, dtype=np.int64), len(V))
    if len(edges) == 0:
        return default
    middle = (V.max(axis=0) + V.min(axis=0)) / 2
    d = V[np.unique(edges)].mean(axis=0) - middle
    if np.linalg.norm(d) < 1e-3 * np.linalg.norm(V.max(axis=0) - V.min(axis=0)):
        return default
    azimuth = np.degrees(np.arctan2(-d[0], d[2]))
    elevation = np.degrees(np.arctan2(d[1], np.hypot(d[0], d[2])))
    return round(float(azimuth), 2), round(float(elevation), 2)


#: The views :func:`best_view` tries: every 30° around the up axis, from three heights.
CANDIDATE_VIEWS = tuple((float(a), float(e)) for e in (25, -20, 70) for a in range(-180, 180, 30))


def best_view(vertices: np.ndarray, faces: np.ndarray, face_mask, *, candidates=CANDIDATE_VIEWS,
              size: int = 96, default=(35.0, 25.0)) -> tuple[float, float]:
    """The view (azimuth, elevation) that shows most of the faces in ``face_mask``.

    Each candidate view is rendered into a small z-buffer (``size`` × ``size`` pixels)
    and scored by the pixels where a masked face is the nearest one, so hidden damage
    (a hole on the far side, behind an ear) does not count. ``default`` is tried first
    and kept on ties, and when no masked face is visible at all.

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> V, F = meshset.vertex_matrix(ms), meshset.face_matrix(ms)
    >>> back = V[F].mean(1)[:, 2] < -0.8              # faces at the back (-z)
    >>> abs(best_view(V, F, back)[0])                 # looked at from behind
    180.0
    """
    V = np.asarray(vertices, dtype=np.float64)
    F = np.asarray(faces, dtype=np.int64)
    mask = np.asarray(face_mask, dtype=bool)
    if not mask.any():
        return tuple(map(float, default))
    middle = (V.max(0) + V.min(0)) / 2
    radius = max(float(np.linalg.norm(V - middle, axis=1).max()), 1e-300)
    best, best_score = tuple(map(float, default)), 0
    for azimuth, elevation in [tuple(default), *candidates]:
        view = (V - middle) @ view_rotation(azimuth, elevation).T
        scale = 0.5 * size / radius      # a fixed frame: every view sees the same pixel size
        _, face_buffer = rasterize_triangles(view[:, 0] * scale + size / 2, size / 2 - view[:, 1] * scale,
                                             view[:, 2], F, size, size)
        seen = face_buffer[face_buffer >= 0]
        score = int(np.count_nonzero(mask[seen]))
        if score > best_score:
            best, best_score = (float(azimuth), float(elevation)), score
    return best


def label_colors(labels, colors=None) -> np.ndarray:
    """RGB colours for integer labels (face classes, removed/kept, ...).

    Parameters
    ----------
    labels : (m,) int array
        Label k gets ``colors[k]``; negative labels get the first colour.
    colors : sequence of matplotlib colours, optional
        Default: light grey for 0, then red, blue, green, orange, purple, brown, pink.

    Examples
    --------
    >>> label_colors(np.array([0, 1]), ["white", "black"]).tolist()
    [[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]]
    """
    from matplotlib.colors import to_rgb
    table = np.array([to_rgb(c) for c in (colors or _PALETTE)])
    labels = np.asarray(labels, dtype=np.int64)
    return table[np.clip(labels, 0, None) % len(table)]


def value_colors(values, vmax: float) -> np.ndarray:
    """RGB colours of scalar values (e.g. per-face angle errors) on :data:`ERROR_COLORS`.

    0 maps to the plain mesh colour, ``vmax`` and above to dark red, linearly between the
    colours of the ramp; NaN (undefined) to the plain colour. Numpy only (thumbnails are
    drawn in worker processes that need not import matplotlib).

    Examples
    --------
    >>> value_colors(np.array([0.0, 90.0, np.nan]), 45.0).round(2).tolist()[1]
    [0.5, 0.0, 0.0]
    """
    if not vmax > 0:
        raise ParameterError("value_colors", f"vmax must be > 0, got {vmax!r}", "vmax")
    ramp = np.array([[int(c[i:i + 2], 16) / 255 for i in (1, 3, 5)] for c in ERROR_COLORS])
    scaled = np.clip(np.nan_to_num(np.asarray(values, dtype=np.float64), nan=0.0) / vmax, 0.0, 1.0)
    stops = np.linspace(0.0, 1.0, len(ramp))
    return np.column_stack([np.interp(scaled, stops, ramp[:, k]) for k in range(3)])


def save_image(image: np.ndarray, png_path) -> Path:
    """Write an RGB image in [0, 1] (e.g. from :func:`rasterize`) as a PNG without metadata,
    so that equal images give equal bytes. Uses Pillow (installed with matplotlib, the
    ``render`` extra), not matplotlib itself, so a worker drawing thumbnails starts fast.

    Examples
    --------
    >>> import tempfile, os
    >>> save_image(np.ones((4, 6, 3)), os.path.join(tempfile.mkdtemp(), "w.png")).suffix
    '.png'
    """
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover - Pillow comes with matplotlib
        raise ImportError("pictures need matplotlib (and its Pillow): pip install nm-filters[render]") from None
    path = Path(png_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    pixels = np.round(np.clip(image, 0.0, 1.0) * 255).astype(np.uint8)
    Image.fromarray(pixels, "RGB").save(path, format="PNG")
    return path


def save_thumbnail(vertices: np.ndarray, faces: np.ndarray, png_path, *, view=(35.0, 25.0),
                   face_colors=None, frame=None) -> Path:
    """Render a report page's thumbnail (:data:`THUMBNAIL_SIZE`) of a mesh and write it as PNG.

    ``view`` is ``(azimuth, elevation)`` (e.g. from :func:`view_towards`), the inside of the
    mesh seen through its holes is drawn in :data:`INSIDE_COLOR`, and ``face_colors`` /
    ``frame`` are those of :func:`rasterize` (``frame`` keeps the framing of another mesh,
    such as the clean one, so that thumbnails of one row line up).

    Examples
    --------
    >>> import tempfile, os, pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
    >>> V, F = meshset.vertex_matrix(ms), meshset.face_matrix(ms)
    >>> save_thumbnail(V, F, os.path.join(tempfile.mkdtemp(), "t.png")).suffix
    '.png'
    """
    width, height = THUMBNAIL_SIZE
    return save_image(rasterize(vertices, faces, width=width, height=height, face_colors=face_colors,
                                frame=frame, azimuth=view[0], elevation=view[1], back_color=INSIDE_COLOR),
                      png_path)


def _color_array(values, count: int, what: str) -> np.ndarray | None:
    if values is None:
        return None
    if isinstance(values, str) or (np.ndim(values) == 1 and len(values) in (3, 4) and count not in (3, 4)):
        from matplotlib.colors import to_rgb
        return np.tile(to_rgb(values) if isinstance(values, str) else np.asarray(values, float)[:3], (count, 1))
    arr = np.asarray(values)
    if arr.ndim != 2 or arr.shape[0] != count or arr.shape[1] not in (3, 4):
        raise ParameterError("render_mesh", f"expected ({count}, 3) or ({count}, 4) colours, got "
                             f"shape {arr.shape}", what)
    arr = arr[:, :3].astype(np.float64)
    if np.issubdtype(np.asarray(values).dtype, np.integer):
        arr /= 255.0
    return np.clip(arr, 0.0, 1.0)


def rasterize(vertices: np.ndarray, faces: np.ndarray, *, width: int = 800, height: int = 600,
              azimuth: float = 35.0, elevation: float = 25.0, face_colors=None, vertex_colors=None,
              background=(1.0, 1.0, 1.0), supersample: int = 2, frame=None,
              back_color=None) -> np.ndarray:
    """Render a triangle mesh into an RGB image with a z-buffer.

    Parameters
    ----------
    vertices : (n, 3) float array
    faces : (m, 3) int array
    width, height : int
        Image size in pixels.
    azimuth, elevation : float
        View direction in degrees (see :func:`view_rotation`).
    face_colors : (m, 3) array, optional
        RGB per face in [0, 1] (or uint8).
    vertex_colors : (n, 3) array, optional
        RGB per vertex, interpolated over each face; ignored when ``face_colors`` is given.
    background : 3 floats
    supersample : int
        Render at this many times the size and average down (anti-aliasing).
    frame : (k, 3) array, optional
        Points to fit into the picture instead of the mesh's own vertices: meshes rendered
        with the same frame share position and scale (before/after pictures).
    back_color : 3 floats, optional
        Colour of the faces seen from behind (their vertex order clockwise on screen): on a
        consistently oriented closed mesh, the inside seen through a hole. Default: as the front.

    Returns
    -------
    (height, width, 3) float64 image in [0, 1]

    Examples
    --------
    >>> V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0]]); F = np.array([[0, 1, 2]])
    >>> img = rasterize(V, F, width=40, height=30, azimuth=0, elevation=0)
    >>> img.shape, bool((img < 0.99).any())
    ((30, 40, 3), True)
    """
    V = np.asarray(vertices, dtype=np.float64)
    F = np.asarray(faces, dtype=np.int64)
    s = max(int(supersample), 1)
    W, H = int(width) * s, int(height) * s
    face_rgb = _color_array(face_colors, len(F), "face_colors")
    vertex_rgb = None if face_rgb is not None else _color_array(vertex_colors, len(V), "vertex_colors")
    if face_rgb is None and vertex_rgb is None:
        face_rgb = np.tile(BASE_COLOR, (len(F), 1))
    rotation = view_rotation(azimuth, elevation)
    if frame is None:
        frame = _referenced(V, F)
    frame = np.asarray(frame, dtype=np.float64)
    middle = (frame.max(0) + frame.min(0)) / 2
    view = (V - middle) @ rotation.T
    framed = (frame - middle) @ rotation.T
    extent = np.maximum(framed.max(0) - framed.min(0), 1e-300)
    centre = (framed.max(0) + framed.min(0)) / 2
    scale = 0.92 * min(W / extent[0], H / extent[1])
    x = (view[:, 0] - centre[0]) * scale + W / 2
    y = H / 2 - (view[:, 1] - centre[1]) * scale
    z = view[:, 2]

    normals = np.cross(view[F[:, 1]] - view[F[:, 0]], view[F[:, 2]] - view[F[:, 0]])
    lengths = np.linalg.norm(normals, axis=1)
    shade = _AMBIENT + (1 - _AMBIENT) * np.abs(normals @ _LIGHT) / np.where(lengths > 0, lengths, 1.0)

    _, face_buffer = rasterize_triangles(x, y, z, F, W, H)   # larger z is nearer
    fbuf = face_buffer.ravel()
    hit = fbuf >= 0
    image = np.empty((H * W, 3))
    image[:] = np.asarray(background, dtype=np.float64)[:3]
    f = fbuf[hit]
    if face_rgb is not None:
        rgb = face_rgb[f]
    else:
        rgb = np.einsum("pk,pkc->pc", pixel_barycentrics(x, y, F, face_buffer), vertex_rgb[F[f]])
    if back_color is not None:
        rgb = np.where((normals[f, 2] < 0)[:, None], np.asarray(back_color, dtype=np.float64)[:3], rgb)
    image[hit] = np.clip(rgb * shade[f, None], 0, 1)
    image = image.reshape(H, W, 3)
    if s > 1:
        image = image.reshape(int(height), s, int(width), s, 3).mean(axis=(1, 3))
    return image


def render_meshes(meshes, png_path, *, titles=None, face_colors=None, vertex_colors=None,
                  width: int = 800, height: int = 600, azimuth: float = 35.0,
                  elevation: float = 25.0, background="white", same_frame: bool = False,
                  views=None, columns: int | None = None, legend=None, caption: str | None = None,
                  progress=None) -> Path:
    """Render several meshes side by side into one picture (each panel ``width`` × ``height``).

    Parameters
    ----------
    meshes : sequence of pymeshlab.MeshSet or path
        The current mesh of each MeshSet, or mesh files. Nothing in a MeshSet changes.
    png_path : path
    titles : sequence of str, optional
        One caption per panel, drawn at its top.
    face_colors, vertex_colors : sequence, optional
        One entry per mesh (None, or a colour array as in :func:`rasterize`).
    width, height : int
        Size of one panel in pixels; the PNG is ``len(meshes) * width`` × ``height``.
    azimuth, elevation : float
        View direction in degrees.
    background : matplotlib colour
    same_frame : bool
        Fit the vertices of all meshes together into every panel (same position and scale
        in every panel), instead of fitting each mesh to its own panel.
    views : sequence of (azimuth, elevation) or None, optional
        One view per panel (None entries: ``azimuth``, ``elevation``), e.g. from
        :func:`best_view` so that each panel shows its own damage.
    columns : int, optional
        Panels per row (default: all in one row); the rows fill left to right, top down.
    legend : sequence of (label, colour), optional
        Colour swatches with their meaning, in a strip below the panels.
    caption : str, optional
        One line of text below the panels (below the legend, if both are given).
    progress : callable, optional
        Called with a short text before each mesh is read and before each is drawn
        (2 × len(meshes) calls), e.g. a :class:`nm_filters.progress.Steps`.

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> import pymeshlab, tempfile, os
    >>> ms = pymeshlab.MeshSet(); ms.create_torus()
    >>> out = render_meshes([ms, ms], os.path.join(tempfile.mkdtemp(), "two.png"),
    ...                     titles=["a", "b"], width=160, height=120)
    >>> out.stat().st_size > 0
    True
    """
    from matplotlib.colors import to_rgb
    Figure, _ = _figure_class()
    picture_format(png_path)
    meshes = list(meshes)
    if not meshes:
        raise ParameterError("render_meshes", "give at least one mesh", "meshes")
    if int(width) < 8 or int(height) < 8:
        raise ParameterError("render_meshes", f"panels must be at least 8 × 8 pixels, got "
                             f"{width} × {height}", "width")
    count = len(meshes)
    face_colors = list(face_colors) if face_colors is not None else [None] * count
    vertex_colors = list(vertex_colors) if vertex_colors is not None else [None] * count
    titles = list(titles) if titles is not None else [None] * count
    views = [v if v is not None else (azimuth, elevation)
             for v in (list(views) if views is not None else [None] * count)]
    if not len(face_colors) == len(vertex_colors) == len(titles) == len(views) == count:
        raise ParameterError("render_meshes", "titles, colours and views need one entry per mesh", "titles")
    columns = count if columns is None else int(columns)
    if columns < 1:
        raise ParameterError("render_meshes", f"columns must be >= 1, got {columns}", "columns")
    columns = min(columns, count)
    rows = -(-count // columns)
    bg = to_rgb(background)
    arrays = []
    progress = progress or (lambda text: None)
    for i, mesh in enumerate(meshes):
        progress(f"reading mesh {i + 1}")
        ms = meshset.as_meshset("render_mesh", mesh)
        if not meshset.has_faces(ms):
            raise MeshError("render_mesh", "the mesh has no faces (a point cloud); nothing to shade")
        arrays.append((meshset.vertex_matrix(ms), meshset.face_matrix(ms)))
    frame = np.vstack([_referenced(V, F) for V, F in arrays]) if same_frame else None
    fontsize = max(7, min(13, height // 28))
    title_pad = int(2.2 * fontsize) if any(titles) else 0    # pixels above each picture: titles never cover it
    if height - title_pad < 8:
        title_pad = 0
    images = []
    for i, ((V, F), fc, vc, (az, el)) in enumerate(zip(arrays, face_colors, vertex_colors, views)):
        progress(f"drawing mesh {i + 1}")
        images.append(rasterize(V, F, width=width, height=height - title_pad, azimuth=az, elevation=el,
                                face_colors=fc, vertex_colors=vc, background=bg, frame=frame))
    dpi = 100
    line = int(3 * fontsize)
    strip = line * (bool(legend) + bool(caption))    # pixels below the panels
    total_height = rows * height + strip
    fig = Figure(figsize=(columns * width / dpi, total_height / dpi), dpi=dpi, facecolor=bg)
    for i, (image, title) in enumerate(zip(images, titles)):
        row, column = divmod(i, columns)
        bottom = (strip + (rows - 1 - row) * height) / total_height
        ax = fig.add_axes([column / columns, bottom, 1 / columns, (height - title_pad) / total_height])
        ax.imshow(image, interpolation="nearest")
        ax.set_axis_off()
        if title:
            fig.text((column + 0.5) / columns, bottom + (height - 0.15 * title_pad) / total_height, title,
                     ha="center", va="top", fontsize=fontsize)
    if legend:
        from matplotlib.patches import Patch
        handles = [Patch(facecolor=colour, edgecolor="0.3", label=label) for label, colour in legend]
        fig.legend(handles=handles, loc="center", ncol=len(handles), frameon=False, fontsize=fontsize,
                   bbox_to_anchor=(0.5, (strip - line / 2) / total_height))
    if caption:
        fig.text(0.5, line / 2 / total_height, caption, ha="center", va="center", fontsize=fontsize - 1,
                 color="0.25")
    return _save(fig, png_path)


def render_mesh(mesh, png_path, *, face_colors=None, vertex_colors=None, title=None, **view) -> Path:
    """Render one mesh (a MeshSet's current mesh, or a file) into a PNG.

    Parameters
    ----------
    mesh : pymeshlab.MeshSet or path
    png_path : path
    face_colors : (m, 3) array, optional
        RGB per face, e.g. ``label_colors(removed)`` to show removed or classified parts.
    vertex_colors : (n, 3) array, optional
    title : str, optional
    **view
        ``width``, ``height``, ``azimuth``, ``elevation``, ``background`` (see :func:`render_meshes`).

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> import pymeshlab, tempfile, os
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> up = meshset.vertex_matrix(ms)[meshset.face_matrix(ms)[:, 0], 1] > 0  # upper faces in red
    >>> out = render_mesh(ms, os.path.join(tempfile.mkdtemp(), "s.png"), face_colors=label_colors(up),
    ...                   width=200, height=150)
    >>> out.suffix
    '.png'
    """
    return render_meshes([mesh], png_path, titles=[title], face_colors=[face_colors],
                         vertex_colors=[vertex_colors], **view)


def plot_cluster_probability(png_path, *, sigma: float = 0.5, dividers=(10, 20, 40, 80),
                             radius: float = 100) -> Path:
    """The removal probability of a cluster against the hop distance for several h
    (the paper's Figure 3): the N(0, σ²) density of d/h clipped to [0, 1], zero from R on,
    1 at the centre (:func:`nm_filters.kernels.topology.cluster_probability`).

    Examples
    --------
    >>> import tempfile, os
    >>> plot_cluster_probability(os.path.join(tempfile.mkdtemp(), "p.png")).stat().st_size > 0
    True
    """
    from ..kernels.topology import cluster_probability
    Figure, _ = _figure_class()
    fig = Figure(figsize=(6.4, 4.0), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    d = np.arange(0, int(np.ceil(radius * 1.1)) + 1, dtype=np.float64)  # hop distances are whole
    for h in dividers:
        ax.plot(d, cluster_probability(d, sigma, float(h), radius), marker=".", ms=3, lw=1,
                label=f"h = {h:g}")
    ax.annotate("the centre is always removed", (0, 1), (0.08 * d[-1], 0.97), fontsize=8,
                arrowprops={"arrowstyle": "->", "lw": 0.6})
    ax.axvline(radius, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("hop distance d from the centre")
    ax.set_ylabel("removal probability")
    ax.set_title(f"cluster removal probability, σ = {sigma:g}, R = {radius:g}")
    ax.set_ylim(-0.02, 1.05)
    ax.legend()
    fig.tight_layout()
    return _save(fig, png_path)


def plot_shift_histograms(comparison, png_path, *, columns: int = 3) -> Path:
    """Shift histograms of a :class:`nm_filters.evaluation.stats.NoiseComparison` (the paper's Figure 6).

    One panel per pair: its histogram of shifts along the clean normal (in ℓ), the mean
    histogram of all pairs (dashed) and its best fitted law (red), as densities. The two
    outermost bins, which hold the tails (see :mod:`nm_filters.kernels.histogram_distances`),
    are not drawn.

    Examples
    --------
    >>> import pymeshlab, nm_filters, tempfile, os
    >>> from nm_filters.evaluation.stats import compare_noise
    >>> c = pymeshlab.MeshSet(); c.create_sphere(subdiv=3)
    >>> n = pymeshlab.MeshSet(); n.create_sphere(subdiv=3)
    >>> _ = nm_filters.apply_coord_noise_gaussian(n, sigma=0.2, seed=1)
    >>> out = plot_shift_histograms(compare_noise([(c, n)]), os.path.join(tempfile.mkdtemp(), "h.png"))
    >>> out.stat().st_size > 0
    True
    """
    Figure, _ = _figure_class()
    count = len(comparison.names)
    columns = max(1, min(int(columns), count))
    rows = -(-count // columns)
    fig = Figure(figsize=(4.2 * columns, 3.2 * rows), dpi=100)
    edges = comparison.edges[1:-1]   # the outer bins hold the tails: not drawn
    widths = np.diff(edges)
    inner = slice(1, -1)
    for i, name in enumerate(comparison.names):
        ax = fig.add_subplot(rows, columns, i + 1)
        ax.stairs(comparison.histograms[i][inner] / widths, edges, fill=True, color="#9ab", label="shifts")
        ax.stairs(comparison.mean_histogram[inner] / widths, edges, color="k", ls="--", lw=1,
                  label="mean of pairs")
        if np.all(np.isfinite(comparison.fitted_histograms[i])):
            best = comparison.fits[i][0]
            ax.stairs(comparison.fitted_histograms[i][inner] / widths, edges, color="#d62728", lw=1.2,
                      label=f"fit: {best.distribution}")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("shift along the clean normal (ℓ)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, png_path)


def plot_severity_curves(errors: dict, png_path, *, family: str, methods, severities,
                         ylabel: str = "mean normal-angle error (°)", title: str | None = None) -> Path:
    """Error against severity for one corruption family, one line per method.

    Parameters
    ----------
    errors : dict
        ``{(method, family, severity): value}`` (as :func:`nm_filters.evaluation.mce.mean_errors`);
        missing or NaN values leave a gap.
    png_path : path
    family : str
    methods : sequence of str
        In legend order.
    severities : sequence of int
        The x axis (0 is the clean mesh).

    Examples
    --------
    >>> import tempfile, os
    >>> E = {("none", "g", 0): 0.0, ("none", "g", 1): 3.0}
    >>> out = plot_severity_curves(E, os.path.join(tempfile.mkdtemp(), "g.png"), family="g",
    ...                            methods=["none"], severities=[0, 1])
    >>> out.stat().st_size > 0
    True
    """
    Figure, _ = _figure_class()
    methods = list(methods)
    fig = Figure(figsize=(5.6, 3.3 + 0.17 * ((len(methods) + 1) // 2)), dpi=100, layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    severities = sorted(int(s) for s in severities)
    for index, method in enumerate(methods):
        y = [errors.get((method, family, s), np.nan) for s in severities]
        ax.plot(severities, y, marker="o", ms=4, lw=1.5, label=method,
                color=_PALETTE[1:][index % (len(_PALETTE) - 1)] if method != "none" else "0.35",
                ls="--" if method == "none" else "-")
    ax.set_xticks(severities)
    ax.set_xticklabels(["clean" if s == 0 else str(s) for s in severities])
    ax.set_xlabel("severity")
    ax.set_ylabel(ylabel)
    ax.set_title(title or family, fontsize=10)
    ax.grid(alpha=0.3)
    fig.legend(loc="outside lower center", ncols=2, fontsize=7, frameon=False)  # never over the lines
    return _save(fig, png_path)
