"""Helpers shared by the benchmark scripts: the standard big sphere, a best-of timer and the
pymeshlab floor of a node-noise call (all its steps, or one at a time)."""

from __future__ import annotations

import time

import pymeshlab


def big_sphere(subdiv: int = 7, midpoint: bool = True) -> pymeshlab.MeshSet:
    """``create_sphere(subdiv)`` plus one midpoint subdivision: 1.3 M faces for subdiv 7."""
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=subdiv)
    if midpoint:
        ms.meshing_surface_subdivision_midpoint(iterations=1, threshold=pymeshlab.PureValue(0))
    return ms


def torus(hsubdiv: int = 250, vsubdiv: int = 200) -> pymeshlab.MeshSet:
    """pymeshlab's torus; the defaults give 100 000 faces."""
    ms = pymeshlab.MeshSet()
    ms.create_torus(hsubdiv=hsubdiv, vsubdiv=vsubdiv)
    return ms


def best_of(function, repeat: int = 3) -> float:
    """The smallest wall time of ``repeat`` calls of ``function()``, in seconds."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def glue_steps(ms: pymeshlab.MeshSet, coordinates) -> None:
    """What a node-noise call asks of pymeshlab, with nothing of its own: the normals it reads
    (``meshset.recompute_normals``) and the coordinate write (``meshset.write_vertex_coordinates``:
    point-cloud PLY, morph, layer removal, normalisation). Time it to see the floor of the
    filters' write path; ``coordinates`` are read beforehand, untimed."""
    from nm_filters import meshset

    meshset.recompute_normals(ms)
    meshset.write_vertex_coordinates(ms, coordinates)


def glue_step_list(coordinates) -> list:
    """:func:`glue_steps` one pymeshlab call at a time, to time each alone on a fresh copy:
    ``(name, prepare(ms), step(ms))``, where ``prepare`` brings a fresh copy to the state
    before the step (untimed). ``coordinates`` are the new positions the write is given."""
    from nm_filters import meshset

    def loaded(ms):
        meshset._load_point_cloud(ms, coordinates)
        ms.set_current_mesh(0)

    def morphed(ms):
        loaded(ms)
        ms.compute_coord_linear_morphing(targetmesh=1, percentmorph=100.0)

    def at_the_layer(ms):
        morphed(ms)
        ms.set_current_mesh(1)

    def layer_removed(ms):
        at_the_layer(ms)
        ms.delete_current_mesh()
        ms.set_current_mesh(0)

    return [
        ("face normals", None, lambda ms: ms.compute_normal_per_face()),
        ("'Simple Average' vertex normals", lambda ms: ms.compute_normal_per_face(),
         lambda ms: ms.compute_normal_per_vertex(weightmode="Simple Average")),
        ("point-cloud PLY load (the morph's target)", None,
         lambda ms: meshset._load_point_cloud(ms, coordinates)),
        ("morph 100 % to the target", loaded,
         lambda ms: ms.compute_coord_linear_morphing(targetmesh=1, percentmorph=100.0)),
        ("removal of the target layer", at_the_layer, lambda ms: ms.delete_current_mesh()),
        ("vertex-normal normalisation", layer_removed, lambda ms: ms.apply_normal_normalization_per_vertex()),
    ]
