"""Filters of MeshLab 1.2–2016.12 (meshlabserver's era) in ``.mlx`` scripts, run as today's
pymeshlab filters.

:func:`legacy_step` turns one old ``<filter>`` element into a :class:`~nm_filters.pipelines.pipeline.Step`
of today's filter with today's parameter names and values, after a
:class:`LegacyFilterWarning` naming today's filter; the table is
:data:`nm_filters.pipelines.legacy_table.ROWS` (see there for its columns). Old parameter values are read
as their old type: ``RichAbsPerc`` lengths as :mod:`nm_filters.pipelines.mlx` reads them,
``RichDynamicFloat`` as a plain number, booleans as ``true``/``false`` (or ``1``/``0``), an
enumeration by its OLD index, mapped to today's value by name. An old filter without a
faithful successor is refused in one line naming the nearest one; nothing runs.

Examples
--------
>>> import warnings
>>> import xml.etree.ElementTree as ET
>>> from nm_filters.pipelines.mlx import _read_value, python_filter_name
>>> element = ET.fromstring('<filter name="Remove Duplicated Vertex"/>')
>>> with warnings.catch_warnings(record=True) as seen:
...     warnings.simplefilter("always")
...     legacy_step(element, "relative", read_value=_read_value, todays_name=python_filter_name)[0].filter
'meshing_remove_duplicate_vertices'
>>> str(seen[0].message)
"Remove Duplicated Vertex: a MeshLab 1.2–1.3.3 filter name; runs as pymeshlab's 'meshing_remove_duplicate_vertices'"
"""

from __future__ import annotations

import keyword
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from functools import lru_cache

from ..errors import NMFilterWarning, ParameterError, UnknownFilterError, suggest, warn
from .legacy_table import ROWS

__all__ = ["LegacyFilter", "LegacyFilterWarning", "legacy_filters", "legacy_step", "unknown_filter_hint"]

# the .mlx types an old script may give a parameter of each declared type
_SAME_TYPES = {"Float": {"Float", "DynamicFloat"}, "DynamicFloat": {"Float", "DynamicFloat"},
               "Point3f": {"Point3f", "Position", "Direction"}, "Enum": {"Enum", "Int"}}


class LegacyFilterWarning(NMFilterWarning, DeprecationWarning):
    """An ``.mlx`` script names a filter as MeshLab 1.2–2016.12 did; the message names today's."""


@dataclass(frozen=True)
class LegacyFilter:
    """One old filter: ``name`` (MeshLab's GUI name then), ``filter`` (today's pymeshlab filter,
    None when refused or dropped), ``group``, ``versions``, ``params`` (old name → (old type,
    today's name)) and the columns of :mod:`nm_filters.pipelines.legacy_table`."""

    name: str
    filter: str | None
    group: str
    versions: str
    params: dict = field(default_factory=dict)
    enums: dict = field(default_factory=dict)
    when: dict = field(default_factory=dict)
    fixed: dict = field(default_factory=dict)
    absolute: tuple = ()
    same: bool = False
    drop: str = ""
    refuse: str = ""
    note: str = ""

    @property
    def kind(self) -> str:
        """``same``, ``mapped``, ``dropped`` or ``refused``."""
        return ("refused" if self.refuse else "dropped" if self.drop else
                "same" if self.same else "mapped")


def _params(spec: str) -> dict:
    out = {}
    for word in spec.split():
        name, _, rest = word.partition(":")
        kind, _, today = rest.partition("=")
        out[name] = (kind, today or name.lower())
    return out


@lru_cache(maxsize=1)
def legacy_filters() -> dict:
    """The table as :class:`LegacyFilter` by old name.

    Examples
    --------
    >>> legacy_filters()["Transform: Scale"].params["ToAll"]
    ('Bool', 'alllayers')
    """
    table = {}
    for name, today, group, versions, spec in ROWS:
        spec = dict(spec)
        table[name] = LegacyFilter(name, today, group, versions, params=_params(spec.pop("params", "")), **spec)
    return table


def unknown_filter_hint(gui_name: str) -> str:
    """``"; did you mean 'X'?"`` for a name close to one of the table (the closest), else ``""``.

    Examples
    --------
    >>> unknown_filter_hint("Butterfly Subdivision Surface")
    "; did you mean 'Butterfly Subdivision Surfaces'?"
    """
    close = suggest(gui_name, legacy_filters())
    return f"; did you mean {close[0]!r}?" if close else ""


def _enum(entry: LegacyFilter, name: str, param: ET.Element, index: int):
    """Today's value of an old enumeration: by the script's own label when it has one
    (``enum_valN``), else by the old index."""
    pairs = [(text.partition("=")[0], text.partition("=")[2] or text) for text in entry.enums[name]]
    label = param.get(f"enum_val{index}")
    if label is not None:
        return next((today for old, today in pairs if label in (old, today)), label)
    if not 0 <= index < len(pairs):
        raise ParameterError(entry.name, f"enumeration index {index} out of range; MeshLab's values were "
                             + ", ".join(f"{i} = {old}" for i, (old, _) in enumerate(pairs)), name)
    return pairs[index][1]


def _value(entry: LegacyFilter, param: ET.Element, lengths: str, current: bool, read_value):
    """(old name, today's name, value, converted) of one ``<Param>`` of an old filter."""
    from ..pymeshlab_params import declared_parameters
    name = param.get("name", "")
    match = next((k for k in entry.params if k.lower() == name.lower()), None)
    if match is None:
        if current and name.lower() in declared_parameters(entry.filter):  # today's own parameter
            return name, name.lower(), read_value(entry.filter, param, lengths), False
        close = suggest(name, entry.params)
        raise ParameterError(entry.name, "not a parameter of this MeshLab filter; " + (
            "did you mean " + " or ".join(repr(c) for c in close) + "?" if close else
            "it takes " + (", ".join(entry.params) or "no parameters")), name)
    kind, today = entry.params[match]
    given = (param.get("type") or "Rich" + kind).removeprefix("Rich")
    if given not in _SAME_TYPES.get(kind, {kind}):
        raise ParameterError(entry.name, f"declared {given!r} in the script; MeshLab declared it Rich{kind}", match)
    # pymeshlab's own rename of a Python keyword (lambda → lambda_) is no old convention
    renamed = today != match.lower() and not (keyword.iskeyword(match.lower()) and today == match.lower() + "_")
    number = read_value(entry.name, ET.Element("Param", dict(param.attrib, type="Rich" + kind)),
                         "absolute" if match in entry.absolute else lengths)
    if kind == "Enum" and match in entry.enums:
        converted = _enum(entry, match, param, number)
        label = param.get(f"enum_val{number}")
        return match, today, converted, renamed or label is None or label != converted
    return match, today, number, renamed or match in entry.absolute


def legacy_step(element: ET.Element, lengths: str, *, read_value, todays_name):
    """Today's steps for an old ``<filter>`` element, or None when the name is not an old one
    (or reads as it is today).

    Parameters
    ----------
    element : xml.etree.ElementTree.Element
        A ``<filter name=... >`` element with its ``<Param>`` children.
    lengths : {'relative', 'absolute'}
        How ``RichAbsPerc`` lengths come back (see :func:`nm_filters.pipelines.mlx.load_mlx`).
    read_value : callable
        ``read_value(filter_name, param_element, lengths)``, the ``.mlx`` reader's value of a
        ``<Param>`` (:mod:`nm_filters.pipelines.mlx` passes its own, which imports this module).
    todays_name : callable
        The pymeshlab filter a GUI name reads as today, or None
        (:func:`nm_filters.pipelines.mlx.python_filter_name`).

    Returns
    -------
    list of Step or None
        One :class:`~nm_filters.pipelines.pipeline.Step`, or none for an old filter that does nothing in
        pymeshlab (a warning says so).

    Raises
    ------
    UnknownFilterError
        For an old filter without a faithful successor (the message names the nearest one).
    ParameterError
        For a parameter the old filter did not take, a value of the wrong type, or a value
        without a counterpart today.
    """
    from .pipeline import Step
    entry = legacy_filters().get(element.get("name", ""))
    if entry is None:
        return None
    if entry.same:   # read as today; a name whose meaning changed says so
        if entry.note:
            warn(entry.name, f"the name of a MeshLab {entry.versions} filter runs today's {entry.filter!r}: "
                 f"{entry.note}", category=LegacyFilterWarning)
        return None
    if entry.refuse:
        raise UnknownFilterError(entry.name, f"MeshLab {entry.versions} filter without a faithful successor: "
                                 f"{entry.refuse}; nothing was run")
    if entry.drop:
        warn(entry.name, f"a MeshLab {entry.versions} filter; dropped: {entry.drop}", category=LegacyFilterWarning)
        return []
    current = todays_name(entry.name) == entry.filter   # today's name too (a today's script?)
    params, converted = dict(entry.fixed), bool(entry.fixed) or not current
    for param in element:
        if param.tag != "Param":
            continue
        old, today, value, changed = _value(entry, param, lengths, current, read_value)
        converted |= changed or old in entry.when
        if old in entry.when:
            if value not in entry.when[old]:
                raise ParameterError(entry.name, f"{value!r} has no counterpart in today's {entry.filter!r} "
                                     f"({entry.note or 'the parameter is gone'})", old)
            params.update(entry.when[old][value])
        else:
            params[today] = value
    if converted:
        message = (f"a MeshLab {entry.versions} filter" + ("" if current else " name")
                   + f"; runs as pymeshlab's {entry.filter!r}" + (f" ({entry.note})" if entry.note else ""))
        warn(entry.name, message, category=LegacyFilterWarning)
    return [Step(entry.filter, params)]

