"""Node noise: every vertex v moves by unit × x_v along d_v (Noisemaker 3D, section 3).

x_v is drawn from one of the 12 distributions of :mod:`nm_filters.kernels.node`
(signed, as drawn: positive-only laws push outwards); d_v is the unit vertex normal
(simple average of the unit face normals, the original's convention) or a direction
uniform on the sphere. ``apply_coord_noise_impulsive`` moves only a fraction of the
vertices, chosen without replacement, by N(0, σ²).

All filters change the current mesh in place (coordinates, then normals recomputed) and
return the same MeshSet; each is written once, against a target (:mod:`nm_filters.filters._targets`),
so that :mod:`nm_filters.arrays` runs the same code on plain arrays. A vertex without a
defined normal (unreferenced, or only on degenerate faces) does not move under
``direction='normal'``; how many there were is recorded in the history as
``vertices_without_normal``.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import MeshError
from ..kernels.node import DISTRIBUTIONS, sample
from ..kernels.geometry import random_unit_vectors
from ..registry import Bool, Choice, Float, Levels, Seed
from ._targets import register_on_target
from ._units import unit_param

__all__ = ["apply_coord_noise_impulsive"] + [f"apply_coord_noise_{d}" for d in DISTRIBUTIONS]

DIRECTIONS = ("normal", "random")


def _common_params():
    return [
        Choice("direction", "normal", DIRECTIONS,
               "'normal': along the unit vertex normal; 'random': uniform on the unit sphere."),
        unit_param(),
        Bool("selected_only", False, "Move only the vertices in the current vertex selection."),
        Seed(),
    ]


def _displace(mesh, rng, filter_name, *, direction, unit, selected_only, draw):
    """Validate, draw and write one node-noise displacement of the target ``mesh``
    (:mod:`nm_filters.filters._targets`); ``draw(rng, eligible_idx)`` returns (sorted indices to move,
    samples)."""
    vertices = mesh.vertices   # read-only
    faces = mesh.faces(native=True)
    if direction == "normal" and len(faces) == 0 and not mesh.has_stored_vertex_normals():
        raise MeshError(filter_name, "direction='normal' needs vertex normals, and this point "
                        "cloud has none (use direction='random' or compute normals first)",
                        "direction")
    # ℓ of the clean surface (the recorded clean positions, current faces: a chain of noise
    # filters is scaled to the clean mesh), possibly found while this thread draws
    unit_length = mesh.unit_length_later(filter_name, unit)
    eligible = np.flatnonzero(mesh.vertex_selection()) if selected_only \
        else np.arange(len(vertices))
    info = {"unit_length": None, "moved_vertices": 0}
    if eligible.size == 0:
        info["unit_length"] = unit_length()
        return info
    if direction == "normal":
        normals, valid = mesh.unit_vertex_normals(recompute=len(faces) > 0)
        moved, samples = draw(rng, eligible)
        keep = valid if moved.size == len(vertices) else valid[moved]   # (moved: sorted, unique)
        info["vertices_without_normal"] = int(keep.size - np.count_nonzero(keep))
        if info["vertices_without_normal"]:
            samples, moved = samples[keep], moved[keep]
        directions = normals if moved.size == len(vertices) else normals[moved]
    else:
        moved, samples = draw(rng, eligible)
        directions = random_unit_vectors(rng, moved.size)
    length = info["unit_length"] = unit_length()
    with np.errstate(over="ignore", invalid="ignore"):
        if moved.size == len(vertices):   # sorted and complete: every vertex, in order
            # vertices + step, made in the row order the point-cloud file is written in; one
            # column at a time (a (n, 1) × (n, 3) broadcast runs an inner loop of 3 per row)
            scaled = length * samples
            displaced = np.empty((moved.size, 3))
            for axis in range(3):
                np.multiply(scaled, directions[:, axis], out=displaced[:, axis])
            displaced += vertices
        else:
            displaced = np.array(vertices)
            displaced[moved] += (length * samples)[:, None] * directions
    if not np.all(np.isfinite(displaced)):
        raise MeshError(filter_name, "the drawn displacements overflow to infinity; "
                        "use a smaller scale or a lighter-tailed distribution")
    mesh.write_vertex_coordinates(displaced)
    info["moved_vertices"] = int(moved.size)
    return info


_DISTRIBUTION_DOC = """Move every vertex by unit × x, x ~ {title}({names}).

Acts on the current mesh of the MeshSet in place and returns the same MeshSet; vertex
and face normals are recomputed afterwards.

Examples
--------
>>> import pymeshlab, nm_filters
>>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
>>> ms = nm_filters.{name}(ms, {arguments}, seed=0)
"""


def _make_distribution_filter(dist):
    name = f"apply_coord_noise_{dist.name}"
    params = [Float(p, default, doc, low=low, low_open=strict) for p, default, low, strict, doc in dist.params]
    checks = []
    if dist.name == "uniform":
        checks.append(lambda v: ("low", f"low ({v['low']!r}) must be < high ({v['high']!r})")
                      if v["low"] >= v["high"] else None)
        checks.append(lambda v: ("high", f"high - low ({v['high']!r} - {v['low']!r}) overflows a float")
                      if not math.isfinite(v["high"] - v["low"]) else None)

    def core(mesh, *, rng, direction, unit, selected_only, **dist_params):
        def draw(rng, eligible):
            return eligible, sample(dist.name, rng, eligible.size, **dist_params)
        return _displace(mesh, rng, name, direction=direction, unit=unit,
                         selected_only=selected_only, draw=draw)

    core.__doc__ = _DISTRIBUTION_DOC.format(
        title=dist.title, names=", ".join(p[0] for p in dist.params), name=name,
        arguments=", ".join(f"{p}={d!r}" for p, d, *_ in dist.params))
    return register_on_target(name, category="node", role="noise", params=params + _common_params(),
                              levels=Levels(**dist.levels), checks=checks)(core)


for _dist in DISTRIBUTIONS.values():
    globals()[f"apply_coord_noise_{_dist.name}"] = _make_distribution_filter(_dist)


@register_on_target("apply_coord_noise_impulsive", category="node", role="noise",
                    levels=Levels(fraction=[0.1, 0.15, 0.2, 0.25, 0.3], sigma=[0.5, 0.6667, 1.0, 1.2, 1.667]), params=[
    Float("sigma", 0.2, "Standard deviation of the impulses, in units of `unit`.", low=0.0, low_open=True),
    Float("fraction", 0.2, "Fraction of the (selected) vertices that move, chosen without replacement.",
          low=0.0, high=1.0),
] + _common_params())
def apply_coord_noise_impulsive(mesh, *, rng, sigma, fraction, direction, unit, selected_only):
    """Move a random fraction of the vertices by unit × x, x ~ N(0, σ²) (impulsive noise).

    round(fraction × n) vertices are chosen without replacement among the eligible ones
    (all, or the selected ones with ``selected_only``); the others stay exactly where they
    are. Acts on the current mesh in place and returns the same MeshSet.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> ms = nm_filters.apply_coord_noise_impulsive(ms, sigma=0.3, fraction=0.3, seed=0)
    """
    def draw(rng, eligible):
        count = int(round(fraction * eligible.size))
        chosen = np.sort(rng.choice(eligible, size=count, replace=False))
        return chosen, rng.normal(0.0, sigma, count)

    return _displace(mesh, rng, "apply_coord_noise_impulsive", direction=direction, unit=unit,
                     selected_only=selected_only, draw=draw)
