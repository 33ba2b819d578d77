"""Metrics of the Noisemaker 3D paper (section 6) and of topological damage.

Every function takes meshes as a ``pymeshlab.MeshSet`` (its current mesh), a
``pymeshlab.Mesh``, a ``(vertices, faces)`` pair or a file path. Distances from points
to a surface are exact (see :mod:`nm_filters.kernels.distances`); where a metric samples
the surface it uses its own seeded numpy generator (pymeshlab's samplers have no seed),
so the same ``seed`` gives the same number.

**Normalisation (one convention, the paper's).** Eq. 5 and Eq. 7 are measured with the
meshes scaled so that D, the diagonal of the minimal oriented bounding box of the noisy
mesh (``box``), is 1: Eq. 5 divides a distance by D, Eq. 7 a squared distance by D². The
paper states this for Eq. 5; for Eq. 7 it is the same scaling (see
``docs/denoising_and_metrics.md`` for what was checked). ``box=1.0`` gives mesh units.

=====================  =====================================================================
``hausdorff_eq5``      Eq. 5: mean distance from the vertices of ``mesh`` to the surface of
                       ``reference``, divided by the diagonal of the minimal oriented bounding
                       box of ``box`` (default ``mesh``; the paper uses the noisy mesh)
``normal_angle``       Eq. 6: mean angle in degrees between corresponding unit face normals
``chamfer``            Eq. 7: mean squared nearest-neighbour distance from A's points to B's
                       plus the same from B to A (points: the vertices, or seeded samples),
                       divided by D² of ``box`` (default ``mesh``)
``paper_errors``       Eq. 5, 6 and 7 of a denoised mesh, normalised by the noisy mesh's D
``hausdorff``          symmetric Hausdorff distance, vertices plus seeded surface samples
``hole_count`` …       boundary loops, boundary length, surface and removed area
``surface_fit``        seeded samples on one surface, distances to another (mean, RMS, max)
=====================  =====================================================================
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pymeshlab
from scipy.spatial import cKDTree

from .. import meshset
from ..errors import MeshError
from ..kernels.distances import boundary_edges, boundary_loop_count, min_obb_diagonal, point_surface_distance, sample_surface
from ..kernels.geometry import face_areas
from ..kernels.denoise import face_geometry

__all__ = ["as_arrays", "referenced", "vertex_distances", "obb_diagonal", "hausdorff_eq5", "face_normal_angles", "normal_angle",
           "chamfer", "paper_errors", "hausdorff", "hole_count", "boundary_length", "surface_area",
           "removed_area", "topology_measures", "surface_fit"]


def as_arrays(mesh) -> tuple[np.ndarray, np.ndarray]:
    """``(vertices (n, 3) float64, faces (m, 3) int64)`` of a MeshSet, Mesh, pair or path.

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=1)
    >>> [a.shape for a in as_arrays(ms)]
    [(42, 3), (80, 3)]
    """
    if isinstance(mesh, (str, Path)):
        from ..loading import load
        mesh = load(mesh)
    if isinstance(mesh, pymeshlab.MeshSet):
        return meshset.vertex_matrix(mesh), meshset.face_matrix(mesh)
    if isinstance(mesh, pymeshlab.Mesh):
        return (np.ascontiguousarray(mesh.vertex_matrix(), dtype=np.float64),
                np.ascontiguousarray(mesh.face_matrix(), dtype=np.int64))
    vertices, faces = mesh
    return (np.ascontiguousarray(vertices, dtype=np.float64),
            np.ascontiguousarray(faces, dtype=np.int64).reshape(-1, 3))


def referenced(mesh) -> tuple[np.ndarray, np.ndarray, int]:
    """``(vertices, faces, dropped)``: the vertices that a face uses, the faces renumbered onto
    them, and how many vertices were left out. A mesh without faces (a point cloud) is kept
    whole.

    A vertex that no face uses lies off the surface the errors measure against (pymeshlab's
    ``bone.ply`` has 359 of 1 872), so Eq. 5 of a clean mesh against itself would not be 0.

    Examples
    --------
    >>> V = np.array([[0., 0, 0], [9, 9, 9], [1, 0, 0], [0, 1, 0]]); F = np.array([[0, 2, 3]])
    >>> vertices, faces, dropped = referenced((V, F))
    >>> faces.tolist(), dropped
    ([[0, 1, 2]], 1)
    """
    vertices, faces = as_arrays(mesh)
    used = np.zeros(len(vertices), dtype=bool)
    used[faces.ravel()] = True
    if len(faces) == 0 or used.all():
        return vertices, faces, 0
    return vertices[used], (np.cumsum(used) - 1)[faces], int(len(used) - used.sum())


def _with_faces(name: str, mesh) -> tuple[np.ndarray, np.ndarray]:
    vertices, faces = as_arrays(mesh)
    if len(faces) == 0:
        raise MeshError(name, "the mesh has no faces; a surface is needed")
    return vertices, faces


def vertex_distances(mesh, reference) -> np.ndarray:
    """Exact distance from every vertex of ``mesh`` to the surface of ``reference``, (n,).

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
    >>> float(vertex_distances(ms, ms).max())
    0.0
    """
    vertices, _ = as_arrays(mesh)
    if len(vertices) == 0:
        raise MeshError("vertex_distances", "the mesh has no vertices")
    return point_surface_distance(vertices, *_with_faces("vertex_distances", reference))


def obb_diagonal(mesh) -> float:
    """Diagonal of the minimal oriented bounding box of the vertices (see
    :func:`nm_filters.kernels.distances.min_obb_diagonal` for how the box is found).

    Examples
    --------
    >>> round(obb_diagonal((np.array([[0., 0, 0], [3, 4, 0], [0, 0, 1]]), np.zeros((0, 3), int))), 3) <= 5.1
    True
    """
    vertices = as_arrays(mesh)[0]
    if len(vertices) == 0:
        raise MeshError("obb_diagonal", "the mesh has no vertices")
    return min_obb_diagonal(vertices)


def hausdorff_eq5(mesh, reference, *, box=None) -> float:
    """Paper Eq. 5: mean vertex-to-surface distance, normalised by a minimal OBB diagonal.

    Parameters
    ----------
    mesh : mesh-like
        The mesh whose vertices are measured (e.g. the denoised mesh).
    reference : mesh-like
        The surface they are measured against (the clean mesh).
    box : mesh-like or float, optional
        Whose minimal oriented bounding-box diagonal normalises the mean (the paper: the
        noisy mesh), or that diagonal itself (see :func:`obb_diagonal`); default ``mesh``.
        ``box=1.0`` gives mesh units.

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
    >>> hausdorff_eq5(ms, ms)
    0.0
    """
    mean = float(vertex_distances(mesh, reference).mean())
    return mean / _diagonal("hausdorff_eq5", mesh if box is None else box)


def face_normal_angles(mesh, reference) -> np.ndarray:
    """Angle (degrees) between the unit normals of each pair of corresponding faces, (m,).

    Both meshes must have the same faces in the same order (as a noisy or denoised mesh
    and its clean mesh); a face degenerate in either mesh gets NaN. Eq. 6 is their mean
    (:func:`normal_angle`); the benchmark's pictures colour the faces by them.

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=1)
    >>> face_normal_angles(ms, ms).shape
    (80,)
    """
    va, fa = _with_faces("normal_angle", mesh)
    vb, fb = _with_faces("normal_angle", reference)
    if fa.shape != fb.shape or not np.array_equal(fa, fb):
        raise MeshError("normal_angle", f"the meshes must have the same faces ({len(fa)} vs {len(fb)} "
                        "faces, or other vertex indices); Eq. 6 compares corresponding faces")
    na, nb = face_geometry(va, fa).normals, face_geometry(vb, fb).normals
    valid = (np.abs(na).sum(axis=1) > 0) & (np.abs(nb).sum(axis=1) > 0)
    if not valid.any():
        raise MeshError("normal_angle", "every face is degenerate in one of the meshes")
    angles = np.full(len(fa), np.nan)
    na, nb = na[valid], nb[valid]
    angles[valid] = np.degrees(np.arctan2(np.linalg.norm(np.cross(na, nb), axis=1),
                                          np.einsum("ij,ij->i", na, nb)))
    return angles


def normal_angle(mesh, reference) -> float:
    """Paper Eq. 6: mean angle (degrees) between the unit normals of corresponding faces.

    Both meshes must have the same faces in the same order (as a noisy or denoised mesh
    and its clean mesh); faces degenerate in either mesh are left out
    (see :func:`face_normal_angles`).

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
    >>> normal_angle(ms, ms)
    0.0
    """
    return _mean_angle(face_normal_angles(mesh, reference))


def _mean_angle(angles: np.ndarray) -> float:
    """Eq. 6 from the per-face angles: their mean over the faces that are not degenerate."""
    return float(angles[~np.isnan(angles)].mean())


def _points(name, mesh, samples, rng):
    vertices, faces = as_arrays(mesh)
    if samples is None:
        return vertices
    if len(faces) == 0:
        raise MeshError(name, "surface samples need a mesh with faces", "samples")
    return sample_surface(vertices, faces, samples, rng)


def chamfer(mesh, reference, *, box=None, samples: int | None = None, seed: int = 0) -> float:
    """Paper Eq. 7, Chamfer distance, in the paper's normalisation (the meshes scaled so that
    the minimal oriented bounding-box diagonal D of ``box`` is 1).

    CD(A, B) = [(1/|A|) Σ_{a∈A} min_{b∈B} ‖a − b‖² + (1/|B|) Σ_{b∈B} min_{a∈A} ‖a − b‖²] / D²,
    with A, B the vertices of the two meshes (``samples=None``) or ``samples`` points drawn
    uniformly on each surface with ``numpy.random.default_rng(seed)``. For meshes with the
    same number of vertices this is Eq. 7's sum of both directions over |V|.

    Parameters
    ----------
    mesh, reference : mesh-like
    box : mesh-like or float, optional
        Whose minimal OBB diagonal D normalises, as in :func:`hausdorff_eq5` (the paper:
        the noisy mesh), or D itself; default ``mesh``. ``box=1.0`` gives squared mesh units.
    samples : int, optional
    seed : int

    Examples
    --------
    >>> V = np.array([[0., 0, 0], [3, 0, 0], [0, 4, 0]]); F = np.array([[0, 1, 2]])
    >>> round(chamfer((V + [0, 0, 0.1], F), (V, F), box=1.0), 12)  # squared mesh units: 0.01 each way
    0.02
    >>> round(chamfer((V + [0, 0, 0.1], F), (V, F), box=5.0), 6)  # the same scaled to D = 1
    0.0008
    """
    rng = np.random.default_rng(seed)
    a = _points("chamfer", mesh, samples, rng)
    b = _points("chamfer", reference, samples, rng)
    if len(a) == 0 or len(b) == 0:
        raise MeshError("chamfer", "a mesh without points has no Chamfer distance")
    ab = cKDTree(b).query(a)[0]
    ba = cKDTree(a).query(b)[0]
    diagonal = _diagonal("chamfer", mesh if box is None else box)
    return float((ab ** 2).mean() + (ba ** 2).mean()) / diagonal ** 2


def _diagonal(name: str, box) -> float:
    """D of a normalising ``box``: a number as given, else the mesh's minimal OBB diagonal."""
    diagonal = float(box) if isinstance(box, (int, float, np.floating)) else obb_diagonal(box)
    if not diagonal > 0:
        raise MeshError(name, "the normalising box has a zero diagonal", "box")
    return diagonal


def paper_errors(result, clean, *, box, mesh_units: bool = False, face_angles=None) -> dict:
    """The three errors of the paper's denoising probe, in its normalisation.

    ``hausdorff_eq5`` (Eq. 5, normalised by the diagonal D of ``box``'s minimal oriented
    bounding box, the paper's noisy mesh), ``angle_deg`` (Eq. 6; None when the faces of
    ``result`` do not correspond to those of ``clean``) and ``chamfer`` (Eq. 7 on the
    vertices, divided by D²: the meshes scaled to D = 1). Used by ``nm-filters probe`` and
    the benchmark.

    Parameters
    ----------
    result, clean : mesh-like
    box : mesh-like or float
        The mesh whose minimal OBB diagonal D normalises (the noisy mesh), or D itself.
    mesh_units : bool
        Also return ``hausdorff_mesh`` and ``chamfer_mesh``: the same two errors in mesh
        units (× D and × D²).
    face_angles : (m,) array, optional
        :func:`face_normal_angles` of ``result`` against ``clean`` when the caller has them
        already (the benchmark colours its pictures by them), so they are computed once.

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
    >>> paper_errors(ms, ms, box=ms)
    {'hausdorff_eq5': 0.0, 'angle_deg': 0.0, 'chamfer': 0.0}
    """
    diagonal = _diagonal("paper_errors", box)
    if face_angles is not None:
        angle = _mean_angle(face_angles)
    else:
        try:
            angle = normal_angle(result, clean)
        except MeshError:
            angle = None  # the faces changed (a remesher, a removal): Eq. 6 is undefined
    out = {"hausdorff_eq5": hausdorff_eq5(result, clean, box=diagonal), "angle_deg": angle,
           "chamfer": chamfer(result, clean, box=diagonal)}
    if mesh_units:
        out.update(hausdorff_mesh=out["hausdorff_eq5"] * diagonal, chamfer_mesh=out["chamfer"] * diagonal ** 2)
    return out


def hausdorff(mesh, reference, *, samples: int | None = None, seed: int = 0) -> float:
    """Symmetric Hausdorff distance between two surfaces (exact point-to-surface distances).

    The points measured on each side are its vertices plus ``samples`` points uniform on
    its surface (default: as many as it has vertices; 0 for vertices only, as pymeshlab's
    ``get_hausdorff_distance(samplevert=True)``), drawn with ``default_rng(seed)``.

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
    >>> round(hausdorff(ms, ms), 12)
    0.0
    """
    rng = np.random.default_rng(seed)
    out = 0.0
    for source, target in ((mesh, reference), (reference, mesh)):
        vertices, faces = _with_faces("hausdorff", source)
        count = len(vertices) if samples is None else int(samples)
        points = np.vstack([vertices, sample_surface(vertices, faces, count, rng)])
        out = max(out, float(point_surface_distance(points, *_with_faces("hausdorff", target)).max()))
    return out


def hole_count(mesh) -> int:
    """Number of boundary loops (chains of edges with one face; loops touching at a vertex
    count once). For a mesh that was closed, this is its number of holes.

    Examples
    --------
    >>> hole_count((np.zeros((3, 3)), np.array([[0, 1, 2]])))
    1
    """
    vertices, faces = as_arrays(mesh)
    return boundary_loop_count(boundary_edges(faces, len(vertices)), len(vertices))


def boundary_length(mesh) -> float:
    """Total length of the boundary edges.

    Examples
    --------
    >>> boundary_length((np.array([[0., 0, 0], [3, 0, 0], [0, 4, 0]]), np.array([[0, 1, 2]])))
    12.0
    """
    vertices, faces = as_arrays(mesh)
    edges = boundary_edges(faces, len(vertices))
    return float(np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1).sum())


def surface_area(mesh) -> float:
    """Total area of the faces.

    Examples
    --------
    >>> surface_area((np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]])))
    0.5
    """
    vertices, faces = as_arrays(mesh)
    return float(face_areas(vertices, faces).sum()) if len(faces) else 0.0


def removed_area(damaged, clean) -> float:
    """Surface area of ``clean`` minus that of ``damaged``: the area a topology filter removed
    (exact when the surviving faces were not moved).

    Examples
    --------
    >>> V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])
    >>> removed_area((V, np.array([[0, 1, 2]])), (V, np.array([[0, 1, 2], [1, 3, 2]])))
    0.5
    """
    return surface_area(clean) - surface_area(damaged)


def topology_measures(mesh, clean=None) -> dict:
    """``holes``, ``boundary_length`` and ``area`` of a mesh, plus ``removed_area`` and
    ``new_holes`` (loops beyond the clean mesh's own borders) when ``clean`` is given.

    Examples
    --------
    >>> V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])
    >>> topology_measures((V, np.array([[0, 1, 2]])))["holes"]
    1
    """
    out = {"holes": hole_count(mesh), "boundary_length": boundary_length(mesh), "area": surface_area(mesh)}
    if clean is not None:
        out["removed_area"] = removed_area(mesh, clean)
        out["new_holes"] = out["holes"] - hole_count(clean)
    return out


def surface_fit(surface, reference, *, samples: int = 20000, seed: int = 0) -> dict:
    """How closely ``surface`` lies on ``reference``: ``samples`` points drawn uniformly on
    ``surface`` with ``default_rng(seed)``, exact distances to the surface of ``reference``.

    Used by the hole-filling probe in both directions: the faces a hole filler made
    against the clean mesh (accuracy), and the clean faces that were removed against the
    filled mesh (completeness).

    Returns
    -------
    dict
        ``mean``, ``rms``, ``max`` distance (mesh units) and the ``area`` of ``surface``;
        NaN distances when ``surface`` has no area.

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> round(surface_fit(ms, ms, samples=500)["max"], 12)
    0.0
    """
    vertices, faces = as_arrays(surface)
    area = surface_area((vertices, faces))
    if not area > 0:
        return {"mean": float("nan"), "rms": float("nan"), "max": float("nan"), "area": 0.0}
    points = sample_surface(vertices, faces, int(samples), np.random.default_rng(seed))
    d = point_surface_distance(points, *_with_faces("surface_fit", reference))
    return {"mean": float(d.mean()), "rms": float(np.sqrt((d ** 2).mean())), "max": float(d.max()), "area": area}
