"""Compiled loops of the array filters (Numba): vertex normals and ℓ in one pass each.

:mod:`nm_filters.arrays` computes what a MeshSet filter gets from pymeshlab (the unit
vertex normals) or from numpy's sort of the edge keys (ℓ, the mean unique-edge length)
in serial loops over the faces, with the same arithmetic up to the order of the sums
(within a few units in the last place). Compiled on first use and cached beside this file
(``cache=True``), as :mod:`nm_filters.kernels.denoise_loops`; ``import nm_filters`` does not
import this module.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["unit_vertex_normals", "mean_unique_edge_length"]


@njit(cache=True, nogil=True)
def unit_vertex_normals(vertices, faces):
    """The normalised sum of the unit normals of each vertex's faces (MeshLab's 'Simple
    Average'), and which vertices have one: (normals (n, 3), valid (n,)).

    A face's normal is (v1 − v0) × (v2 − v0), normalised (a degenerate face adds nothing);
    a vertex whose sum is zero (no face, or only degenerate ones) gets a zero row.

    Four loops: the cross products (gathering the corners), their normalisation (no
    branch and no gather, so the compiler makes it SIMD: the square roots and divisions,
    which bound a one-loop version, go four at a time), the sums at the corners, and the
    normalisation of the sums.
    """
    m, n = len(faces), len(vertices)
    fx, fy, fz = np.empty(m), np.empty(m), np.empty(m)
    for f in range(m):
        a, b, c = faces[f, 0], faces[f, 1], faces[f, 2]
        ux, uy, uz = vertices[b, 0] - vertices[a, 0], vertices[b, 1] - vertices[a, 1], vertices[b, 2] - vertices[a, 2]
        vx, vy, vz = vertices[c, 0] - vertices[a, 0], vertices[c, 1] - vertices[a, 1], vertices[c, 2] - vertices[a, 2]
        fx[f], fy[f], fz[f] = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    for f in range(m):
        x, y, z = fx[f], fy[f], fz[f]
        norm = np.sqrt(x * x + y * y + z * z)
        ok = norm > 0.0
        d = norm if ok else 1.0
        fx[f], fy[f], fz[f] = (x / d if ok else 0.0), (y / d if ok else 0.0), (z / d if ok else 0.0)
    sums = np.zeros((n, 3))
    for f in range(m):
        x, y, z = fx[f], fy[f], fz[f]
        for k in range(3):
            v = faces[f, k]
            sums[v, 0] += x
            sums[v, 1] += y
            sums[v, 2] += z
    valid = np.zeros(n, np.bool_)
    for v in range(n):
        x, y, z = sums[v, 0], sums[v, 1], sums[v, 2]
        norm = np.sqrt(x * x + y * y + z * z)
        ok = 1e-300 < norm < np.inf   # (false for NaN; np.isfinite here costs a fifth of the loop)
        d = norm if ok else 1.0
        sums[v, 0], sums[v, 1], sums[v, 2] = (x / d if ok else 0.0), (y / d if ok else 0.0), (z / d if ok else 0.0)
        valid[v] = ok
    return sums, valid


@njit(cache=True, nogil=True, inline="always")
def _distance(vertices, a, b):
    dx = vertices[b, 0] - vertices[a, 0]
    dy = vertices[b, 1] - vertices[a, 1]
    dz = vertices[b, 2] - vertices[a, 2]
    return np.sqrt(dx * dx + dy * dy + dz * dz)


#: neighbours of larger index a vertex's row of the fast path holds (one 32-byte row per
#: vertex; a vertex with more sends the whole mesh down the listing path)
_ROW = 7


@njit(cache=True, nogil=True)
def _edge_sum_in_rows(vertices, faces):
    """(sum, count) of the unique edges through a small row per vertex of its larger-index
    neighbours met so far, each side's length taken as it is met; count -1 when a row
    overflows."""
    table = np.zeros((len(vertices), _ROW + 1), np.int32)   # [count, neighbours + 1 ...]
    total = 0.0
    count = 0
    for f in range(len(faces)):
        for k in range(3):
            i, j = faces[f, k], faces[f, (k + 1) % 3]
            lo, hi = min(i, j), max(i, j)
            key = hi + 1          # never 0, the empty slots' value
            found = False
            for s in range(1, _ROW + 1):   # the whole row, no early exit: one compare, no branch
                found |= table[lo, s] == key
            if not found:
                used = table[lo, 0]
                if used == _ROW:
                    return 0.0, -1
                table[lo, 0] = used + 1
                table[lo, used + 1] = key
                total += _distance(vertices, lo, hi)
                count += 1
    return total, count


@njit(cache=True, nogil=True)
def _edge_sum_listed(vertices, faces):
    """(sum, count) of the unique edges: the sides listed under their smaller end
    (counting sort), a side counted the first time its larger end shows up in that list."""
    n, m = len(vertices), len(faces)
    starts = np.zeros(n + 1, np.int64)
    for f in range(m):
        for k in range(3):
            starts[min(faces[f, k], faces[f, (k + 1) % 3]) + 1] += 1
    for v in range(n):
        starts[v + 1] += starts[v]
    fill = starts[:-1].copy()
    others = np.empty(3 * m, np.int64)
    for f in range(m):
        for k in range(3):
            i, j = faces[f, k], faces[f, (k + 1) % 3]
            lo = min(i, j)
            others[fill[lo]] = max(i, j)
            fill[lo] += 1
    seen = np.full(n, -1, np.int64)
    total = 0.0
    count = 0
    for lo in range(n):
        for t in range(starts[lo], starts[lo + 1]):
            hi = others[t]
            if seen[hi] != lo:
                seen[hi] = lo
                total += _distance(vertices, lo, hi)
                count += 1
    return total, count


@njit(cache=True, nogil=True)
def mean_unique_edge_length(vertices, faces):
    """The mean length of the undirected edges of the faces, each edge once (a zero-length
    side of a degenerate face counts as an edge, as in
    :func:`nm_filters.kernels.geometry.unique_edge_ends`); 0 without faces.

    No sort of edge keys: each vertex keeps a short row of the larger-index neighbours met
    so far (a valence up to about 14); a vertex with more makes the whole mesh go through a
    counting sort of the sides by their smaller end instead.
    """
    total, count = _edge_sum_in_rows(vertices, faces)
    if count < 0:
        total, count = _edge_sum_listed(vertices, faces)
    return total / count if count else 0.0
