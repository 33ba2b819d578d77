"""Modules imported at their first use, so that ``import nm_filters`` stays light; the
versions of installed packages, read without importing them.

scipy and the heavier kernels cost more to import than pymeshlab itself; a module that
needs one of them only inside its functions holds it as a :func:`lazy_import` object,
which imports the real module the first time one of its attributes is read.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import itertools
import re
from pathlib import Path
from types import ModuleType

__all__ = ["lazy_import", "installed_version"]


class _LazyModule:
    """Stands for the module ``name`` and imports it at the first attribute access."""

    def __init__(self, name: str):
        self._name = name

    def __getattr__(self, attribute: str):
        return getattr(self._module(), attribute)

    def _module(self) -> ModuleType:
        return importlib.import_module(self._name)

    def __repr__(self) -> str:
        return f"<lazy module {self._name!r}>"


def lazy_import(name: str) -> _LazyModule:
    """A stand-in for the module ``name`` that imports it when an attribute is first read.

    Parameters
    ----------
    name : str
        Absolute module name, e.g. ``"scipy.sparse"``.

    Examples
    --------
    >>> import sys
    >>> fractions = lazy_import("fractions")
    >>> fractions.Fraction(1, 3)
    Fraction(1, 3)
    >>> "fractions" in sys.modules
    True
    """
    return _LazyModule(name)


def installed_version(name: str) -> str:
    """The installed version of the distribution that provides the top-level package ``name``
    (``"unknown"`` when none does), without importing the package.

    Read from the ``Version:`` line of the wheel's ``<name>-<version>.dist-info/METADATA``
    beside the package (the usual layout; its ``Name:`` must be ``name``);
    ``importlib.metadata`` (whose import alone costs ≈ 15 ms of every one-mesh command)
    only where that is not found.

    Examples
    --------
    >>> import numpy as np
    >>> installed_version("numpy") == np.__version__, installed_version("no_such_package")
    (True, 'unknown')
    """
    spec = importlib.util.find_spec(name)
    found = list(Path(spec.origin).parent.parent.glob(f"{name}-*.dist-info/METADATA")) \
        if spec is not None and spec.origin else []
    if len(found) == 1:
        fields = {}
        with contextlib.suppress(OSError), open(found[0], encoding="utf-8") as handle:
            for line in itertools.islice(handle, 32):   # Metadata-Version, Name, Version, ...
                key, _, value = line.partition(":")
                fields.setdefault(key, value.strip())
        if re.sub(r"[-_.]+", "_", fields.get("Name", "")).lower() == name.lower() and fields.get("Version"):
            return fields["Version"]
    from importlib import metadata
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "unknown"
