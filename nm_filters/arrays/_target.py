"""The array target: what a filter reads from plain arrays and what it leaves there.

:class:`ArrayTarget` has the members of :class:`nm_filters.filters._targets.MeshSetTarget` (see
:mod:`nm_filters.filters._targets`) and stands for a fresh MeshSet holding the arrays: no nm filter
has touched it (the input positions are the clean ones, every element is its own original),
its selection is ``selection`` (none by default), its normals are ``normals`` or the
project's (the normalised sum of the unit face normals). Nothing is written into the input
arrays; the filter's writes are kept and read back by :class:`nm_filters.arrays.Result`.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..kernels.geometry import unit_rows
from ..kernels.topology import faces_touching, referenced_vertices
from ..lazy import lazy_import
from ..background import in_background
from ..filters._units import resolve_unit

loops = lazy_import("nm_filters.kernels.array_loops")   # numba: compiled (or loaded) at first use

__all__ = ["ArrayTarget"]

#: meshes with at least this many faces measure ℓ on a second thread (below, handing it
#: over, about 15–80 µs, costs more than it saves)
_BACKGROUND_FACES = 8_000


class ArrayTarget:
    """Plain arrays as a filter's target.

    Parameters
    ----------
    vertices : (n, 3) float64 C-ordered array, read-only view
    faces : (m, 3) int64 C-ordered array
    normals : (n, 3) float64 array or None
        The user's vertex normals (used as they are, made unit), else computed.
    selection : (n,) bool array or None
        The vertex selection (None: no vertex selected).

    Examples
    --------
    >>> target = ArrayTarget(np.eye(3), np.array([[0, 1, 2]]))
    >>> target.remove_faces(np.array([True])); target.counts()
    (0, 0)
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray | None = None,
                 selection: np.ndarray | None = None):
        self.vertices = vertices
        self._faces = faces
        self._normals = normals
        self._selection = selection
        self.coordinates: np.ndarray | None = None     # written coordinates, if any
        self.kept_vertices: np.ndarray | None = None   # masks over the input, after a removal
        self.kept_faces: np.ndarray | None = None
        self.selections: dict = {}                     # 'vertex' / 'face' -> mask, as written
        self.face_attributes: dict = {}
        self.extra: dict = {}                          # further ground-truth fields

    # ------------------------------------------------------------------ reads
    def faces(self, native: bool = False) -> np.ndarray:
        return self._faces

    def counts(self) -> tuple[int, int]:
        if self.kept_vertices is None:
            return len(self.vertices), len(self._faces)
        return int(self.kept_vertices.sum()), int(self.kept_faces.sum())

    def clean_positions(self, current: np.ndarray | None = None) -> np.ndarray:
        return self.vertices

    def unit_length(self, filter_name: str, unit: str) -> float:
        return resolve_unit(filter_name, unit, self.vertices, self._faces,
                            mean_edge=loops.mean_unique_edge_length)

    def unit_length_later(self, filter_name: str, unit: str) -> Callable[[], float]:
        if unit == "mean_edge" and len(self._faces) >= _BACKGROUND_FACES:
            # ℓ on a thread while the normals and draws go on, checked when asked for (before
            # any write reaches the caller: this target keeps them until the filter returns)
            waiting = in_background(loops.mean_unique_edge_length, self.vertices, self._faces)
            return lambda: resolve_unit(filter_name, unit, self.vertices, self._faces,
                                        mean_edge=lambda vertices, faces: waiting())
        length = self.unit_length(filter_name, unit)
        return lambda: length

    def unit_vertex_normals(self, recompute: bool = True) -> tuple[np.ndarray, np.ndarray]:
        if self._normals is not None:
            return unit_rows(self._normals)
        if len(self._faces):
            return loops.unit_vertex_normals(self.vertices, self._faces)
        return np.zeros((len(self.vertices), 3)), np.zeros(len(self.vertices), dtype=bool)

    def has_stored_vertex_normals(self) -> bool:
        return self._normals is not None and bool(np.any(np.linalg.norm(self._normals, axis=1) > 0))

    def vertex_selection(self) -> np.ndarray:
        if self._selection is None:
            return np.zeros(len(self.vertices), dtype=bool)
        return self._selection

    def original_vertex_index(self) -> np.ndarray:
        return np.arange(len(self.vertices), dtype=np.int64)

    # ------------------------------------------------------------------ writes
    def write_vertex_coordinates(self, coordinates: np.ndarray) -> None:
        self.coordinates = coordinates

    def select_vertices(self, mask: np.ndarray) -> None:
        self.selections = {"vertex": mask, "face": faces_touching(self._faces, mask)}

    def select_faces(self, mask: np.ndarray, clear_vertex_selection: bool) -> None:
        vertex = np.zeros(len(self.vertices), dtype=bool) if clear_vertex_selection \
            else self.vertex_selection().copy()
        self.selections = {"vertex": vertex, "face": mask}

    def set_vertex_selection(self, mask: np.ndarray) -> None:
        self.selections = {"vertex": mask, "face": np.zeros(len(self._faces), dtype=bool)}

    def grow_faces_by_vertex(self, mask: np.ndarray, rings: int) -> np.ndarray:
        """``mask`` grown by ``rings`` rings of vertex-adjacent faces: the faces touching the
        vertices of the selected ones, ring by ring (what pymeshlab's
        ``apply_selection_dilatation`` does), until nothing grows."""
        count = int(mask.sum())
        for _ in range(rings):
            mask = faces_touching(self._faces, referenced_vertices(self._faces[mask], len(self.vertices)))
            if int(mask.sum()) == count:
                break
            count = int(mask.sum())
        return mask

    def remove_vertices(self, mask: np.ndarray) -> None:
        self._removed(~faces_touching(self._faces, mask))

    def remove_faces(self, mask: np.ndarray) -> None:
        self._removed(~np.asarray(mask, dtype=bool))

    def _removed(self, kept_faces: np.ndarray) -> None:
        """Keep the faces ``kept_faces`` and the vertices they use (in order), as pymeshlab's
        removal followed by ``meshing_remove_unreferenced_vertices`` does."""
        self.kept_faces = kept_faces
        self.kept_vertices = referenced_vertices(self._faces[kept_faces], len(self.vertices))

    def set_face_quality_codes(self, codes: np.ndarray) -> None:
        self.face_attributes["quality"] = np.asarray(codes, dtype=np.float64)

    def write_face_fields(self, fields: dict) -> None:
        self.face_attributes.update({name: np.asarray(values, dtype=np.float64)
                                     for name, values in fields.items()})

    def add_cluster_centers(self, key: str, indices: list) -> None:
        self.extra[key] = np.array(indices, dtype=np.int64)
