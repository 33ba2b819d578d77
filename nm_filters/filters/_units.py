"""Length units: lengths are relative to the mesh unless the caller says absolute.

``mean_edge``  ℓ, the mean length of the unique edges of the clean mesh (the NoiseMaker3D unit);
``bbox_diag``  the diagonal of the axis-aligned bounding box of the clean mesh;
``absolute``   1, lengths in mesh units.

"Clean" is the current connectivity with the positions the vertices had when the first nm
filter that moves vertices began (:func:`nm_filters.records.clean_positions`; vertices made
after that, e.g. by remeshing, and not yet seen by another such filter count with their
current positions). So a chain of noise filters is scaled to
the clean surface, not to the noise of the call before; ``history(ms)[i]["info"]
["unit_length"]`` is the length call ``i`` used.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..background import in_background
from ..errors import MeshError
from ..kernels.geometry import bbox_diagonal, length_sum, mean_edge_length, segment_halves, unique_edge_ends
from ..registry import Choice

__all__ = ["UNITS", "unit_param", "resolve_unit", "resolve_unit_in_background"]

UNITS = ("mean_edge", "bbox_diag", "absolute")


def unit_param(default: str = "mean_edge", what: str = "displacements") -> "Choice":
    """The ``unit`` parameter shared by every filter that takes lengths."""
    return Choice("unit", default, UNITS,
                  f"Unit of {what}: 'mean_edge' (ℓ, the mean unique-edge length of the clean "
                  "mesh: the current faces with the positions before any nm filter moved them), "
                  "'bbox_diag' (bounding-box diagonal) or 'absolute' (mesh units).")


def resolve_unit(filter_name: str, unit: str, vertices: np.ndarray, faces: np.ndarray, *,
                 mean_edge: Callable[[np.ndarray, np.ndarray], float] = mean_edge_length) -> float:
    """The length of one ``unit`` on the mesh ``(vertices, faces)``.

    Raises MeshError (naming ``unit``) when the unit is undefined: ``mean_edge`` on a mesh
    without faces, a zero length, or an infinite one (coordinates beyond about 1e154, whose
    squared lengths overflow). ``mean_edge(vertices, faces)`` measures ℓ (numpy's sort of
    the edge keys; :mod:`nm_filters.arrays` passes its compiled loop).

    Examples
    --------
    >>> V = np.array([[0., 0, 0], [2, 0, 0], [0, 2, 0]]); F = np.array([[0, 1, 2]])
    >>> bool(resolve_unit("f", "bbox_diag", V, F) == np.sqrt(8))
    True
    """
    if unit == "absolute":
        return _finite(filter_name, unit, 1.0 if _norms_fit(vertices) else np.inf, vertices)
    if unit == "mean_edge":
        if len(faces) == 0:
            raise MeshError(filter_name, "unit='mean_edge' needs a mesh with faces; this is a "
                            "point cloud (use unit='bbox_diag' or 'absolute')", "unit")
        length = _quietly(mean_edge, vertices, faces)
    else:
        length = _quietly(bbox_diagonal, vertices)
    if not length > 0:
        raise MeshError(filter_name, f"unit={unit!r} has zero length on this mesh", "unit")
    return _finite(filter_name, unit, length, vertices)


def _norms_fit(vertices: np.ndarray) -> bool:
    """Whether differences of coordinates, their squares and the normals' cross products stay
    finite: every coordinate within ±2**510 (about 3e153). One pass over the coordinates,
    made only for ``unit='absolute'`` (the other units find out from their own length)."""
    return len(vertices) == 0 or float(np.max(np.abs(vertices))) <= 2.0 ** 510


def _finite(filter_name: str, unit: str, length: float, vertices: np.ndarray) -> float:
    """``length``, or a MeshError when it overflowed: coordinates so large (beyond about 1e154)
    that squared lengths, and so lengths and normals, are infinite in double precision."""
    if np.isfinite(length):
        return length
    largest = float(np.max(np.abs(vertices)))
    raise MeshError(filter_name, f"unit={unit!r} cannot be used on this mesh: its coordinates reach "
                    f"{largest:.3g}, so its lengths and normals are infinite in double precision "
                    "(scale the mesh down first)", "unit")


def resolve_unit_in_background(filter_name: str, unit: str, vertices: np.ndarray,
                               faces: np.ndarray) -> Callable[[], float]:
    """:func:`resolve_unit`, with ℓ's unique edges found on a thread while the caller goes on.

    Every error :func:`resolve_unit` can raise is raised here, before returning, but an
    infinite ℓ, which the returned function raises: ℓ goes to the background only when it is
    sure to be positive (a face among the first ones has an edge of non-zero length).
    Returns a function that waits for the length; callers call it before changing the mesh.

    Examples
    --------
    >>> V = np.array([[0., 0, 0], [2, 0, 0], [0, 2, 0]]); F = np.array([[0, 1, 2]])
    >>> length = resolve_unit_in_background("f", "mean_edge", V, F)
    >>> bool(length() == resolve_unit("f", "mean_edge", V, F))
    True
    """
    if unit == "mean_edge" and len(faces):
        corners = np.asarray(vertices)[np.asarray(faces[:64])]
        sides = corners - np.roll(corners, 1, axis=1)
        if np.any(np.einsum("fkc,fkc->fk", sides, sides) > 0):
            # the sort in the background; the lengths, when asked, on both threads
            ends = in_background(unique_edge_ends, faces, len(vertices))
            return lambda: _finite(filter_name, unit, _mean_length_on_two_threads(
                np.asarray(vertices, dtype=np.float64), *ends()), vertices)
    length = resolve_unit(filter_name, unit, vertices, faces)
    return lambda: length


def _mean_length_on_two_threads(vertices: np.ndarray, first: np.ndarray, second: np.ndarray) -> float:
    """:func:`~nm_filters.kernels.geometry.mean_length`, its upper half summed on a thread."""
    lower, upper = segment_halves(first, second)
    upper_sum = in_background(_quietly, length_sum, vertices, *upper)
    return (_quietly(length_sum, vertices, *lower) + upper_sum()) / len(first)


def _quietly(function, *args):
    """``function(*args)`` without numpy's overflow warnings (an infinite length is refused
    by :func:`_finite` in one line instead); numpy's error state is per thread."""
    with np.errstate(over="ignore", invalid="ignore"):
        return function(*args)
