"""Filters by name and pymeshlab's own: :func:`apply_filter` runs an nm filter or one of
pymeshlab's (checked first, recorded in the history), :func:`pymeshlab_filter_names`;
:func:`install` makes the nm filters methods of ``pymeshlab.MeshSet``
and :func:`uninstall` undoes it.
"""

from __future__ import annotations

import copy
import functools
from typing import Callable

import pymeshlab

from .. import meshset, pymeshlab_params, records
from ..errors import MeshError, NMFilterError, ParameterError, UnknownFilterError
from .catalogue import get_spec, is_nm_filter, list_filters, specs
from .parameters import _did_you_mean


def pymeshlab_filter_names() -> list[str]:
    """Every filter name pymeshlab knows (its Python names)."""
    return sorted(pymeshlab.filter_list())


def apply_filter(ms, name: str, **params):
    """Run a filter by name: an nm filter, or else one of pymeshlab's own.

    A pymeshlab filter is checked first (:mod:`nm_filters.pymeshlab_params`), keeps the
    ground truth (:func:`nm_filters.records.pymeshlab_filter`) and goes into the history
    with every parameter as pymeshlab resolved it.

    Parameters
    ----------
    ms : pymeshlab.MeshSet
    name : str
        An nm filter name (see :func:`list_filters`) or any pymeshlab filter name.
    **params
        The filter's parameters.

    Returns
    -------
    pymeshlab.MeshSet
        ``ms`` itself, so calls chain.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
    >>> ms = nm_filters.apply_filter(ms, "apply_coord_noise_gaussian", sigma=0.1, seed=1)
    >>> ms = nm_filters.apply_filter(ms, "meshing_remove_duplicate_vertices")
    """
    if is_nm_filter(name):
        return get_spec(name).function(ms, **params)
    name = pymeshlab_params.current_name(name)
    known = pymeshlab_filter_names()
    if name in known:
        _run_pymeshlab(ms, name, params)
        return ms
    raise UnknownFilterError(name, "unknown filter (neither an nm filter nor a pymeshlab filter)"
                             + _did_you_mean(name, list_filters() + known))


def _run_pymeshlab(ms, name: str, params: dict):
    """Run one of pymeshlab's filters: parameters checked against its declarations first
    (:mod:`nm_filters.pymeshlab_params`), those not given taken from the shipped pristine
    defaults (:mod:`nm_filters.pristine_defaults`), the mesh stamped, the step recorded in the
    history (on the new mesh, after the earlier steps, when the filter makes one); returns what
    pymeshlab's ``apply_filter`` returned."""
    meshset.check_is_meshset(name, ms)
    pymeshlab_params.check_parameters(name, params, ms)
    from .. import pristine_defaults   # imported at the first pymeshlab filter: json and the table
    called = pristine_defaults.complete(name, params)   # pymeshlab's own defaults vary by process
    try:
        resolved = ms.filter_parameter_values(name, **called)
    except pymeshlab.PyMeshLabException as error:
        raise ParameterError(name, _first_line(error)) from None
    before, earlier = ms.current_mesh_id(), records.stamp(ms).history   # outside changes first
    with records.own_calls(ms):   # this call is nm_filters' own: install()'s apply_filter lets it through
        try:
            with records.pymeshlab_filter(ms, name, called):
                result = ms.apply_filter(name, **called)
        except pymeshlab.PyMeshLabException as error:
            raise MeshError(name, "pymeshlab: " + _first_line(error)) from None
        record = records.stamp(ms)
        if ms.current_mesh_id() != before and not record.history:
            record.history.extend(copy.deepcopy(earlier))
    records.record(ms, name, pymeshlab_params.plain(params),
                   {"kind": "pymeshlab", "resolved": pymeshlab_params.plain(resolved)})
    return result


def _first_line(error: Exception) -> str:
    return (str(error).strip().splitlines() or [type(error).__name__])[0]


def install() -> None:
    """Make nm_filters part of ``pymeshlab.MeshSet`` (idempotent; :func:`uninstall` undoes it).

    The only call in nm_filters that changes a pymeshlab class. It makes two changes to
    ``pymeshlab.MeshSet`` and no others:

    * every nm filter becomes a method, ``ms.<nm filter>(**params)``;
    * ``MeshSet.apply_filter`` is replaced by one that runs an nm filter by name
      (``ms.apply_filter("apply_coord_noise_gaussian", sigma=0.2)``), and runs a pymeshlab
      filter on a mesh an nm filter has touched as :func:`apply_filter` does: parameters
      checked (a refusal is a ParameterError or MeshError, not pymeshlab's exception), the
      ground truth kept, the call in :func:`nm_filters.history` with its resolved
      parameters. pymeshlab's filter methods (``ms.meshing_close_holes(...)``) call
      ``apply_filter``, so they are recorded too. On any other mesh, and for
      nm_filters' own calls, pymeshlab's ``apply_filter`` runs as it is.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> nm_filters.install()
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
    >>> ms = ms.apply_coord_noise_gaussian(sigma=0.1, seed=3)
    >>> ms.apply_coord_laplacian_smoothing(stepsmoothnum=1)
    >>> [step["filter"] for step in nm_filters.history(ms)]
    ['apply_coord_noise_gaussian', 'apply_coord_laplacian_smoothing']
    >>> nm_filters.uninstall()
    """
    for spec in specs():
        name = spec.name
        existing = getattr(pymeshlab.MeshSet, name, None)
        if existing is not None and getattr(existing, "_nm_filter", None) != name:
            raise NMFilterError(name, "pymeshlab already has a filter of this name; not replaced")
    for spec in specs():
        method = _as_method(spec.function)
        method._nm_filter = spec.name
        setattr(pymeshlab.MeshSet, spec.name, method)
    if not hasattr(pymeshlab.MeshSet.apply_filter, "_nm_original"):
        pymeshlab.MeshSet.apply_filter = _installed_apply_filter(pymeshlab.MeshSet.apply_filter)


def uninstall() -> None:
    """Undo :func:`install`: ``pymeshlab.MeshSet`` as it was before (idempotent).

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> nm_filters.install(); nm_filters.uninstall()
    >>> hasattr(pymeshlab.MeshSet, "apply_coord_noise_gaussian")
    False
    """
    for name in [n for n, value in vars(pymeshlab.MeshSet).items() if hasattr(value, "_nm_filter")]:
        delattr(pymeshlab.MeshSet, name)
    original = getattr(pymeshlab.MeshSet.apply_filter, "_nm_original", None)
    if original is not None:
        pymeshlab.MeshSet.apply_filter = original


def _as_method(function: Callable) -> Callable:
    @functools.wraps(function)
    def method(self, **kwargs):
        return function(self, **kwargs)
    return method


def _installed_apply_filter(original: Callable) -> Callable:
    """``MeshSet.apply_filter`` as :func:`install` makes it (see there)."""
    @functools.wraps(original)
    def apply_filter(self, filter_name, **kwargs):
        if isinstance(filter_name, str) and is_nm_filter(filter_name):
            return get_spec(filter_name).function(self, **kwargs)
        if records.is_recorded(self) and filter_name in pymeshlab_filter_names():
            return _run_pymeshlab(self, filter_name, kwargs)
        return original(self, filter_name, **kwargs)

    apply_filter._nm_original = original
    return apply_filter
