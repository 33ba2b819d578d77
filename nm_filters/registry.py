"""The filter registry: one entry per nm filter, the single source for the CLI's
choices, the docs catalogue and the registry-wide tests.

A filter is written as a plain implementation ``impl(ms, *, rng, **params)`` and
registered with :func:`register`, which returns the public function: it validates
every parameter and the MeshSet before the implementation touches anything,
stamps the ground-truth attributes, resolves the seed and records what was done
(see :mod:`nm_filters.records`).
"""

from __future__ import annotations

import copy
import functools
import importlib
import inspect
import json
import math
import numbers
import pkgutil
import re
import textwrap
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable

import numpy as np
import pymeshlab

from . import meshset, pymeshlab_params, records
from .errors import MeshError, NMFilterError, ParameterError, UnknownFilterError, short_repr, suggest
from .randomness import resolve_seed

__all__ = [
    "Param", "Float", "Int", "Bool", "Choice", "Subset", "Seed", "Point",
    "FilterSpec", "register", "list_filters", "specs", "is_nm_filter", "filter_info", "get_spec",
    "apply_filter", "install", "uninstall", "suggest", "pymeshlab_filter_names", "implementation_call",
    "parse_param", "parse_params", "ROLES", "NOISE_ROLES", "Levels", "GENERATED_MESHES", "shared_text",
]

#: the package whose modules declare the filters (found by name, imported when first needed)
FILTER_PACKAGE = "nm_filters.filters"

_MISSING = object()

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


@dataclass(frozen=True)
class Param:
    """Declaration of one keyword-only filter parameter.

    Use the constructors :func:`Float`, :func:`Int`, :func:`Bool`, :func:`Choice`,
    :func:`Subset`, :func:`Seed` and :func:`Point` rather than this class.
    """

    name: str
    kind: str
    default: Any
    doc: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple = ()
    allow_none: bool = False

    def range_text(self) -> str:
        """The allowed values as a short human-readable text."""
        if self.kind in ("choice", "subset"):
            return ", ".join(repr(c) for c in self.choices)
        if self.kind == "bool":
            return "True, False"
        if self.kind == "point":
            return "3 finite numbers" + (" or None" if self.allow_none else "")
        def number(bound):  # whole-number bounds exactly (2**63 - 1, not 9.22337e+18)
            return str(int(bound)) if self.kind == "int" else f"{bound:g}"

        parts = []
        if self.low is not None:
            parts.append(f"{'>' if self.low_open else '>='} {number(self.low)}")
        if self.high is not None:
            parts.append(f"{'<' if self.high_open else '<='} {number(self.high)}")
        text = " and ".join(parts) if parts else "any finite value"
        return text + (" or None" if self.allow_none else "")

    def validate(self, filter_name: str, value: Any) -> Any:
        """Return ``value`` coerced to the parameter's type, or raise ParameterError."""
        def fail(msg: str) -> ParameterError:
            return ParameterError(filter_name, msg, self.name)

        if value is None:
            if self.allow_none:
                return None
            raise fail(f"None is not allowed; expected {self.range_text()}")
        kind = self.kind
        if kind == "bool":
            if isinstance(value, (bool, np.bool_)):
                return bool(value)
            raise fail(f"expected True or False, got {value!r}")
        if kind == "choice":
            if isinstance(value, str) and value in self.choices:
                return value
            raise fail(f"{value!r} is not one of {self.range_text()}{_did_you_mean(value, self.choices)}")
        if kind == "subset":
            items = [v.strip() for v in value.split(",")] if isinstance(value, str) else value
            try:
                items = list(items)
            except TypeError:
                raise fail(f"expected names from {self.range_text()}, got {value!r}") from None
            if not items:
                raise fail(f"choose at least one of {self.range_text()}")
            for item in items:
                if not isinstance(item, str) or item not in self.choices:
                    raise fail(f"{item!r} is not one of {self.range_text()}{_did_you_mean(item, self.choices)}")
            return tuple(c for c in self.choices if c in items)
        if kind == "point":
            try:
                arr = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                raise fail(f"expected 3 finite numbers, got {value!r}") from None
            if arr.shape != (3,) or not np.all(np.isfinite(arr)):
                raise fail(f"expected 3 finite numbers, got {value!r}")
            return tuple(float(v) for v in arr)
        # numbers
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
            raise fail(f"expected a number, got {type(value).__name__} {value!r}")
        if kind == "int":
            if isinstance(value, numbers.Integral):
                value = int(value)
            elif float(value).is_integer():
                value = int(value)
            else:
                raise fail(f"expected a whole number, got {value!r}")
            if not -2**63 <= value < 2**63:
                raise fail(f"{short_repr(value)} does not fit a 64-bit integer; expected {self.range_text()}")
        else:
            try:
                value = float(value)
            except OverflowError:
                raise fail(f"{short_repr(value)} is too large for a float; expected {self.range_text()}") from None
            if not math.isfinite(value):
                raise fail(f"expected a finite number, got {value!r}")
        if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
            raise fail(f"{value!r} is out of range; expected {self.range_text()}")
        if self.high is not None and (value > self.high or (self.high_open and value == self.high)):
            raise fail(f"{value!r} is out of range; expected {self.range_text()}")
        return value

    def type_text(self) -> str:
        """The numpydoc type of the parameter, e.g. ``float`` or ``{'normal', 'random'}``."""
        names = ", ".join(repr(c) for c in self.choices)
        text = {"float": "float", "int": "int", "bool": "bool", "point": "3 floats",
                "choice": f"{{{names}}}", "subset": f"subset of {{{names}}}"}[self.kind]
        return text + (" or None" if self.allow_none else "")

    def numpydoc(self) -> str:
        """The parameter's entry of a numpydoc Parameters section."""
        default = list(self.default) if isinstance(self.default, tuple) else self.default
        text = self.doc
        if self.kind in ("float", "int") and (self.low is not None or self.high is not None):
            text += f" Allowed: {self.range_text()}."
        body = textwrap.fill(text, width=88, initial_indent="    ", subsequent_indent="    ")
        return f"{self.name} : {self.type_text()}, default {default!r}\n{body}"

    def describe(self) -> dict:
        """The parameter as a plain dict (for docs, CLI and JSON)."""
        default = list(self.default) if isinstance(self.default, tuple) else self.default
        return {
            "name": self.name, "type": self.kind, "default": default,
            "allowed": self.range_text(), "description": self.doc,
        }


def Float(name, default, doc, *, low=None, high=None, low_open=False, high_open=False, allow_none=False):
    """A real-valued parameter; ``low_open``/``high_open`` make a bound strict."""
    return Param(name, "float", default, doc, low, high, low_open, high_open, (), allow_none)


def Int(name, default, doc, *, low=None, high=None, allow_none=False):
    """A whole-number parameter (closed bounds)."""
    return Param(name, "int", default, doc, low, high, False, False, (), allow_none)


def Bool(name, default, doc):
    """A True/False parameter."""
    return Param(name, "bool", default, doc)


def Choice(name, default, choices, doc):
    """One name from ``choices``."""
    return Param(name, "choice", default, doc, choices=tuple(choices))


def Subset(name, default, choices, doc):
    """One or more names from ``choices`` (a list, or a comma-separated string)."""
    return Param(name, "subset", tuple(default), doc, choices=tuple(choices))


def Point(name, default, doc, *, allow_none=True):
    """A 3-D point or vector."""
    return Param(name, "point", default, doc, allow_none=allow_none)


def Seed():
    """The ``seed`` parameter every random filter has: an int >= 0, or None for fresh entropy."""
    return Int("seed", None, "Random seed; None draws fresh entropy (the seed used is recorded).",
               low=0, high=2**63 - 1, allow_none=True)


def parse_param(text: str) -> tuple[str, object]:
    """Split ``key=value``; the value is JSON if it parses (numbers, true, lists), else text.

    Examples
    --------
    >>> parse_param("sigma=0.3"), parse_param("direction=random"), parse_param("classes=[\\"edge\\"]")
    (('sigma', 0.3), ('direction', 'random'), ('classes', ['edge']))
    """
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise ValueError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key.strip(), json.loads(value)
    except json.JSONDecodeError:
        return key.strip(), value


def parse_params(texts) -> dict:
    """``key=value`` texts as a dict (see :func:`parse_param`); a key given twice is refused
    (ValueError naming it) rather than silently keeping one of the values.

    Examples
    --------
    >>> parse_params(["sigma=0.3", "seed=1"])
    {'sigma': 0.3, 'seed': 1}
    >>> parse_params(["sigma=0.3", "sigma=0.4"])
    Traceback (most recent call last):
    ...
    ValueError: sigma is given twice (0.3 and 0.4); give each parameter once
    """
    params = {}
    for text in texts:
        key, value = parse_param(text)
        if key in params:
            raise ValueError(f"{key} is given twice ({params[key]!r} and {value!r}); give each "
                             "parameter once")
        params[key] = value
    return params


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
_SECTION = re.compile(r"^(Raises|Warns|See Also|Notes|References|Examples)\n-+$", re.M)


def parameters_section(params: Iterable[Param]) -> str:
    """The numpydoc Parameters and Returns sections of a filter, made from its declarations.

    Examples
    --------
    >>> print(parameters_section([Float("sigma", 0.2, "Spread.", low=0, low_open=True)]))
    Parameters
    ----------
    ms : pymeshlab.MeshSet
        Acted on in its current mesh, in place.
    sigma : float, default 0.2
        Spread. Allowed: > 0.
    <BLANKLINE>
    Returns
    -------
    pymeshlab.MeshSet
        ``ms`` itself, so that calls chain.
    <BLANKLINE>
    """
    entries = ["ms : pymeshlab.MeshSet\n    Acted on in its current mesh, in place."]
    entries += [p.numpydoc() for p in params]
    return ("Parameters\n----------\n" + "\n".join(entries) + "\n\nReturns\n-------\n"
            "pymeshlab.MeshSet\n    ``ms`` itself, so that calls chain.\n")


def with_parameters_section(doc: str, params: Iterable[Param]) -> str:
    """``doc`` with the generated Parameters and Returns sections put before its first later
    section (Raises, Examples, ...), or at its end.

    Examples
    --------
    >>> doc = with_parameters_section("Do it.\\n\\nExamples\\n--------\\n>>> 1\\n", [])
    >>> doc.index("Parameters") < doc.index("Examples")
    True
    """
    section = parameters_section(params)
    match = _SECTION.search(doc)
    if match is None:
        return doc.rstrip() + "\n\n" + section
    return doc[:match.start()] + section + "\n" + doc[match.start():]


def shared_text(**texts):
    """A decorator that puts shared text into an implementation's docstring before
    :func:`register` reads it: each line that is only ``{NAME}`` becomes ``texts[NAME]``,
    indented as that line (e.g. the references several filters cite).

    Examples
    --------
    >>> @shared_text(CITE=".. [1] A paper.\\n   Its venue.")
    ... def _impl(ms):
    ...     '''Do it.
    ...
    ...     References
    ...     ----------
    ...     {CITE}
    ...     '''
    >>> print(_impl.__doc__.splitlines()[-1])
       Its venue.
    """
    def decorate(impl: Callable) -> Callable:
        lines = []
        for line in inspect.cleandoc(impl.__doc__ or "").splitlines():
            name = line.strip()[1:-1] if line.strip().startswith("{") and line.strip().endswith("}") else None
            if name in texts:
                indent = line[:len(line) - len(line.lstrip())]
                lines += [indent + part if part else part for part in texts[name].splitlines()]
            else:
                lines.append(line)
        impl.__doc__ = "\n".join(lines)
        return impl
    return decorate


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


def _did_you_mean(word: Any, candidates: Iterable[str]) -> str:
    close = suggest(word, candidates)
    return ("; did you mean " + " or ".join(repr(c) for c in close) + "?") if close else ""


def _load_filters() -> dict[str, FilterSpec]:
    """Every registered filter: the modules of :data:`FILTER_PACKAGE` are imported (in name
    order) the first time any filter is looked up; a new module needs no wiring."""
    global _loaded
    if not _loaded:
        package = importlib.import_module(FILTER_PACKAGE)
        for module in sorted(m.name for m in pkgutil.iter_modules(package.__path__)):
            if not module.startswith("_"):   # the filters' helpers (_units, _targets, ...)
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
    from . import pristine_defaults   # imported at the first pymeshlab filter: json and the table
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
