"""Ground truth that travels with the mesh, and the record of what was applied.

The first nm filter applied to a mesh stamps it: from then on this process knows, for
every vertex and face of the current mesh, its original index and the vertex's clean
position. :func:`ground_truth` returns them as arrays.

The clean position of a vertex is where it was when the first nm filter that moves
vertices (or one of pymeshlab's noises, random and fractal displacement) began: what
pymeshlab did before (cleanup, remeshing, smoothing) is part of the clean mesh, the noise
is not. A vertex made later than that (by a remesher after the
noise) gets the position it had when the next nm filter that moves vertices began; until
then it counts with its current position. Moves after the first nm move, outside ones
included, are displacement.

Where it is kept. pymeshlab never frees a custom attribute, not even with its MeshSet
(8 bytes per element for the life of the process; ``benchmarks/probe_leaks.py``), so the
ground truth stays in this process's record of the mesh for as long as only nm filters
and pymeshlab filters that keep the elements change it (nm filters say which elements a
removal keeps), and becomes pymeshlab custom attributes when something else may change
the mesh or read it in an expression:

=====================  =======  ===========================================================
attribute              element  value
=====================  =======  ===========================================================
``nm_vertex_index``    vertex   original vertex index + 1 (0: made later, e.g. by remeshing;
                               -1: made later, its clean position since recorded)
``nm_clean_x/y/z``     vertex   the vertex's clean position
``nm_face_index``      face     original face index + 1 (0: made later)
=====================  =======  ===========================================================

nm_filters never changes pymeshlab's classes on its own: only :func:`nm_filters.install`
replaces ``pymeshlab.MeshSet.apply_filter``. A pymeshlab filter run through
:func:`nm_filters.apply_filter` (or on a stamped mesh after ``install()``, whichever way it is
called) runs within :func:`pymeshlab_filter`: one that may add, remove or reorder elements, or
whose parameters name an ``nm_`` attribute (``compute_scalar_by_function_per_vertex(q="x -
nm_clean_x")``), first gets the attributes written (:func:`write_attributes`), and the call
goes into the history with its resolved parameters. pymeshlab keeps the attributes through
its own filters and compacts them with the mesh, so survivors keep their original indices.

Any other change is never silent. After each recorded step the record keeps a fingerprint
of the mesh (vertex and face counts and a CRC-32 of the vertex and face matrices: under 5 %
of a chained node-noise call, ``benchmarks/bench_history.py``); the next read of the record (:func:`history`, :func:`ground_truth`,
the next nm filter) that finds the mesh changed adds an entry whose ``filter`` is
:data:`OUTSIDE` with the counts before and after. Coordinates moved at equal counts and
faces are followed (the ground truth is kept; displacements include the outside move once an
nm filter has moved vertices, before that it is part of the clean mesh), as
is anything when the ground truth lives in attributes; a change of counts or faces to a
mesh whose ground truth is in the record loses it: :func:`ground_truth` then refuses with a
MeshError that says why, and later nm filters see every vertex as made later.

What was applied (filter, resolved parameters, seed, facts such as the resolved unit
length) is kept per mesh in this process and returned by :func:`history`; the CLI and
the batch runner write it into each output's JSON sidecar.
"""

from __future__ import annotations

import contextlib
import copy
import weakref
import zlib
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import meshset
from ._version import __version__
from .errors import MeshError
from .pymeshlab_params import plain

__all__ = ["VERTEX_INDEX", "CLEAN_COORDS", "FACE_INDEX", "OUTSIDE", "stamp", "stamp_before_first_change",
           "positions_before_change", "record", "history", "original_vertex_index", "clean_positions", "write_attributes",
           "write_face_fields", "face_field",
           "pymeshlab_filter", "ground_truth", "ground_truth_fields", "register_ground_truth",
           "original_counts", "mesh_record", "own_calls", "is_recorded"]

VERTEX_INDEX = "nm_vertex_index"
CLEAN_COORDS = ("nm_clean_x", "nm_clean_y", "nm_clean_z")
FACE_INDEX = "nm_face_index"
#: the ``filter`` of a history entry for a change made outside nm_filters
OUTSIDE = "(changed outside nm_filters)"

# pymeshlab filters that never add, remove or reorder the current mesh's vertices or faces
# (pymeshlab's own naming: they move vertices, select, colour, write normals or quality, or
# measure): a stamped mesh goes through them with its ground truth still in the record
_KEEPS_ELEMENTS = ("apply_coord_", "apply_color_", "apply_normal_", "apply_scalar_",
                   "apply_selection_", "compute_color_", "compute_coord_", "compute_normal_",
                   "compute_scalar_", "compute_selection_", "set_selection_", "get_")
_REMOVES_UNREFERENCED = "meshing_remove_unreferenced_vertices"
# pymeshlab filters that are noise: the clean positions are fixed before them, as before an
# nm filter's move (what they do is displacement; a remesher's or smoother's moves before the
# first noise are part of the clean mesh)
_PYMESHLAB_NOISE = ("apply_coord_random_displacement", "apply_coord_fractal_displacement")
# pymeshlab filters that never move the current mesh's vertices (select, colour, write
# normals or quality, measure, remove unreferenced vertices)
_KEEPS_COORDINATES = ("apply_color_", "apply_normal_", "apply_scalar_", "apply_selection_",
                      "compute_color_", "compute_normal_", "compute_scalar_", "compute_selection_",
                      "set_selection_", "get_", _REMOVES_UNREFERENCED)


@dataclass
class MeshRecord:
    """What this process knows of one stamped mesh.

    ``vertex_index`` / ``face_index`` (original index of each current element, int64) and
    ``clean`` (clean positions by original vertex index) hold the ground truth while it is
    kept here; all three are None once it lives in the mesh's custom attributes.
    ``face_fields``: further per-face ground truth of the current faces while it is kept
    here (attribute name -> float64 array, e.g. the NVT classes; :func:`write_face_fields`).
    ``fingerprint`` is the mesh as the last recorded step left it (:func:`_fingerprint`);
    ``lost`` says why the ground truth cannot follow the mesh any more (None while it can).
    ``settled``: an nm filter has moved vertices, so the clean positions are fixed (before,
    they are the current ones); ``stale``: before that, something else moved vertices since
    the clean positions were taken (a pymeshlab filter, an outside change), so the first
    move takes them again. ``copied``: the ground truth came in attributes with a copy of
    the mesh (``MeshSet.add_mesh``), on which pymeshlab crashes evaluating vertex
    expressions: its clean attributes are read, never rewritten.
    """

    vertices: int
    faces: int
    history: list = field(default_factory=list)
    extra: dict = field(default_factory=dict)
    vertex_index: np.ndarray | None = None
    face_index: np.ndarray | None = None
    clean: np.ndarray | None = None
    face_fields: dict = field(default_factory=dict)
    fingerprint: tuple | None = None
    lost: str | None = None
    settled: bool = False
    stale: bool = False
    copied: bool = False

    @property
    def in_mesh(self) -> bool:
        """Whether the ground truth lives in the mesh's custom attributes."""
        return self.vertex_index is None


_records: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
_providers: list = []
_stamp_pending: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
_running: "weakref.WeakSet" = weakref.WeakSet()


@contextlib.contextmanager
def stamp_before_first_change(ms, positions: np.ndarray | None = None):
    """Within the block, the first change :mod:`nm_filters.meshset` makes to ``ms`` stamps
    the current mesh just before it (the registry runs every filter so): a filter that
    refuses its input before changing anything leaves the mesh as it was, unstamped.

    ``positions``, the current mesh's vertex coordinates if the caller has just read them,
    are made read-only and serve until that first change: the stamp records them as the
    clean positions and :func:`positions_before_change` returns them, so neither reads
    them again.

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_tetrahedron()
    >>> with stamp_before_first_change(ms):
    ...     before = mesh_record(ms)
    ...     meshset.set_vertex_selection(ms, [True, False, False, False])
    >>> before is None, original_vertex_index(ms).tolist(), mesh_record(ms).vertices
    (True, [0, 1, 2, 3], 4)
    """
    _held(ms, positions)   # an outside change since the last step goes into the history first
    if positions is not None:
        positions.flags.writeable = False
        _stamp_pending[ms] = (ms.current_mesh_id(), positions)
    else:
        _stamp_pending[ms] = (None, None)
    try:
        with own_calls(ms):   # pymeshlab calls in here are nm_filters' own (meshset follows removals)
            yield
    finally:
        _stamp_pending.pop(ms, None)


@contextlib.contextmanager
def own_calls(ms):
    """Within the block, every change to ``ms`` is nm_filters' own: the records do not look
    for outside changes, and ``install()``'s ``apply_filter`` lets pymeshlab calls through
    unrecorded (nested blocks are fine)."""
    if ms in _running:
        yield
        return
    _running.add(ms)
    try:
        yield
    finally:
        _running.discard(ms)


def is_recorded(ms) -> bool:
    """Whether ``ms`` has a current mesh with a record here and nm_filters is not at work on
    it: a pymeshlab filter called on it now is a user's call (``install()`` records it)."""
    return ms not in _running and ms.mesh_number() > 0 and _lookup(ms) is not None


def _stamp_if_pending(ms) -> None:
    if ms in _stamp_pending:
        stamp(ms, _pending_positions(ms))


def _pending_positions(ms) -> np.ndarray | None:
    """The positions given to :func:`stamp_before_first_change`, if the stamp is still
    pending and they belong to the current mesh."""
    mesh_id, positions = _stamp_pending.get(ms, (None, None))
    if positions is None or mesh_id != ms.current_mesh_id() \
            or len(positions) != ms.current_mesh().vertex_number():
        return None
    return positions


def positions_before_change(ms) -> np.ndarray:
    """The current mesh's vertex coordinates, (n, 3) float64, column-major, not to be changed.

    Before the first change of a filter run whose caller gave them to
    :func:`stamp_before_first_change`, that same (read-only) array, not read again;
    otherwise a fresh ``meshset.vertex_matrix(ms, native=True)``.

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_tetrahedron()
    >>> checked = meshset.check_meshset("demo", ms)
    >>> with stamp_before_first_change(ms, checked):
    ...     positions_before_change(ms) is checked
    True
    """
    positions = _pending_positions(ms)
    return meshset.vertex_matrix(ms, native=True) if positions is None else positions


def _follow_removal(ms, kept_vertices: np.ndarray, kept_faces: np.ndarray) -> None:
    """After a removal through :mod:`nm_filters.meshset`: keep the survivors' indices."""
    rec = _records.get(ms, {}).get(ms.current_mesh_id())
    if rec is not None and not rec.in_mesh:
        rec.vertex_index = rec.vertex_index[kept_vertices]
        rec.face_index = rec.face_index[kept_faces]
        rec.face_fields = {name: values[kept_faces] for name, values in rec.face_fields.items()}


def _settle_before_move(ms) -> None:
    """Before an nm filter moves vertices (the current mesh is stamped): fix the clean
    positions at the current ones the first time, and take those of the vertices made later
    whose clean position is not recorded yet (see the module's docstring)."""
    rec = _lookup(ms)
    if rec is None or rec.lost:
        return
    if not rec.in_mesh:   # no vertex made later here: only the first move takes positions
        if not rec.settled and rec.stale:
            current = meshset.vertex_matrix(ms)
            if len(rec.vertex_index) == len(rec.clean):
                clean = current
            else:
                clean = np.array(rec.clean)
                clean[rec.vertex_index] = current
            clean.flags.writeable = False
            rec.clean = clean
        rec.settled, rec.stale = True, False
        return
    if rec.copied:   # no vertex expression on a copy (pymeshlab crashes): made-later count as current
        rec.settled = True
        return
    unrecorded = bool(_unrecorded(ms).any())
    refresh = not rec.settled and rec.stale
    if refresh or unrecorded:
        # every vertex at the first move after others moved them, else those made later and
        # not yet recorded (index attribute 0, then -1)
        _take_clean_attributes(ms, "1" if refresh else _UNRECORDED)
        if unrecorded:
            meshset.rewrite_vertex_attribute(ms, VERTEX_INDEX, f"{_UNRECORDED} ? -1 : {VERTEX_INDEX}")
    rec.settled, rec.stale = True, False


#: the pymeshlab condition of a vertex made later whose clean position is not recorded yet
_UNRECORDED = f"abs({VERTEX_INDEX}) < 0.5"


def _unrecorded(ms) -> np.ndarray:
    """Which vertices of the current mesh (ground truth in attributes) were made later and
    have no recorded clean position yet (index attribute 0; :data:`_UNRECORDED`)."""
    return np.abs(meshset.vertex_attribute(ms, VERTEX_INDEX)) < 0.5


def _take_clean_attributes(ms, where: str) -> None:
    """Make the clean attributes the current positions where the pymeshlab condition
    ``where`` holds: a pass of pymeshlab's expression parser per attribute (about 0.1 µs a
    vertex), in place (:func:`nm_filters.meshset.rewrite_vertex_attribute`)."""
    for axis, name in zip("xyz", CLEAN_COORDS):
        meshset.rewrite_vertex_attribute(ms, name, f"({where}) ? {axis} : {name}")


meshset.before_change.append(_stamp_if_pending)
meshset.after_removal.append(_follow_removal)
meshset.before_move.append(_settle_before_move)


def _refuse_copies(ms) -> None:
    """Before any change but a coordinate write: a MeshError for a copy that carries the
    ground truth's attributes (pymeshlab crashes on its selections and conditions: a
    segmentation fault, not an exception)."""
    rec = _lookup(ms)
    if rec is not None and rec.copied:
        raise MeshError("nm_filters", "the current mesh is a copy (MeshSet.add_mesh) of a mesh that carries "
                        "nm_filters' ground-truth attributes, and pymeshlab crashes evaluating selections "
                        "and conditions on such a copy (only filters that just move vertices can run on "
                        "it); copy the mesh before nm_filters writes them (before a pymeshlab filter run "
                        "through nm_filters.apply_filter that changes its elements), or save it and load "
                        "the file")


meshset.before_other_change.append(_refuse_copies)


def _lookup(ms) -> MeshRecord | None:
    """The record of the current mesh as it is, not checked against the mesh."""
    return _records.get(ms, {}).get(ms.current_mesh_id())


def _held(ms, positions: np.ndarray | None = None, what: str = "ground_truth") -> MeshRecord | None:
    """The record of the current mesh, brought up to date with any change made outside
    nm_filters since the last recorded step (:func:`_follow_outside_change`); None for an
    unstamped mesh. ``positions``: the current vertex coordinates, if the caller has them;
    ``what`` names the caller in the MeshError for anything but a MeshSet with a mesh."""
    meshset.check_is_meshset(what, ms)
    key = ms.current_mesh_id()
    rec = _records.get(ms, {}).get(key)
    if rec is None:
        if meshset.vertex_attribute(ms, VERTEX_INDEX) is None:
            return None
        # stamped in another MeshSet or process: counts unknown here, the ground truth (and its
        # clean positions, as recorded there) in attributes
        rec = _records.setdefault(ms, {})[key] = MeshRecord(-1, -1, settled=True, copied=True)
    if ms not in _running:
        _follow_outside_change(ms, rec, positions)
    return rec


def _fingerprint(ms, positions: np.ndarray | None = None, faces_crc: int | None = None) -> tuple:
    """The current mesh's vertex and face counts and CRC-32s of its vertex and face matrices
    (pymeshlab's column-major layout), ``positions`` standing for the vertex matrix and
    ``faces_crc`` for the faces' CRC when the caller knows them."""
    mesh = ms.current_mesh()
    vertices = meshset.vertex_matrix(ms, native=True) if positions is None else positions
    if faces_crc is None:
        faces_crc = zlib.crc32(np.asfortranarray(meshset.face_matrix(ms, native=True)).ravel(order="F"))
    return (mesh.vertex_number(), mesh.face_number(),
            zlib.crc32(np.asfortranarray(vertices).ravel(order="F")), faces_crc)


def _follow_outside_change(ms, rec: MeshRecord, positions: np.ndarray | None = None) -> None:
    """Compare the mesh with the record's fingerprint; if something outside nm_filters changed
    it, add an :data:`OUTSIDE` entry to the history and keep or lose the ground truth."""
    now = _fingerprint(ms, positions)
    before, rec.fingerprint = rec.fingerprint, now
    if before is None or before == now:
        return
    (v0, f0, vertices0, faces0), (v1, f1, vertices1, faces1) = before, now
    changed = []
    if (v0, vertices0) != (v1, vertices1):
        changed.append("vertex count" if v0 != v1 else "coordinates")
    if (f0, faces0) != (f1, faces1):
        changed.append("face count" if f0 != f1 else "faces")
    follows = rec.in_mesh or (v0, f0, faces0) == (v1, f1, faces1)
    rec.stale = rec.stale or not rec.settled
    if not follows and rec.lost is None:
        rec.lost = (f"the mesh was changed outside nm_filters ({', '.join(changed)}: vertices "
                    f"{v0} -> {v1}, faces {f0} -> {f1}), so which of its vertices and faces are "
                    "the original ones is unknown")
        rec.vertex_index = np.full(v1, -1, dtype=np.int64)   # from now on: all made later
        rec.face_index = np.full(f1, -1, dtype=np.int64)
        rec.clean = None
        rec.face_fields = {}
    rec.history.append({
        "filter": OUTSIDE, "parameters": {}, "seed": None,
        "info": {"kind": "outside", "changed": changed, "vertices": {"before": v0, "after": v1},
                 "faces": {"before": f0, "after": f1},
                 "ground_truth": "kept" if follows else "lost"},
        "nm_filters": __version__,
    })


def stamp(ms, positions: np.ndarray | None = None) -> MeshRecord:
    """Stamp the current mesh unless it is stamped already; return its record.

    A mesh without a record or the attributes is taken as new: its history starts empty,
    and its ground truth is kept in the record (see the module's docstring), with
    ``positions`` (the current vertex coordinates, if the caller has them; not copied) or
    a fresh read as the clean positions.
    """
    _stamp_pending.pop(ms, None)   # stamped now: its own writes must not stamp again
    rec = _held(ms)
    if rec is None:
        mesh = ms.current_mesh()
        n, m = mesh.vertex_number(), mesh.face_number()
        if positions is None or positions.shape != (n, 3):
            positions = meshset.vertex_matrix(ms)
        positions.flags.writeable = False   # the ground truth: shared, never changed
        rec = MeshRecord(n, m, vertex_index=np.arange(n, dtype=np.int64),
                         face_index=np.arange(m, dtype=np.int64), clean=positions)
        if ms not in _running:   # within a filter run, the step's record() takes it
            rec.fingerprint = _fingerprint(ms)
        _records.setdefault(ms, {})[ms.current_mesh_id()] = rec
    return rec


def write_attributes(ms) -> MeshRecord:
    """Stamp the current mesh and write its ground truth into custom attributes
    (``nm_vertex_index``, ``nm_clean_x/y/z``, ``nm_face_index``, and the fields of
    :func:`write_face_fields`, e.g. ``nm_nvt_class``, ``nm_nvt_l1/l2/l3`` of a classified
    mesh), unless they are there.

    Done by itself before a pymeshlab filter that needs them, run through
    :func:`nm_filters.apply_filter` or after :func:`nm_filters.install` (see the module's
    docstring); call it before anything else that should see them or that may add or remove
    elements: a pymeshlab filter called directly without ``install()``, or a filter script
    run with ``apply_filter_script``. The attributes cost 32 bytes per vertex and 8 per face
    (8 more per face field) that pymeshlab never frees.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_tetrahedron()
    >>> _ = nm_filters.apply_coord_noise_gaussian(ms, seed=1)
    >>> _ = write_attributes(ms)
    >>> ms.compute_scalar_by_function_per_vertex(q="x - nm_clean_x")
    >>> bool(np.allclose(ms.current_mesh().vertex_scalar_array(),
    ...                  nm_filters.ground_truth(ms)["displacement"][:, 0]))
    True
    """
    rec = stamp(ms)
    if rec.in_mesh:
        _refresh_clean_attributes(ms, rec)
        return rec
    index, faces = rec.vertex_index, rec.face_index
    # before the first nm move the clean positions are the current ones
    clean = meshset.vertex_matrix(ms) if rec.lost or not rec.settled else rec.clean[index]
    rec.stale = False
    meshset.add_vertex_attribute(ms, VERTEX_INDEX, index + 1.0)
    for k, name in enumerate(CLEAN_COORDS):
        meshset.add_vertex_attribute(ms, name, clean[:, k])
    if len(faces):
        meshset.add_face_attribute(ms, FACE_INDEX, faces + 1.0)
    for name, values in rec.face_fields.items():
        meshset.write_face_attribute(ms, name, values)
    rec.vertex_index = rec.face_index = rec.clean = None
    rec.face_fields = {}
    return rec


def write_face_fields(ms, fields: dict) -> None:
    """Keep per-face ground truth of the current mesh: ``fields`` maps a custom attribute
    name to one value per current face (replacing fields of the same name).

    Kept in the record while the rest of the ground truth is, following removals, and
    written as the custom face attributes of those names by :func:`write_attributes` (or
    at once, overwriting, when the ground truth lives in the mesh already); read with
    :func:`face_field`.

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_tetrahedron()
    >>> write_face_fields(ms, {"nm_demo": np.arange(4.0)})
    >>> meshset.face_attribute(ms, "nm_demo") is None, face_field(ms, "nm_demo").tolist()
    (True, [0.0, 1.0, 2.0, 3.0])
    >>> _ = write_attributes(ms); meshset.face_attribute(ms, "nm_demo").tolist()
    [0.0, 1.0, 2.0, 3.0]
    """
    rec = stamp(ms)
    if rec.in_mesh:
        for name, values in fields.items():
            meshset.write_face_attribute(ms, name, values)
        return
    rec.face_fields.update({name: np.array(values, dtype=np.float64) for name, values in fields.items()})


def face_field(ms, name: str) -> np.ndarray | None:
    """The per-face ground truth ``name`` of the current mesh (:func:`write_face_fields`),
    from the record or the mesh's custom attribute; None if it has neither."""
    rec = _lookup(ms)
    if rec is not None and name in rec.face_fields:
        return rec.face_fields[name].copy()
    return meshset.face_attribute(ms, name)


@contextlib.contextmanager
def pymeshlab_filter(ms, name: str, params: dict):
    """Run a pymeshlab filter on ``ms`` within the block without losing the ground truth.

    A stamped mesh keeps its ground truth in the record through filters that keep its
    elements (and through ``meshing_remove_unreferenced_vertices``, whose survivors are
    known); before any other filter, or one whose parameters name an ``nm_`` attribute,
    it is written into the mesh (:func:`write_attributes`). :func:`nm_filters.apply_filter`
    runs pymeshlab's filters within this, and so does ``MeshSet.apply_filter`` after
    :func:`nm_filters.install`; the caller has brought the record up to date first.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_tetrahedron()
    >>> _ = nm_filters.apply_coord_noise_gaussian(ms, seed=1)
    >>> with pymeshlab_filter(ms, "meshing_isotropic_explicit_remeshing", {}):
    ...     pass
    >>> mesh_record(ms).in_mesh
    True
    """
    rec = _lookup(ms) if ms.mesh_number() else None
    if rec is None:
        yield
        return
    if name in _PYMESHLAB_NOISE:
        _settle_before_move(ms)   # noise: what it does is displacement, as an nm filter's move
    mentions_nm = any(isinstance(v, str) and "nm_" in v for v in params.values())
    if rec.in_mesh:
        if mentions_nm:   # the expression reads the clean positions ground_truth() gives
            _refresh_clean_attributes(ms, rec)
        _note_possible_move(rec, name)
        yield
        return
    if name == _REMOVES_UNREFERENCED and not params:
        kept = meshset.referenced_vertices(ms)
        yield
        if ms.current_mesh().vertex_number() == int(kept.sum()):
            _follow_removal(ms, kept, np.ones(len(rec.face_index), dtype=bool))
        return
    if mentions_nm or not name.startswith(_KEEPS_ELEMENTS):
        write_attributes(ms)
    _note_possible_move(rec, name)
    yield


def _note_possible_move(rec: MeshRecord, name: str) -> None:
    """Before the pymeshlab filter ``name`` runs: if it may move vertices before any nm filter
    did, the clean positions taken so far are stale (what it does is part of the clean mesh)."""
    if not rec.settled and not name.startswith(_KEEPS_COORDINATES):
        rec.stale = True


def _refresh_clean_attributes(ms, rec: MeshRecord) -> None:
    """Before the first nm move, make the clean attributes the current positions (what
    :func:`clean_positions` gives) where something moved the vertices since they were
    written (not on a copy: pymeshlab crashes on its vertex expressions)."""
    if rec.settled or not rec.stale or rec.copied:
        return
    _take_clean_attributes(ms, "1")
    rec.stale = False


def mesh_record(ms) -> MeshRecord | None:
    """The record of the current mesh, or None if no nm filter has touched it."""
    return _held(ms)


def record(ms, filter_name: str, params: dict, info: dict, *, nm_filter: bool = False) -> None:
    """Append one applied filter to the current mesh's history, just after nm_filters made
    the change (the mesh as it is now becomes the record's fingerprint).

    Where the filter cannot have rewritten the faces at unchanged vertex and face counts,
    they are the ones the record was checked against when it began, and their CRC is not
    computed again (a read of 1.3 M faces and its CRC, ≈ 17 ms, saved): an nm filter
    (``nm_filter``), which rewrites faces only by removing elements, and a pymeshlab filter
    that keeps the elements by pymeshlab's naming (``compute_selection_…``, ``apply_coord_…``,
    …). (A removal of vertices alone renumbers the faces at an unchanged face count.)
    """
    with own_calls(ms):
        rec = stamp(ms)
    known, mesh = rec.fingerprint, ms.current_mesh()
    same_counts = known is not None and known[:2] == (mesh.vertex_number(), mesh.face_number())
    keeps_faces = nm_filter or filter_name.startswith(_KEEPS_ELEMENTS)
    faces_crc = known[3] if keeps_faces and same_counts else None
    rec.history.append({
        "filter": filter_name,
        "parameters": plain(params),
        "seed": params.get("seed"),
        "info": plain(info),
        "nm_filters": __version__,
    })
    rec.fingerprint = _fingerprint(ms, faces_crc=faces_crc)


def history(ms) -> list[dict]:
    """The filters applied to the current mesh, oldest first: the nm filters, and
    pymeshlab's own filters run through :func:`nm_filters.apply_filter` (or a pipeline).

    Each entry has ``filter``, ``parameters`` (nm filters: all resolved values, the seed
    actually used included; pymeshlab filters: the values given, lengths as
    ``{"percent": p}``/``{"absolute": x}``), ``seed``, ``info`` (facts the filter resolved,
    e.g. the unit length; for a pymeshlab filter ``kind: "pymeshlab"`` and ``resolved``, every
    parameter as pymeshlab used it) and the ``nm_filters`` version.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
    >>> _ = nm_filters.apply_coord_noise_gaussian(ms, sigma=0.1, seed=5)
    >>> [h["filter"] for h in nm_filters.history(ms)], nm_filters.history(ms)[0]["seed"]
    (['apply_coord_noise_gaussian'], 5)
    """
    rec = _held(ms, what="history")
    return copy.deepcopy(rec.history) if rec else []


def original_vertex_index(ms) -> np.ndarray:
    """The original index of every vertex of the current mesh (-1: made later), int64.

    An unstamped mesh is its own original.

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_tetrahedron()
    >>> original_vertex_index(ms).tolist()
    [0, 1, 2, 3]
    """
    rec = _held(ms)
    if rec is None:
        return np.arange(ms.current_mesh().vertex_number(), dtype=np.int64)
    if not rec.in_mesh:
        return rec.vertex_index.copy()
    return _original_index(meshset.vertex_attribute(ms, VERTEX_INDEX))


def clean_positions(ms, current: np.ndarray | None = None) -> np.ndarray:
    """The clean position of every vertex of the current mesh, (n, 3) float64.

    The position each vertex had when the first nm filter that moved vertices began (see
    the module's docstring); before that move, and for a vertex made later whose clean
    position is not recorded yet, its current one, as for every vertex of a mesh no nm
    filter has touched. Lengths that scale noise (the unit ℓ) are measured on these
    positions with the current faces, so a chain of noise filters is scaled to the clean
    surface, not to the noise before it.

    Parameters
    ----------
    ms : pymeshlab.MeshSet
    current : (n, 3) array, optional
        The current vertex positions if the caller has them already (saves a read); on a
        mesh no nm filter has touched it is returned as it is, not copied.

    Returns
    -------
    (n, 3) float64 array, to be read only: it may be ``current`` or the record's own
    (read-only) clean positions, which serve as they are while no vertex was removed.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_tetrahedron()
    >>> clean = clean_positions(ms)
    >>> _ = nm_filters.apply_coord_noise_gaussian(ms, sigma=0.5, seed=0)
    >>> bool(np.array_equal(clean_positions(ms), clean)), bool(np.array_equal(meshset.vertex_matrix(ms), clean))
    (True, False)
    """
    if current is None:
        current = meshset.vertex_matrix(ms)
    rec = _held(ms)
    if rec is None or not rec.settled:
        return current   # nothing moved by an nm filter yet: the current positions are clean
    if rec.lost and not rec.in_mesh:
        return current   # lost: every vertex counts as made later
    if not rec.in_mesh:
        # the survivors' indices only ever lose entries, in order: as many as there are clean
        # positions means none was removed, and the record's own (read-only) array serves
        return rec.clean if len(rec.vertex_index) == len(rec.clean) else rec.clean[rec.vertex_index]
    clean = np.column_stack([meshset.vertex_attribute(ms, name) for name in CLEAN_COORDS])
    made_later = _unrecorded(ms)
    if made_later.any():
        clean[made_later] = np.asarray(current)[made_later]
    return clean


def _original_index(stored: np.ndarray) -> np.ndarray:
    """A stored ``index + 1`` attribute as 0-based int64 indices (-1: made later, stored as
    0 or, once its clean position is recorded, -1)."""
    return np.maximum(np.rint(stored).astype(np.int64) - 1, -1)


def original_counts(ms) -> tuple[int, int]:
    """Vertex and face counts of the current mesh when it was stamped (-1 if unknown)."""
    rec = mesh_record(ms)
    return (rec.vertices, rec.faces) if rec else (-1, -1)


def register_ground_truth(provider: Callable) -> Callable:
    """Add a provider ``provider(ms) -> dict`` of extra ground-truth fields (used as a decorator)."""
    _providers.append(provider)
    return provider


def ground_truth(ms) -> dict:
    """The ground truth of the current mesh as numpy arrays.

    Returns
    -------
    dict
        ``vertex_index`` (n,) int64: original index of each vertex, -1 for vertices made later;
        ``displacement`` (n, 3): current minus clean position;
        ``clean_vertices`` (n, 3): the clean positions (where each vertex was when the first
        nm filter that moved vertices began; a vertex made after that, when the next one
        began; see :mod:`nm_filters.records`);
        ``face_index`` (m,) int64: original index of each face, -1 for faces made later;
        ``removed_vertices`` / ``removed_faces``: bool masks over the *original* vertices and
        faces, True where removed (present when the original counts are known);
        plus the fields of the filters that made them (e.g. cluster centres, face classes).
        Empty if no nm filter has touched the mesh.

    Raises
    ------
    MeshError
        For anything but a MeshSet with a current mesh, and for a mesh whose ground truth
        was lost to a change made outside nm_filters (its history says which).

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
    >>> _ = nm_filters.apply_coord_noise_gaussian(ms, sigma=0.1, seed=5)
    >>> gt = nm_filters.ground_truth(ms)
    >>> gt["displacement"].shape == (ms.current_mesh().vertex_number(), 3)
    True
    """
    rec = _held(ms)
    if rec is None:
        return {}
    if rec.lost:
        raise MeshError("ground_truth", rec.lost + "; run pymeshlab filters through "
                        "nm_filters.apply_filter or after nm_filters.install(), or call "
                        "nm_filters.write_ground_truth_attributes(ms) before calling them directly")
    with own_calls(ms):   # checked once: the reads below need not look again
        return _ground_truth(ms, rec)


def _ground_truth(ms, rec: MeshRecord) -> dict:
    coords = meshset.vertex_matrix(ms)
    if not rec.in_mesh:
        face_index = rec.face_index.copy()
    else:
        stored = meshset.face_attribute(ms, FACE_INDEX)
        face_index = _original_index(stored) if stored is not None \
            else np.full(ms.current_mesh().face_number(), -1, dtype=np.int64)
    out = ground_truth_fields(coords, np.array(clean_positions(ms, coords)),   # the caller's own copy
                              original_vertex_index(ms), face_index, original_counts(ms))
    for provider in _providers:
        out.update(provider(ms))
    return out


def ground_truth_fields(coords: np.ndarray, clean: np.ndarray, vertex_index: np.ndarray,
                        face_index: np.ndarray, counts: tuple[int, int]) -> dict:
    """The common fields of :func:`ground_truth` from the current and clean positions, the
    original indices of the current vertices and faces and the original counts (-1: unknown;
    then no ``removed_*`` masks). Shared with :mod:`nm_filters.arrays`.

    Examples
    --------
    >>> fields = ground_truth_fields(np.ones((2, 3)), np.zeros((2, 3)), np.array([0, 2]),
    ...                              np.array([1]), (3, 2))
    >>> fields["removed_vertices"].tolist(), fields["removed_faces"].tolist()
    ([False, True, False], [True, False])
    """
    out = {"vertex_index": vertex_index, "clean_vertices": clean, "displacement": coords - clean,
           "face_index": face_index}
    n0, m0 = counts
    if n0 >= 0:
        out["removed_vertices"] = _removed_mask(n0, vertex_index)
        out["removed_faces"] = _removed_mask(m0, face_index)
    return out


def _removed_mask(count: int, survivors: np.ndarray) -> np.ndarray:
    removed = np.ones(count, dtype=bool)
    kept = survivors[(survivors >= 0) & (survivors < count)]
    removed[kept] = False
    return removed
