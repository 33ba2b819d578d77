"""A ``compute_selection_*`` filter and its ``meshing_remove_*`` twin, declared once.

Topological and patch noise come in pairs: one filter only selects what the other removes,
with the same draws for the same seed. The pair is declared with :func:`register_pair` on
one function that *chooses* — it validates, draws and returns a boolean mask over the
vertices or the faces of the current mesh, with the facts to record — and the two filters
are derived from it: the selection writes the mask as the mesh's selection, the removal
removes the chosen elements. All of it is written against a target
(:mod:`nm_filters.filters._targets`): on a MeshSet, the removal goes through pymeshlab
(:func:`nm_filters.meshset.remove_vertices` / ``remove_selected_faces``). Both have the same
parameters, checks and severity-free declaration; only their docstrings differ.
"""

from __future__ import annotations

from typing import Callable, Iterable

import numpy as np

from ..registry import Param
from ._targets import register_on_target

__all__ = ["register_pair", "ELEMENTS"]

#: what a pair chooses: ``vertex`` (a removal takes the faces touching them too) or ``face``
ELEMENTS = ("vertex", "face")


def _select(mesh, element: str, mask: np.ndarray, *, clear_vertex_selection: bool) -> None:
    if element == "vertex":
        mesh.select_vertices(mask)
    else:
        mesh.select_faces(mask, clear_vertex_selection)


def _remove(mesh, element: str, mask: np.ndarray) -> dict:
    before = mesh.counts()
    if element == "vertex":
        mesh.remove_vertices(mask)
    else:
        mesh.remove_faces(mask)
    after = mesh.counts()
    return {"removed_vertices": before[0] - after[0], "removed_faces": before[1] - after[1]}


def register_pair(choose: Callable, select: str, remove: str, *, element: str, category: str,
                  params: Iterable[Param], levels: dict, select_doc: str, remove_doc: str,
                  requires_faces: bool = True, checks: Iterable[Callable] = (),
                  clear_vertex_selection: bool = True, record_removed: bool = True):
    """Register the selection filter ``select`` and its removal twin ``remove``, both made
    from one chooser.

    Parameters
    ----------
    choose : callable
        ``choose(mesh, filter_name, **params) -> (mask, info)``, on a target ``mesh``
        (:mod:`nm_filters.filters._targets`): validates (naming ``filter_name`` in its errors), draws,
        and returns the boolean mask of the chosen vertices or faces and the facts to record.
        It may write only what the selection filter writes anyway (the face selection, for
        example).
    select, remove : str
        The two filter names (``compute_selection_*``, ``meshing_remove_*``).
    element : {'vertex', 'face'}
        What the mask marks. A vertex selection also selects the faces touching the chosen
        vertices (those the removal deletes); their removal takes those faces too.
    category : str
    params : iterable of Param
        Shared by both filters; a random pair declares :func:`~nm_filters.registry.Seed`
        and ``choose`` receives ``rng``.
    levels : dict
        The removal's five severity levels (:func:`~nm_filters.registry.Levels`); the
        selection (role ``selection``) has none, the removal has role ``removal``.
    select_doc, remove_doc : str
        The docstrings of the two filters (the registry adds their Parameters section).
    requires_faces, checks
        As for :func:`~nm_filters.registry.register`.
    clear_vertex_selection : bool
        For ``element='face'``: whether the selection filter clears the vertex selection
        (topological noise) or leaves it as it is (patch noise).
    record_removed : bool
        Whether the removal records ``removed_vertices`` and ``removed_faces``. When False,
        an empty choice leaves the mesh untouched.

    Returns
    -------
    (callable, callable)
        The public selection and removal filters.

    Examples
    --------
    >>> from nm_filters.registry import Levels, Seed
    >>> def _every_face(mesh, filter_name, *, rng):
    ...     return np.ones(mesh.counts()[1], dtype=bool), {}
    >>> select, remove = register_pair(
    ...     _every_face, "compute_selection_example_faces", "meshing_remove_example_faces",
    ...     element="face", category="example", params=[Seed()], levels=Levels(),
    ...     select_doc="Select every face (an example).", remove_doc="Remove every face (an example).")
    """
    if element not in ELEMENTS:
        raise ValueError(f"element must be one of {ELEMENTS}, got {element!r}")
    params, checks = tuple(params), tuple(checks)

    def select_impl(mesh, **call):
        mask, info = choose(mesh, select, **call)
        _select(mesh, element, mask, clear_vertex_selection=clear_vertex_selection)
        return info

    def remove_impl(mesh, **call):
        mask, info = choose(mesh, remove, **call)
        if record_removed:
            info.update(_remove(mesh, element, mask))
        elif mask.any():
            _remove(mesh, element, mask)
        return info

    public = []
    for name, impl, doc, role, table in ((select, select_impl, select_doc, "selection", None),
                                         (remove, remove_impl, remove_doc, "removal", levels)):
        impl.__doc__ = doc
        impl.__module__ = choose.__module__
        public.append(register_on_target(name, category=category, role=role, params=params, levels=table,
                                         requires_faces=requires_faces, checks=checks)(impl))
    return tuple(public)
