"""The site's filter reference, generated from the registry: a page for every filter.

Each page holds the filter's docstring (parameters with defaults, ranges and units, and its
example, all written by the registry), its severity levels, the command line that runs it
and a picture of its effect. The picture replays the nm filter calls of the docstring's
example, with the same parameters, on pymeshlab's bundled cow (a more telling shape than
the example's sphere) and draws the mesh before the filter beside the result: moved
vertices as they are, selected vertices or faces in red, face classes in their colours,
removed faces in red on the mesh before, generated layers as made. ``docs/build.py`` calls
:func:`write`; ``python docs/filter_pages.py DIR`` writes the pages alone.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import numpy as np
import pymeshlab

import nm_filters
from nm_filters import arrays
from nm_filters.evaluation.render import best_view, label_colors, render_meshes, view_rotation

sys.path.insert(0, str(Path(__file__).resolve().parent))
from generate_filters import CATEGORY_TITLES  # noqa: E402

PICTURE_MESH = "cow"
PANEL = {"width": 360, "height": 300}
NVT_CLASSES = ("plane", "edge", "corner", "transitional")
NVT_COLORS = ["#c8ccd8", "#c8ccd8", "#1f77b4", "#d62728", "#ff7f0e"]  # label 0 unused, then the classes


def example_calls(name: str) -> list[tuple[str, dict]]:
    """The nm filter calls of ``name``'s docstring example, in order, as (filter, keywords).

    The picture replays the calls before the first call of ``name`` and then that call.
    """
    lines, code = nm_filters.filter_info(name)["doc"].splitlines(), []
    for line in lines[lines.index("Examples"):]:
        stripped = line.strip()
        if stripped.startswith((">>> ", "... ")):
            code.append(stripped[4:])
    calls = []
    for node in ast.walk(ast.parse("\n".join(code))):
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                and isinstance(node.func.value, ast.Name) and node.func.value.id == "nm_filters"
                and node.func.attr in nm_filters.list_filters()):
            calls.append((node.func.attr, {k.arg: ast.literal_eval(k.value) for k in node.keywords}))
    return sorted(calls, key=lambda call: code_position(code, call[0]))


def code_position(code: list[str], filter_name: str) -> int:
    return next(i for i, line in enumerate(code) if f"nm_filters.{filter_name}(" in line)


def _copy(ms: pymeshlab.MeshSet) -> pymeshlab.MeshSet:
    copy = pymeshlab.MeshSet()
    copy.add_mesh(ms.current_mesh())
    return copy


def picture(name: str, png: Path) -> str:
    """Render ``name``'s effect into ``png``; the caption that says what the panels show."""
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(nm_filters.sample_mesh(PICTURE_MESH))
    calls = example_calls(name)
    first = next(i for i, (filter_name, _) in enumerate(calls) if filter_name == name)
    for filter_name, params in calls[:first]:
        nm_filters.apply_filter(ms, filter_name, **params)
    before, meshes_before = _copy(ms), ms.mesh_number()
    nm_filters.apply_filter(ms, name, **calls[first][1])
    mesh = ms.current_mesh()
    call = f"{name}({', '.join(f'{k}={v!r}' for k, v in calls[first][1].items())})"
    if mesh.face_number() == 0:
        _points_beside(before, mesh.vertex_matrix(), png)
        return f"``{call}`` on pymeshlab's {PICTURE_MESH}: the mesh, and the point cloud the filter made."
    truth = nm_filters.ground_truth(ms)
    titles, colors, legend, damage = ["before", "after"], {}, None, None
    if ms.mesh_number() > meshes_before:
        what = "the mesh, and the layer the filter made"
    elif truth.get("removed_faces") is not None and truth["removed_faces"].any():
        damage = truth["removed_faces"]
        colors["face_colors"] = [label_colors(damage.astype(int)), None]
        titles[0] = f"{int(damage.sum())} faces removed (red)"
        what = "the faces it removes in red on the mesh before, and the result"
    elif mesh.selected_face_number():
        damage = mesh.face_selection_array()
        colors["face_colors"] = [None, label_colors(damage.astype(int))]
        titles[1] = f"{int(damage.sum())} faces selected (red)"
        what = "the mesh, and the faces it selects in red"
    elif mesh.selected_vertex_number():
        selected = mesh.vertex_selection_array()
        damage = selected[mesh.face_matrix()].any(axis=1)
        colors["vertex_colors"] = [None, label_colors(selected.astype(int))]
        titles[1] = f"{int(selected.sum())} vertices selected (red)"
        what = "the mesh, and the vertices it selects in red"
    elif "nvt_class" in truth:
        colors["face_colors"] = [None, label_colors(truth["nvt_class"].astype(int), NVT_COLORS)]
        legend = list(zip(NVT_CLASSES, NVT_COLORS[1:]))
        titles[1] = "face classes"
        what = "the mesh, and the class of every face"
    else:
        what = "the mesh before and after"
    view = best_view(before.current_mesh().vertex_matrix(), before.current_mesh().face_matrix(), damage) \
        if damage is not None else None
    render_meshes([before, ms], png, titles=titles, same_frame=True, legend=legend,
                  views=[view, view] if view else None, **colors, **PANEL)
    return f"``{call}`` on pymeshlab's {PICTURE_MESH}: {what}."


def _points_beside(ms: pymeshlab.MeshSet, points: np.ndarray, png: Path) -> None:
    """The mesh rendered beside a scatter plot of ``points`` seen from the same direction."""
    import matplotlib.pyplot as plt

    rendered = png.with_suffix(".mesh.png")
    render_meshes([ms], rendered, titles=["before"], **PANEL)
    view = view_rotation(35.0, 25.0)  # render_meshes' default view
    seen = (points - ms.current_mesh().vertex_matrix().mean(axis=0)) @ view.T
    dpi = 100
    figure, (left, right) = plt.subplots(1, 2, figsize=(2 * PANEL["width"] / dpi, PANEL["height"] / dpi), dpi=dpi)
    left.imshow(plt.imread(rendered))
    order = np.argsort(seen[:, 2])
    right.scatter(seen[order, 0], seen[order, 1], s=0.5, c=seen[order, 2], cmap="viridis")
    right.set_aspect("equal")
    right.set_title(f"{len(points)} points", fontsize=9)
    for axis in (left, right):
        axis.axis("off")
    figure.tight_layout()
    figure.savefig(png)
    plt.close(figure)
    rendered.unlink()


def page(name: str, image: str | None, caption: str | None) -> str:
    """The reStructuredText of ``name``'s page."""
    info = nm_filters.filter_info(name)
    lines = [name, "=" * len(name), "", f".. currentmodule:: nm_filters", "",
             f"Category: :doc:`{CATEGORY_TITLES.get(info['category'], info['category'])} <index>` "
             f"(``{info['category']}``)" + (" · random: takes ``seed=``" if info["random"] else ""), ""]
    if image:
        lines += [f".. figure:: {image}", f"   :alt: the effect of {name}", "", f"   {caption}", ""]
    lines += [f".. autofunction:: nm_filters.{name}", ""]
    if info["severity"]:
        lines += ["Severity levels", "---------------", "",
                  f"``nm_filters.corrupt(ms, \"{name}\", level)`` applies these parameters "
                  "(:doc:`../../severity`):", "", ".. list-table::", "   :header-rows: 1", "",
                  "   * - level", "     - parameters"]
        for level, params in sorted(info["severity"].items()):
            lines += [f"   * - {level}", "     - " + ", ".join(f"``{k}={v!r}``" for k, v in params.items())]
        lines.append("")
    if info["category"] in arrays.CATEGORIES:
        lines += ["On plain arrays", "---------------", "",
                  f"``nm_filters.arrays.{name}(vertices, faces, ...)`` takes the same parameters and returns "
                  "``vertices, faces, truth`` without a MeshSet (:doc:`../../on_the_fly`).", ""]
    lines += ["Command line", "------------", "", ".. code-block:: bash", "",
              f"   nm-filters describe {name}",
              f"   nm-filters apply {name} in.ply out.ply" + (" --seed 0" if info["random"] else ""), ""]
    return "\n".join(lines)


def index(names: list[str]) -> str:
    """The filter reference's index page: every filter by category, with its summary."""
    lines = ["Filter reference", "================", "",
             "Every registered filter, generated from the registry. Each acts on the current mesh of a "
             "``pymeshlab.MeshSet`` in place and returns the same MeshSet (a ``generate_*`` filter adds "
             "a layer instead); see also the one-page :doc:`catalogue <../../filters>`.", ""]
    infos = [nm_filters.filter_info(n) for n in names]
    order = list(CATEGORY_TITLES)
    for category in sorted({i["category"] for i in infos}, key=lambda c: (order.index(c) if c in order else 99, c)):
        title = CATEGORY_TITLES.get(category, category.title())
        lines += [title, "-" * len(title), "", ".. list-table::", "   :widths: 40 60", ""]
        for info in (i for i in infos if i["category"] == category):
            lines += [f"   * - :doc:`{info['name']}`", f"     - {info['summary']}"]
        lines.append("")
    lines += [".. toctree::", "   :hidden:", ""] + [f"   {n}" for n in names] + [""]
    return "\n".join(lines)


def write(folder: Path, *, pictures: bool = True) -> list[Path]:
    """Write the index and one page per filter (and its picture) into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    names = nm_filters.list_filters()
    written = [folder / "index.rst"]
    written[0].write_text(index(names), encoding="utf-8")
    for name in names:
        image = caption = None
        if pictures:
            (folder / "_images").mkdir(exist_ok=True)
            caption = picture(name, folder / "_images" / f"{name}.png")
            image = f"_images/{name}.png"
        path = folder / f"{name}.rst"
        path.write_text(page(name, image, caption), encoding="utf-8")
        written.append(path)
    return written


if __name__ == "__main__":
    for written in write(Path(sys.argv[1])):
        print(written)
