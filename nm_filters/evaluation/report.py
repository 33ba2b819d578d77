"""HTML report pages to look over a benchmark or a dataset in a browser, without a network.

One page generator serves both:

* :func:`benchmark_page` — ``report.html`` of ``nm-filters benchmark``: the mCE table, the
  error-against-severity plots, the removal table, and for each mesh, family and level a row
  of thumbnails (clean, noisy, each method's result) coloured by per-face angle error;
* :func:`run_page` — ``nm-filters report RUN_DIR`` for any ``nm-filters run`` folder: one
  thumbnail per output with its filter chain, seeds and ground-truth figures (moved vertices,
  removed faces and area, holes), with a filter box to find outputs by name or filter.

The page is one HTML file with its CSS and a few lines of script inline; the pictures are PNG
files beside it in the same folder (``rows/``, ``plots/``, ``report_files/``), referenced by
relative paths, never embedded. Embedded (base64) pictures would make a page of 1 000 outputs
about 15 MB that the browser must parse before it shows anything, and ``loading="lazy"`` cannot
defer data that is already in the page; as separate files the page stays small (≈ 0.5 kB per
output), the thumbnails load as they scroll into view, and a rerun reuses them. Copy the folder,
not the page alone. The page never refers to anything outside its folder.
"""

from __future__ import annotations

import html
import json
import math
import re
from pathlib import Path

from .render import THUMBNAIL_SIZE

__all__ = ["benchmark_page", "run_page", "output_figures", "write_page", "RUN_PAGE",
           "RUN_FILES"]

RUN_PAGE = "report.html"
RUN_FILES = "report_files"
_THUMB_VERSION = 3  # in the thumbnails' names: a rerun after a change of drawing redraws them

_INSIDE = ('<span class="inside"></span> dark: the inside of the mesh seen through a hole (a removal '
           'is shown from the side of its holes)')
_CSS = """
:root { font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; color: #1d2330; }
body { margin: 0 auto; max-width: 1500px; padding: 16px 24px 48px; background: #f6f7f9; }
h1 { font-size: 1.5rem; margin: 8px 0 4px; } h2 { font-size: 1.15rem; margin: 28px 0 8px; }
h3 { font-size: 1rem; margin: 18px 0 6px; }
p.lead { margin: 0 0 12px; color: #4a5160; max-width: 70em; }
table { border-collapse: collapse; background: #fff; font-size: .9rem; margin: 4px 0 8px; }
th, td { border: 1px solid #d6d9e0; padding: 4px 10px; text-align: right; }
th:first-child, td:first-child, td.text { text-align: left; }
th { background: #eceef3; font-weight: 600; } td.best { font-weight: 700; background: #e6f4ea; }
tr.baseline td { background: #f3f4f8; font-style: italic; }
.plots { display: flex; flex-wrap: wrap; gap: 12px; }
.plots img { background: #fff; border: 1px solid #d6d9e0; max-width: 100%; height: auto; }
.legend { display: flex; flex-wrap: wrap; align-items: center; gap: 4px 8px; font-size: .85rem; margin: 4px 0 8px; }
.legend span { white-space: nowrap; }
.ramp { width: 240px; height: 14px; border: 1px solid #999; border-radius: 2px; }
.strip { display: flex; flex-wrap: nowrap; overflow-x: auto; gap: 6px; align-items: flex-start;
         margin-bottom: 10px; padding-bottom: 4px; }
.strip > * { flex: none; }
.strip .label { width: 130px; font-size: .85rem; padding-top: 60px; color: #4a5160; }
figure, .card { margin: 0; background: #fff; border: 1px solid #d6d9e0; border-radius: 4px; padding: 4px; }
figure img, .card img { display: block; background: #fff; }
figcaption { font-size: .75rem; max-width: 200px; line-height: 1.25; padding-top: 3px; overflow-wrap: break-word; }
figcaption b { font-weight: 600; }
.failed { width: 200px; height: 160px; display: flex; align-items: center; justify-content: center;
          background: #fbe9e9; color: #8a1c1c; font-size: .8rem; text-align: center; }
.grid { display: grid; grid-template-columns: repeat(auto-fill, minmax(214px, 1fr)); gap: 8px; }
.card .meta { font-size: .75rem; line-height: 1.3; padding-top: 3px; overflow-wrap: break-word; }
.card .meta .chain { color: #2a4d8f; } .card.hidden { display: none; }
.inside { display: inline-block; width: 12px; height: 12px; background: rgb(92, 84, 102);
          vertical-align: -1px; border-radius: 2px; }
input#filter { font-size: .95rem; padding: 5px 8px; width: 360px; margin: 4px 0 12px; }
"""

_FILTER_SCRIPT = """
document.getElementById('filter').addEventListener('input', function (event) {
  var words = event.target.value.toLowerCase().split(/\\s+/).filter(Boolean);
  var shown = 0;
  document.querySelectorAll('.card').forEach(function (card) {
    var text = card.getAttribute('data-text');
    var keep = words.every(function (w) { return text.indexOf(w) >= 0; });
    card.classList.toggle('hidden', !keep);
    if (keep) { shown += 1; }
  });
  document.getElementById('shown').textContent = shown;
});
"""


def _e(text) -> str:
    return html.escape(str(text), quote=True)


def _wrap(text) -> str:
    """``text`` escaped, with line-break chances after ``_``, ``:`` and ``,``: a long filter
    name wraps between its words (``apply_coord_laplacian_`` / ``smoothing``), not inside one."""
    return re.sub(r"([_:,])", r"\1<wbr>", _e(text))


def _number(value, digits: int = 3) -> str:
    if value is None or value == "" or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if isinstance(value, int):
        return str(value)
    value = float(value)
    if value != 0 and (abs(value) < 10 ** -(digits - 1) or abs(value) >= 10 ** 5):
        return f"{value:.{digits - 1}e}"
    return f"{value:.{digits}g}" if abs(value) < 1 else f"{value:.{max(digits - 2, 1)}f}"


def write_page(path, *, title: str, body: str, script: str = "") -> Path:
    """Write one self-contained HTML page (inline CSS and script, no network).

    Examples
    --------
    >>> import tempfile, os
    >>> p = write_page(os.path.join(tempfile.mkdtemp(), "r.html"), title="t", body="<p>x</p>")
    >>> "<title>t</title>" in p.read_text()
    True
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    page = ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            f"<title>{_e(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n{body}\n"
            + (f"<script>{script}</script>\n" if script else "") + "</body>\n</html>\n")
    path.write_text(page, encoding="utf-8")
    return path


def _img(src: str, alt: str, width: int = THUMBNAIL_SIZE[0], height: int = THUMBNAIL_SIZE[1], lazy: bool = True) -> str:
    loading = ' loading="lazy" decoding="async"' if lazy else ""
    return f'<img src="{_e(src)}" alt="{_e(alt)}" width="{width}" height="{height}"{loading}>'


def _table(columns, rows, *, best=None, highlight=None) -> str:
    """An HTML table; ``best`` are the columns whose lowest value is bold, ``highlight`` a
    ``(column, value)`` whose row is set apart."""
    lowest = {}
    for column in best or ():
        values = [r.get(column) for r in rows]
        values = [float(v) for v in values if v not in (None, "") and not math.isnan(float(v))]
        lowest[column] = min(values) if values else None
    out = ["<table>", "<tr>" + "".join(f"<th>{_e(title)}</th>" for _, title in columns) + "</tr>"]
    for row in rows:
        special = highlight and row.get(highlight[0]) == highlight[1]
        cells = []
        for key, _ in columns:
            value = row.get(key)
            is_best = (key in lowest and lowest[key] is not None and value not in (None, "")
                       and not math.isnan(float(value)) and float(value) == lowest[key])
            text = _e(value) if isinstance(value, str) else _number(value)
            kind = " class=best" if is_best else (" class=text" if isinstance(value, str) else "")
            cells.append(f"<td{kind}>{text}</td>")
        out.append(f"<tr{' class=baseline' if special else ''}>" + "".join(cells) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def _legend(scale: float) -> str:
    from .render import ERROR_COLORS
    stops = ", ".join(ERROR_COLORS)
    return (f'<div class="legend"><span>face colour: angle between the face normal and the clean '
            f'mesh\'s</span><span>0°</span><span class="ramp" style="background: linear-gradient(to right, '
            f'{stops})"></span><span>≥ {scale:g}°</span><span>(grey everywhere: no error, or faces that '
            f'no longer correspond)</span></div>\n<div class="legend">{_INSIDE}</div>')


def benchmark_page(path, *, rows, summary, removal, families, severities, labels, baseline, plots,
                   scale: float) -> Path:
    """Write the benchmark's ``report.html`` (see :mod:`nm_filters.evaluation.benchmark`).

    ``rows`` are the benchmark rows (with ``thumbnail``, a path relative to the page),
    ``summary`` and ``removal`` the tables' rows, ``plots`` the plot files relative to the page.
    """
    from ..severity import is_removal_filter
    node = [f for f in families if not is_removal_filter(f)]
    meshes = list(dict.fromkeys(r["mesh"] for r in rows))
    parts = ["<h1>Denoiser robustness benchmark</h1>",
             f'<p class="lead">{len(meshes)} mesh(es) × {len(families)} corruption famil'
             f'{"y" if len(families) == 1 else "ies"} × severities {", ".join(map(str, severities))} × '
             f'{len(labels)} methods. Error E: mean normal-angle error (Eq. 6, degrees) averaged over the '
             f'meshes. CE = 100 · Σ<sub>s</sub> E<sub>method</sub> / Σ<sub>s</sub> E<sub>baseline</sub> '
             f'per family; mCE: mean CE over the families; relative mCE: the same with the errors on the '
             f'clean mesh (severity 0) subtracted first (ImageNet-C). Baseline: <b>{_e(baseline)}</b> '
             f'(100 by construction); lower is better, the best of each column in bold. '
             f'<code>none</code> is the noisy mesh itself.</p>']
    if node:
        columns = [("method", "method")] + [(f"CE_{f}", f"CE {f}") for f in node] + \
                  [("mCE", "mCE"), ("relative_mCE", "relative mCE")]
        parts += ["<h2>Corruption errors</h2>",
                  _table(columns, summary, best=[c for c, _ in columns[1:]], highlight=("method", baseline))]
    parts += ["<h2>Error against severity</h2>", '<div class="plots">']
    parts += [_img(p, f"error against severity: {f}", 560, 360, lazy=False) for p, f in zip(plots, families)]
    parts.append("</div>")
    if removal:
        parts += ["<h2>Removal families (no part in the mCE)</h2>",
                  '<p class="lead">Faces no longer correspond, so there is no angle error: new holes '
                  '(boundary loops beyond the clean mesh\'s), removed area (fraction of the clean area), '
                  'Eq. 5 and Eq. 7 of the result against the clean mesh, means over the meshes.</p>',
                  _table([("family", "family"), ("severity", "severity"), ("method", "method"),
                          ("new_holes", "new holes"), ("removed_area", "removed area"),
                          ("hausdorff_eq5", "Hausdorff Eq. 5"), ("chamfer", "Chamfer Eq. 7")], removal)]
    parts += ["<h2>Pictures</h2>", _legend(scale)]
    by_key = {(r["mesh"], r["family"], r["severity"], r["method"]): r for r in rows}
    for family in families:
        parts.append(f"<h3>{_e(family)}</h3>")
        for mesh in meshes:
            for s in severities:
                clean, noisy = by_key.get((mesh, family, 0, labels[0])), by_key.get((mesh, family, s, labels[0]))
                if clean and noisy and noisy["status"] == "done" and noisy.get("clean_thumbnail"):
                    clean = {**clean, "thumbnail": noisy["clean_thumbnail"]}   # a removal's view
                strip = [f'<div class="strip"><div class="label">{_e(mesh)}<br>severity {s}</div>',
                         _figure(clean, "clean")]
                strip += [_figure(by_key.get((mesh, family, s, label)),
                                  "noisy (none)" if label == labels[0] else label) for label in labels]
                parts.append("\n".join(strip) + "</div>")
    return write_page(path, title="nm_filters benchmark", body="\n".join(parts))


def _figure(row, caption: str) -> str:
    if row is None:
        return f'<figure><div class="failed">not run</div><figcaption>{_wrap(caption)}</figcaption></figure>'
    if row["status"] != "done":
        return (f'<figure><div class="failed" title="{_e(row["error"])}">failed:<br>{_e(row["error"][:120])}'
                f'</div><figcaption><b>{_wrap(caption)}</b></figcaption></figure>')
    if row.get("angle_deg") is not None:
        figures = f"angle {_number(row['angle_deg'])}°"
    else:  # a removal: faces no longer correspond
        figures = (f"holes {row['new_holes']:+d}, removed {100 * row['removed_area']:.1f} %, "
                   if row.get("new_holes") is not None else "") + f"Eq. 5 {_number(row.get('hausdorff_eq5'))}"
    if row.get("seconds"):
        figures += f", {row['seconds']:.3f} s" if row["seconds"] >= 0.001 else ", < 1 ms"
    return (f'<figure>{_img(row["thumbnail"], caption)}<figcaption><b>{_wrap(caption)}</b><br>{_e(figures)}'
            f'</figcaption></figure>')


# -- nm-filters report RUN_DIR ------------------------------------------------------------

def _card_data(job: dict) -> dict:
    """Mesh work for one output of a run (in a worker process): thumbnail and figures."""
    import numpy as np
    import pymeshlab
    from . import metrics
    from .render import save_thumbnail, view_towards
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(job["mesh"])
    vertices, faces = metrics.as_arrays(ms)
    out = {"vertices": len(vertices), "faces": len(faces)}
    truth = {}
    truth_path = Path(job["mesh"] + ".npz")
    if truth_path.is_file():
        with np.load(truth_path) as archive:
            truth = {k: archive[k] for k in ("displacement", "clean_vertices", "face_index", "removed_faces")
                     if k in archive}
    if "displacement" in truth:
        out["moved"] = int((np.abs(truth["displacement"]).sum(axis=1) > 0).sum())
    if "removed_faces" in truth:
        out["removed_faces"] = int(truth["removed_faces"].sum())
        out["faces_before"] = int(truth["removed_faces"].size)
    if "face_index" in truth:   # faces that are no original face (a remesher's, a hole filler's)
        out["new_faces"] = int((truth["face_index"] < 0).sum())
    if len(faces):
        out["holes"] = metrics.hole_count((vertices, faces))
        if not Path(job["png"]).exists():
            # a removal's holes turned towards the viewer; other outputs from the usual angle
            view = view_towards(vertices, faces) if out.get("removed_faces") else (35.0, 25.0)
            save_thumbnail(vertices, faces, job["png"], view=view)
    if job.get("clean"):
        clean = metrics.as_arrays(job["clean"])
        out["new_holes"] = out.get("holes", 0) - metrics.hole_count(clean)
        if "clean_vertices" in truth and "face_index" in truth:
            # the clean area minus that of the surviving original faces at their clean positions:
            # what the removals took, whatever the node noise did to the area
            kept = faces[truth["face_index"] >= 0]
            out["removed_area"] = 1 - metrics.surface_area((truth["clean_vertices"], kept)) / \
                metrics.surface_area(clean)
    return out


def output_figures(jobs_list, *, jobs: int = 1, show_progress: bool = True) -> list[dict]:
    """Thumbnails and ground-truth figures of a run's outputs, on ``jobs`` processes, in order.

    Each job is ``{"mesh": output path, "png": thumbnail path, "clean": clean mesh path or
    None}``; a thumbnail that exists is kept. Returns per output ``vertices``, ``faces``,
    ``holes`` and, as the ground truth allows, ``moved``, ``removed_faces``, ``faces_before``,
    ``new_holes`` and ``removed_area``.
    """
    from concurrent.futures import ProcessPoolExecutor
    from ..progress import progress
    if jobs <= 1 or len(jobs_list) < 2:
        return [_card_data(j) for j in progress(jobs_list, total=len(jobs_list), desc="report",
                                                enabled=show_progress)]
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        return list(progress(pool.map(_card_data, jobs_list, chunksize=8), total=len(jobs_list),
                             desc="report", enabled=show_progress))


def _chain_text(sidecar: dict) -> tuple[str, str]:
    steps = (sidecar.get("pipeline") or {}).get("steps") or \
        [{"filter": s.get("filter"), "params": s.get("parameters", {})} for s in sidecar.get("steps", [])]
    chain = " → ".join(s["filter"] + ("(" + ", ".join(f"{k}={v}" for k, v in sorted((s.get("params") or {}).items())
                                                      if k != "seed") + ")" if s.get("params") else "")
                       for s in steps)
    seeds = [c.get("seed") for c in sidecar.get("chain", [])]
    return chain, ", ".join(str(s) for s in seeds if s is not None) or "–"


def _run_card(name: str, row: dict, run_dir: Path, figures: dict | None, picture: str | None):
    """``(name, HTML)`` of one output's card in the run page (``figures`` None: failed)."""
    from .. import registry
    from ..severity import is_removal_filter
    if figures is None:
        error = row.get("error", "output missing")
        return name, (f'<div class="card" data-text="{_e((name + " failed " + error).lower())}">'
                      f'<div class="failed">failed</div><div class="meta"><b>{_wrap(name)}</b><br>'
                      f'{_e(error[:200])}</div></div>')
    sidecar = json.loads((run_dir / (name + ".json")).read_text(encoding="utf-8"))
    chain, seeds = _chain_text(sidecar)
    f = figures
    facts = []
    if "moved" in f:
        facts.append(f"moved vertices {f['moved']:,} of {f['vertices']:,}")
    # original faces gone while new ones came (a remesher) were replaced, not removed: removal
    # figures only where no face is new or an nm filter removed elements on purpose
    removing = not f.get("new_faces") or any(registry.is_nm_filter(s["filter"]) and is_removal_filter(s["filter"])
                                             for s in sidecar.get("steps", []))
    if f.get("faces_before") and not removing:
        facts.append(f"remeshed: faces {f['faces_before']:,} → {f['faces']:,}")
    elif f.get("faces_before"):
        facts.append(f"removed faces {f['removed_faces']:,} of {f['faces_before']:,}"
                     + (f", {f['new_faces']:,} new" if f.get("new_faces") else ""))
        if "removed_area" in f:
            facts.append(f"removed area {100 * f['removed_area']:.2f} %")
    if "holes" in f:
        facts.append(f"holes {f['holes']}" + (f" ({f['new_holes']:+d} vs clean)" if "new_holes" in f else ""))
    image = _img(picture, name) if f["faces"] else '<div class="failed">no faces (point cloud)</div>'
    text = " ".join([name, row.get("input", ""), chain]).lower()
    return name, (f'<div class="card" data-text="{_e(text)}">{image}<div class="meta"><b>{_wrap(name)}</b>'
                  f'<br><span class="chain">{_wrap(chain)}</span><br>seed {_e(seeds)}<br>'
                  + "<br>".join(_e(x) for x in facts) + "</div></div>")


def run_page(run_dir, *, inputs=(), jobs: int = 1, show_progress: bool = True) -> Path:
    """Write ``RUN_DIR/report.html`` for the outputs of an ``nm-filters run`` folder.

    Parameters
    ----------
    run_dir : path
        A folder written by ``nm-filters run`` (``manifest.jsonl``, outputs, sidecars, ``.npz``).
    inputs : sequence of path, optional
        The run's clean inputs (files or folders): when given, each output's clean mesh is found
        by its SHA-256 and the removed area and new holes are measured against it.
    jobs : int
        Processes rendering the thumbnails (kept in ``RUN_DIR/report_files/``, named by the
        output's hash, so a rerun renders only new outputs).

    Returns
    -------
    pathlib.Path
        The page.
    """
    from ..pipelines.batch import find_inputs, read_manifest
    from ..errors import ParameterError
    from ..pipelines.outputs import file_sha256
    run_dir = Path(run_dir)
    manifest = read_manifest(run_dir)
    if not manifest:
        raise ParameterError("report", f"{run_dir} has no manifest.jsonl rows: not an nm-filters run "
                             "folder", "run_dir")
    clean_by_hash = {}
    for path, _ in find_inputs(inputs):
        clean_by_hash.setdefault(file_sha256(path), str(path))
    thumbs = run_dir / RUN_FILES
    thumbs.mkdir(exist_ok=True)
    rows = [manifest[name] for name in sorted(manifest)]
    # every mesh a done row wrote (a virtual scan writes one per view besides the output): the
    # files with a sidecar (not a sidecar, ground truth, .mtl or texture)
    meshes = [(name, row) for row in rows if row.get("status") == "done"
              for name in [row["output"]] + sorted(n for n in row.get("files", {})
                                                   if n != row["output"] and n + ".json" in row["files"])
              if (run_dir / name).is_file()]
    work = [{"mesh": str(run_dir / name), "png": str(thumbs / f"{row['files'][name][:20]}-{_THUMB_VERSION}.png"),
             "clean": clean_by_hash.get(row.get("input_sha256"))} for name, row in meshes]
    figures = dict(zip((name for name, _ in meshes), output_figures(work, jobs=jobs, show_progress=show_progress)))
    cards = [_run_card(name, row, run_dir, figures[name], f"{RUN_FILES}/{Path(job['png']).name}")
             for (name, row), job in zip(meshes, work)]
    cards += [_run_card(row["output"], row, run_dir, None, None) for row in rows if row["output"] not in figures]
    cards.sort(key=lambda card: card[0])
    cards = [html_text for _, html_text in cards]
    failed = sum(row["output"] not in figures for row in rows)
    body = (f"<h1>{_e(run_dir.resolve().name)}: {len(cards)} outputs</h1>"
            f'<p class="lead">{len(figures)} done, {failed} failed. Each card: the output, its filter '
            f'chain with parameters, the seed of each step, and its ground truth '
            f'(from the <code>.npz</code> beside it'
            + ("; removed area and new holes against the clean inputs" if clean_by_hash else
               "; give <code>--inputs</code> for removed area against the clean meshes") + '). '
            + _INSIDE + '</p>'
            f'<input id="filter" type="search" placeholder="filter by name or filter, e.g. gaussian">'
            f' <span id="shown">{len(cards)}</span> shown'
            f'<div class="grid">\n' + "\n".join(cards) + "\n</div>")
    return write_page(run_dir / RUN_PAGE, title=f"{run_dir.resolve().name}: nm_filters run",
                      body=body, script=_FILTER_SCRIPT)
