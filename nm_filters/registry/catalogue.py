"""Registering and running the nm filters: :func:`register` makes a filter's public
function from its implementation and declarations (:class:`FilterSpec`, :data:`ROLES`,
:func:`Levels`, :data:`GENERATED_MESHES`); the filter modules of :data:`FILTER_PACKAGE`
are found by name and imported at the first look-up (:func:`specs`, :func:`get_spec`,
:func:`is_nm_filter`, :func:`list_filters`, :func:`filter_info`).
"""

from __future__ import annotations

import functools
import importlib
import inspect
import pkgutil
from dataclasses import dataclass, field
from typing import Callable, Iterable

import numpy as np

from .. import meshset, records
from ..errors import ParameterError, UnknownFilterError
from ..randomness import resolve_seed
from .docstrings import with_parameters_section
from .parameters import Param, _did_you_mean


#: the package whose modules declare the filters (found by name, imported when first needed)
FILTER_PACKAGE = "nm_filters.filters"

#: What a filter does, declared where it is registered (``register(..., role=...)``):
ROLES = {
    "noise": "moves vertices the way scanning errs (severity levels required)",
    "removal": "removes vertices or faces, so the mesh no longer matches the clean one element "
               "by element (severity levels required)",
    "selection": "only selects vertices or faces",
    "classification": "only writes a per-element class (quality, attributes)",
    "generator": "adds new meshes to the MeshSet and leaves the current one as it is; lists them "
                 "under :data:`GENERATED_MESHES`",
    "denoiser": "moves vertices to undo noise",
}
#: The roles that corrupt a mesh: their filters have five severity levels.
NOISE_ROLES = ("noise", "removal")
#: The further outputs of a filter. A ``generator`` adds meshes to the MeshSet (pymeshlab's
#: ``generate_*`` convention) and returns their ids, in order, under this key of the facts it
#: returns (the last is current afterwards). Each of them gets the history record, whose
#: ``info`` keeps the list; :func:`nm_filters.pipelines.outputs.further_outputs` saves the others
#: beside the current one.
GENERATED_MESHES = "generated_meshes"


def Levels(**columns) -> dict[int, dict]:
    """The five severity levels of a filter, ``{1: params, ..., 5: params}`` (see
    :mod:`nm_filters.severity`): a list of five values for each parameter that changes with the
    level, one value (any other type, tuples included) for each that does not.

    Examples
    --------
    >>> Levels(mean=0.0, sigma=[0.05, 0.1, 0.2, 0.3, 0.5])[2]
    {'mean': 0.0, 'sigma': 0.1}
    """
    return {k + 1: {p: (v[k] if isinstance(v, list) else v) for p, v in columns.items()}
            for k in range(5)}


@dataclass
class FilterSpec:
    """Everything the registry knows about one filter."""

    name: str
    category: str
    params: tuple
    impl: Callable
    doc: str
    requires_faces: bool = False
    checks: tuple = ()
    role: str = ""
    levels: dict | None = None
    function: Callable | None = field(default=None, repr=False)
    #: the filter written against a target (:mod:`nm_filters.filters._targets`), which ``impl`` runs on
    #: the MeshSet and :mod:`nm_filters.arrays` on plain arrays; None for MeshSet-only filters
    core: Callable | None = field(default=None, repr=False)

    @property
    def random(self) -> bool:
        return any(p.name == "seed" for p in self.params)

    @property
    def severity(self) -> dict | None:
        """``{level: {param: value}}`` for levels 1..5 (declared with the filter), or None."""
        return self.levels

    @property
    def summary(self) -> str:
        """The docstring's first paragraph (its summary sentence), on one line."""
        paragraph = self.doc.strip().split("\n\n", 1)[0]
        return " ".join(line.strip() for line in paragraph.splitlines())

    def param(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    def resolve(self, kwargs: dict) -> dict:
        """Validate ``kwargs`` against the declared parameters; return all values, defaults filled."""
        names = [p.name for p in self.params]
        for key in kwargs:
            if key not in names:
                raise ParameterError(self.name, "unknown parameter; this filter takes "
                                     + ", ".join(names) + _did_you_mean(key, names), key)
        values = {p.name: p.validate(self.name, kwargs.get(p.name, p.default)) for p in self.params}
        for check in self.checks:
            problem = check(values)
            if problem:
                param, message = problem
                raise ParameterError(self.name, message, param)
        return values


_FILTERS: dict[str, FilterSpec] = {}
_loaded = False


def register(name: str, *, category: str, role: str, params: Iterable[Param],
             levels: dict[int, dict] | None = None, requires_faces: bool = False,
             checks: Iterable[Callable[[dict], tuple | None]] = (), core: Callable | None = None):
    """Register ``impl`` as the filter ``name`` and return its public function.

    Parameters
    ----------
    name : str
        pymeshlab-style name (``verb_object_qualifier``).
    category : str
        ``node``, ``topology``, ``patch``, ``denoise``, ``sensor``, ...: the module
        ``nm_filters/filters/<category>.py`` that declares it.
    role : str
        What the filter does, one of :data:`ROLES`: ``noise``, ``removal``, ``selection``,
        ``classification``, ``generator`` or ``denoiser``.
    params : iterable of Param
        The keyword-only parameters, in display order. Include :func:`Seed` for random filters;
        the implementation then receives ``rng`` (a ``numpy.random.Generator``) instead of ``seed``.
    levels : dict, optional
        The five severity levels (:func:`Levels`); required for the :data:`NOISE_ROLES`,
        refused for the others. Each level must be a valid parameter set.
    requires_faces : bool
        Refuse point clouds and meshes without faces before anything is touched.
    checks : iterable of callables
        Cross-parameter checks ``check(values) -> None | (parameter, message)``.
    core : callable, optional
        The same filter written against a target (``core(target, **call)``), of which
        ``impl`` is the MeshSet run (:func:`nm_filters.filters._targets.register_on_target` makes both);
        :mod:`nm_filters.arrays` runs it on arrays.

    Returns
    -------
    callable
        The public filter ``fn(ms, **params) -> ms``; ``impl`` may return a dict of extra facts
        (resolved lengths, fall-backs, ...) that goes into the history record; a
        ``generator`` returns the ids of the meshes it added under :data:`GENERATED_MESHES`.

    Examples
    --------
    >>> from nm_filters.registry import register, Float
    >>> @register("apply_coord_example_shift", category="example", role="denoiser",
    ...           params=[Float("amount", 0.0, "Shift.")])
    ... def _shift(ms, *, amount):
    ...     '''Do nothing useful (an example).'''
    """
    params = tuple(params)
    if role not in ROLES:
        raise ValueError(f"filter {name!r}: role {role!r} is not one of {', '.join(ROLES)}")
    if (levels is not None) != (role in NOISE_ROLES):
        raise ValueError(f"filter {name!r}: a {role} filter " + ("needs" if levels is None else "has no")
                         + " severity levels")
    if levels is not None and sorted(levels) != [1, 2, 3, 4, 5]:
        raise ValueError(f"filter {name!r}: severity levels must be 1 to 5, got {sorted(levels)}")

    def decorate(impl: Callable) -> Callable:
        if name in _FILTERS:
            raise ValueError(f"filter {name!r} is registered twice")
        spec = FilterSpec(name, category, params, impl,
                          with_parameters_section(inspect.getdoc(impl) or "", params),
                          requires_faces, tuple(checks), role, levels, core=core)
        for level in (levels or {}).values():
            spec.resolve(level)   # a level that is not a valid parameter set fails here, not in use

        @functools.wraps(impl)
        def public(ms, **kwargs):
            return _run(spec, ms, kwargs)

        public.__name__ = public.__qualname__ = name
        public.__doc__ = spec.doc
        public.__signature__ = inspect.Signature(
            [inspect.Parameter("ms", inspect.Parameter.POSITIONAL_ONLY)]
            + [inspect.Parameter(p.name, inspect.Parameter.KEYWORD_ONLY, default=p.default) for p in params])
        del public.__wrapped__
        spec.function = public
        _FILTERS[name] = spec
        return public

    return decorate


def implementation_call(spec: FilterSpec, values: dict) -> dict:
    """The keyword arguments of ``spec``'s implementation for the resolved ``values``: a
    random filter's ``seed`` resolved (fresh entropy for None, written back into ``values``
    for the record) and replaced by ``rng``, a ``numpy.random.Generator`` of it.

    Examples
    --------
    >>> values = {"sigma": 0.1, "seed": 3}
    >>> call = implementation_call(get_spec("apply_coord_noise_impulsive"), values)
    >>> sorted(call), values["seed"]
    (['rng', 'sigma'], 3)
    """
    call = dict(values)
    if spec.random:
        seed = resolve_seed(values["seed"])
        values["seed"] = seed
        del call["seed"]
        call["rng"] = np.random.default_rng(seed)
    return call


def _run(spec: FilterSpec, ms, kwargs: dict):
    values = spec.resolve(kwargs)
    checked = meshset.check_meshset(spec.name, ms, requires_faces=spec.requires_faces)
    call = implementation_call(spec, values)
    with records.stamp_before_first_change(ms, checked):
        info = spec.impl(ms, **call) or {}
    current = ms.current_mesh_id()
    # a generator lists the meshes it added (its further outputs): each of them gets the record
    generated = info.get(GENERATED_MESHES, [current]) if spec.role == "generator" else [current]
    for mesh_id in generated:
        ms.set_current_mesh(mesh_id)
        records.record(ms, spec.name, values, info, nm_filter=True)
    ms.set_current_mesh(current)
    return ms


def _load_filters() -> dict[str, FilterSpec]:
    """Every registered filter: the modules of :data:`FILTER_PACKAGE` are imported (in name
    order) the first time any filter is looked up; a new module needs no wiring; a
    ``_``-prefixed module is a helper of the filters, imported by those that use it."""
    global _loaded
    if not _loaded:
        package = importlib.import_module(FILTER_PACKAGE)
        for module in sorted(m.name for m in pkgutil.iter_modules(package.__path__)
                             if not m.name.startswith("_")):
            importlib.import_module(f"{FILTER_PACKAGE}.{module}")
        _loaded = True
    return _FILTERS


def specs(category: str | None = None) -> list[FilterSpec]:
    """The :class:`FilterSpec` of every registered nm filter, by name; optionally of one category.

    Examples
    --------
    >>> [spec.name for spec in specs("patch")]
    ['compute_scalar_nvt_class_per_face', 'compute_selection_patch_by_nvt_class', 'meshing_remove_nvt_patches']
    """
    return [spec for name, spec in sorted(_load_filters().items())
            if category is None or spec.category == category]


def is_nm_filter(name: str) -> bool:
    """Whether ``name`` is a registered nm filter (not one of pymeshlab's own).

    Examples
    --------
    >>> is_nm_filter("apply_coord_noise_gaussian"), is_nm_filter("meshing_close_holes")
    (True, False)
    """
    return name in _load_filters()


def list_filters(category: str | None = None) -> list[str]:
    """Names of the registered nm filters, sorted; optionally of one category.

    Examples
    --------
    >>> import nm_filters
    >>> "apply_coord_noise_gaussian" in nm_filters.list_filters()
    True
    """
    return [spec.name for spec in specs(category)]


def get_spec(name: str) -> FilterSpec:
    """The :class:`FilterSpec` of an nm filter; unknown names raise with suggestions."""
    filters = _load_filters()
    try:
        return filters[name]
    except KeyError:
        raise UnknownFilterError(name, "unknown nm filter" + _did_you_mean(name, filters)) from None


def filter_info(name: str) -> dict:
    """Describe an nm filter: category, role, summary, docstring, parameters, severity levels.

    Examples
    --------
    >>> import nm_filters
    >>> info = nm_filters.filter_info("apply_coord_noise_gaussian")
    >>> [p["name"] for p in info["parameters"]][:2]
    ['mean', 'sigma']
    """
    spec = get_spec(name)
    return {
        "name": spec.name, "category": spec.category, "role": spec.role, "summary": spec.summary,
        "doc": spec.doc,
        "random": spec.random, "requires_faces": spec.requires_faces,
        "parameters": [p.describe() for p in spec.params],
        "severity": {int(k): dict(v) for k, v in (spec.severity or {}).items()},
    }
