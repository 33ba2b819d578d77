"""Pipelines as data: named chains of filter steps plus a seed.

A :class:`Pipeline` holds one or more *variants*; each variant is an ordered chain of
:class:`Step` (a filter name — any nm filter or any pymeshlab filter — and its
parameters) and gives one output per input mesh. A plain chain is a pipeline with the
single variant ``""``.

pymeshlab length parameters stay relative: write them as :func:`percent` (of the
bounding-box diagonal, pymeshlab's ``PercentageValue``) and they are resolved on each mesh
when the step runs; :func:`absolute` (``PureValue``) fixes a length in mesh units.

Seeds: step ``i`` of variant ``v`` run on a mesh whose identity is ``key`` (the batch
runner uses the SHA-256 of the input file) gets ``child_seed(pipeline.seed, key, v, i)``.
nm filters get it as ``seed=``; pymeshlab's random filters (those with a ``randomseed``
or ``seed`` parameter) get it as an explicit non-zero seed. An output therefore never
depends on the order of the inputs, the number of workers or the machine.

pymeshlab remembers the last values some of its filters were called with (isotropic
remeshing, quadric decimation, ...) and uses them as the defaults of later calls in the same
process, even on another MeshSet, and even in a fresh process its default-reporting call is
not a reliable source. A step therefore passes every parameter explicitly: those it does not
set take pymeshlab's pristine defaults from the table shipped for the installed pymeshlab
(:func:`pymeshlab_defaults`, :mod:`nm_filters.pristine_defaults`); lengths among them stay
relative.

Files: JSON (read and written) and TOML (read only: ``tomllib``, or ``tomli`` on Python
3.10), both with ``schema = 1``::

    {"schema": 1, "name": "demo", "seed": 0,
     "variants": {"gauss": [{"filter": "apply_coord_noise_gaussian", "params": {"sigma": 0.2}}]}}

``"steps": [...]`` instead of ``"variants"`` is a single chain. A length is written
``{"percent": 1.0}`` or ``{"absolute": 0.01}``. Reading files and meshlab scripts:
:mod:`nm_filters.pipelines.pipeline_files`; ``.mlx`` import/export: :mod:`nm_filters.pipelines.mlx`.
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

import pymeshlab

from .. import pristine_defaults, pymeshlab_params, registry
from ..errors import ParameterError, UnknownFilterError
from ..randomness import child_seed

__all__ = ["SCHEMA", "Percent", "Absolute", "percent", "absolute", "Step", "Pipeline",
           "pymeshlab_defaults", "pymeshlab_arguments"]

SCHEMA = 1
_SEED_PARAMS = ("randomseed", "seed")
_VARIANT_NAME = re.compile(r"^[A-Za-z0-9_.\-]*$")


@dataclass(frozen=True)
class Percent:
    """A pymeshlab length as a percentage of the bounding-box diagonal, resolved per mesh."""

    value: float

    def to_pymeshlab(self):
        return pymeshlab.PercentageValue(self.value)


@dataclass(frozen=True)
class Absolute:
    """A pymeshlab length in mesh units (``PureValue``)."""

    value: float

    def to_pymeshlab(self):
        return pymeshlab.PureValue(self.value)


def percent(value: float) -> Percent:
    """A length relative to each mesh: ``value`` % of its bounding-box diagonal.

    Examples
    --------
    >>> percent(1.5)
    Percent(value=1.5)
    """
    return Percent(float(value))


def absolute(value: float) -> Absolute:
    """A length in mesh units, the same on every mesh.

    Examples
    --------
    >>> absolute(0.01)
    Absolute(value=0.01)
    """
    return Absolute(float(value))


def _encode(value):
    if isinstance(value, Percent):
        return {"percent": value.value}
    if isinstance(value, Absolute):
        return {"absolute": value.value}
    if isinstance(value, (list, tuple)):
        return [_encode(v) for v in value]
    return value


def _decode(value):
    if isinstance(value, Mapping) and len(value) == 1 and set(value) <= {"percent", "absolute"}:
        (kind, number), = value.items()
        return percent(number) if kind == "percent" else absolute(number)
    if isinstance(value, list):
        return tuple(_decode(v) for v in value)
    return _from_pymeshlab(value)


def _from_pymeshlab(value):
    """Turn pymeshlab's ``PercentageValue``/``PureValue`` into :class:`Percent`/:class:`Absolute`."""
    kind = type(value).__name__
    if kind == "PercentageValue":
        return percent(value.value())
    if kind == "PureValue":
        return absolute(value.value())
    return value


@dataclass(frozen=True)
class Step:
    """One filter call: ``filter`` (nm or pymeshlab name) with keyword ``params``.

    Examples
    --------
    >>> Step("meshing_isotropic_explicit_remeshing", {"targetlen": percent(1)}).params["targetlen"]
    Percent(value=1.0)
    """

    filter: str
    params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        if not isinstance(self.filter, str) or not self.filter:
            raise ParameterError("pipeline", f"a step needs a filter name, got {self.filter!r}", "filter")
        object.__setattr__(self, "filter", pymeshlab_params.current_name(self.filter))
        params = {str(k): _decode(_encode(_from_pymeshlab(v))) for k, v in dict(self.params).items()}
        object.__setattr__(self, "params", params)

    def to_dict(self) -> dict:
        """The step as plain JSON-ready data.

        Examples
        --------
        >>> Step("x", {"targetlen": absolute(0.5)}).to_dict()
        {'filter': 'x', 'params': {'targetlen': {'absolute': 0.5}}}
        """
        return {"filter": self.filter, "params": {k: _encode(v) for k, v in self.params.items()}}

    @classmethod
    def from_dict(cls, data: Mapping) -> "Step":
        """Inverse of :meth:`to_dict`.

        Examples
        --------
        >>> Step.from_dict({"filter": "x", "params": {"l": {"percent": 1}}}).params
        {'l': Percent(value=1.0)}
        """
        if not isinstance(data, Mapping) or "filter" not in data:
            raise ParameterError("pipeline", f"a step must be a table with 'filter', got {data!r}", "steps")
        unknown = set(data) - {"filter", "params"}
        if unknown:
            raise ParameterError("pipeline", f"unknown step keys {sorted(unknown)}", "steps")
        return cls(data["filter"], dict(data.get("params") or {}))


@dataclass(frozen=True)
class Pipeline:
    """Named variants, each an ordered chain of steps, plus the pipeline seed.

    Parameters
    ----------
    variants : mapping of str to sequence of Step
        Output suffix -> chain. ``""`` names the single output of a plain chain.
    seed : int
        The pipeline seed every step seed is derived from.
    name, description : str

    Examples
    --------
    >>> import pymeshlab
    >>> p = Pipeline.chain([Step("apply_coord_noise_gaussian", {"sigma": 0.1})], seed=3)
    >>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
    >>> [r["seed"] == child_seed(3, "sphere", "", 0) for r in p.apply(ms, key="sphere")]
    [True]
    """

    variants: Mapping[str, tuple]
    seed: int = 0
    name: str = ""
    description: str = ""

    def __post_init__(self):
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("pipeline", f"seed must be an int >= 0, got {self.seed!r}", "seed")
        variants = {}
        for variant, steps in dict(self.variants).items():
            if not isinstance(variant, str) or not _VARIANT_NAME.match(variant):
                raise ParameterError("pipeline", f"variant name {variant!r} may only use letters, "
                                     "digits, '_', '.' and '-'", "variants")
            steps = tuple(s if isinstance(s, Step) else Step.from_dict(s) for s in steps)
            if not steps:
                raise ParameterError("pipeline", f"variant {variant!r} has no steps", "variants")
            variants[variant] = steps
        if not variants:
            raise ParameterError("pipeline", "a pipeline needs at least one step", "variants")
        object.__setattr__(self, "variants", variants)

    @classmethod
    def chain(cls, steps: Iterable[Step], *, seed: int = 0, name: str = "", description: str = ""):
        """A pipeline of one chain (its single variant is ``""``).

        Examples
        --------
        >>> list(Pipeline.chain([Step("meshing_remove_null_faces")]).variants)
        ['']
        """
        return cls({"": tuple(steps)}, seed=seed, name=name, description=description)

    def with_seed(self, seed: int) -> "Pipeline":
        """The same pipeline with another seed.

        Examples
        --------
        >>> Pipeline.chain([Step("meshing_remove_null_faces")]).with_seed(4).seed
        4
        """
        return Pipeline(self.variants, seed=seed, name=self.name, description=self.description)

    def filters(self) -> list[str]:
        """Every filter name used, in first-use order.

        Examples
        --------
        >>> Pipeline({"a": [Step("x"), Step("y")], "b": [Step("x")]}).filters()
        ['x', 'y']
        """
        return list(dict.fromkeys(s.filter for steps in self.variants.values() for s in steps))

    def missing_filters(self) -> list[str]:
        """Filter names that are neither nm filters nor pymeshlab filters.

        Examples
        --------
        >>> Pipeline.chain([Step("meshing_remove_null_faces"), Step("no_such_filter")]).missing_filters()
        ['no_such_filter']
        """
        known = set(registry.list_filters()) | set(registry.pymeshlab_filter_names())
        return [f for f in self.filters() if f not in known]

    # -- plain data ------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The pipeline as plain JSON-ready data (schema :data:`SCHEMA`).

        Examples
        --------
        >>> Pipeline.chain([Step("x", {"targetlen": percent(2)})]).to_dict()["variants"]
        {'': [{'filter': 'x', 'params': {'targetlen': {'percent': 2.0}}}]}
        """
        return {"schema": SCHEMA, "name": self.name, "description": self.description, "seed": self.seed,
                "variants": {v: [s.to_dict() for s in steps] for v, steps in self.variants.items()}}

    @classmethod
    def from_dict(cls, data: Mapping) -> "Pipeline":
        """Inverse of :meth:`to_dict`; also accepts ``steps`` for a single chain.

        Examples
        --------
        >>> Pipeline.from_dict({"schema": 1, "seed": 3, "steps": [{"filter": "x"}]}).seed
        3
        """
        if not isinstance(data, Mapping):
            raise ParameterError("pipeline", "a pipeline file must hold a table", "schema")
        schema = data.get("schema")
        if "schema" not in data:
            raise ParameterError("pipeline", f"no 'schema': add \"schema\": {SCHEMA} (the version of "
                                 f"the format; in TOML schema = {SCHEMA})", "schema")
        if schema != SCHEMA:
            raise ParameterError("pipeline", f"schema {schema!r} is not supported (this version "
                                 f"reads schema {SCHEMA})", "schema")
        unknown = set(data) - {"schema", "name", "description", "seed", "variants", "steps"}
        if unknown:
            raise ParameterError("pipeline", f"unknown keys {sorted(unknown)}", "schema")
        if ("steps" in data) == ("variants" in data):
            raise ParameterError("pipeline", "give exactly one of 'steps' and 'variants'", "variants")
        variants = data["variants"] if "variants" in data else {"": data["steps"]}
        return cls(variants, seed=data.get("seed", 0), name=data.get("name", ""),
                   description=data.get("description", ""))

    def to_json(self) -> str:
        """Canonical JSON text (sorted keys): equal pipelines give equal text.

        Examples
        --------
        >>> p = Pipeline.chain([Step("x")])
        >>> Pipeline.from_dict(json.loads(p.to_json())) == p
        True
        """
        return json.dumps(self.to_dict(), indent=2, sort_keys=True) + "\n"

    def save(self, path) -> Path:
        """Write the pipeline as JSON (``.json``); for ``.mlx`` see :func:`nm_filters.pipelines.mlx.save_mlx`.

        Examples
        --------
        >>> import tempfile, os
        >>> path = Pipeline.chain([Step("x")]).save(os.path.join(tempfile.mkdtemp(), "p.json"))
        >>> Pipeline.from_dict(json.loads(path.read_text())).variants[""][0].filter
        'x'
        """
        path = Path(path)
        if path.suffix.lower() != ".json":
            raise ParameterError("pipeline", f"pipelines are written as .json (got {path.name}); "
                                 "TOML is read-only, .mlx via nm_filters.pipelines.mlx.save_mlx", "path")
        path.write_text(self.to_json(), encoding="utf-8")
        return path

    def recipe_hash(self, variant: str) -> str:
        """SHA-256 of what decides the outputs of ``variant``: its steps and the seed.

        Examples
        --------
        >>> p = Pipeline.chain([Step("x")])
        >>> p.recipe_hash("") != p.with_seed(1).recipe_hash("")
        True
        """
        text = json.dumps({"seed": self.seed, "steps": [s.to_dict() for s in self.variants[variant]]},
                          sort_keys=True)
        return hashlib.sha256(text.encode("utf-8")).hexdigest()

    # -- running ---------------------------------------------------------------------
    def validate(self) -> None:
        """Check every filter name and every parameter name/value before anything runs.

        nm filter parameters are validated by the registry; pymeshlab parameters against
        pymeshlab's declarations (:func:`nm_filters.pymeshlab_params.check_parameters`: types,
        NaN/inf, negative counts), then by pymeshlab itself on a small icosphere. Filters named
        as before pymeshlab 2022.2 were renamed when the steps were made.

        Examples
        --------
        >>> Pipeline.chain([Step("apply_coord_noise_gaussian", {"sigma": -1})]).validate()
        Traceback (most recent call last):
        ...
        nm_filters.errors.ParameterError: apply_coord_noise_gaussian: parameter 'sigma': -1.0 is out of range; expected > 0
        """
        missing = self.missing_filters()
        if missing:
            raise UnknownFilterError(missing[0], "unknown filter in the pipeline (neither an nm "
                                     "filter nor a pymeshlab filter)" + registry._did_you_mean(
                                         missing[0], registry.list_filters() + registry.pymeshlab_filter_names()))
        probe = pymeshlab.MeshSet()
        probe.create_sphere(subdiv=1)
        for steps in self.variants.values():
            for step in steps:
                if registry.is_nm_filter(step.filter):
                    if any(isinstance(v, (Percent, Absolute)) for v in step.params.values()):
                        raise ParameterError(step.filter, "nm filters take lengths through their "
                                             "'unit' parameter, not percent()/absolute()")
                    registry.get_spec(step.filter).resolve(step.params)
                else:
                    pymeshlab_params.check_parameters(step.filter, step.params)
                    _pymeshlab_values(probe, step, pymeshlab_arguments(step.params))

    def apply(self, ms, variant: str = "", *, key: object = "", defaults: Mapping | None = None) -> list[dict]:
        """Run one variant on the current mesh of ``ms`` in place.

        The whole pipeline is validated first (:meth:`validate`); a step that then refuses
        this particular mesh raises, leaving the steps before it applied.

        Parameters
        ----------
        ms : pymeshlab.MeshSet
        variant : str
            Which chain (``""`` for a plain chain).
        key : object
            The mesh's identity for seed derivation (the batch runner passes the SHA-256 of
            the input file).
        defaults : mapping, optional
            :func:`pymeshlab_defaults` of this pipeline's pymeshlab filters (computed when
            not given).

        Returns
        -------
        list of dict
            One record per step: ``index``, ``filter``, ``kind`` (``nm``/``pymeshlab``),
            ``seed`` (None for a step without randomness) and, for pymeshlab steps,
            ``resolved`` (every parameter as pymeshlab used it, lengths in mesh units).
        """
        if variant not in self.variants:
            raise ParameterError("pipeline", f"unknown variant {variant!r}; the pipeline has "
                                 + ", ".join(repr(v) for v in self.variants), "variant")
        self.validate()  # nothing runs when any step is wrong
        if defaults is None:
            defaults = pymeshlab_defaults([f for f in self.filters() if not registry.is_nm_filter(f)])
        done = []
        for index, step in enumerate(self.variants[variant]):
            seed = child_seed(self.seed, key, variant, index)
            params = pymeshlab_arguments(step.params)
            record = {"index": index, "filter": step.filter}
            if registry.is_nm_filter(step.filter):
                record["kind"] = "nm"
                if registry.get_spec(step.filter).random:
                    params.setdefault("seed", seed)
                record["seed"] = params.get("seed")
            else:
                record["kind"] = "pymeshlab"
                declared = pymeshlab_params.declared_parameters(step.filter)
                seed_param = next((p for p in _SEED_PARAMS if p in declared), None)
                if seed_param:
                    if seed_param not in params:
                        params[seed_param] = seed % (2**31 - 1) + 1  # never 0 (time-seeded)
                    elif not params[seed_param]:
                        raise ParameterError(step.filter, "0 makes pymeshlab seed from the clock; "
                                             "leave it out to get a derived seed", seed_param)
                for name, value in pristine_defaults.arguments(defaults.get(step.filter, {})).items():
                    params.setdefault(name, value)
                values = _pymeshlab_values(ms, step, params)
                record["seed"] = params.get(seed_param) if seed_param else None
                record["resolved"] = pymeshlab_params.plain(values)
            registry.apply_filter(ms, step.filter, **params)
            done.append(record)
        return done


def pymeshlab_defaults(filters: Iterable[str]) -> dict:
    """pymeshlab's pristine default parameters of ``filters``, as plain data.

    From the table shipped for the installed pymeshlab (:mod:`nm_filters.pristine_defaults`:
    the same in every process; a length is ``{"percent": p}``, resolved on each mesh; a
    parameter whose default depends on the mesh in another way is left out, pymeshlab computes
    it on the mesh). With a pymeshlab version that has no table, a warning and a fresh process.

    Examples
    --------
    >>> pymeshlab_defaults(["meshing_isotropic_explicit_remeshing"])[
    ...     "meshing_isotropic_explicit_remeshing"]["targetlen"]
    {'percent': 1.0}
    """
    return pristine_defaults.defaults(filters)


def pymeshlab_arguments(params: Mapping) -> dict:
    """Step parameters as a filter call takes them: lengths as pymeshlab values, tuples as lists.

    Examples
    --------
    >>> pymeshlab_arguments({"iterations": 2, "axis": (1, 0, 0)})
    {'iterations': 2, 'axis': [1, 0, 0]}
    """
    return {k: v.to_pymeshlab() if isinstance(v, (Percent, Absolute)) else
            (list(v) if isinstance(v, tuple) else v) for k, v in params.items()}


def _pymeshlab_values(ms, step: Step, params: dict) -> dict:
    try:
        return ms.filter_parameter_values(step.filter, **params)
    except pymeshlab.PyMeshLabException as error:
        raise ParameterError(step.filter, str(error).strip(), "params") from None

