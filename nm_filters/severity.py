"""Five severity levels per noise filter, and :func:`corrupt`, the one-line entry point.

As ImageNet-C does for images, every noise filter has levels 1..5, kept as data
(:data:`LEVELS`), so that level k means comparable damage on any mesh:

* node noise is calibrated by the mean absolute displacement, in units of ℓ (the mean
  edge length): 0.0399, 0.0798, 0.160, 0.239 and 0.399 ℓ — the mean |x| of a Gaussian
  with σ = 0.05, 0.1, 0.2, 0.3, 0.5 ℓ. For each law the scale parameter is set to give that
  mean with its default shape (Cauchy has no mean: its *median* |x| is used); impulsive
  noise moves 10 to 30 % of the vertices by that mean over all vertices;
* topological noise (random vertices or faces, clusters, NVT patches) is calibrated by the
  removed fraction of the surface area: about 1, 2, 5, 10 and 20 % (random removal exactly
  in expectation; clusters and patches measured on a sphere, the bunny and ``block.obj``,
  within a factor of about 1.5 of these);
* the scanner filters use physical settings: ``apply_coord_noise_depth_sensor`` the working
  distance (Kinect v1 at 1 to 5 m, incidence capped at 70°: the noise relative to the
  object's size grows with depth at every angle; below 1 m, or with the 85° cap, the
  large-angle term would make near scans relatively noisier), and
  ``meshing_remove_occluded_faces`` fewer viewpoints with a grazing limit of 40° (14, 10,
  6, 5 and 3 viewpoints). Their damage grows strictly with the level but is not calibrated
  to the fractions above (one viewpoint alone removes more than half of any closed mesh).

Each filter declares its levels where it is registered (``register(..., levels=Levels(...))``,
:func:`nm_filters.registry.Levels`); :data:`LEVELS` gathers them, and ``filter_info`` and
``nm-filters describe`` show them.
"""

from __future__ import annotations

from .errors import ParameterError
from .registry import NOISE_ROLES, get_spec, specs

__all__ = ["LEVELS", "levels", "corrupt", "is_noise_filter", "is_removal_filter"]


def __getattr__(name: str):
    """``LEVELS``: ``{filter name: {level: parameters}}`` of every noise filter, gathered from the
    declarations (the filter modules are imported when it is first read)."""
    if name == "LEVELS":
        return {spec.name: spec.levels for spec in specs() if spec.levels}
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def is_noise_filter(name: str) -> bool:
    """Whether the filter corrupts the mesh (and so has severity levels): its declared role is
    ``noise`` or ``removal`` (:data:`nm_filters.registry.NOISE_ROLES`); denoisers, classifiers,
    selections and generators are not.

    Examples
    --------
    >>> is_noise_filter("apply_coord_noise_gaussian"), is_noise_filter("compute_selection_random_vertices")
    (True, False)
    """
    return get_spec(name).role in NOISE_ROLES


def is_removal_filter(name: str) -> bool:
    """Whether the filter removes elements (declared role ``removal``), so that the damaged mesh
    no longer corresponds face by face to the clean one.

    Examples
    --------
    >>> is_removal_filter("meshing_remove_vertex_cluster"), is_removal_filter("apply_coord_noise_gaussian")
    (True, False)
    """
    return get_spec(name).role == "removal"


def levels(name: str) -> dict[int, dict]:
    """The five severity levels of a filter: ``{1: params, ..., 5: params}``.

    Raises ParameterError (naming ``severity``) when the filter has none.

    Examples
    --------
    >>> levels("apply_coord_noise_gaussian")[3]
    {'mean': 0.0, 'sigma': 0.2}
    """
    table = get_spec(name).severity
    if not table:
        raise ParameterError(name, "this filter has no severity levels", "severity")
    return {int(k): dict(v) for k, v in table.items()}


def corrupt(ms, name: str, severity: int, seed: int | None = None):
    """Apply the noise filter ``name`` at ``severity`` 1..5 to the current mesh, in place.

    Parameters
    ----------
    ms : pymeshlab.MeshSet
    name : str
        A noise filter (see :func:`is_noise_filter`).
    severity : int
        1 (mild) to 5 (severe); see the module docstring for what a level means.
    seed : int or None
        Passed to random filters (None: fresh entropy, recorded in the history); ignored by
        deterministic ones such as ``meshing_remove_occluded_faces``.

    Returns
    -------
    pymeshlab.MeshSet
        ``ms``; the history records the filter with the level's parameters.

    Examples
    --------
    >>> import pymeshlab
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
    >>> ms = corrupt(ms, "apply_coord_noise_gaussian", 2, seed=0)
    >>> ms = corrupt(ms, "meshing_remove_random_faces", 1, seed=0)
    """
    spec = get_spec(name)
    if isinstance(severity, bool) or not isinstance(severity, int) or not 1 <= severity <= 5:
        raise ParameterError(name, f"severity must be an integer from 1 to 5, got {severity!r}",
                             "severity")
    params = levels(name)[severity]
    if spec.random:
        params["seed"] = seed
    return spec.function(ms, **params)

