"""The MeshSet glue: the one module that reads arrays from, and writes results into,
the current mesh of a ``pymeshlab.MeshSet``.

pymeshlab has no setters; this module knows the paths that work (docs/pymeshlab.md has
them with the traps to avoid, docs/performance.md their timings):

* coordinates are written with ``compute_coord_linear_morphing`` towards a temporary
  point cloud at 100 %, which keeps the mesh id, label, selection, colours, textures and
  custom attributes, and is about twice as fast as ``compute_coord_by_function``; the
  point cloud comes in through a temporary binary PLY, read straight into the MeshSet.
  The morph computes a + (b − a): deterministic, exact where the old and new coordinate
  are within a factor of two (most coordinates under noise), else within one unit in the
  last place of the larger of the two;
* a point cloud (the morph filter needs faces) goes through three fresh attributes and
  ``compute_coord_by_function``;
* selections are written with ``compute_selection_by_condition_per_*``: on the index
  (``vi``/``fi``) for a mask of few runs on a mesh that is not large, else through a fresh
  scalar custom attribute ``nm_sel_v<k>`` / ``nm_sel_f<k>`` (attributes cannot be overwritten
  or deleted, and pymeshlab never frees them: 8 bytes per element for the process's life);
* normals come from pymeshlab: unit face normals, then their simple average.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import re
import shutil
import tempfile
import weakref

import numpy as np
import pymeshlab

from .errors import MeshError

__all__ = [
    "check_is_meshset", "check_meshset", "vertex_matrix", "face_matrix", "has_faces",
    "unit_vertex_normals", "unit_face_normals", "write_vertex_coordinates",
    "set_vertex_selection", "set_face_selection", "vertex_selection", "face_selection",
    "add_vertex_attribute", "add_face_attribute", "vertex_attribute", "face_attribute",
    "dilate_face_selection", "remove_vertices", "remove_selected_faces", "recompute_normals",
    "as_meshset", "write_face_attribute", "set_face_quality_from_attribute", "referenced_vertices",
    "select_faces_touching_selected_vertices", "remove_temporary_folder",
    "current_mesh_id", "counts", "stored_vertex_normals", "add_mesh", "temporary_mesh",
    "point_cloud_normals", "poisson_surface", "add_cleaned_mesh",
]

_TEMP_ROOT = "/dev/shm" if os.access("/dev/shm", os.W_OK) else tempfile.gettempdir()
_TEMP_FOLDER = re.compile(r"nm_filters-(\d+)-[\w]+")
_temp_folder: tuple[int, str] | None = None   # (owning pid, path)
_attribute_counters: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()

#: Functions ``hook(ms)`` run before every change this module makes to a MeshSet (the
#: records module stamps the ground truth here, at a filter's first change, so that a filter
#: that refuses its input leaves the mesh exactly as it was).
before_change: list = []
#: Functions ``hook(ms, kept_vertices, kept_faces)`` run after every removal this module
#: makes, with bool masks over the elements before it (the records module follows the
#: survivors' original indices without custom attributes).
after_removal: list = []


def _changing(ms) -> None:
    for hook in before_change:
        hook(ms)


def check_is_meshset(filter_name: str, ms) -> None:
    """Raise MeshError unless ``ms`` is a ``pymeshlab.MeshSet`` with a current mesh."""
    if not isinstance(ms, pymeshlab.MeshSet):
        raise MeshError(filter_name, f"expected a pymeshlab.MeshSet, got {type(ms).__name__}")
    if ms.mesh_number() == 0:
        raise MeshError(filter_name, "the MeshSet is empty (load or create a mesh first)")


def check_meshset(filter_name: str, ms, *, requires_faces: bool = False) -> np.ndarray:
    """Validate the MeshSet before a filter touches it; return the coordinates it checked.

    Refuses a non-MeshSet, an empty MeshSet, a current mesh without vertices, NaN or
    infinite coordinates and, when ``requires_faces``, a mesh without faces. The vertex
    coordinates it read are returned (pymeshlab's column-major copy, as
    ``vertex_matrix(ms, native=True)``), so a caller need not read them again.

    Examples
    --------
    >>> import pymeshlab
    >>> check_meshset("demo", pymeshlab.MeshSet())
    Traceback (most recent call last):
    ...
    nm_filters.errors.MeshError: demo: the MeshSet is empty (load or create a mesh first)
    """
    check_is_meshset(filter_name, ms)
    mesh = ms.current_mesh()
    if mesh.vertex_number() == 0:
        raise MeshError(filter_name, "the current mesh has no vertices")
    vertices = mesh.vertex_matrix()
    if not np.all(np.isfinite(vertices)):
        raise MeshError(filter_name, "the current mesh has NaN or infinite vertex coordinates")
    if requires_faces and mesh.face_number() == 0:
        raise MeshError(filter_name, "the current mesh has no faces (a point cloud); this filter needs faces")
    return vertices


def as_meshset(what: str, mesh) -> "pymeshlab.MeshSet":
    """``mesh`` itself if it is a MeshSet, else a new MeshSet with the file ``mesh`` loaded
    (checked first: :func:`nm_filters.loading.load`).

    Either way the result passes :func:`check_meshset`; errors are MeshErrors naming ``what``.

    Examples
    --------
    >>> as_meshset("demo", "no/such/file.obj")
    Traceback (most recent call last):
    ...
    nm_filters.errors.MeshError: demo: mesh file not found: no/such/file.obj
    """
    if not isinstance(mesh, pymeshlab.MeshSet):
        path = os.fspath(mesh)
        if not os.path.isfile(path):
            raise MeshError(what, f"mesh file not found: {path}")
        from .loading import load
        mesh = load(path)
    check_meshset(what, mesh)
    return mesh


def vertex_matrix(ms, *, native: bool = False) -> np.ndarray:
    """Vertex coordinates of the current mesh, (n, 3) float64.

    A C-ordered array; with ``native=True`` pymeshlab's own column-major one, which saves
    a copy where only columns or whole-array arithmetic are needed.
    """
    matrix = ms.current_mesh().vertex_matrix()
    return matrix if native else np.ascontiguousarray(matrix, dtype=np.float64)


def face_matrix(ms, *, native: bool = False) -> np.ndarray:
    """Vertex indices of the current mesh's faces, (m, 3).

    An int64 C-ordered array; with ``native=True`` pymeshlab's own int32 column-major one
    (no copy; cast before any arithmetic that could overflow 32 bits).
    """
    matrix = ms.current_mesh().face_matrix()
    return matrix if native else np.ascontiguousarray(matrix, dtype=np.int64)


def has_faces(ms) -> bool:
    """Whether the current mesh has at least one face."""
    return ms.current_mesh().face_number() > 0


def _unit_rows(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    norms = np.sqrt(np.einsum("ij,ij->i", a, a))
    valid = np.isfinite(norms) & (norms > 1e-300)
    if valid.all():
        if np.abs(norms - 1.0).max() <= 4 * np.finfo(float).eps:   # unit already (pymeshlab's)
            return a, valid
        return a / norms[:, None], valid
    out = np.zeros(a.shape)
    out[valid] = a[valid] / norms[valid, None]
    return out, valid


def recompute_normals(ms) -> None:
    """Recompute face and vertex normals of the current mesh with pymeshlab.

    Face normals are normalised; vertex normals are the simple average of the unit face
    normals (the NoiseMaker3D convention). A point cloud keeps the normals it has.
    """
    if has_faces(ms):
        _changing(ms)
        _pymeshlab_normals(ms)


def _pymeshlab_normals(ms) -> None:
    ms.compute_normal_per_face()
    # 'Simple Average' normalises the face normals itself, then sums and normalises
    ms.compute_normal_per_vertex(weightmode="Simple Average")


def unit_vertex_normals(ms, *, recompute: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Unit vertex normals of the current mesh and a mask of the vertices that have one.

    For a mesh with faces the normals are recomputed by pymeshlab (see
    :func:`recompute_normals`); a vertex with no incident face, or only degenerate ones, has
    no defined normal: its row is zero and its mask entry False. A point cloud uses the
    normals stored in it.

    Returns
    -------
    normals : (n, 3) float64
    valid : (n,) bool
    """
    if recompute:
        recompute_normals(ms)
    normals = np.asarray(ms.current_mesh().vertex_normal_matrix(), dtype=np.float64)
    return _unit_rows(normals)


def unit_face_normals(ms, *, recompute: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Unit face normals of the current mesh and a mask of the non-degenerate faces."""
    if recompute:
        _changing(ms)
        ms.compute_normal_per_face()
    normals = np.ascontiguousarray(ms.current_mesh().face_normal_matrix(), dtype=np.float64)
    return _unit_rows(normals)


def write_vertex_coordinates(ms, coordinates: np.ndarray) -> None:
    """Set the current mesh's vertex coordinates in place.

    Keeps the mesh id, label, current-mesh status, selection, colours, textures and custom
    attributes. Works by morphing 100 % towards a temporary point cloud, which is removed
    again. The bounding box and normals follow the new geometry, as after MeshLab's own
    coordinate filters: unit face normals and unit angle-weighted vertex normals. A point
    cloud keeps the normals it has.

    Parameters
    ----------
    ms : pymeshlab.MeshSet
    coordinates : (n, 3) array_like
        New coordinates, one row per vertex of the current mesh, finite.

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_cube()
    >>> write_vertex_coordinates(ms, 2 * vertex_matrix(ms))
    >>> float(ms.current_mesh().bounding_box().diagonal()) == 2 * 3 ** 0.5
    True
    """
    coordinates = np.asarray(coordinates, dtype=np.float64)
    mesh = ms.current_mesh()
    if coordinates.shape != (mesh.vertex_number(), 3):
        raise ValueError(f"expected ({mesh.vertex_number()}, 3) coordinates, got {coordinates.shape}")
    _changing(ms)
    if mesh.face_number() == 0:
        _write_point_cloud_coordinates(ms, coordinates)
        ms.current_mesh().update_bounding_box()
        return
    # the morph updates the box, the unit face normals and the (unnormalised) angle-weighted
    # vertex normals
    _morph_coordinates(ms, coordinates)
    ms.apply_normal_normalization_per_vertex()


def _morph_coordinates(ms, coordinates: np.ndarray) -> None:
    current = ms.current_mesh_id()
    _load_point_cloud(ms, coordinates)
    target = ms.current_mesh_id()
    try:
        ms.set_current_mesh(current)
        ms.compute_coord_linear_morphing(targetmesh=target, percentmorph=100.0)
    finally:
        ms.set_current_mesh(target)
        ms.delete_current_mesh()
        ms.set_current_mesh(current)


def _load_point_cloud(ms, coordinates: np.ndarray) -> None:
    """Add ``coordinates`` to the MeshSet as a new, current point cloud.

    Through a temporary binary PLY in this process's private folder, which
    pymeshlab reads straight into the MeshSet: faster than ``pymeshlab.Mesh`` + ``add_mesh``,
    which build the mesh and then copy it. Doubles round-trip exactly.
    """
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(coordinates)}\n"
              "property double x\nproperty double y\nproperty double z\nend_header\n")
    handle, path = tempfile.mkstemp(suffix=".ply", dir=_temporary_folder())
    try:
        with os.fdopen(handle, "wb") as file:
            file.write(header.encode("ascii"))
            file.write(np.ascontiguousarray(coordinates, dtype="<f8").data)
        ms.load_new_mesh(path)
    finally:
        os.unlink(path)


def _temporary_folder() -> str:
    """This process's private folder for temporary meshes (in memory-backed ``/dev/shm``
    where there is one), made on first use and removed at exit; folders left by processes
    that are gone (killed) are removed when a new one is made.

    Examples
    --------
    >>> folder = _temporary_folder()
    >>> os.path.basename(folder).startswith(f"nm_filters-{os.getpid()}-")
    True
    """
    global _temp_folder
    if _temp_folder is None or _temp_folder[0] != os.getpid():   # none yet, or a forked child
        _remove_orphan_folders()
        _temp_folder = (os.getpid(), tempfile.mkdtemp(prefix=f"nm_filters-{os.getpid()}-", dir=_TEMP_ROOT))
        atexit.register(remove_temporary_folder)
    return _temp_folder[1]


def remove_temporary_folder() -> None:
    """Remove this process's temporary folder (see :func:`_temporary_folder`), if it has one."""
    global _temp_folder
    if _temp_folder is not None and _temp_folder[0] == os.getpid():
        shutil.rmtree(_temp_folder[1], ignore_errors=True)
        _temp_folder = None


def _remove_orphan_folders() -> None:
    try:
        entries = list(os.scandir(_TEMP_ROOT))
    except OSError:
        return
    for entry in entries:
        match = _TEMP_FOLDER.fullmatch(entry.name)
        if match and entry.is_dir(follow_symlinks=False) and not _process_exists(int(match[1])):
            shutil.rmtree(entry.path, ignore_errors=True)


def _process_exists(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:   # someone else's
        return True
    return True


def _write_point_cloud_coordinates(ms, coordinates: np.ndarray) -> None:
    # the morph filter refuses meshes without faces: go through three fresh attributes
    names = [_fresh_attribute_name(ms, f"nm_coord_{axis}", "v") for axis in "xyz"]
    for name, column in zip(names, coordinates.T):
        add_vertex_attribute(ms, name, column)
    ms.compute_coord_by_function(x=names[0], y=names[1], z=names[2])


def _attribute_exists(getter, name: str) -> bool:
    try:
        getter(name)
    except pymeshlab.PyMeshLabException:
        return False
    return True


def vertex_attribute(ms, name: str) -> np.ndarray | None:
    """A scalar per-vertex custom attribute of the current mesh, or None if absent."""
    try:
        return np.array(ms.current_mesh().vertex_custom_scalar_attribute_array(name), dtype=np.float64)
    except pymeshlab.PyMeshLabException:
        return None


def face_attribute(ms, name: str) -> np.ndarray | None:
    """A scalar per-face custom attribute of the current mesh, or None if absent."""
    try:
        return np.array(ms.current_mesh().face_custom_scalar_attribute_array(name), dtype=np.float64)
    except pymeshlab.PyMeshLabException:
        return None


def add_vertex_attribute(ms, name: str, values: np.ndarray) -> None:
    """Add a scalar per-vertex custom attribute to the current (in-set) mesh.

    ``name`` must be a plain identifier and must not exist yet (pymeshlab can neither
    overwrite nor delete attributes).
    """
    _check_attribute_name(name)
    _changing(ms)
    ms.current_mesh().add_vertex_custom_scalar_attribute(np.ascontiguousarray(values, dtype=np.float64), name)


def add_face_attribute(ms, name: str, values: np.ndarray) -> None:
    """Add a scalar per-face custom attribute to the current (in-set) mesh (see above)."""
    _check_attribute_name(name)
    _changing(ms)
    ms.current_mesh().add_face_custom_scalar_attribute(np.ascontiguousarray(values, dtype=np.float64), name)


def _check_attribute_name(name: str) -> None:
    if not name.isidentifier() or not name.isascii():
        raise ValueError(f"attribute name {name!r} must be a plain identifier")


def _fresh_attribute_name(ms, prefix: str, element: str) -> str:
    """``<prefix><k>`` with the smallest k not yet used on the current mesh (element 'v' or 'f')."""
    counters = _attribute_counters.setdefault(ms, {})
    key = (ms.current_mesh_id(), prefix)
    mesh = ms.current_mesh()
    getter = mesh.vertex_custom_scalar_attribute_array if element == "v" else mesh.face_custom_scalar_attribute_array
    k = counters.get(key, 0)
    while _attribute_exists(getter, f"{prefix}{k}"):
        k += 1
    counters[key] = k + 1
    return f"{prefix}{k}"


def set_vertex_selection(ms, mask: np.ndarray) -> None:
    """Make ``mask`` (one bool per vertex) the vertex selection of the current mesh.

    The face selection is left as it is.
    """
    _set_selection(ms, mask, "v")


def set_face_selection(ms, mask: np.ndarray) -> None:
    """Make ``mask`` (one bool per face) the face selection of the current mesh.

    The vertex selection is left as it is.
    """
    _set_selection(ms, mask, "f")


def _set_selection(ms, mask: np.ndarray, element: str) -> None:
    mesh = ms.current_mesh()
    if element == "v":
        count, add, select, what, index, selected = (
            mesh.vertex_number(), add_vertex_attribute, ms.compute_selection_by_condition_per_vertex,
            "vertex", "vi", mesh.selected_vertex_number)
    else:
        count, add, select, what, index, selected = (
            mesh.face_number(), add_face_attribute, ms.compute_selection_by_condition_per_face,
            "face", "fi", mesh.selected_face_number)
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != (count,):
        raise ValueError(f"{what} mask has the wrong length")
    _changing(ms)
    if not mask.any() or mask.all():   # no attribute (they are never freed)
        select(condselect="1 > 0" if mask.any() else "0 > 1")  # pymeshlab has no true/false literals
        return
    condition = _index_condition(mask, index) if count <= _CONDITION_MAX_ELEMENTS else None
    if condition is not None:
        try:
            select(condselect=condition)
            if selected() == int(mask.sum()):
                return
        except (pymeshlab.PyMeshLabException, RuntimeError):  # too long for MeshLab's parser
            pass
    name = _fresh_attribute_name(ms, f"nm_sel_{element}", element)
    add(ms, name, mask.astype(np.float64))
    select(condselect=f"{name} > 0.5")


#: A selection of at most this many runs of consecutive indices, on a mesh of at most this
#: many elements, is written as a condition on the index (no attribute, which pymeshlab would
#: never free); longer conditions fail in MeshLab's parser (beyond about 900 runs) or cost more
#: time than the memory is worth (about 1 µs per element).
_CONDITION_MAX_RUNS = 512
_CONDITION_MAX_ELEMENTS = 200_000


def _index_condition(mask: np.ndarray, index: str) -> str | None:
    """A MeshLab condition on ``index`` (``vi`` or ``fi``) true exactly where ``mask`` is: a
    balanced tree of ``?:`` over the starts and ends of its runs (log-depth to evaluate), or
    None if it has more than :data:`_CONDITION_MAX_RUNS` runs.

    Examples
    --------
    >>> _index_condition(np.array([0, 1, 1, 0, 1], bool), "vi")
    '(vi<4?(vi<3?(vi<1?0:1):0):(vi<5?1:0))'
    """
    steps = np.flatnonzero(np.diff(mask.astype(np.int8), prepend=0, append=0))
    if len(steps) > 2 * _CONDITION_MAX_RUNS:
        return None
    bounds = steps.tolist()   # starts and ends of the runs, alternating: inside after an odd count

    def tree(lo: int, hi: int, inside: bool) -> str:
        if lo == hi:
            return "1" if inside else "0"
        mid = (lo + hi) // 2
        return (f"({index}<{bounds[mid]}?{tree(lo, mid, inside)}:"
                f"{tree(mid + 1, hi, inside != ((mid - lo) % 2 == 0))})")
    return tree(0, len(bounds), False)


def vertex_selection(ms) -> np.ndarray:
    """The current mesh's vertex selection as a bool array."""
    return np.array(ms.current_mesh().vertex_selection_array(), dtype=bool)


def face_selection(ms) -> np.ndarray:
    """The current mesh's face selection as a bool array."""
    return np.array(ms.current_mesh().face_selection_array(), dtype=bool)


def dilate_face_selection(ms, rings: int) -> None:
    """Grow the face selection by ``rings`` rings of vertex-adjacent faces with pymeshlab's
    ``apply_selection_dilatation``; the vertex selection is kept as it was.

    Examples
    --------
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
    >>> mask = np.zeros(ms.current_mesh().face_number(), dtype=bool); mask[0] = True
    >>> set_face_selection(ms, mask); dilate_face_selection(ms, 1)
    >>> int(face_selection(ms).sum()) > 1, int(vertex_selection(ms).sum())
    (True, 0)
    """
    _changing(ms)
    kept = vertex_selection(ms)
    mesh = ms.current_mesh()
    for _ in range(rings):
        before = mesh.selected_face_number()
        ms.apply_selection_dilatation()
        if mesh.selected_face_number() == before:  # a superset of the same size: nothing grew
            break
    set_vertex_selection(ms, kept)


def referenced_vertices(ms) -> np.ndarray:
    """Which vertices of the current mesh some face uses, as a bool array."""
    from .kernels.topology import referenced_vertices as used
    return used(face_matrix(ms, native=True), ms.current_mesh().vertex_number())


def select_faces_touching_selected_vertices(ms) -> None:
    """Make the faces with at least one selected vertex the face selection (no attribute)."""
    _changing(ms)
    ms.compute_selection_transfer_vertex_to_face(inclusive=False)


def remove_vertices(ms, mask: np.ndarray) -> None:
    """Remove the vertices of ``mask`` (one bool per vertex) and every face touching them,
    then the vertices no face uses any more (unreferenced ones the mesh had go too).

    On a mesh without edges this is one pymeshlab removal: the vertices that lose their
    last face, and those no face used before, are selected with the others for
    ``meshing_remove_selected_vertices`` (the same mesh as that filter followed by
    ``meshing_remove_unreferenced_vertices``, one compaction of the mesh fewer). A mesh
    with edges, whose vertices an edge may hold, takes the two filters. Leaves the vertex
    selection empty.

    Examples
    --------
    >>> ms = pymeshlab.MeshSet(); ms.create_tetrahedron()
    >>> remove_vertices(ms, np.array([True, False, False, False]))
    >>> ms.current_mesh().vertex_number(), ms.current_mesh().face_number()
    (3, 1)
    """
    from .kernels.topology import faces_touching, referenced_vertices as used
    mask = np.asarray(mask, dtype=bool)
    faces = face_matrix(ms, native=True)
    kept_faces = ~faces_touching(faces, mask)
    kept_vertices = used(faces[kept_faces], len(mask))
    one_step = ms.current_mesh().edge_number() == 0 and not kept_vertices.all()
    set_vertex_selection(ms, ~kept_vertices if one_step else mask)
    if one_step or mask.any():
        ms.meshing_remove_selected_vertices()
    if not one_step:
        ms.meshing_remove_unreferenced_vertices()
    _removed(ms, kept_vertices, kept_faces)


def remove_selected_faces(ms) -> None:
    """Remove the selected faces, then the vertices no face references any more."""
    from .kernels.topology import referenced_vertices as used
    faces = face_matrix(ms, native=True)
    kept_faces = ~face_selection(ms)
    vertex_count = ms.current_mesh().vertex_number()
    _changing(ms)
    if not kept_faces.all():
        ms.meshing_remove_selected_faces()
    ms.meshing_remove_unreferenced_vertices()
    _removed(ms, used(faces[kept_faces], vertex_count), kept_faces)


def _removed(ms, kept_vertices: np.ndarray, kept_faces: np.ndarray) -> None:
    """Tell the :data:`after_removal` hooks which elements a removal kept: the faces
    ``kept_faces`` and the vertices ``kept_vertices`` (those the kept faces use), in their
    order (pymeshlab compacts so). Checked against the counts first: on a mismatch the hooks
    are not told."""
    mesh = ms.current_mesh()
    if (mesh.vertex_number(), mesh.face_number()) != (int(kept_vertices.sum()), int(kept_faces.sum())):
        return   # e.g. vertices kept by edges: the records module then refuses the mesh's ground truth
    for hook in after_removal:
        hook(ms, kept_vertices, kept_faces)


def write_face_attribute(ms, name: str, values: np.ndarray) -> None:
    """Set a scalar per-face custom attribute of the current mesh, adding or overwriting it.

    pymeshlab cannot overwrite an attribute from numpy, so an existing one is rewritten by
    ``compute_new_custom_scalar_attribute_per_face`` from a fresh staging attribute
    ``nm_stage_f<k>`` (which stays on the mesh).

    Examples
    --------
    >>> ms = pymeshlab.MeshSet(); ms.create_tetrahedron()
    >>> write_face_attribute(ms, "demo", np.arange(4.0))
    >>> write_face_attribute(ms, "demo", np.ones(4))
    >>> face_attribute(ms, "demo").tolist()
    [1.0, 1.0, 1.0, 1.0]
    """
    if face_attribute(ms, name) is None:
        add_face_attribute(ms, name, values)
        return
    stage = _fresh_attribute_name(ms, "nm_stage_f", "f")
    add_face_attribute(ms, stage, values)
    ms.compute_new_custom_scalar_attribute_per_face(name=name, expr=stage)


def set_face_quality_from_attribute(ms, name: str) -> None:
    """Copy the scalar per-face custom attribute ``name`` into the face quality (MeshLab's
    per-face scalar, used by its colour-by-quality filters).

    Examples
    --------
    >>> ms = pymeshlab.MeshSet(); ms.create_tetrahedron()
    >>> add_face_attribute(ms, "demo_q", np.arange(4.0))
    >>> set_face_quality_from_attribute(ms, "demo_q")
    >>> ms.current_mesh().face_scalar_array().tolist()
    [0.0, 1.0, 2.0, 3.0]
    """
    _changing(ms)
    ms.compute_scalar_by_function_per_face(q=name)


# ------------------------------------------------ new meshes: the outputs of generator filters
#
# A generator (``generate_virtual_scan``) leaves the clean mesh as it is and adds meshes; these
# helpers add, measure and remove meshes of a MeshSet and run the reconstruction that makes one.
# They change no existing mesh, so no ``before_change`` hook runs.

def current_mesh_id(ms) -> int:
    """The id of the current mesh."""
    return ms.current_mesh_id()


def counts(ms) -> tuple[int, int]:
    """The number of vertices and faces of the current mesh.

    Examples
    --------
    >>> ms = pymeshlab.MeshSet(); ms.create_tetrahedron()
    >>> counts(ms)
    (4, 4)
    """
    mesh = ms.current_mesh()
    return mesh.vertex_number(), mesh.face_number()


def stored_vertex_normals(ms) -> np.ndarray:
    """The current mesh's vertex normals as pymeshlab stores them (not recomputed), (n, 3) float64."""
    return np.array(ms.current_mesh().vertex_normal_matrix(), dtype=np.float64)


def add_mesh(ms, label: str, vertices: np.ndarray, faces: np.ndarray | None = None, *,
             vertex_normals: np.ndarray | None = None, vertex_quality: np.ndarray | None = None,
             normals: bool = True) -> int:
    """Add a mesh made of arrays to ``ms``; it becomes the current mesh. Returns its id.

    With faces (and ``normals``), its normals are pymeshlab's, as :func:`recompute_normals`
    makes them; a point cloud keeps ``vertex_normals`` (if given).

    Examples
    --------
    >>> ms = pymeshlab.MeshSet(); ms.create_tetrahedron()
    >>> add_mesh(ms, "copy", vertex_matrix(ms), face_matrix(ms)), ms.mesh_number(), counts(ms)
    (1, 2, (4, 4))
    """
    kwargs = {"vertex_matrix": np.ascontiguousarray(vertices, dtype=np.float64)}
    if vertex_quality is not None:
        kwargs["v_scalar_array"] = np.asarray(vertex_quality, dtype=np.float64)
    if faces is not None:
        kwargs["face_matrix"] = np.ascontiguousarray(faces, dtype=np.int32)
    if vertex_normals is not None:
        kwargs["v_normals_matrix"] = np.ascontiguousarray(vertex_normals, dtype=np.float64)
    ms.add_mesh(pymeshlab.Mesh(**kwargs), label)
    if normals and faces is not None and len(faces):
        _pymeshlab_normals(ms)
    return ms.current_mesh_id()


@contextlib.contextmanager
def temporary_mesh(ms, label: str, vertices: np.ndarray, **arrays):
    """Within the block, a mesh made of arrays (as :func:`add_mesh`, no normals computed) is
    the current mesh (the block receives its id); afterwards it is deleted and the former
    current mesh is current again.

    Examples
    --------
    >>> ms = pymeshlab.MeshSet(); ms.create_tetrahedron()
    >>> with temporary_mesh(ms, "points", np.zeros((3, 3))):
    ...     counts(ms)
    (3, 0)
    >>> ms.mesh_number(), counts(ms)
    (1, (4, 4))
    """
    current = ms.current_mesh_id()
    mesh_id = add_mesh(ms, label, vertices, normals=False, **arrays)
    try:
        yield mesh_id
    finally:
        ms.set_current_mesh(mesh_id)
        ms.delete_current_mesh()
        ms.set_current_mesh(current)


def point_cloud_normals(ms, points: np.ndarray, *, k: int = 10) -> np.ndarray:
    """pymeshlab's normals of a point cloud (``compute_normal_for_point_clouds``, ``k``
    neighbours, no smoothing, unoriented), (n, 3) float64; ``ms`` is left as it was."""
    with temporary_mesh(ms, "nm_scan_normals", points):
        ms.compute_normal_for_point_clouds(k=k, smoothiter=0, flipflag=False, viewpos=np.zeros(3))
        return stored_vertex_normals(ms)


def poisson_surface(ms, points, normals, depth: int) -> tuple[np.ndarray, np.ndarray]:
    """pymeshlab's screened Poisson surface of oriented points, as arrays (vertices float64,
    faces int64); ``ms`` is left as it was (its temporary meshes are removed)."""
    with temporary_mesh(ms, "nm_scan_fused", points, vertex_normals=normals):   # the points
        ms.generate_surface_reconstruction_screened_poisson(
            visiblelayer=False, depth=depth, fulldepth=5, cgdepth=0, scale=1.1, samplespernode=1.5,
            pointweight=4.0, iters=8, confidence=False, preclean=False,
            threads=1)   # 2 threads were 5-10x slower on a loaded 2-core machine
        V = np.array(ms.current_mesh().vertex_matrix(), dtype=np.float64)
        F = np.array(ms.current_mesh().face_matrix(), dtype=np.int64)
        ms.delete_current_mesh()   # the surface; the points go when the block ends
    return V, F


def add_cleaned_mesh(ms, V, F, label: str) -> int:
    """Add the mesh (current afterwards; its id) and clean it as scanning software does:
    pieces under 1 % of the faces, null faces and unreferenced vertices removed; normals
    recomputed."""
    mesh_id = add_mesh(ms, label, V, F, normals=False)
    ms.meshing_remove_connected_component_by_face_number(mincomponentsize=max(int(0.01 * len(F)), 1),
                                                         removeunref=True)
    ms.meshing_remove_null_faces()
    ms.meshing_remove_unreferenced_vertices()
    _pymeshlab_normals(ms)
    return mesh_id
