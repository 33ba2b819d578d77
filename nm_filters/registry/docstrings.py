"""The generated parts of a filter's docstring: the numpydoc Parameters and Returns
sections made from its declarations (:func:`parameters_section`,
:func:`with_parameters_section`) and text shared between docstrings (:func:`shared_text`).
"""

from __future__ import annotations

import inspect
import re
from typing import Callable, Iterable

from .parameters import Param


_SECTION = re.compile(r"^(Raises|Warns|See Also|Notes|References|Examples)\n-+$", re.M)


def parameters_section(params: Iterable[Param]) -> str:
    """The numpydoc Parameters and Returns sections of a filter, made from its declarations.

    Examples
    --------
    >>> from nm_filters.registry import Float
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
