"""The filter registry: one entry per nm filter, the single source for the CLI's
choices, the docs catalogue and the registry-wide tests.

A filter is written as a plain implementation ``impl(ms, *, rng, **params)`` and
registered with :func:`register`, which returns the public function: it validates
every parameter and the MeshSet before the implementation touches anything,
stamps the ground-truth attributes, resolves the seed and records what was done
(see :mod:`nm_filters.records`).

The package, one module a job: :mod:`.parameters` (parameter types),
:mod:`.docstrings` (generated docstring sections), :mod:`.catalogue` (registering
and looking up the nm filters), :mod:`.pymeshlab_filters` (:func:`apply_filter`,
pymeshlab's own filters and :func:`install`).
"""

from __future__ import annotations

from ..errors import suggest
from .parameters import (
    Bool, Choice, Float, Int, Param, Point, Seed, Subset, _did_you_mean, parse_param, parse_params,
)
from .docstrings import parameters_section, shared_text, with_parameters_section
from .catalogue import (
    FILTER_PACKAGE, FilterSpec, GENERATED_MESHES, Levels, NOISE_ROLES, ROLES, _FILTERS,
    filter_info, get_spec, implementation_call, is_nm_filter, list_filters, register, specs,
)
from .pymeshlab_filters import apply_filter, install, pymeshlab_filter_names, uninstall

__all__ = [
    "Param", "Float", "Int", "Bool", "Choice", "Subset", "Seed", "Point",
    "FilterSpec", "register", "list_filters", "specs", "is_nm_filter", "filter_info", "get_spec",
    "apply_filter", "install", "uninstall", "suggest", "pymeshlab_filter_names", "implementation_call",
    "parse_param", "parse_params", "ROLES", "NOISE_ROLES", "Levels", "GENERATED_MESHES", "shared_text",
]
