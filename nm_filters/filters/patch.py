"""Patch noise: normal-voting-tensor (NVT) face classes, and removal of grown patches
(Noisemaker 3D, "patch noise"; see :mod:`nm_filters.kernels.patch` for the tensor).

* ``compute_scalar_nvt_class_per_face`` classifies every face as Plane (1), Edge (2),
  Corner (3) or Transitional (4) and writes the class into the face quality; the class
  and the normalised eigenvalues are ground truth (``nvt_class``, ``nvt_eigenvalues``),
  the face attributes ``nm_nvt_class``, ``nm_nvt_l1/l2/l3`` only on request;
* ``compute_selection_patch_by_nvt_class`` picks each face of the chosen classes with
  probability ``probability`` and grows the picked set by ``grow_rings`` rings;
* ``meshing_remove_nvt_patches`` makes the same selection and removes those faces (and
  the vertices no face uses any more).

σ is a length in units of ``unit`` (default ℓ, the mean edge length), so the classes do
not depend on the mesh's scale; ``unit='absolute', sigma=1/3`` gives the original's
weight exp(−3‖c′‖) in mesh units.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..kernels.patch import CLASS_NAMES, DEFAULT_THRESHOLDS, classify_eigenvalues, grow_face_mask, \
    nvt_eigenvalues
from ..records import face_field, register_ground_truth
from ..registry import Choice, Float, Int, Levels, Seed, Subset
from ._selection_pairs import register_pair
from ._targets import register_on_target
from ._units import unit_param

__all__ = ["CLASS_ATTRIBUTE", "EIGENVALUE_ATTRIBUTES", "nvt_ground_truth"]

CLASS_ATTRIBUTE = "nm_nvt_class"
EIGENVALUE_ATTRIBUTES = ("nm_nvt_l1", "nm_nvt_l2", "nm_nvt_l3")
GROW_MODES = ("edge", "vertex")


def _tensor_params():
    return [
        Int("rings", 2, "Patch radius: faces within this many vertex rings vote (original: 2).",
            low=1, high=10),
        Float("sigma", 0.5, "Distance scale σ of the vote weight exp(−‖c′‖/σ), in units of `unit`.",
              low=0.0, low_open=True),
        unit_param(what="sigma"),
    ] + [Float(f"c{k}", value, doc, low=0.0, high=1.0) for k, (value, doc) in enumerate(zip(
        DEFAULT_THRESHOLDS,
        ("Plane if λ2 < c1 and λ3 < c2.", "Plane if λ2 < c1 and λ3 < c2.",
         "Edge if λ2 > c3 and λ3 < c4.", "Edge if λ2 > c3 and λ3 < c4.", "Corner if λ3 > c5.")), 1)]


def _selection_params():
    return [
        Subset("classes", ("corner",), tuple(CLASS_NAMES), "Classes whose faces may seed a patch."),
        Float("probability", 0.3, "Probability that a face of the chosen classes seeds a patch.",
              low=0.0, high=1.0),
        Int("grow_rings", 4, "Rings the seed faces are grown by.", low=0, high=1000),
        Choice("grow_mode", "edge", GROW_MODES,
               "'edge': rings of edge-adjacent faces (the original); 'vertex': vertex-adjacent "
               "faces (pymeshlab's apply_selection_dilatation)."),
        Seed(),
    ]


def _classes(mesh, filter_name, *, rings, sigma, unit, c1, c2, c3, c4, c5):
    """Eigenvalues, class codes and the resolved unit length of the target ``mesh``."""
    vertices, faces = mesh.vertices, mesh.faces()
    length = mesh.unit_length(filter_name, unit)
    sigma_length = sigma * length
    if not 0 < sigma_length < np.inf:
        raise ParameterError(filter_name, f"sigma={sigma!r} times the {unit} length {length:.6g} "
                             f"is {sigma_length!r} in mesh units; choose a sigma whose product "
                             "with the unit length is a positive finite number", "sigma")
    eigenvalues = nvt_eigenvalues(vertices, faces, sigma=sigma_length, rings=rings)
    return eigenvalues, classify_eigenvalues(eigenvalues, (c1, c2, c3, c4, c5)), length


def _class_shares(codes) -> dict:
    counts = np.bincount(codes, minlength=5)
    return {name: int(counts[code]) for name, code in CLASS_NAMES.items()}


def _grown(mesh, seeds, grow_rings, grow_mode):
    """``seeds`` grown by rings of edge-adjacent faces (numpy, the original's rings) or of
    vertex-adjacent faces (on a MeshSet, pymeshlab's own ``apply_selection_dilatation``)."""
    if grow_mode == "edge":
        return grow_face_mask(mesh.faces(), mesh.counts()[0], seeds, grow_rings)
    if grow_rings == 0 or not seeds.any():
        return seeds
    return mesh.grow_faces_by_vertex(seeds, grow_rings)


@register_on_target("compute_scalar_nvt_class_per_face", category="patch", role="classification",
                    requires_faces=True, params=_tensor_params())
def compute_scalar_nvt_class_per_face(mesh, *, rings, sigma, unit, c1, c2, c3, c4, c5):
    """Classify every face as Plane (1), Edge (2), Corner (3) or Transitional (4) by its
    normal voting tensor, into the face quality.

    For face i, every face j within ``rings`` vertex rings votes with its unit normal
    reflected about the plane orthogonal to c′ = c_j − c_i (centroids), weighted by
    (a_j / a_max) · exp(−‖c′‖/σ); the sorted eigenvalues λ1 ≥ λ2 ≥ λ3 of the summed tensor,
    divided by their Euclidean norm, give the class, checked in this order: Plane if
    λ2 < c1 and λ3 < c2, Edge if λ2 > c3 and λ3 < c4, Corner if λ3 > c5, else Transitional.
    A face whose patch carries no weight (no neighbours, or only zero-area ones) gets
    eigenvalues (0, 0, 0) and class Transitional; zero-area faces do not vote but are
    classified from their neighbours. Sharp (90°) creases come out Corner with these
    thresholds (the voted normals of faces offset along the crease leave the crease's
    normal plane), Edge catches creases of about 20°–30°; see docs/patch_noise.md.

    Acts on the current mesh in place (geometry, topology, selections and normals
    untouched) and returns the same MeshSet. Writes the class into the face quality
    (MeshLab's per-face scalar: colour by it with ``compute_color_from_scalar_per_face``);
    :func:`nm_filters.ground_truth` returns the classes and eigenvalues as ``nvt_class`` and
    ``nvt_eigenvalues`` (overwritten on a second run), and they follow later removals. No
    custom attribute is made (pymeshlab never frees one: docs/memory.md); they become the
    face attributes ``nm_nvt_class`` and ``nm_nvt_l1``, ``nm_nvt_l2``, ``nm_nvt_l3`` with the
    rest of the ground truth, by :func:`nm_filters.write_ground_truth_attributes` or before
    a pymeshlab filter that needs them (e.g. ``q="nm_nvt_l3"``).

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> ms = nm_filters.compute_scalar_nvt_class_per_face(ms)
    >>> sorted(set(nm_filters.ground_truth(ms)["nvt_class"].tolist()))
    [1]
    """
    eigenvalues, codes, length = _classes(mesh, "compute_scalar_nvt_class_per_face", rings=rings,
                                          sigma=sigma, unit=unit, c1=c1, c2=c2, c3=c3, c4=c4, c5=c5)
    mesh.set_face_quality_codes(codes)
    mesh.write_face_fields({CLASS_ATTRIBUTE: codes, **{name: eigenvalues[:, k]
                                                       for k, name in enumerate(EIGENVALUE_ATTRIBUTES)}})
    return {"unit_length": length, "sigma_length": sigma * length, "class_counts": _class_shares(codes)}


def _patches(mesh, filter_name, *, rng, classes, probability, grow_rings, grow_mode, **tensor):
    """The grown patch faces of the target ``mesh``, and the facts to record."""
    _, codes, length = _classes(mesh, filter_name, **tensor)
    draws = rng.random(len(codes))
    eligible = np.isin(codes, [CLASS_NAMES[c] for c in classes])
    seeds = eligible & (draws < probability)
    grown = _grown(mesh, seeds, grow_rings, grow_mode)
    info = {"unit_length": length, "sigma_length": tensor["sigma"] * length,
            "class_counts": _class_shares(codes), "seed_faces": int(seeds.sum()),
            "selected_faces": int(grown.sum())}
    return grown, info


compute_selection_patch_by_nvt_class, meshing_remove_nvt_patches = register_pair(
    _patches, "compute_selection_patch_by_nvt_class", "meshing_remove_nvt_patches", element="face",
    category="patch", params=_tensor_params() + _selection_params(),
    levels=Levels(probability=[0.003, 0.006, 0.01, 0.02, 0.03], grow_rings=[2, 2, 3, 3, 4],
                  classes=("corner", "edge", "transitional")),
    clear_vertex_selection=False, record_removed=False, select_doc="""
    Select random patches around faces of the chosen NVT classes.

    Classifies the faces as :func:`compute_scalar_nvt_class_per_face` does (same tensor
    parameters), picks each face of ``classes`` independently with probability
    ``probability`` (one uniform draw per face, in face order), and grows the picked set by
    ``grow_rings`` rings of edge-adjacent (``grow_mode='edge'``, the original) or
    vertex-adjacent faces (``'vertex'``, the same as pymeshlab's
    ``apply_selection_dilatation`` applied ``grow_rings`` times).

    Acts on the current mesh in place: the face selection is replaced by the grown set,
    the vertex selection and everything else are left as they are. Returns the same
    MeshSet; the history records the class counts, seed and selected face counts.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_cube()
    >>> ms.meshing_surface_subdivision_midpoint(iterations=3, threshold=pymeshlab.PureValue(0))
    >>> ms = nm_filters.compute_selection_patch_by_nvt_class(ms, probability=0.5, grow_rings=1, seed=2)
    >>> 0 < ms.current_mesh().selected_face_number() < ms.current_mesh().face_number()
    True
    """, remove_doc="""
    Remove random patches around faces of the chosen NVT classes (patch noise).

    Makes exactly the selection of :func:`compute_selection_patch_by_nvt_class` (same
    parameters and seed give the same faces), then removes those faces through pymeshlab
    and the vertices no remaining face uses. With the defaults this is the original's
    patch noise: Corner faces, 30 % picked, grown by 4 rings of edge-adjacent faces.

    Acts on the current mesh in place and returns the same MeshSet; survivors keep their
    ground-truth attributes, so ``nm_filters.ground_truth(ms)["removed_faces"]`` marks the
    removed original faces.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_cube()
    >>> ms.meshing_surface_subdivision_midpoint(iterations=3, threshold=pymeshlab.PureValue(0))
    >>> ms = nm_filters.meshing_remove_nvt_patches(ms, probability=0.5, grow_rings=1, seed=2)
    >>> ms.current_mesh().face_number() < 768
    True
    """)


@register_ground_truth
def _nvt_ground_truth(ms) -> dict:
    """``nvt_class`` (m,) int8 (0 for faces made after the classification) and
    ``nvt_eigenvalues`` (m, 3), when the mesh has been classified."""
    return nvt_ground_truth(lambda name: face_field(ms, name))


def nvt_ground_truth(face_attribute) -> dict:
    """The NVT fields of the ground truth from ``face_attribute(name)`` (an array, or None
    when absent): of a MeshSet's current mesh, or of :mod:`nm_filters.arrays`' result."""
    codes = face_attribute(CLASS_ATTRIBUTE)
    if codes is None:
        return {}
    return {"nvt_class": np.rint(codes).astype(np.int8),
            "nvt_eigenvalues": np.column_stack([face_attribute(n) for n in EIGENVALUE_ATTRIBUTES])}
