"""Denoisers: the three normal-filtering methods the Noisemaker 3D paper probes (section 6).

Each filters the face normals of the current mesh, then moves the vertices to fit them
(the iterative vertex update of Sun et al. 2007, which all three papers use), and writes
the coordinates back in place (mesh id, selection and attributes kept; normals
recomputed). Lengths are multiples of the mean distance between the centroids of
edge-adjacent faces, the unit of Zheng et al. and Zhang et al.; on a mesh without any
edge-adjacent faces the mean unique-edge length stands in. A mesh whose faces are all
degenerate is left unchanged (``info["unchanged"]`` says why).

pymeshlab's own smoothers (``apply_coord_laplacian_smoothing``, ``apply_coord_taubin_smoothing``,
``apply_coord_hc_laplacian_smoothing``, ``apply_coord_two_steps_smoothing``) run by name
through :func:`nm_filters.apply_filter` next to these.
"""

from __future__ import annotations

import numpy as np

from .. import meshset
from ..errors import MeshError
from ..kernels.geometry import mean_edge_length
from ..lazy import lazy_import
from ..registry import Float, Int, register

kd = lazy_import("nm_filters.kernels.denoise")   # scipy: imported when a denoiser first runs

__all__ = ["apply_coord_denoise_bilateral_normal", "apply_coord_denoise_guided_normal",
           "apply_coord_denoise_feature_preserving"]


def _prepare(ms):
    vertices = meshset.vertex_matrix(ms)
    faces = meshset.face_matrix(ms)
    geometry = kd.face_geometry(vertices, faces)
    pairs = kd.edge_adjacent_pairs(faces, len(vertices))
    unit = kd.mean_adjacent_centroid_distance(geometry.centroids, pairs)
    if not unit > 0 and np.any(geometry.areas > 0):
        unit = mean_edge_length(vertices, faces)
    return vertices, faces, geometry, pairs, unit


def _denoise(ms, name, move):
    """The denoisers' common run: the current mesh's arrays, face geometry, edge-adjacent face
    pairs and unit length (:func:`_prepare`); a mesh whose faces are all degenerate is left
    unchanged; else ``move(vertices, faces, geometry, pairs, unit) -> (moved, facts)`` and the
    moved vertices are checked and written. Returns the facts for the history."""
    vertices, faces, geometry, pairs, unit = _prepare(ms)
    if not unit > 0:
        return _unchanged(unit)
    moved, facts = move(vertices, faces, geometry, pairs, unit)
    return facts | _write(ms, name, vertices, moved, unit)


def _normal_filtering(per_squared_level, normal_iterations, vertex_iterations, filter_normals):
    """The ``move`` of a one-pass normal filter: the normal iterations (from the noise level
    when None, :func:`_normal_iterations`), the face normals filtered over the faces sharing a
    vertex by ``filter_normals(geometry, adjacency, iterations, unit)``, then the vertex update."""
    def move(vertices, faces, geometry, pairs, unit):
        iterations, used = _normal_iterations(normal_iterations, geometry, pairs, per_squared_level)
        adjacency = kd.vertex_ring_adjacency(faces, len(vertices))
        normals = filter_normals(geometry, adjacency, iterations, unit)
        return kd.update_vertices(vertices, faces, normals, iterations=vertex_iterations), used
    return move


# The normal iterations the noise level may ask for: at least 2 (at Gaussian noise of 0.1 ℓ
# one left block at 0.8-0.9 of pymeshlab's best error and Sun's filter at 1.2 of it on
# fertility; two give 0.6 and 1.02), at most 30 (at 0.7 ℓ the rules below ask for 20-27;
# bounds the time on very noisy meshes).
_FEWEST_AUTO_ITERATIONS, _MOST_AUTO_ITERATIONS = 2, 30


def _normal_iterations(requested, geometry, pairs, per_squared_level):
    """The normal iterations to run and the noise level η they follow (see the Param texts).

    ``requested`` None: round(per_squared_level · η²), clamped to 2 … 30, with η the median of
    ‖n_a − n_b‖ over edge-adjacent faces (:func:`nm_filters.kernels.denoise.normal_noise_level`).
    Averaging k times over face rings spreads each normal over an area growing like k, so the
    normal noise left falls like 1 / √k: the same residual from noise η takes k ∝ η².
    """
    level = kd.normal_noise_level(geometry.normals, pairs)
    if requested is None:
        requested = min(max(round(per_squared_level * level * level), _FEWEST_AUTO_ITERATIONS),
                        _MOST_AUTO_ITERATIONS)
    return requested, {"normal_iterations": requested, "noise_level": level}


def _write(ms, name, vertices, moved, unit):
    if not np.all(np.isfinite(moved)):
        raise MeshError(name, "the vertex update produced non-finite coordinates")
    meshset.write_vertex_coordinates(ms, moved)
    return {"unit_length": unit, "max_displacement": float(np.linalg.norm(moved - vertices, axis=1).max())}


def _unchanged(unit):
    return {"unit_length": unit, "max_displacement": 0.0,
            "unchanged": "every face is degenerate (zero area): no normal to filter"}


#: The most iterations of any kind a denoiser accepts (far above any useful count: the automatic
#: counts are at most 30), so that a count such as 2**31 - 1 is refused before any work instead
#: of running for ever.
MAX_ITERATIONS = 1000
_NORMAL_ITERATIONS = "Normal filtering iterations."
_WHY = "docs/denoising_and_metrics.md, 'How the defaults were chosen'"   # the measured figures
_VERTEX_ITERATIONS = "Vertex update iterations (x_i += mean over incident faces of n (n·(c - x_i)))."


@register("apply_coord_denoise_bilateral_normal", category="denoise", role="denoiser", requires_faces=True, params=[
    Float("sigma_s", 2.0, "Spatial Gaussian width σ_s, × the mean centroid distance of edge-adjacent faces "
          "(the paper's σ_c is that mean distance; the authors' code defaults to 1.0).",
          low=0.0, low_open=True),
    Float("sigma_r", 0.45, "Range Gaussian width σ_r on normal differences ‖n_i − n_j‖ (the paper recommends "
          "0.2–0.6; the authors' code defaults to 0.35; how 2.0 / 0.45 were chosen: " + _WHY + ").",
          low=0.0, low_open=True),
    Int("normal_iterations", None, _NORMAL_ITERATIONS + " None: round(50 η²), clamped to 2–30, η the mesh's "
        "noise level, the median of ‖n_i − n_j‖ over edge-adjacent faces; the count used and η are in the "
        "history's info (the authors' code runs 20 whatever the noise; " + _WHY + ").",
        low=0, high=MAX_ITERATIONS, allow_none=True),
    Int("vertex_iterations", 10, _VERTEX_ITERATIONS, low=0, high=MAX_ITERATIONS),
])
def apply_coord_denoise_bilateral_normal(ms, *, sigma_s, sigma_r, normal_iterations, vertex_iterations):
    """Bilateral normal filtering (Zheng et al. 2011, local iterative scheme).

    Each face normal becomes the normalised sum, over the faces sharing a vertex with it
    (itself included), of A_j · exp(−‖c_i − c_j‖² / 2σ_s²) · exp(−‖n_i − n_j‖² / 2σ_r²) · n_j;
    then the vertices are updated to fit the filtered normals. Acts on the current mesh in
    place and returns the same MeshSet.

    References
    ----------
    Y. Zheng, H. Fu, O. K.-C. Au, C.-L. Tai, "Bilateral normal filtering for mesh
    denoising", IEEE TVCG 17(10):1521–1530, 2011.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> ms = nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=0)
    >>> ms = nm_filters.apply_coord_denoise_bilateral_normal(ms)
    """
    def bilateral(geometry, adjacency, iterations, unit):
        return kd.bilateral_normals(geometry, adjacency, sigma_s=sigma_s * unit, sigma_r=sigma_r,
                                    iterations=iterations)
    return _denoise(ms, "apply_coord_denoise_bilateral_normal",
                    _normal_filtering(50.0, normal_iterations, vertex_iterations, bilateral))


@register("apply_coord_denoise_guided_normal", category="denoise", role="denoiser", requires_faces=True, params=[
    Float("radius", 2.0, "Filtering neighbourhood: the faces reached through face rings (faces sharing a "
          "vertex) without leaving a ball of this radius around the centroid, × the mean centroid distance "
          "of edge-adjacent faces.", low=0.0, low_open=True),
    Float("sigma_s", 1.0, "Spatial Gaussian width, × the mean centroid distance of edge-adjacent faces "
          "(measured once, on the input mesh: the spatial kernel is kept through the rounds).", low=0.0, low_open=True),
    Float("sigma_r", 0.6, "Range Gaussian width on guidance-normal differences (the authors' code: 0.35; 0.6 "
          "goes with 3 vertex iterations per round, " + _WHY + ").", low=0.0, low_open=True),
    Int("normal_iterations", 10, "Rounds of one guided normal filtering step followed by the vertex update "
        "(the authors' code: 20; " + _WHY + ").", low=0, high=MAX_ITERATIONS),
    Int("vertex_iterations", 3, _VERTEX_ITERATIONS + " Per round (the authors' code: 10; 3 goes with "
        "sigma_r 0.6, see there).", low=0, high=MAX_ITERATIONS),
])
def apply_coord_denoise_guided_normal(ms, *, radius, sigma_s, sigma_r, normal_iterations, vertex_iterations):
    """Guided normal filtering (Zhang et al. 2015, local scheme).

    Each of ``normal_iterations`` rounds computes a guidance normal per face — the
    area-weighted mean normal of the most consistent 1-ring patch (a face j and the faces
    sharing a vertex with it) that contains it, consistency H = D · R as in the paper (D
    measured from the patch's mean normal, see
    :func:`nm_filters.kernels.denoise.patch_consistency`) — then joint-bilaterally filters
    the normals over each face's neighbourhood with the range kernel on the guidance
    normals, and at once moves the vertices to fit them (``vertex_iterations`` steps), as
    the authors' implementation does. The neighbourhood is the paper's geometric one,
    found as the authors' code finds it: the faces reached through face rings without
    leaving a ball of ``radius`` around the face's centroid — so it never reaches across
    a gap to a sheet the mesh does not connect. Acts on the current mesh in place and
    returns the same MeshSet.

    References
    ----------
    W. Zhang, B. Deng, J. Zhang, S. Bouaziz, L. Liu, "Guided mesh normal filtering",
    Computer Graphics Forum 34(7):23–34, 2015.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> ms = nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=0)
    >>> ms = nm_filters.apply_coord_denoise_guided_normal(ms, normal_iterations=5)
    """
    def guided(vertices, faces, geometry, pairs, unit):
        return kd.guided_denoise(vertices, faces, geometry, pairs, unit=unit, radius=radius, sigma_s=sigma_s,
                                 sigma_r=sigma_r, iterations=normal_iterations,
                                 vertex_iterations=vertex_iterations), {}
    return _denoise(ms, "apply_coord_denoise_guided_normal", guided)


@register("apply_coord_denoise_feature_preserving", category="denoise", role="denoiser", requires_faces=True, params=[
    Float("threshold", 0.3, "The paper's T on n_i·n_j: neighbours with a smaller dot product get no weight, "
          "the others (n_i·n_j − T)²; larger keeps sharper features (and more noise).",
          low=0.0, high=1.0, high_open=True),
    Int("normal_iterations", None, _NORMAL_ITERATIONS + " The paper's n1. None: round(40 η²), clamped to 2–30, "
        "η the mesh's noise level, the median of ‖n_i − n_j‖ over edge-adjacent faces; the count used and η "
        "are in the history's info.", low=0, high=MAX_ITERATIONS, allow_none=True),
    Int("vertex_iterations", 10, _VERTEX_ITERATIONS + " The paper's n2 (the authors' reference code, "
        "GuidedDenoising: T 0.5, n1 20, n2 50; why T 0.3 and n2 10: " + _WHY + ").", low=0, high=MAX_ITERATIONS),
])
def apply_coord_denoise_feature_preserving(ms, *, threshold, normal_iterations, vertex_iterations):
    """Fast and effective feature-preserving mesh denoising (Sun et al. 2007).

    Each face normal becomes the normalised sum, over the faces sharing a vertex with it
    (itself included), of f(n_i·n_j) n_j with f(x) = (x − T)² for x > T, else 0; then the
    vertices are updated to fit the filtered normals. Acts on the current mesh in place and
    returns the same MeshSet.

    References
    ----------
    X. Sun, P. L. Rosin, R. R. Martin, F. C. Langbein, "Fast and effective feature-preserving
    mesh denoising", IEEE TVCG 13(5):925–938, 2007.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> ms = nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=0)
    >>> ms = nm_filters.apply_coord_denoise_feature_preserving(ms)
    """
    def feature_preserving(geometry, adjacency, iterations, unit):
        return kd.feature_preserving_normals(geometry, adjacency, threshold=threshold, iterations=iterations)
    return _denoise(ms, "apply_coord_denoise_feature_preserving",
                    _normal_filtering(40.0, normal_iterations, vertex_iterations, feature_preserving))
