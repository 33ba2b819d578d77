"""Topological noise: random vertex/face removal, BFS cluster holes, sets of clusters.

Every kind comes as two filters (Noisemaker 3D, section 3; see docs/topology.md):

* ``compute_selection_*`` only selects, so the result can be inspected, combined, dilated
  or eroded with pymeshlab's own selection filters. Vertex-based filters replace the vertex
  selection with the chosen vertices and the face selection with the faces touching them
  (the faces a vertex removal deletes; pymeshlab's dilation grows face selections);
  face-based filters replace the face selection and clear the vertex selection.
* ``meshing_remove_*`` selects the same way and removes the selection with pymeshlab
  (``meshing_remove_selected_vertices`` / ``_faces``), then the vertices no face uses
  any more (unreferenced vertices the mesh already had go too).

All act on the current mesh in place and return the same MeshSet. Survivors keep their
order and their ground-truth attributes, so :func:`nm_filters.ground_truth` gives boolean
masks of the removed original vertices and faces, and ``cluster_centers``: the original
indices of every cluster centre chosen on the mesh so far.

Hop parameters (``radius``, ``divider``, ``spacing``) are in units of ``hop_unit``:
``'diameter'`` (default) is the hop diameter of the centre's connected component
(double-sweep estimate, :func:`nm_filters.kernels.topology.hop_diameter`), so one setting
gives comparable holes at any resolution; ``'area'`` takes them as fractions of the area of
the centre's component, each resolved to the hop radius of the hop ball around the (first)
centre whose area is nearest (:func:`nm_filters.kernels.topology.area_hop_radii`);
``'hops'`` takes them as hop counts (the original's convention). The resolved hop values
are recorded in the history.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import MeshError, ParameterError, warn
from ..kernels import topology as topo
from ..records import mesh_record, register_ground_truth
from ..registry import Choice, Float, Int, Levels, Seed
from ._selection_pairs import register_pair

HOP_UNITS = ("diameter", "hops", "area")
CENTERS_KEY = "cluster_centers"


# ---------------------------------------------------------------- shared parameters

def _probability_param(what):
    return Float("probability", 0.05, f"Probability that each {what} is selected (removed).",
                 low=0.0, high=1.0)


def _cluster_params():
    return [
        Int("center", None, "Index of the (first) centre vertex in the current mesh; None: a random "
            "vertex used by a face (with hop_unit='area', a face with a positive area).",
            low=0, allow_none=True),
        Float("sigma", 0.5, "σ of the N(0, σ²) density of d/h giving the removal probability, "
              "clipped to [0, 1]: below 0.399 the density is clipped to 1 near the centre, so the "
              "hole is a solid hop ball there.", low=0.0, low_open=True),
        Float("divider", 0.12, "h: hop distances are divided by h before the density.",
              low=0.0, low_open=True),
        Float("radius", 0.15, "R: only vertices with hop distance d < R can be removed.",
              low=0.0, low_open=True),
        Choice("hop_unit", "diameter", HOP_UNITS, "Unit of radius, divider and spacing: "
               "'diameter' (fractions of the hop diameter of the centre's component), 'hops', or "
               "'area' (fractions in (0, 1] of the area of the centre's component, each resolved "
               "to the radius of the hop ball around the (first) centre whose area is nearest: "
               "radius=0.02 is a hole region of about 2 % of the surface at any resolution; "
               "docs/topology.md)."),
    ]


def _set_params():
    return [
        Int("count", 3, "K: number of clusters.", low=1, high=10000),
        Float("spacing", 0.2, "D: hop distance between consecutive centres (in hop_unit; a whole "
              "number of hops, at least 1, after resolving).", low=0.0, low_open=True),
        Choice("strategy", "merged", topo.STRATEGIES, "How each next centre is chosen among the "
               "vertices D hops from the current one: 'separated' maximises the summed hop distance "
               "to the previous centres (spread-out holes), 'merged' minimises it (holes close "
               "together)."),
    ]


def _area_fractions(values):
    if values["hop_unit"] != "area":
        return None
    for name in ("radius", "divider", "spacing"):
        if values.get(name) is not None and values[name] > 1:
            return name, (f"with hop_unit='area' {name} is a fraction of the area of the centre's "
                          f"component, in (0, 1]; got {values[name]!r}")
    return None


def _whole_spacing(values):
    if values["hop_unit"] == "hops" and not float(values["spacing"]).is_integer():
        return "spacing", f"with hop_unit='hops' spacing must be a whole number, got {values['spacing']!r}"
    return None


# ---------------------------------------------------------------- clusters

@register_ground_truth
def _cluster_centers(ms) -> dict:
    """``cluster_centers``: original indices of the cluster centres chosen on this mesh."""
    rec = mesh_record(ms)
    if rec is None or CENTERS_KEY not in rec.extra:
        return {}
    return {CENTERS_KEY: np.array(rec.extra[CENTERS_KEY], dtype=np.int64)}


def _clusters(mesh, name, *, rng, center, sigma, divider, radius, hop_unit,
              count=1, spacing=None, strategy="merged"):
    """Choose the centres and draw the clusters (:func:`nm_filters.kernels.topology.draw_cluster_set`);
    returns (vertex mask, info) and records the centres' original indices.

    Validates the mesh-dependent parameters before anything is written.
    """
    faces = mesh.faces(native=True)
    n = mesh.counts()[0]
    graph = topo.HopGraph(faces, n)
    referenced = graph.referenced
    areas = topo.relative_face_areas(mesh.vertices, faces) if hop_unit == "area" else None
    if center is not None:
        if center >= n:
            raise ParameterError(name, f"vertex {center} does not exist; the current mesh has {n} "
                                 f"vertices (0..{n - 1})", "center")
        if not referenced[center]:
            raise ParameterError(name, f"vertex {center} is not used by any face", "center")
    elif hop_unit == "area":  # a hole's area needs a centre on a face with an area
        with_area = topo.referenced_vertices(faces[areas > 0], n)
        if not with_area.any():
            raise MeshError(name, "hop_unit='area' needs faces with a positive area; every face of "
                            "this mesh is degenerate", "hop_unit")
        center = int(rng.choice(np.flatnonzero(with_area)))
    else:
        center = int(rng.choice(np.flatnonzero(referenced)))
    first = None  # distances from the first centre, when resolving needed them anyway
    info = {}
    if hop_unit == "area":
        first = graph.distances(center)
        fractions = [radius, divider] + ([spacing] if spacing is not None else [])
        try:
            hops, covered = topo.area_hop_radii(first, faces, areas, fractions)
        except ValueError:
            raise ParameterError(name, f"vertex {center} lies in a connected component without area "
                                 "(all its faces are degenerate): hop_unit='area' is undefined "
                                 "there", "center") from None
        info["radius_area_covered"] = float(covered[0])
    else:
        scale = 1.0
        if hop_unit == "diameter":
            scale = float(graph.diameter(center))
            info["hop_diameter"] = int(scale)
        hops = [radius * scale, divider * scale] + ([spacing * scale] if spacing is not None else [])
        for param, value in zip(("radius", "divider", "spacing"), hops):
            if not math.isfinite(value):
                raise ParameterError(name, f"{param} × the hop diameter ({scale:g} hops) overflows a "
                                     "float; give a smaller value", param)
    radius_hops, divider_hops = float(hops[0]), max(float(hops[1]), 1e-12)
    # no hop distance reaches n: a larger spacing only means "the farthest ring" (the fall-back)
    spacing_hops = int(min(max(1.0, round(hops[2])), n)) if spacing is not None else 0
    reach = topo.cluster_reach(sigma, divider_hops, n)
    info.update(radius_hops=radius_hops, divider_hops=divider_hops, reach_hops=reach,
                density_clipped=bool(1.0 / (sigma * math.sqrt(2.0 * math.pi)) > 1.0))
    if radius_hops > reach + 1:
        warn(name, f"R = {radius_hops:.4g} hops lies beyond the cluster's reach, {reach:.4g} hops, "
             f"where the removal probability f(d/h) falls below 1/{n} (one vertex of the mesh): a "
             "larger radius removes nothing more. The hole's size is set by sigma and divider (h); "
             "enlarge those for a larger hole", "radius")
    chosen, centers, used = topo.draw_cluster_set(
        rng, graph, center, count=count, sigma=sigma, divider=divider_hops, radius=radius_hops,
        spacing=spacing_hops, strategy=strategy, first_distance=first)
    if spacing is not None:
        info.update(spacing_hops=spacing_hops, spacing_used=used,
                    spacing_fallbacks=int(sum(h != spacing_hops for h in used)))
    original = mesh.original_vertex_index()[centers]
    info.update(centers=centers, centers_original=original.tolist(),
                selected_vertices=int(chosen.sum()),
                regions=int(graph.region_sizes(chosen).size))
    mesh.add_cluster_centers(CENTERS_KEY, info["centers_original"])
    return chosen, info


# ---------------------------------------------------------------- random vertices and faces

def _random_vertices(mesh, name, *, rng, probability):
    mask = rng.random(mesh.counts()[0]) < probability
    return mask, {"selected_vertices": int(mask.sum())}


compute_selection_random_vertices, meshing_remove_random_vertices = register_pair(
    _random_vertices, "compute_selection_random_vertices", "meshing_remove_random_vertices",
    element="vertex", category="topology", params=[_probability_param("vertex"), Seed()],
    levels=Levels(probability=[0.003345, 0.006712, 0.01695, 0.03451, 0.07168]), select_doc="""
    Select each vertex independently with probability ``probability``.

    Replaces the vertex selection with the drawn vertices and the face selection with the
    faces touching them (the faces :func:`meshing_remove_random_vertices` would delete).
    Only selects: the current mesh is changed in place in its selection alone.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> ms = nm_filters.compute_selection_random_vertices(ms, probability=0.1, seed=1)
    >>> ms.current_mesh().selected_vertex_number() > 0
    True
    """, remove_doc="""
    Remove each vertex with probability ``probability``, with all its faces.

    The vertices left without faces are removed too. Acts on the current mesh in place;
    survivors keep their order and ground-truth indices. Same draws as
    :func:`compute_selection_random_vertices` for the same seed.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> ms = nm_filters.meshing_remove_random_vertices(ms, probability=0.1, seed=1)
    >>> int(nm_filters.ground_truth(ms)["removed_vertices"].sum()) > 0
    True
    """)


def _random_faces(mesh, name, *, rng, probability):
    mask = rng.random(mesh.counts()[1]) < probability
    return mask, {"selected_faces": int(mask.sum())}


compute_selection_random_faces, meshing_remove_random_faces = register_pair(
    _random_faces, "compute_selection_random_faces", "meshing_remove_random_faces", element="face",
    category="topology", params=[_probability_param("face"), Seed()],
    levels=Levels(probability=[0.01, 0.02, 0.05, 0.1, 0.2]), select_doc="""
    Select each face independently with probability ``probability``.

    Replaces the face selection and clears the vertex selection. Only selects: the current
    mesh is changed in place in its selection alone.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> ms = nm_filters.compute_selection_random_faces(ms, probability=0.1, seed=1)
    >>> ms.current_mesh().selected_face_number() > 0
    True
    """, remove_doc="""
    Remove each face with probability ``probability``, then the vertices left unused.

    Acts on the current mesh in place; survivors keep their order and ground-truth indices.
    Same draws as :func:`compute_selection_random_faces` for the same seed.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> ms = nm_filters.meshing_remove_random_faces(ms, probability=0.1, seed=1)
    >>> ms.current_mesh().face_number() < 1280
    True
    """)


# ---------------------------------------------------------------- one cluster, sets of clusters

compute_selection_vertex_cluster, meshing_remove_vertex_cluster = register_pair(
    _clusters, "compute_selection_vertex_cluster", "meshing_remove_vertex_cluster", element="vertex",
    category="topology", params=_cluster_params() + [Seed()], checks=[_area_fractions],
    levels=Levels(radius=[0.1, 0.14, 0.22, 0.31, 0.45], divider=[0.08, 0.112, 0.176, 0.248, 0.36],
                  sigma=0.5, hop_unit="diameter"),
    select_doc="""
    Select one BFS cluster C(c, σ, h, R) of vertices around a centre.

    The centre is always selected; a vertex at hop distance d < R is selected with
    probability min(1, N(0, σ²) density of d/h). The cluster stays in the centre's
    connected component. Replaces the vertex selection with the cluster and the face
    selection with the faces touching it; only selects (in place). The centre's original
    index goes into ``ground_truth(ms)["cluster_centers"]``.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=4)
    >>> ms = nm_filters.compute_selection_vertex_cluster(ms, center=0, sigma=0.2, radius=3,
    ...                                                  divider=100, hop_unit="hops", seed=1)
    >>> ms.current_mesh().selected_vertex_number()
    19
    """, remove_doc="""
    Remove one BFS cluster C(c, σ, h, R) of vertices, with their faces: a hole.

    Draws exactly as :func:`compute_selection_vertex_cluster` (same seed, same cluster),
    then removes the cluster, the faces touching it and the vertices left unused. Acts on
    the current mesh in place; survivors keep their order and ground-truth indices.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=4)
    >>> ms = nm_filters.meshing_remove_vertex_cluster(ms, radius=0.2, seed=1)
    >>> nm_filters.ground_truth(ms)["cluster_centers"].shape
    (1,)

    A solid hole of about 5 % of the surface, at any resolution:

    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=5)
    >>> ms = nm_filters.meshing_remove_vertex_cluster(ms, radius=0.05, hop_unit="area", sigma=0.2,
    ...                                               divider=1.0, seed=1)
    >>> round(nm_filters.history(ms)[-1]["info"]["radius_area_covered"], 2)
    0.05
    """)


compute_selection_vertex_cluster_set, meshing_remove_vertex_cluster_set = register_pair(
    _clusters, "compute_selection_vertex_cluster_set", "meshing_remove_vertex_cluster_set",
    element="vertex", category="topology", params=_cluster_params() + _set_params() + [Seed()],
    checks=[_whole_spacing, _area_fractions],
    levels=Levels(radius=[0.06, 0.085, 0.13, 0.18, 0.26], divider=[0.048, 0.068, 0.104, 0.144, 0.208],
                  spacing=[0.12, 0.17, 0.26, 0.36, 0.52], count=3, sigma=0.5, hop_unit="diameter",
                  strategy="merged"),
    select_doc="""
    Select a set of K BFS clusters whose centres are about D hops apart.

    The first centre is ``center`` or random; each next one is drawn among the vertices
    exactly D hops from the current centre (the centres chosen so far excluded), scored by
    the summed hop distance to all previous centres: the largest score wins for
    'separated', the smallest for 'merged', ties at random. When no vertex lies exactly D
    hops away, the nearest reachable distance is used and recorded (``spacing_used``,
    ``spacing_fallbacks``). Every cluster is drawn as in
    :func:`compute_selection_vertex_cluster`; the selection is their union. The search
    from centre j stops at max(R, (K - 1 - j)·D) hops, which keeps the scores exact.
    Replaces the vertex selection and the face selection (faces touching it); only
    selects (in place).

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=4)
    >>> ms = nm_filters.compute_selection_vertex_cluster_set(ms, count=2, strategy="separated",
    ...                                                      spacing=0.4, seed=1)
    >>> len(nm_filters.history(ms)[-1]["info"]["centers"])
    2
    """, remove_doc="""
    Remove a set of K BFS clusters whose centres are about D hops apart: K holes.

    Draws exactly as :func:`compute_selection_vertex_cluster_set` (same seed, same
    clusters), then removes them, the faces touching them and the vertices left unused.
    Acts on the current mesh in place; survivors keep their order and ground-truth indices.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=4)
    >>> ms = nm_filters.meshing_remove_vertex_cluster_set(ms, count=3, seed=2)
    >>> nm_filters.ground_truth(ms)["cluster_centers"].shape
    (3,)
    """)
