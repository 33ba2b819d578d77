"""Basic mesh geometry on arrays: unique edges, lengths, areas, random directions."""

from __future__ import annotations

import numpy as np

__all__ = ["unique_edges", "unique_edge_ends", "length_sum", "segment_halves", "mean_length", "mean_edge_length", "bbox_diagonal", "face_areas",
           "random_unit_vectors", "nonmanifold_edge_count", "unit_rows"]


def _edge_keys(faces: np.ndarray, n_vertices: int) -> tuple[np.ndarray, int]:
    """One int64 key per face side, ``min << shift | max``, and the ``shift``.

    Works column by column, so a column-major face matrix (pymeshlab's) is read without a
    copy; a shift instead of a product lets the keys be decoded without a division.
    """
    shift = max(int(n_vertices).bit_length(), 1)
    count = len(faces)
    keys = np.empty(3 * count, dtype=np.int64)
    larger = np.empty(count, dtype=np.int64)
    for side, (i, j) in enumerate(((0, 1), (1, 2), (2, 0))):
        segment = keys[side * count:(side + 1) * count]
        np.minimum(faces[:, i], faces[:, j], out=segment)
        np.maximum(faces[:, i], faces[:, j], out=larger)
        segment <<= shift
        segment |= larger
    return keys, shift


def _sorted_unique(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sort ``keys`` in place; return the distinct keys and a first-occurrence mask."""
    keys.sort()
    first = np.empty(keys.shape, dtype=bool)
    if keys.size:
        first[0] = True
        np.not_equal(keys[1:], keys[:-1], out=first[1:])
    return keys[first], first


def unique_edge_ends(faces: np.ndarray, n_vertices: int) -> tuple[np.ndarray, np.ndarray]:
    """The two ends of every undirected edge, each edge once, sorted (first < second).

    Examples
    --------
    >>> [e.tolist() for e in unique_edge_ends(np.array([[0, 1, 2], [2, 1, 3]]), 4)]
    [[0, 0, 1, 1, 2], [1, 2, 2, 3, 3]]
    """
    keys, shift = _edge_keys(np.asarray(faces), n_vertices)
    uniq, _ = _sorted_unique(keys)
    return _edge_ends(uniq, shift)


def _edge_ends(keys: np.ndarray, shift: int) -> tuple[np.ndarray, np.ndarray]:
    """The two vertices of each key made by :func:`_edge_keys`."""
    return keys >> shift, keys & ((1 << shift) - 1)


def unique_edges(faces: np.ndarray, n_vertices: int, *, return_counts: bool = False):
    """The undirected edges of a triangle mesh, each once.

    Parameters
    ----------
    faces : (m, 3) int array
    n_vertices : int
    return_counts : bool
        Also return how many faces share each edge.

    Returns
    -------
    edges : (e, 2) int64, sorted, ``edges[:, 0] < edges[:, 1]``
    counts : (e,) int64, only if ``return_counts``

    Examples
    --------
    >>> unique_edges(np.array([[0, 1, 2], [2, 1, 3]]), 4).tolist()
    [[0, 1], [0, 2], [1, 2], [1, 3], [2, 3]]
    """
    keys, shift = _edge_keys(np.asarray(faces), n_vertices)
    uniq, first = _sorted_unique(keys)
    edges = np.column_stack(_edge_ends(uniq, shift))
    if not return_counts:
        return edges
    starts = np.flatnonzero(first)
    counts = np.diff(np.append(starts, keys.size))
    return edges, counts


def length_sum(vertices: np.ndarray, first: np.ndarray, second: np.ndarray) -> float:
    """Sum of the lengths of the segments ``vertices[first] – vertices[second]``.

    Examples
    --------
    >>> V = np.array([[0., 0, 0], [3, 4, 0], [0, 1, 0]])
    >>> length_sum(V, np.array([0, 0]), np.array([1, 2]))
    6.0
    """
    squared = np.zeros(len(first))
    for axis in range(3):
        column = vertices[:, axis]
        delta = np.take(column, first)
        delta -= np.take(column, second)
        delta *= delta
        squared += delta
    np.sqrt(squared, out=squared)
    return float(squared.sum())


def segment_halves(first: np.ndarray, second: np.ndarray) -> tuple[tuple, tuple]:
    """The segments split in two halves, ``((first, second) of the lower half, ... upper)``.

    :func:`mean_length` sums the halves in this order, so the sums can be made on two
    threads (:func:`nm_filters.filters._units.resolve_unit_in_background`) with the same result.

    Examples
    --------
    >>> segment_halves(np.arange(3), np.arange(3) + 1)[1][0].tolist()
    [1, 2]
    """
    half = len(first) // 2
    return (first[:half], second[:half]), (first[half:], second[half:])


def mean_length(vertices: np.ndarray, first: np.ndarray, second: np.ndarray) -> float:
    """Mean length of the segments ``vertices[first] – vertices[second]``.

    Examples
    --------
    >>> V = np.array([[0., 0, 0], [3, 4, 0], [0, 1, 0]])
    >>> mean_length(V, np.array([0, 0]), np.array([1, 2]))
    3.0
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    lower, upper = segment_halves(first, second)
    return (length_sum(vertices, *lower) + length_sum(vertices, *upper)) / len(first)


def mean_edge_length(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Mean length of the unique edges (the NoiseMaker3D unit ℓ).

    Examples
    --------
    >>> V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0]])
    >>> round(mean_edge_length(V, np.array([[0, 1, 2]])), 6)
    1.138071
    """
    if len(faces) == 0:
        raise ValueError("a mesh without faces has no edges")
    return mean_length(vertices, *unique_edge_ends(faces, len(vertices)))


def bbox_diagonal(vertices: np.ndarray) -> float:
    """Length of the axis-aligned bounding-box diagonal.

    Examples
    --------
    >>> bbox_diagonal(np.array([[0., 0, 0], [3, 4, 0]]))
    5.0
    """
    return float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))


def face_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area of every triangle, (m,).

    Examples
    --------
    >>> face_areas(np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]])).tolist()
    [0.5]
    """
    p0 = vertices[faces[:, 0]]
    cross = np.cross(vertices[faces[:, 1]] - p0, vertices[faces[:, 2]] - p0)
    return 0.5 * np.linalg.norm(cross, axis=1)


def random_unit_vectors(rng: np.random.Generator, count: int) -> np.ndarray:
    """``count`` directions uniform on the unit sphere, (count, 3).

    Normalised standard normal draws; the (probability-zero) all-zero draw is replaced by +z.

    Examples
    --------
    >>> d = random_unit_vectors(np.random.default_rng(0), 4)
    >>> np.allclose(np.linalg.norm(d, axis=1), 1)
    True
    """
    draws = rng.standard_normal((count, 3))
    norms = np.linalg.norm(draws, axis=1)
    zero = norms == 0
    draws[zero] = (0.0, 0.0, 1.0)
    norms[zero] = 1.0
    return draws / norms[:, None]


def nonmanifold_edge_count(faces: np.ndarray, n_vertices: int) -> int:
    """Number of edges shared by more than two faces.

    Examples
    --------
    >>> nonmanifold_edge_count(np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]]), 5)
    1
    """
    if len(faces) == 0:
        return 0
    _, counts = unique_edges(faces, n_vertices, return_counts=True)
    return int((counts > 2).sum())


def unit_rows(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rows of ``a`` (k, 3) made unit, zero where a row has no direction (zero, tiny or
    not finite), and a mask of the rows that have one; ``a`` itself when its rows are unit
    already (pymeshlab's normals).

    Examples
    --------
    >>> rows, valid = unit_rows(np.array([[0.0, 0.0, 2.0], [0.0, 0.0, 0.0]]))
    >>> rows.tolist(), valid.tolist()
    ([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]], [True, False])
    """
    norms = np.sqrt(np.einsum("ij,ij->i", a, a))
    valid = np.isfinite(norms) & (norms > 1e-300)
    if valid.all():
        if np.abs(norms - 1.0).max() <= 4 * np.finfo(float).eps:   # unit already (pymeshlab's)
            return a, valid
        return a / norms[:, None], valid
    out = np.zeros(a.shape)
    out[valid] = a[valid] / norms[valid, None]
    return out, valid
