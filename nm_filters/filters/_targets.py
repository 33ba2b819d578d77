"""What a filter reads and writes, for a MeshSet: the layer between the filters and pymeshlab.

The filters of the node, topology, patch and sensor categories are written once, against a
*target*: an object that hands them the current mesh's arrays and takes their results. A
MeshSet filter runs on a :class:`MeshSetTarget`, which reads from and writes into the
current mesh (through :mod:`nm_filters.meshset` and :mod:`nm_filters.records` only); the
same filter in :mod:`nm_filters.arrays` runs on an
:class:`nm_filters.arrays.ArrayTarget`, which reads plain arrays and keeps the results.
Both have the members below (the filters use no others).

Reads
    ``vertices`` (n, 3) float64, read-only; ``faces(native=False)`` (m, 3) (``native``:
    whatever layout is cheapest, for read-only use); ``counts()``; ``clean_positions()`` (the
    positions before any nm filter moved them); ``unit_length(filter_name, unit)`` and
    ``unit_length_later(...)`` (a function returning it; errors are raised before, or
    by that function, which filters call before their first write);
    ``unit_vertex_normals(recompute=True)``; ``has_stored_vertex_normals()``;
    ``vertex_selection()``; ``original_vertex_index()``.
Writes
    ``write_vertex_coordinates(coordinates)``; ``select_vertices(mask)`` (and the faces
    touching them); ``select_faces(mask, clear_vertex_selection)``;
    ``set_vertex_selection(mask)``; ``grow_faces_by_vertex(mask, rings)``;
    ``remove_vertices(mask)``; ``remove_faces(mask)``; ``set_face_quality_codes(codes)``;
    ``write_face_fields(fields)`` (per-face ground truth, attribute name -> values);
    ``add_cluster_centers(indices)``.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .. import meshset, records
from ..registry import register
from ._units import resolve_unit, resolve_unit_in_background

__all__ = ["MeshSetTarget", "register_on_target"]


class MeshSetTarget:
    """The current mesh of a ``pymeshlab.MeshSet`` as a filter's target (see the module).

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_tetrahedron()
    >>> target = MeshSetTarget(ms)
    >>> target.counts(), target.faces().dtype.name
    ((4, 4), 'int64')
    """

    def __init__(self, ms):
        self.ms = ms

    # ------------------------------------------------------------------ reads
    @property
    def vertices(self) -> np.ndarray:
        return records.positions_before_change(self.ms)

    def faces(self, native: bool = False) -> np.ndarray:
        return meshset.face_matrix(self.ms, native=native)

    def counts(self) -> tuple[int, int]:
        return meshset.counts(self.ms)

    def clean_positions(self, current: np.ndarray | None = None) -> np.ndarray:
        return records.clean_positions(self.ms, current)

    def unit_length(self, filter_name: str, unit: str) -> float:
        vertices = self.vertices
        clean = vertices if unit == "absolute" else self.clean_positions(vertices)
        return resolve_unit(filter_name, unit, clean, self.faces())

    def unit_length_later(self, filter_name: str, unit: str) -> Callable[[], float]:
        # ℓ of the clean surface, found on a second core while pymeshlab stamps the mesh and
        # recomputes normals and this thread draws the samples
        vertices = self.vertices
        clean = vertices if unit == "absolute" else self.clean_positions(vertices)
        return resolve_unit_in_background(filter_name, unit, clean, self.faces(native=True))

    def unit_vertex_normals(self, recompute: bool = True) -> tuple[np.ndarray, np.ndarray]:
        return meshset.unit_vertex_normals(self.ms, recompute=recompute)

    def has_stored_vertex_normals(self) -> bool:
        return meshset.has_stored_vertex_normals(self.ms)

    def vertex_selection(self) -> np.ndarray:
        return meshset.vertex_selection(self.ms)

    def original_vertex_index(self) -> np.ndarray:
        return records.original_vertex_index(self.ms)

    # ------------------------------------------------------------------ writes
    def write_vertex_coordinates(self, coordinates: np.ndarray) -> None:
        meshset.write_vertex_coordinates(self.ms, coordinates)

    def select_vertices(self, mask: np.ndarray) -> None:
        meshset.set_vertex_selection(self.ms, mask)
        meshset.select_faces_touching_selected_vertices(self.ms)

    def select_faces(self, mask: np.ndarray, clear_vertex_selection: bool) -> None:
        meshset.set_face_selection(self.ms, mask)
        if clear_vertex_selection:
            meshset.set_vertex_selection(self.ms, np.zeros(self.counts()[0], dtype=bool))

    def set_vertex_selection(self, mask: np.ndarray) -> None:
        meshset.set_vertex_selection(self.ms, mask)

    def grow_faces_by_vertex(self, mask: np.ndarray, rings: int) -> np.ndarray:
        """``mask`` grown by ``rings`` rings of vertex-adjacent faces (pymeshlab's
        ``apply_selection_dilatation``; it stays the face selection)."""
        meshset.set_face_selection(self.ms, mask)
        meshset.dilate_face_selection(self.ms, rings)
        return meshset.face_selection(self.ms)

    def remove_vertices(self, mask: np.ndarray) -> None:
        meshset.remove_vertices(self.ms, mask)

    def remove_faces(self, mask: np.ndarray) -> None:
        meshset.set_face_selection(self.ms, mask)
        meshset.remove_selected_faces(self.ms)

    def set_face_quality_codes(self, codes: np.ndarray) -> None:
        meshset.set_face_quality_codes(self.ms, codes)

    def write_face_fields(self, fields: dict) -> None:
        """Per-face ground truth, kept in the record (custom attributes only when the ground
        truth goes into the mesh: :func:`nm_filters.records.write_face_fields`)."""
        records.write_face_fields(self.ms, fields)

    def add_cluster_centers(self, key: str, indices: list) -> None:
        """Record the original indices of cluster centres chosen on the mesh (its ground truth)."""
        records.stamp(self.ms).extra.setdefault(key, []).extend(indices)


def register_on_target(name: str, **declaration) -> Callable:
    """Register the filter ``name`` from ``core(target, **call)``, written against a target:
    the MeshSet filter runs it on a :class:`MeshSetTarget`, and the registry keeps it as
    the spec's ``core`` for :mod:`nm_filters.arrays`. ``declaration`` is that of
    :func:`nm_filters.registry.register`; the docstring is the core's.

    Examples
    --------
    >>> from nm_filters.registry import Float
    >>> @register_on_target("apply_coord_example_nothing", category="example", role="selection",
    ...                     params=[Float("amount", 0.0, "Unused.")])
    ... def _nothing(mesh, *, amount):
    ...     '''Do nothing (an example).'''
    """
    def decorate(core: Callable) -> Callable:
        def impl(ms, **call):
            return core(MeshSetTarget(ms), **call)
        impl.__doc__, impl.__module__ = core.__doc__, core.__module__
        return register(name, core=core, **declaration)(impl)
    return decorate
