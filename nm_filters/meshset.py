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
* a point cloud (the morph filter needs faces) gets its new coordinates through its vertex
  normals (a transfer from a temporary point cloud, then ``compute_coord_by_function``), and
  its normals back the same way; three fresh attributes only where points coincide;
* selections: a vertex mask of more than a few runs is transferred
  (``transfer_attributes_per_vertex``) from a temporary point cloud at the same coordinates
  whose quality carries it, which keeps nothing for the process's life; other masks are
  written with ``compute_selection_by_condition_per_*`` on the index (``vi``/``fi``: a
  ``?:`` tree over the runs, which MeshLab keeps about 27 bytes per run boundary of), and a
  face mask of too many runs for that through a fresh scalar custom attribute
  ``nm_sel_f<k>`` (attributes cannot be overwritten or deleted, and pymeshlab never frees
  them: 8 bytes per face for the process's life);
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
    "check_is_meshset", "check_meshset", "check_coordinates", "vertex_matrix", "face_matrix",
    "has_faces", "counts", "has_stored_vertex_normals",
    "unit_vertex_normals", "unit_face_normals", "write_vertex_coordinates", "rewrite_vertex_attribute",
    "set_vertex_selection", "set_face_selection", "vertex_selection", "face_selection",
    "add_vertex_attribute", "add_face_attribute", "vertex_attribute", "face_attribute",
    "dilate_face_selection", "remove_vertices", "remove_selected_faces", "recompute_normals",
    "as_meshset", "write_face_attribute", "set_face_quality_codes", "referenced_vertices",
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
#: Functions ``hook(ms)`` run before this module writes new vertex coordinates (only nm
#: filters do), after the :data:`before_change` hooks: the records module fixes the clean
#: positions there, at the first move.
before_move: list = []
#: Functions ``hook(ms)`` run before every change but a coordinate or normal write, after the
#: :data:`before_change` hooks: the records module refuses a mesh that pymeshlab would crash
#: on (a copy, made by ``MeshSet.add_mesh``, of a mesh carrying custom vertex attributes:
#: pymeshlab segfaults evaluating its selections and conditions).
before_other_change: list = []


def _changing(ms, geometry: bool = False) -> None:
    """Run the hooks before a change; ``geometry``: the change writes only coordinates or
    normals (no selection, condition or attribute)."""
    for hook in before_change:
        hook(ms)
    if not geometry:
        for hook in before_other_change:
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
    vertices = mesh.vertex_matrix() if mesh.vertex_number() else np.empty((0, 3))
    check_coordinates(filter_name, vertices, mesh.face_number(), requires_faces=requires_faces)
    return vertices


def check_coordinates(filter_name: str, vertices: np.ndarray, face_count: int, *,
                      requires_faces: bool = False) -> None:
    """The checks of :func:`check_meshset` on a mesh's coordinates and face count (shared
    with :mod:`nm_filters.arrays`): vertices, finite coordinates, faces where required.

    Examples
    --------
    >>> check_coordinates("demo", np.zeros((3, 3)), 0, requires_faces=True)
    Traceback (most recent call last):
    ...
    nm_filters.errors.MeshError: demo: the current mesh has no faces (a point cloud); this filter needs faces
    """
    if len(vertices) == 0:
        raise MeshError(filter_name, "the current mesh has no vertices")
    if not np.all(np.isfinite(vertices)):
        raise MeshError(filter_name, "the current mesh has NaN or infinite vertex coordinates")
    if requires_faces and face_count == 0:
        raise MeshError(filter_name, "the current mesh has no faces (a point cloud); this filter needs faces")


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
    from .kernels.geometry import unit_rows   # kernels are not imported with nm_filters
    return unit_rows(a)


def counts(ms) -> tuple[int, int]:
    """The numbers of vertices and faces of the current mesh."""
    mesh = ms.current_mesh()
    return mesh.vertex_number(), mesh.face_number()


def has_stored_vertex_normals(ms) -> bool:
    """Whether the current mesh holds a non-zero vertex normal (a point cloud may have none)."""
    return bool(np.any(np.linalg.norm(ms.current_mesh().vertex_normal_matrix(), axis=1) > 0))


def recompute_normals(ms) -> None:
    """Recompute face and vertex normals of the current mesh with pymeshlab.

    Face normals are normalised; vertex normals are the simple average of the unit face
    normals (the NoiseMaker3D convention). A point cloud keeps the normals it has.
    """
    if has_faces(ms):
        _changing(ms, geometry=True)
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
        _changing(ms, geometry=True)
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
    _changing(ms, geometry=True)
    for hook in before_move:
        hook(ms)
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


def _load_point_cloud(ms, coordinates: np.ndarray, quality: np.ndarray | None = None,
                      normals: np.ndarray | None = None) -> None:
    """Add ``coordinates`` (and, if given, one ``quality`` or one row of ``normals`` per point)
    to the MeshSet as a new, current point cloud.

    Through a temporary binary PLY in this process's private folder, which
    pymeshlab reads straight into the MeshSet: faster than ``pymeshlab.Mesh`` + ``add_mesh``,
    which build the mesh and then copy it. Doubles round-trip exactly; the quality is
    MeshLab's vertex quality, not a custom attribute (which would never be freed).
    """
    columns = (["x", "y", "z"] + ([] if quality is None else ["quality"])
               + ([] if normals is None else ["nx", "ny", "nz"]))
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(coordinates)}\n"
              + "".join(f"property double {c}\n" for c in columns) + "end_header\n")
    extra = [a for a in (quality, normals) if a is not None]
    if extra:
        coordinates = np.column_stack([coordinates, *extra])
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
    """The morph filter refuses meshes without faces. The new coordinates travel in the
    vertex normals instead (a transfer from a temporary point cloud at the old coordinates,
    bit for bit; ``compute_coord_by_function(x="nx", ...)`` copies them), and the normals
    are transferred back from one at the new coordinates: nothing is kept for the process's
    life. Where coincident points would make a transfer ambiguous (at the old or the new
    coordinates), three fresh attributes carry them (24 B per point, never freed)."""
    mesh = ms.current_mesh()
    old, normals = mesh.vertex_matrix(), mesh.vertex_normal_matrix()
    group = _position_groups(old)
    again = _position_groups(coordinates)
    if (np.array_equal(coordinates[group], coordinates)
            and np.array_equal(normals[again].view(np.uint64), normals.view(np.uint64))):
        _transfer_normals(ms, old, coordinates)
        ms.compute_coord_by_function(x="nx", y="ny", z="nz")
        _transfer_normals(ms, coordinates, normals)
        moved = ms.current_mesh()
        if (np.array_equal(moved.vertex_matrix(), coordinates)
                and np.array_equal(moved.vertex_normal_matrix().view(np.uint64), normals.view(np.uint64))):
            return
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
    count = mesh.vertex_number() if element == "v" else mesh.face_number()
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != (count,):
        raise ValueError(f"{'vertex' if element == 'v' else 'face'} mask has the wrong length")
    _changing(ms)
    select = _selector(ms, element)
    if not mask.any() or mask.all():   # no attribute (they are never freed)
        select(condselect="1 > 0" if mask.any() else "0 > 1")  # pymeshlab has no true/false literals
        return
    index = "vi" if element == "v" else "fi"
    bounds = _run_bounds(mask)
    if len(bounds) > 2 * _CONDITION_RUNS:
        if _select_vertices_by_transfer(ms, mask) if element == "v" else _select_faces_by_codes(ms, mask):
            return
    passes = _index_trees(mask, index)
    if len(passes) <= _MAX_PASSES and len(bounds) * _BYTES_PER_BOUND <= 2 * count:   # a quarter of an attribute
        if _run_passes(ms, element, passes, mask):
            return
    _select_by_attribute(ms, mask, element)


def _selector(ms, element: str):
    return (ms.compute_selection_by_condition_per_vertex if element == "v"
            else ms.compute_selection_by_condition_per_face)


def _selection_is(ms, element: str, mask: np.ndarray) -> bool:
    return np.array_equal(vertex_selection(ms) if element == "v" else face_selection(ms), mask)


def _select_by_attribute(ms, mask: np.ndarray, element: str) -> None:
    """The last resort: a fresh scalar attribute (8 B per element that pymeshlab never frees)."""
    name = _fresh_attribute_name(ms, f"nm_sel_{element}", element)
    (add_vertex_attribute if element == "v" else add_face_attribute)(ms, name, mask.astype(np.float64))
    _selector(ms, element)(condselect=f"{name} > 0.5")


#: A condition on the index is not free either: MeshLab keeps about this many bytes per bound
#: (start or end of a run) of a ``?:`` tree for the life of the process (measured: 37.7 KB a
#: call for a 19 000-character tree), against 8 bytes per element for an attribute. So a
#: mask of more than this many runs goes through :func:`_select_vertices_by_transfer` or
#: :func:`_select_faces_by_codes` (nothing kept); where they cannot, conditions on the index
#: are used while they keep at most a quarter of what an attribute would, in at most this
#: many passes.
_BYTES_PER_BOUND = 27
_CONDITION_RUNS = 64
_MAX_PASSES = 4
#: Each pass is a condition of at most this many characters (MeshLab's parser refuses 20 000),
#: OR-ed with the selection so far; parsing costs about 2.4 µs a character (≈ 0.05 s a full
#: pass), evaluating about 0.05 µs an element.
_PASS_CHARACTERS = 19_000


def _run_bounds(mask: np.ndarray) -> list:
    """Starts and ends of the runs of ``mask``, alternating (inside after an odd count)."""
    return np.flatnonzero(np.diff(mask.astype(np.int8), prepend=0, append=0)).tolist()


def _bounds_tree(bounds: list, index: str) -> str:
    def tree(lo: int, hi: int, inside: bool) -> str:
        if lo == hi:
            return "1" if inside else "0"
        mid = (lo + hi) // 2
        return (f"({index}<{bounds[mid]}?{tree(lo, mid, inside)}:"
                f"{tree(mid + 1, hi, inside != ((mid - lo) % 2 == 0))})")
    return tree(0, len(bounds), False)


def _index_trees(mask: np.ndarray, index: str) -> list[str]:
    """Conditions on ``index`` whose OR is ``mask``: each a :func:`_bounds_tree` over whole
    runs, of at most :data:`_PASS_CHARACTERS` characters, guarded by the range of indices it
    covers (an element outside it costs two comparisons).

    Examples
    --------
    >>> _index_trees(np.array([0, 1, 1, 0, 1], bool), "fi")
    ['(fi<1?0:(fi>=5?0:(fi<4?(fi<3?(fi<1?0:1):0):(fi<5?1:0))))']
    """
    bounds = _run_bounds(mask)
    # characters a bound adds to a tree: "(i<B?" + ":" + ")" and one leaf
    costs = np.char.str_len(np.array(bounds).astype(str)) + len(index) + 6
    run_costs = np.cumsum(costs[0::2] + costs[1::2])
    trees, run = [], 0
    while 2 * run < len(bounds):
        room = _PASS_CHARACTERS - 40 + (run_costs[run - 1] if run else 0)   # 40: the guards
        end = max(run + 1, int(np.searchsorted(run_costs, room, side="right")))
        chunk = bounds[2 * run:2 * end]
        trees.append(f"({index}<{chunk[0]}?0:({index}>={chunk[-1]}?0:{_bounds_tree(chunk, index)}))")
        run = end
    return trees


def _run_passes(ms, element: str, passes: list[str], mask: np.ndarray) -> bool:
    """Select the OR of the :func:`_index_trees` ``passes``, one filter call each (every call
    after the first keeps what is selected); whether the selection is then ``mask``."""
    select, keep = _selector(ms, element), "vsel" if element == "v" else "fsel"
    try:
        for k, condition in enumerate(passes):
            select(condselect=f"({keep}>0?1:{condition})" if k else condition)
    except (pymeshlab.PyMeshLabException, RuntimeError):
        return False
    return _selection_is(ms, element, mask)


def _select_vertices_by_transfer(ms, mask: np.ndarray) -> bool:
    """Select ``mask`` by ``transfer_attributes_per_vertex`` of the selection of a temporary
    point cloud at the same coordinates (its quality, read from a PLY, carries the mask: no
    attribute). Each vertex takes the selection of the nearest point, at distance 0, so the
    result is exact unless coincident vertices differ in ``mask``; those are then corrected
    by conditions on the index. Nothing else of the mesh changes (its quality neither).
    Returns whether the selection is ``mask``."""
    select = ms.compute_selection_by_condition_per_vertex
    select(condselect="0 > 1")   # the transfer only adds to the selection
    _transfer_from_cloud(ms, ms.current_mesh().vertex_matrix(), "selection", quality=mask)
    wrong = vertex_selection(ms) != mask
    if not wrong.any():
        return True
    flips = _index_trees(wrong, "vi")   # coincident vertices that differ: flip them
    if len(flips) > _MAX_PASSES or len(_run_bounds(wrong)) * _BYTES_PER_BOUND > 2 * len(mask):
        return False
    try:
        for condition in flips:
            select(condselect=f"({condition}>0?(vsel>0?0:1):vsel)")
    except (pymeshlab.PyMeshLabException, RuntimeError):
        return False
    return _selection_is(ms, "v", mask)


def _select_faces_by_codes(ms, mask: np.ndarray) -> bool:
    """Select ``mask`` through codes carried in the vertex normals (nothing kept for the
    process's life, no attribute, and the normals are given back bit for bit).

    Every face has a key edge, from its corner of smallest vertex index to the next corner
    (one face per edge of an oriented mesh). In each of three classes of faces
    (``fi`` mod 3), the selected faces' key edges join vertices into components; a vertex's
    code is its component, and a face is selected where its key edge joins equal codes. The
    three classes' codes travel in the three normal components of a temporary point cloud at
    the same coordinates and reach the mesh by ``transfer_attributes_per_vertex`` (exact:
    each vertex takes the nearest point's, at distance 0). The few unselected faces whose
    key edge closes a loop in a component are removed by a second transfer, in the same way,
    and the selected faces that this removes again are added back; then the original normals
    are transferred back. Everything is computed in numpy first: returns False, leaving the
    mesh as it was, where the result would not be exactly ``mask`` (or where coincident
    vertices have different normals, which a transfer cannot give back).
    """
    mesh = ms.current_mesh()
    coordinates, normals = mesh.vertex_matrix(), mesh.vertex_normal_matrix()
    group = _position_groups(coordinates)
    if not np.array_equal(normals.view(np.uint64), normals[group].view(np.uint64)):
        return False
    faces = group[face_matrix(ms, native=True)]
    corner = np.argmin(faces, axis=1)   # the first smallest, as the condition below
    rows = np.arange(len(faces))
    tail, head = faces[rows, corner], faces[rows, (corner + 1) % 3]
    classes = rows % 3
    first = np.zeros((len(coordinates), 3))
    selected = np.zeros(len(faces), dtype=bool)
    for k in range(3):
        first[:, k] = _components(tail, head, mask & (classes == k), len(coordinates))
        selected |= (classes == k) & (first[tail, k] == first[head, k])
    stages = [(first, _CLASS_CONDITION)]
    if not np.array_equal(selected, mask):
        second = np.zeros((len(coordinates), 3))
        second[:, 1] = _components(tail, head, selected & ~mask, len(coordinates))
        kept = selected & (second[tail, 1] != second[head, 1])
        second[:, 2] = _components(tail, head, mask & ~kept, len(coordinates))
        if not np.array_equal(kept | (second[tail, 2] == second[head, 2]), mask):
            return False
        stages.append((second, _FIX_CONDITION))
    try:
        for codes, condition in stages:
            _transfer_normals(ms, coordinates, codes)
            ms.compute_selection_by_condition_per_face(condselect=condition)
    finally:
        _transfer_normals(ms, coordinates, normals)
    if not np.array_equal(normals.view(np.uint64), ms.current_mesh().vertex_normal_matrix().view(np.uint64)):
        raise RuntimeError("nm_filters: the vertex normals could not be given back")  # never seen
    return _selection_is(ms, "f", mask)


def _position_groups(coordinates: np.ndarray) -> np.ndarray:
    """For each vertex, the smallest index of a vertex at exactly the same coordinates.

    Examples
    --------
    >>> _position_groups(np.array([[0, 0, 1], [1, 0, 0], [0, 0, 1.0]])).tolist()
    [0, 1, 0]
    """
    count = len(coordinates)
    x = np.ascontiguousarray(coordinates[:, 0])
    by_x = np.argsort(x, kind="stable")
    if not np.any(x[by_x[1:]] == x[by_x[:-1]]):   # the usual case: no two share even x
        return np.arange(count)
    order = np.lexsort(coordinates.T[::-1])
    ordered = coordinates[order]
    new = np.ones(count, dtype=bool)
    new[1:] = np.any(ordered[1:] != ordered[:-1], axis=1)
    starts = np.flatnonzero(new)
    group = np.empty(count, dtype=np.int64)
    group[order] = np.repeat(np.minimum.reduceat(order, starts), np.diff(np.append(starts, count)))
    return group


def _components(tail: np.ndarray, head: np.ndarray, edges: np.ndarray, count: int) -> np.ndarray:
    """Connected-component labels of ``count`` vertices joined by the edges ``edges`` selects."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    graph = coo_matrix((np.ones(int(edges.sum())), (tail[edges], head[edges])), shape=(count, count))
    return connected_components(graph, directed=False)[1].astype(np.float64)


def _key_edge_equal(channel: str) -> str:
    """Whether the codes in the normal component ``channel`` (nx, ny or nz) are equal at the
    two ends of a face's key edge (see :func:`_select_faces_by_codes`)."""
    return (f"(vi0<=vi1&&vi0<=vi2?{channel}0=={channel}1:"
            f"(vi1<=vi2?{channel}1=={channel}2:{channel}2=={channel}0))")


_CLASS = "(fi-3*rint(fi/3-1/3))"   # fi mod 3, exact
_CLASS_CONDITION = (f"({_CLASS}<0.5?{_key_edge_equal('nx')}:"
                    f"({_CLASS}<1.5?{_key_edge_equal('ny')}:{_key_edge_equal('nz')}))")
_FIX_CONDITION = f"({_key_edge_equal('nz')}?1:(fsel>0?({_key_edge_equal('ny')}?0:1):0))"


def _transfer_normals(ms, coordinates: np.ndarray, normals: np.ndarray) -> None:
    """Give the current mesh's vertices these ``normals`` (one row per vertex; coincident
    vertices must have equal rows) by a transfer from a temporary point cloud."""
    _transfer_from_cloud(ms, coordinates, "normal", normals=normals)


def _transfer_from_cloud(ms, coordinates: np.ndarray, what: str, **columns) -> None:
    """Copy the ``what`` ("selection" or "normal") of a temporary point cloud at
    ``coordinates`` (made with :func:`_load_point_cloud` and these ``columns``; a selection
    is that of its quality > 0.5) to the nearest vertex of the current mesh: exact where no
    two vertices of the mesh coincide, since every vertex has a point at distance 0. The
    point cloud is removed again; the current mesh stays current."""
    current = ms.current_mesh_id()
    _load_point_cloud(ms, coordinates, **columns)
    cloud = ms.current_mesh_id()
    try:
        if what == "selection":
            ms.compute_selection_by_condition_per_vertex(condselect="q > 0.5")
        ms.transfer_attributes_per_vertex(sourcemesh=cloud, targetmesh=current, vertexsampling=True,
                                          geomtransfer=False, normaltransfer=what == "normal",
                                          colortransfer=False, qualitytransfer=False,
                                          selectiontransfer=what == "selection", qualitydistance=False,
                                          savebarycentric=False, onselected=False)
    finally:
        ms.set_current_mesh(cloud)
        ms.delete_current_mesh()
        ms.set_current_mesh(current)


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


def rewrite_vertex_attribute(ms, name: str, expression: str) -> None:
    """Overwrite the existing per-vertex custom attribute ``name`` of the current mesh with
    ``expression`` (pymeshlab's muparser syntax, over ``x``, ``y``, ``z`` and the mesh's
    attributes, ``?:`` included), in place: the attribute is reused, nothing is allocated
    that pymeshlab would keep (RSS flat over 1 000 calls on 41 k vertices), and ``x`` etc.
    are copied exactly.

    Examples
    --------
    >>> ms = pymeshlab.MeshSet(); ms.create_tetrahedron()
    >>> add_vertex_attribute(ms, "demo", np.zeros(4))
    >>> rewrite_vertex_attribute(ms, "demo", "x > 0 ? x : -1")
    >>> bool(np.array_equal(vertex_attribute(ms, "demo"), np.where(vertex_matrix(ms)[:, 0] > 0,
    ...                                                              vertex_matrix(ms)[:, 0], -1)))
    True
    """
    if vertex_attribute(ms, name) is None:
        raise ValueError(f"no vertex attribute {name!r} to rewrite")
    _changing(ms)
    ms.compute_new_custom_scalar_attribute_per_vertex(name=name, expr=expression)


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


def set_face_quality_codes(ms, codes: np.ndarray) -> None:
    """Make the integer ``codes`` (one per face, at least 0) the face quality of the current
    mesh, exactly and without a custom attribute (pymeshlab never frees one).

    The smallest code is written into every face (``compute_scalar_by_function_per_face``),
    then for each bit of the rest the faces that have it set are selected
    (:func:`set_face_selection`, which keeps nothing) and get ``fq + 2**bit`` (``onselected``:
    the others keep theirs): codes 1-4 take at most two selection writes. The face selection
    is given back as it was; the vertex selection is left as it is.

    Examples
    --------
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=1)
    >>> set_face_quality_codes(ms, np.arange(80) % 4 + 1)
    >>> ms.current_mesh().face_scalar_array()[:6].tolist(), ms.current_mesh().selected_face_number()
    ([1.0, 2.0, 3.0, 4.0, 1.0, 2.0], 0)
    """
    codes = np.asarray(codes, dtype=np.int64)
    if codes.shape != (ms.current_mesh().face_number(),) or (len(codes) and codes.min() < 0):
        raise ValueError("face codes must be one integer >= 0 per face")
    _changing(ms)
    base = int(codes.min()) if len(codes) else 0
    ms.compute_scalar_by_function_per_face(q=str(base))
    rest = codes - base
    bits = [bit for bit in range(int(rest.max(initial=0)).bit_length()) if (rest >> bit & 1).any()]
    if not bits:
        return
    kept = face_selection(ms)
    for bit in bits:
        set_face_selection(ms, rest >> bit & 1 == 1)
        ms.compute_scalar_by_function_per_face(q=f"fq + {1 << bit}", onselected=True)
    set_face_selection(ms, kept)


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
