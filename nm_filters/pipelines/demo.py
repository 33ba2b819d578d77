"""The demo: the paper's dataset and topological holes made from pymeshlab's bundled
bunny (no downloads), with pictures.

It runs ``meshlab_scripts/paper_table1.py`` (9 noisy meshes),
``meshlab_scripts/topology_holes.py`` (5 meshes with holes) and ``every_filter`` (each
registered filter once, with its defaults: it grows with the registry) through the batch
runner, so the folder it writes is a small real dataset: outputs, JSON sidecars, ``.npz``
ground truth and ``manifest.jsonl`` per pipeline.

By default the input is a light bunny: pymeshlab's bundled bunny (56 k faces) decimated
to :data:`LIGHT_FACES` faces by pymeshlab's quadric edge collapse, written as
``input/bunny.ply`` (the clean mesh of every output; the decimation is deterministic).
The folder then takes 34 MB instead of 155 MB for the full bunny
(``run_demo(mesh=BUNNY)``, ``nm-filters demo --full``), and the noise is easier to see in
the pictures.

With matplotlib (the ``render`` extra) it also draws ``paper_table1.png`` (one row per
distribution, the clean bunny first, then the outputs by increasing parameter) and
``topology_holes.png`` (the clean bunny with each output's removed faces in red, each
panel from the view that shows most of them, with a legend).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pymeshlab

from ..lazy import lazy_import
from .pipeline import Pipeline, Step
from ..progress import Steps
from ..registry import list_filters
from ..samples import sample_mesh

# the batch runner and the pipeline files: imported when the demo runs, not for `nm-filters --help`
batch = lazy_import("nm_filters.pipelines.batch")
pipeline_files = lazy_import("nm_filters.pipelines.pipeline_files")

__all__ = ["BUNNY", "LIGHT_FACES", "DEMO_PIPELINES", "every_filter_pipeline", "light_bunny", "run_demo",
           "render_demo", "noise_panels", "describe"]

BUNNY = Path(sample_mesh("bunny"))
LIGHT_FACES = 12_000
DEMO_PIPELINES = ("paper_table1", "topology_holes")
DEMO_SEED = 2024
_PANEL = {"width": 360, "height": 330}
_NOT_SHOWN = ("direction", "unit")   # parameters every paper_table1 variant shares


def every_filter_pipeline(seed: int = DEMO_SEED) -> Pipeline:
    """A pipeline with one variant per registered filter: that filter alone, with its defaults.

    Examples
    --------
    >>> pipeline = every_filter_pipeline()
    >>> "apply_coord_noise_gaussian" in pipeline.variants
    True
    """
    return Pipeline(name="every_filter", description="every registered filter once, with its defaults",
                    seed=seed, variants={name: [Step(name, {})] for name in list_filters()})


def light_bunny(output_dir) -> Path:
    """``output_dir/input/bunny.ply``: the bundled bunny decimated to :data:`LIGHT_FACES` faces.

    Made once (an existing file is kept, so a rerun finds the same input and skips its
    outputs) by ``meshing_decimation_quadric_edge_collapse`` with every parameter given
    (pymeshlab remembers some between calls), keeping the topology: still closed and
    two-manifold.

    Examples
    --------
    >>> import tempfile
    >>> ms = pymeshlab.MeshSet(); ms.load_new_mesh(str(light_bunny(tempfile.mkdtemp())))
    >>> ms.current_mesh().face_number()
    12000
    """
    path = Path(output_dir) / "input" / "bunny.ply"
    if path.is_file():
        return path
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(BUNNY))
    ms.meshing_decimation_quadric_edge_collapse(
        targetfacenum=LIGHT_FACES, targetperc=0.0, qualitythr=0.3, preserveboundary=False,
        boundaryweight=1.0, preservenormal=True, preservetopology=True, optimalplacement=True,
        planarquadric=False, planarweight=0.001, qualityweight=False, autoclean=True, selected=False)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(".bunny.partial.ply")
    ms.save_current_mesh(str(partial), save_vertex_normal=False)
    partial.replace(path)
    return path


def run_demo(output_dir="nm-demo", *, mesh=None, seed: int = DEMO_SEED, jobs: int = 1,
             pictures: bool = True, show_progress: bool = True) -> dict:
    """Make the demo dataset: each of :data:`DEMO_PIPELINES` and ``every_filter`` on ``mesh``.

    Parameters
    ----------
    output_dir : path
        Gets one folder per pipeline (``paper_table1/``, ``topology_holes/``,
        ``every_filter/``) and the PNGs (and ``input/bunny.ply`` for the light bunny).
    mesh : path, optional
        Input mesh; default: :func:`light_bunny` (:data:`BUNNY` is the full-resolution one).
    seed : int
        The pipelines' seed.
    jobs : int
        Worker processes.
    pictures : bool
        Draw the PNGs (skipped with a note when matplotlib is missing).
    show_progress : bool
        Progress bars on stderr.

    Returns
    -------
    dict
        Pipeline name -> :class:`~nm_filters.pipelines.batch.BatchSummary`, plus ``"pictures"``: the
        PNG paths written.

    Examples
    --------
    >>> import tempfile
    >>> result = run_demo(tempfile.mkdtemp(), show_progress=False)  # doctest: +SKIP
    """
    output_dir = Path(output_dir)
    mesh = light_bunny(output_dir) if mesh is None else Path(mesh)
    result = {}
    for name in DEMO_PIPELINES:
        pipeline = pipeline_files.load_pipeline(name)
        missing = pipeline.missing_filters()
        if missing:
            result[name] = batch.BatchSummary(failures=[("", "filters not available: " + ", ".join(missing))])
            continue
        result[name] = batch.run_batch(pipeline, [mesh], output_dir / name, jobs=jobs, seed=seed,
                                 show_progress=show_progress)
    result["every_filter"] = batch.run_batch(every_filter_pipeline(seed), [mesh], output_dir / "every_filter",
                                       jobs=jobs, seed=seed, show_progress=show_progress)
    result["pictures"] = render_demo(output_dir, mesh, show_progress=show_progress) if pictures else []
    return result


def render_demo(output_dir, mesh=None, *, show_progress: bool = False) -> list[Path]:
    """Draw the demo's pictures from the folders :func:`run_demo` wrote; [] without matplotlib.

    ``mesh`` is the clean input (default: the light bunny in ``output_dir``);
    ``show_progress`` tells each picture on stderr.

    Examples
    --------
    >>> import tempfile
    >>> render_demo(tempfile.mkdtemp())  # nothing made yet, nothing drawn
    []
    """
    try:
        from ..evaluation import render
    except ImportError:
        return []
    output_dir = Path(output_dir)
    written = []
    with Steps(len(DEMO_PIPELINES), desc="demo: pictures", enabled=show_progress) as steps:
        for name in DEMO_PIPELINES:
            steps(f"{name}.png")
            folder = output_dir / name
            rows = [r for r in batch.read_manifest(folder).values() if r["status"] == "done"]
            if not rows:
                continue
            clean_path = Path(mesh) if mesh is not None else light_bunny(output_dir)
            png = output_dir / f"{name}.png"
            draw = _draw_holes if name == "topology_holes" else _draw_noise
            draw(render, pipeline_files.load_pipeline(name), rows, folder, clean_path, png)
            written.append(png)
    return written


def _step_parameters(pipeline: Pipeline, variant: str) -> tuple[str, dict]:
    step = pipeline.variants[variant][0]
    return step.filter, {k: v for k, v in step.params.items() if k not in _NOT_SHOWN}


def noise_panels(pipeline: Pipeline, rows, folder, clean_path) -> tuple[list, list, int]:
    """The panels of ``paper_table1.png``: (meshes, titles, columns).

    One row per filter, in the pipeline's order: the clean mesh, then the filter's outputs
    by increasing parameter values (rate 4, 7, 10 — not the alphabetical rate10, rate4).
    """
    by_filter: dict = {}
    for row in rows:
        filter_name, params = _step_parameters(pipeline, row["variant"])
        by_filter.setdefault(filter_name, []).append((tuple(params.values()), params, row))
    meshes, titles = [], []
    for filter_name, entries in by_filter.items():   # filters in the pipeline's own order
        meshes.append(clean_path)
        titles.append("clean")
        law = filter_name.removeprefix("apply_coord_noise_").replace("_", " ")
        for _, params, row in sorted(entries, key=lambda e: e[0]):
            meshes.append(Path(folder) / row["output"])
            titles.append(f"{law}: " + ", ".join(f"{k} {v:g}" for k, v in params.items()))
    return meshes, titles, 1 + max(len(entries) for entries in by_filter.values())


def _draw_noise(render, pipeline, rows, folder, clean_path, png) -> None:
    meshes, titles, columns = noise_panels(pipeline, rows, folder, clean_path)
    render.render_meshes(meshes, png, titles=titles, columns=columns, same_frame=True, **_PANEL,
                         caption="node noise along the vertex normals; parameters in units of ℓ, the mean "
                                 "edge length of the clean mesh (Noisemaker 3D, Table 1); one scale for all")


def _draw_holes(render, pipeline, rows, folder, clean_path, png) -> None:
    """The clean mesh with each output's removed faces in red, each from its best view."""
    order = {variant: i for i, variant in enumerate(pipeline.variants)}
    rows = sorted(rows, key=lambda r: order.get(r["variant"], len(order)))
    clean = pymeshlab.MeshSet()
    clean.load_new_mesh(str(clean_path))
    V, F = clean.current_mesh().vertex_matrix(), clean.current_mesh().face_matrix()
    removed = [_removed_faces(folder / r["output"]) for r in rows]
    views = [render.best_view(V, F, mask) for mask in removed]
    titles = [f"{r['variant'].replace('_', ' ')}: {100 * mask.mean():.1f} % of faces"
              for r, mask in zip(rows, removed)]
    legend = [("removed by the filter", render.HIGHLIGHT_COLOR), ("kept (the clean mesh)", render.BASE_COLOR)]
    colours = [np.where(mask[:, None], render.HIGHLIGHT_COLOR, render.BASE_COLOR) for mask in removed]
    render.render_meshes([clean] * len(rows), png, titles=titles, face_colors=colours, views=views,
                         legend=legend, **_PANEL,
                         caption="drawn on the clean mesh, each panel seen from where most of its removed "
                                 "faces show")


def _removed_faces(output: Path) -> np.ndarray:
    with np.load(output.with_name(output.name + ".npz")) as truth:
        return truth["removed_faces"].astype(bool)


def describe(result: dict) -> str:
    """A few lines saying what :func:`run_demo` made.

    Examples
    --------
    >>> print(describe({"paper_table1": batch.BatchSummary(done=9), "pictures": []}))
    paper_table1: 9 done, 0 skipped, 0 failed in 0.0 s
    """
    lines = [f"{name}: {summary}" for name, summary in result.items() if name != "pictures"]
    lines += [f"picture: {p}" for p in result.get("pictures", [])]
    return "\n".join(lines)
