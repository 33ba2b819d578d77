"""Parameter types of the nm filters: :class:`Param` and its constructors (:func:`Float`,
:func:`Int`, :func:`Bool`, :func:`Choice`, :func:`Subset`, :func:`Point`, :func:`Seed`),
which validate a value, describe it and write its numpydoc entry, and :func:`parse_param` /
:func:`parse_params` for ``key=value`` texts.
"""

from __future__ import annotations

import json
import math
import numbers
import textwrap
from dataclasses import dataclass
from typing import Any, Iterable

import numpy as np

from ..errors import ParameterError, short_repr, suggest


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


def _did_you_mean(word: Any, candidates: Iterable[str]) -> str:
    close = suggest(word, candidates)
    return ("; did you mean " + " or ".join(repr(c) for c in close) + "?") if close else ""
