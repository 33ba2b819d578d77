"""A denoiser robustness benchmark: corruption families × severities × methods, with mCE.

ImageNet-C's protocol for mesh denoisers (``nm-filters benchmark``, :func:`run`):

1. every clean mesh gets every *family* (a noise filter of :func:`nm_filters.corrupt`) at every
   *severity* level, once, on the batch engine (``OUTPUT/noisy/``: each noisy mesh with its
   sidecar, ground truth and recorded seed, ``child_seed(seed, input SHA-256, variant, 0)``);
2. every *method* — ``none`` (the noisy input itself), nm or pymeshlab filters by name with
   ``:param=value`` overrides, external commands — runs on that same noisy mesh, and on the
   clean mesh (severity 0, for the relative mCE); each such row is a task of the batch
   engine (``OUTPUT/rows/``: the row's figures as JSON and its thumbnail), so the rows run
   on worker processes or Dask, a rerun skips finished rows, and a failing method or mesh is
   a failed row while the rest is done;
3. ``results.csv`` (one row per mesh, family, severity and method), ``summary.csv`` (CE per
   family, mCE, relative mCE; :mod:`nm_filters.evaluation.mce`), ``removal.csv`` — plain CSV, their
   columns explained in ``datapackage.json`` beside them (:data:`FIELDS`) —, ``plots/*.png``
   and ``report.html`` (:mod:`nm_filters.evaluation.report`) are written from the rows.

Errors, in the paper's normalisation (:func:`nm_filters.evaluation.metrics.paper_errors`), with D the
diagonal of the *noisy* mesh's minimal oriented bounding box:

* ``angle_deg`` — Eq. 6, mean angle between corresponding face normals, degrees: the error of
  the mCE; undefined (empty) when a method or a family changes the faces;
* ``hausdorff_eq5`` — Eq. 5, mean distance from the result's vertices to the clean surface / D
  (vertices that no face uses are left out of every error, with a warning for a clean mesh
  that has them);
* ``chamfer`` — Eq. 7 on the vertices, both directions' mean squared nearest distances, / D²;
* ``hausdorff_mesh``, ``chamfer_mesh`` — the same two in the mesh's own units (× D, × D²): the
  paper's Eq. 7 figures look like these (docs/denoising_and_metrics.md, "One normalisation");
* ``seconds`` — the method's wall time (0 for ``none``; each filter method first runs once,
  untimed, on a small sphere in every worker, so one-time costs such as loading the denoisers'
  compiled loops are not in a row); the only value that differs between runs.

Removal families (``meshing_remove_*``: faces no longer correspond) take no part in the mCE;
they are reported with ``new_holes`` (boundary loops beyond the clean mesh's) and
``removed_area`` (fraction of the clean area) in ``removal.csv``.

Everything except ``seconds`` is identical with any ``jobs`` and on Dask: the noisy meshes
depend only on the seed and the input's content, the methods only on their input.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import io
import json
import math
import re
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from . import metrics
from ..pipelines.batch import check_executor, find_inputs, manifest_row, read_manifest, run_batch, run_tasks
from ..errors import NMFilterError, ParameterError, warn
from .mce import corruption_errors, mean_errors
from ..pipelines.outputs import file_sha256
from ..pipelines.pipeline import Pipeline, Step, pymeshlab_defaults
from ..registry import get_spec, list_filters
from .render import THUMBNAIL_SIZE
from ..severity import is_removal_filter

__all__ = ["NONE", "ERROR_SCALE", "BenchmarkSummary", "parse_method", "plan_rows", "run_row", "run",
           "read_results", "RESULT_COLUMNS", "FIELDS"]

NONE = "none"
#: angle error (degrees) at the top of the thumbnails' colour scale
ERROR_SCALE = 45.0
RESULT_COLUMNS = ("mesh", "family", "severity", "method", "seed", "angle_deg", "hausdorff_eq5",
                  "chamfer", "hausdorff_mesh", "chamfer_mesh", "new_holes", "removed_area", "seconds",
                  "status", "error")
_ROW_VERSION = 5  # bump when the figures of a row change meaning: reruns then redo every row
#: the data dictionary of the tables: column -> (Table Schema type, meaning); written into
#: ``datapackage.json`` beside them (Frictionless Data), listed in docs/benchmark.md
FIELDS = {
    "mesh": ("string", "the clean input's name (its path relative to a folder given)"),
    "family": ("string", "the corruption family: a noise filter of nm_filters.corrupt"),
    "severity": ("integer", "level 1..5 of the family; 0: the method on the clean mesh (one row, "
                 "repeated under each family in results.csv)"),
    "method": ("string", "'none' (the noisy mesh itself), a filter with its ':param=value' "
               "overrides, or an external command's label"),
    "seed": ("integer", "the seed the noisy mesh was made with (empty at severity 0)"),
    "angle_deg": ("number", "Eq. 6: mean angle between corresponding unit face normals of result and "
                  "clean mesh, degrees; empty when the faces no longer correspond"),
    "hausdorff_eq5": ("number", "Eq. 5: mean distance from the result's vertices (those used by a "
                      "face) to the clean surface / D"),
    "chamfer": ("number", "Eq. 7 on the vertices: mean squared nearest distance both ways / D^2"),
    "hausdorff_mesh": ("number", "hausdorff_eq5 in the mesh's own units (x D)"),
    "chamfer_mesh": ("number", "chamfer in the mesh's own units (x D^2)"),
    "new_holes": ("number", "removal families: boundary loops beyond the clean mesh's"),
    "removed_area": ("number", "removal families: the clean area the result lacks, as a fraction "
                     "(hole filling brings it towards 0; a smoother's shrinkage counts too)"),
    "seconds": ("number", "wall time of the method alone (after one untimed run of each filter method "
                "per worker, so that one-time start-up costs are not in a row); 0 for 'none'"),
    "status": ("string", "'done' or 'failed'"),
    "error": ("string", "why a failed row failed"),
    "CE_<family>": ("number", "corruption error of the family: 100 * sum_s E(method, f, s) / "
                    "sum_s E(baseline, f, s); empty: undefined"),
    "mCE": ("number", "mean of the CE over the node-noise families"),
    "relative_mCE": ("number", "mean over the families of 100 * sum_s (E(method, f, s) - E(method, f, 0)) "
                     "/ sum_s (E(baseline, f, s) - E(baseline, f, 0))"),
}
_D = "D: diagonal of the minimal oriented bounding box of the noisy mesh (the clean mesh at severity 0)"


@dataclass
class BenchmarkSummary:
    """What a benchmark run did: the rows computed, skipped (done before) and failed, and the
    files written. A severity-0 row (a method on a clean mesh) counts once, although
    ``results.csv`` repeats it under each family.

    Examples
    --------
    >>> print(BenchmarkSummary(done=4, failed=1, failures=[("a / g / 1 / x", "boom")]))
    4 rows done, 0 skipped, 1 failed in 0.0 s
      failed: a / g / 1 / x: boom
    """

    done: int = 0
    skipped: int = 0
    failed: int = 0
    seconds: float = 0.0
    failures: list = field(default_factory=list)
    files: list = field(default_factory=list)

    def __str__(self) -> str:
        text = f"{self.done} rows done, {self.skipped} skipped, {self.failed} failed in {self.seconds:.1f} s"
        return "\n".join([text] + [f"  failed: {what}: {err}" for what, err in self.failures])


def parse_method(text: str) -> dict:
    """A method of the benchmark from its text: ``none``, ``FILTER[:key=value,...]`` or a
    command ``[LABEL=]COMMAND`` (with ``{input}`` and ``{output}``, as ``probe`` has them).

    Returns
    -------
    dict
        ``label`` plus ``filter`` and ``params``, or ``command``; plain data.

    Examples
    --------
    >>> parse_method("apply_coord_laplacian_smoothing:stepsmoothnum=5")["params"]
    {'stepsmoothnum': 5}
    >>> parse_method("none")
    {'label': 'none'}
    """
    from .probe import command_method, parse_call
    text = text.strip()
    if text == NONE:
        return {"label": NONE}
    if "{input}" in text:
        method = command_method(text)
        return {"label": method.label, "command": method.command}
    name, params = parse_call(text)
    return {"label": text, "filter": name, "params": params}


def _slug(text: str) -> str:
    readable = re.sub(r"[^A-Za-z0-9.\-]+", "-", text).strip("-")[:48]
    return f"{readable}-{hashlib.sha256(text.encode('utf-8')).hexdigest()[:8]}"


def _check(families, severities, methods, baseline, seed):
    from ..severity import is_noise_filter, levels
    known = set(list_filters())
    families = list(families)
    if not families:
        raise ParameterError("benchmark", "give at least one family", "families")
    for family in families:
        if family not in known or not is_noise_filter(family):
            raise ParameterError("benchmark", f"family {family!r} is not a noise filter of "
                                 "nm_filters.corrupt (apply_coord_noise_*, meshing_remove_*)", "families")
        levels(family)
    if len(set(families)) != len(families):
        raise ParameterError("benchmark", "a family is given twice", "families")
    severities = list(severities)
    if not severities or any(isinstance(s, bool) or not isinstance(s, int) or not 1 <= s <= 5
                             for s in severities) or len(set(severities)) != len(severities):
        raise ParameterError("benchmark", f"severities must be distinct levels 1..5, got {severities!r}",
                             "severities")
    labels = [m["label"] for m in methods]
    if len(set(labels)) != len(labels):
        raise ParameterError("benchmark", "two methods have the same label", "denoisers")
    if baseline not in labels:
        raise ParameterError("benchmark", f"baseline {baseline!r} is not one of the methods "
                             f"({', '.join(labels)})", "baseline")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ParameterError("benchmark", f"seed must be an int >= 0, got {seed!r}", "seed")
    try:
        import matplotlib  # noqa: F401  (the plots; before anything runs, not after it)
    except ImportError:
        raise NMFilterError("benchmark", "the benchmark's plots need matplotlib: "
                            "pip install 'nm-filters[render]'") from None
    for method in methods:
        if "filter" in method:
            Pipeline.chain([Step(method["filter"], method["params"])]).validate()
    return families, sorted(severities)


def _noise_pipeline(families, severities, seed) -> Pipeline:
    from ..severity import levels
    return Pipeline({f"{family}-{s}": [Step(family, levels(family)[s])] for family in families
                     for s in severities}, seed=seed, name="benchmark noise")


def plan_rows(found, noisy_dir: Path, rows_dir: Path, *, families, severities, methods) -> list[dict]:
    """The row tasks of a benchmark, sorted by output name (plain data for the batch engine).

    ``found`` are the ``(path, name)`` inputs; the noisy meshes are looked up in the manifest
    of ``noisy_dir`` (a noisy mesh that failed makes its rows fail with its error).
    """
    noisy_rows = {(r["input"], r["variant"]): r for r in read_manifest(noisy_dir).values()}
    defaults = pymeshlab_defaults(sorted({m["filter"] for m in methods if "filter" in m}
                                         - set(list_filters())))
    settings = {m["label"]: _settings(m, defaults) for m in methods}
    tasks = []
    for path, name in found:
        any_row = next((r for (n, _), r in noisy_rows.items() if n == name), None)
        clean_sha = any_row["input_sha256"] if any_row else None
        # severity 0, the method on the clean mesh, is one row per method whatever the families
        # (its figures are reported under each family)
        cases = [(None, 0, str(Path(path).resolve()), clean_sha,
                  None if clean_sha else "the clean mesh could not be read", None)]
        for family in families:
            for s in severities:
                row = noisy_rows.get((name, f"{family}-{s}"))
                if row and row["status"] == "done":
                    noisy = noisy_dir / row["output"]
                    sidecar = json.loads((noisy_dir / (row["output"] + ".json")).read_text(encoding="utf-8"))
                    cases.append((family, s, str(noisy), row["files"][row["output"]], None,
                                  sidecar["chain"][0]["seed"]))
                else:
                    error = (row or {}).get("error", "the noisy mesh was not made")
                    cases.append((family, s, None, None, f"noisy mesh: {error}", None))
        for family, s, source, digest, error, seed in cases:
            for method in methods:
                stem = f"{_slug(name)}_{family or 'clean'}_s{s}_{_slug(method['label'])}"
                recipe = hashlib.sha256(json.dumps(
                    {"version": _ROW_VERSION, "method": method, "settings": settings[method["label"]],
                     "clean": clean_sha, "scale": ERROR_SCALE, "size": THUMBNAIL_SIZE},
                    sort_keys=True, default=str).encode("utf-8")).hexdigest()
                # a removal's noisy row also draws the clean mesh from its view (the holes' side)
                clean_picture = [stem + "-clean.png"] if family and is_removal_filter(family) and \
                    method["label"] == NONE else []
                tasks.append({"output": stem + ".json", "files": [stem + ".json", stem + ".png"] + clean_picture,
                              "input_name": name, "input_sha256": digest, "input_error": error,
                              "variant": f"{family or 'clean'}/{s}/{method['label']}", "recipe": recipe,
                              "output_dir": str(rows_dir), "input": source,
                              "clean": str(Path(path).resolve()), "clean_sha256": clean_sha,
                              "mesh": name, "family": family,
                              "severity": s, "seed": seed, "method": method,
                              "holes": family is None or is_removal_filter(family),
                              "pymeshlab_defaults": defaults})
    return sorted(tasks, key=lambda t: t["output"])


def _settings(method: dict, pymeshlab_defaults: dict) -> dict:
    """Every parameter a filter method runs with (its defaults filled in), so that a rerun
    after a change of defaults redoes its rows instead of keeping stale ones."""
    if "filter" not in method:
        return {}
    if method["filter"] in list_filters():
        return get_spec(method["filter"]).resolve(dict(method["params"]))
    return {**pymeshlab_defaults.get(method["filter"], {}), **method["params"]}


def _apply_method(ms, method: dict, key: str, defaults: dict) -> None:
    if "filter" in method:
        Pipeline.chain([Step(method["filter"], method["params"])]).apply(ms, key=key, defaults=defaults)
    elif "command" in method:
        from .probe import Method
        with tempfile.TemporaryDirectory(prefix="nm_bench_") as tmp:
            Method(method["label"], command=method["command"]).apply(ms, Path(tmp))


def _face_angles(result, clean):
    """Per-face angle errors of a result, None when its faces no longer match the clean ones."""
    try:
        return metrics.face_normal_angles(result, clean)
    except NMFilterError:
        return None


_WARMED_UP: set[str] = set()   # the filter methods this worker process has run once


def _warm_up(method: dict, defaults: dict) -> None:
    """Run a filter method once, untimed, on a small sphere: the first call in a worker process
    pays one-time costs (lazy imports, the denoisers' compiled loops: ≈ 0.9 s from their cache,
    ≈ 15 s right after an install) that would otherwise land in one row's ``seconds``. Once per
    method and worker; an external command is not run twice; a failure here is left to the row."""
    import pymeshlab
    key = json.dumps(method, sort_keys=True, default=str)
    if "filter" not in method or key in _WARMED_UP:
        return
    _WARMED_UP.add(key)
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=2)
    try:
        _apply_method(ms, method, "warm-up", defaults)
    except Exception:   # the row itself reports what goes wrong
        pass


@functools.lru_cache(maxsize=64)
def _box_diagonal(path: str, sha256: str) -> float:
    """D of a benchmark input (of the vertices its faces use), computed once per worker process
    for all the methods that see it (the minimal-box search costs about 0.15 s whatever the
    mesh size)."""
    return metrics.obb_diagonal(metrics.referenced(path)[:2])


@functools.lru_cache(maxsize=2)
def _clean_mesh(path: str, sha256: str) -> tuple:
    """``((V, F), hole count, area, unreferenced)`` of a clean benchmark mesh, read once per
    worker process for the rows of that mesh (the rows run mesh by mesh, so the last two are
    kept): the vertices that no face uses are left out (``unreferenced`` counts them)."""
    *clean, unreferenced = metrics.referenced(path)
    return tuple(clean), metrics.hole_count(clean), metrics.surface_area(clean), unreferenced


def run_row(task: dict) -> dict:
    """Run one benchmark row: the method on its input, the errors, the thumbnail.

    Never raises: a failure goes into the manifest row (``status='failed'``) and leaves no
    file of the row behind.
    """
    import pymeshlab
    from .render import save_thumbnail, value_colors, view_towards

    out = Path(task["output_dir"])
    paths = [out / name for name in task["files"]]
    try:
        if task["input_error"]:
            raise OSError(task["input_error"])
        clean, clean_holes, clean_area, unreferenced = _clean_mesh(task["clean"], task["clean_sha256"])
        ms = pymeshlab.MeshSet()
        ms.load_new_mesh(task["input"])
        diagonal = _box_diagonal(task["input"], task["input_sha256"])
        # every method's picture of a removal from the same side: the noisy mesh's holes in view
        view = view_towards(*metrics.as_arrays(ms)) if task["holes"] and task["severity"] else (35.0, 25.0)
        _warm_up(task["method"], task["pymeshlab_defaults"])
        start = time.perf_counter()
        _apply_method(ms, task["method"], task["input_sha256"], task["pymeshlab_defaults"])
        seconds = time.perf_counter() - start if task["method"]["label"] != NONE else 0.0
        result = metrics.referenced(ms)[:2]   # a vertex no face uses is off every surface
        angles = _face_angles(result, clean)
        figures = metrics.paper_errors(result, clean, box=diagonal, face_angles=angles, mesh_units=True)
        if task["holes"]:
            figures["new_holes"] = metrics.hole_count(result) - clean_holes
            figures["removed_area"] = metrics.removed_area(result, clean) / clean_area
        save_thumbnail(*result, paths[1], view=view, frame=clean[0],
                       face_colors=None if angles is None else value_colors(angles, ERROR_SCALE))
        if len(paths) > 2:   # the clean mesh from this row's view, for the report's strip
            save_thumbnail(*clean, paths[2], view=view, frame=clean[0])
        paths[0].write_text(json.dumps({**figures, "seconds": seconds, "clean_unreferenced": unreferenced},
                                       sort_keys=True) + "\n", encoding="utf-8")
    except Exception as error:  # a failing method or mesh is a failed row, never the end of the run
        for path in paths:
            path.unlink(missing_ok=True)
        message = str(error)
        for path, name in ((task["input"], Path(task["input"] or "").name), (task["clean"], task["mesh"])):
            message = message.replace(path, name) if path else message
        message = " ".join(message.split())  # names, not this machine's paths
        return manifest_row(task, "failed", error=f"{type(error).__name__}: {message}")
    return manifest_row(task, "done", files={p.name: file_sha256(p) for p in paths})


def _format(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, float):
        return f"{value:.9g}"
    return str(value)


def _write_csv(path: Path, columns, rows) -> Path:
    """A plain CSV table: the header on the first line (its meanings: :data:`FIELDS`)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_format(row.get(c)) for c in columns])
    path.write_text(buffer.getvalue(), encoding="utf-8")
    return path


def _field(column: str) -> dict:
    kind, text = FIELDS["CE_<family>" if column.startswith("CE_") else column]
    return {"name": column, "type": kind, "description": text}


def _write_dictionary(output: Path, tables) -> Path:
    """``datapackage.json``: the tables' data dictionary (Frictionless Data Table Schema: each
    column's name, type and meaning; each table's description holds the run's facts)."""
    resources = [{"name": path.stem, "path": path.name, "format": "csv", "encoding": "utf-8",
                  "description": description,
                  "schema": {"fields": [_field(c) for c in columns], "missingValues": [""]}}
                 for path, columns, description in tables]
    package = {"name": "nm-filters-benchmark", "profile": "tabular-data-package",
               "description": "Tables of nm-filters benchmark (docs/benchmark.md). " + _D + ".",
               "resources": resources}
    path = output / "datapackage.json"
    path.write_text(json.dumps(package, indent=2) + "\n", encoding="utf-8")
    return path


def read_results(path) -> list[dict]:
    """The rows of a ``results.csv`` (or ``summary.csv``) as dicts of text (the ``#`` comment
    lines that files of earlier versions started with are skipped).

    Examples
    --------
    >>> import tempfile, os
    >>> p = os.path.join(tempfile.mkdtemp(), "r.csv")
    >>> _ = open(p, "w").write("# a comment\\nmethod,mCE\\nnone,100\\n")
    >>> read_results(p)
    [{'method': 'none', 'mCE': '100'}]
    """
    lines = [line for line in Path(path).read_text(encoding="utf-8").splitlines() if not line.startswith("#")]
    return list(csv.DictReader(lines))


def _collect(tasks, manifest_rows, families) -> list[dict]:
    """The rows of results.csv: one per task, a severity-0 task once under each family."""
    rows = []
    for task in tasks:
        entry = manifest_rows.get(task["output"], {})
        row = {"mesh": task["mesh"], "severity": task["severity"], "method": task["method"]["label"],
               "seed": task["seed"], "status": entry.get("status", "failed"), "error": entry.get("error", ""),
               "thumbnail": f"rows/{task['files'][1]}"}
        if len(task["files"]) > 2:
            row["clean_thumbnail"] = f"rows/{task['files'][2]}"
        if row["status"] == "done":
            row.update(json.loads((Path(task["output_dir"]) / task["output"]).read_text(encoding="utf-8")))
        for family in [task["family"]] if task["family"] else families:
            rows.append({**row, "family": family} if is_removal_filter(family) else
                        {**row, "family": family, "new_holes": None, "removed_area": None})
    return rows


def _tables(rows, *, families, severities, labels, baseline, meshes):
    """summary.csv's and removal.csv's rows and the plotted means, over ``meshes``."""
    wanted = set(meshes)
    rows = [r for r in rows if r["mesh"] in wanted]
    node = [f for f in families if not is_removal_filter(f)]
    errors = mean_errors((r for r in rows if r["family"] in node), metric="angle_deg", meshes=meshes)
    scores = corruption_errors(errors, baseline=baseline, families=node, severities=severities) if node else {}
    summary = [{"method": label, **{f"CE_{f}": scores[label]["CE"][f] for f in node},
                "mCE": scores[label]["mCE"], "relative_mCE": scores[label]["relative_mCE"]}
               for label in labels] if node else [{"method": label} for label in labels]
    removal = []
    removal_rows = [r for r in rows if is_removal_filter(r["family"])]
    columns = ("new_holes", "removed_area", "hausdorff_eq5", "chamfer")
    means = {c: mean_errors(removal_rows, metric=c, meshes=meshes) for c in columns}
    for family in (f for f in families if is_removal_filter(f)):
        for s in [0] + list(severities):
            for label in labels:
                removal.append({"family": family, "severity": s, "method": label,
                                **{c: means[c].get((label, family, s), math.nan) for c in columns}})
    curves = {f: (errors if f in node else means["hausdorff_eq5"]) for f in families}
    return summary, removal, curves


def _write_outputs(output: Path, rows, *, meshes, families, severities, labels, baseline, seed) -> list[Path]:
    """results.csv, summary.csv, removal.csv, the plots and report.html; returns their paths.

    The tables cover the meshes that could be read and noised (every ``none`` row done); a
    method that fails on one of them has no CE for that family.
    """
    covered = [m for m in meshes if all(r["status"] == "done" for r in rows if r["mesh"] == m and r["method"] == NONE)]
    excluded = [m for m in meshes if m not in covered]
    summary_rows, removal_rows, curves = _tables(
        rows, families=families, severities=severities, labels=labels, baseline=baseline, meshes=covered)
    node = [f for f in families if not is_removal_filter(f)]
    summary_columns = ["method"] + [f"CE_{f}" for f in node] + (["mCE", "relative_mCE"] if node else [])
    removal_columns = ("family", "severity", "method", "new_holes", "removed_area", "hausdorff_eq5", "chamfer")
    tables = [
        (output / "results.csv", RESULT_COLUMNS,
         f"One row per mesh, family, severity and method; noisy meshes made with seed {seed} in noisy/, "
         "rows in rows/.", rows),
        (output / "summary.csv", summary_columns,
         f"Error E: angle_deg (Eq. 6) averaged over {len(covered)} of {len(meshes)} meshes"
         + (f" (not read or not noised: {', '.join(excluded)})" if excluded else "")
         + f"; baseline {baseline}; severities s in {' '.join(map(str, severities))}.", summary_rows),
    ]
    if removal_rows:
        tables.append((output / "removal.csv", removal_columns,
                       "Removal families (faces no longer correspond): no part in the mCE; means over "
                       "the meshes.", removal_rows))
    files = [_write_csv(path, columns, table_rows) for path, columns, _, table_rows in tables]
    files.append(_write_dictionary(output, [(path, columns, text) for path, columns, text, _ in tables]))
    from .render import plot_severity_curves
    from .report import benchmark_page
    for family in families:
        files.append(plot_severity_curves(
            curves[family], output / "plots" / f"{family}.png", family=family, methods=labels,
            severities=[0] + severities,
            ylabel="mean Hausdorff Eq. 5 (/ D)" if is_removal_filter(family) else "mean normal-angle error (°)"))
    files.append(benchmark_page(output / "report.html", rows=rows, summary=summary_rows,
                                removal=removal_rows, families=families, severities=severities,
                                labels=labels, baseline=baseline, plots=[f"plots/{f}.png" for f in families],
                                scale=ERROR_SCALE))
    return files


def run(inputs, output, *, families, severities=(1, 2, 3, 4, 5), denoisers=(), baseline: str = NONE,
        commands=(), jobs: int = 1, scheduler: str | None = None, seed: int = 0,
        show_progress: bool = True, limits=None) -> BenchmarkSummary:
    """Run the benchmark and write its tables, plots and report into ``output``.

    Parameters
    ----------
    inputs : sequence of path
        Clean mesh files and folders (searched recursively).
    output : path
        The benchmark folder (created; a rerun resumes in it).
    families : sequence of str
        Noise filters with severity levels (see :func:`nm_filters.severity.levels`).
    severities : sequence of int
        Levels 1..5 to run; severity 0 (the clean mesh) is always added.
    denoisers : sequence of str
        ``FILTER[:key=value,...]`` (nm or pymeshlab filters, each with its own defaults for what
        is not given); ``none`` is always a method.
    baseline : str
        The label of the method whose mCE is 100 (``none``, a denoiser text, a command label).
    commands : sequence of str
        External denoisers ``[LABEL=]COMMAND`` with ``{input}`` and ``{output}`` (OBJ files).
    jobs, scheduler
        Worker processes, or Dask (``'local-dask'`` or ``tcp://HOST:PORT``), as ``nm-filters run``.
    seed : int
        The seed the noisy meshes' seeds are derived from.
    show_progress : bool
    limits : nm_filters.pipelines.workers.Limits, optional
        Worker recycling, time limit and memory ceiling per task, as ``nm-filters run``
        (a method that runs too long or too large is a failed row).

    Returns
    -------
    BenchmarkSummary
        ``failed`` counts the failed rows (a mesh that could not be read or noised fails
        all its rows); ``files`` lists what was written.

    Examples
    --------
    >>> import pymeshlab, tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp()); ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
    >>> ms.save_current_mesh(str(folder / "ball.ply"))
    >>> out = run([folder / "ball.ply"], folder / "bench", families=["apply_coord_noise_gaussian"],
    ...           severities=[1], denoisers=["apply_coord_laplacian_smoothing"],
    ...           baseline="none", show_progress=False)  # doctest: +SKIP
    """
    start = time.perf_counter()
    from .probe import command_method
    methods = [parse_method(NONE)] + [parse_method(t) for t in denoisers if t.strip() != NONE]
    methods += [{"label": m.label, "command": m.command} for m in map(command_method, commands)]
    families, severities = _check(families, severities, methods, baseline, seed)
    check_executor(jobs, scheduler)
    output = Path(output)
    found = find_inputs(inputs, output)
    if not found:
        raise ParameterError("benchmark", "no mesh files in the inputs", "input")
    noisy_dir, rows_dir = output / "noisy", output / "rows"
    # the same inputs, so the same names (paths relative to a folder given)
    run_batch(_noise_pipeline(families, severities, seed), inputs, noisy_dir, jobs=jobs,
              scheduler=scheduler, show_progress=show_progress, limits=limits)
    tasks = plan_rows(found, noisy_dir, rows_dir, families=families, severities=severities, methods=methods)
    manifest_rows, batch_summary = run_tasks(tasks, rows_dir, worker=run_row, jobs=jobs, scheduler=scheduler,
                                             desc="benchmark", unit="row", show_progress=show_progress,
                                             limits=limits)
    rows = _collect(tasks, manifest_rows, families)
    for mesh, count in sorted({r["mesh"]: r["clean_unreferenced"] for r in rows if r.get("clean_unreferenced")}.items()):
        warn("benchmark", f"{mesh} has {count} vertices that no face uses; the errors are measured "
             "on the vertices the faces use (they would make Eq. 5 of the clean mesh > 0)", "input")
    labels = [m["label"] for m in methods]
    rows.sort(key=lambda r: (r["mesh"], families.index(r["family"]), r["severity"], labels.index(r["method"])))
    files = _write_outputs(output, rows, meshes=[name for _, name in found], families=families,
                           severities=severities, labels=labels, baseline=baseline, seed=seed)
    failures = sorted((f"{t['mesh']} / {t['family'] or 'clean'} / {t['severity']} / {t['method']['label']}",
                       manifest_rows[t["output"]].get("error", "")) for t in tasks
                      if manifest_rows[t["output"]]["status"] != "done")
    return BenchmarkSummary(done=batch_summary.done, skipped=batch_summary.skipped, failed=batch_summary.failed,
                            failures=failures, files=files, seconds=time.perf_counter() - start)
