"""The paper's denoising probe (Tables 3–5), the engine of ``nm-filters probe``.

Every clean mesh goes through every noise (an nm or pymeshlab filter call, or a pipeline
file), then through every denoiser — ours, pymeshlab's smoothers by name, and external
programs (``--denoiser-cmd "prog {input} {output}"``) — and each result is measured
against the clean mesh:

* ``hausdorff_e3`` — Eq. 5 (:func:`nm_filters.evaluation.metrics.hausdorff_eq5`, normalised by the
  noisy mesh's minimal oriented bounding-box diagonal D), × 10³;
* ``angle_deg`` — Eq. 6, mean face-normal angle in degrees (empty when a denoiser changed
  the faces);
* ``chamfer_e4`` — Eq. 7 on the vertices, divided by D² (the meshes scaled to D = 1), × 10⁴;
* ``hausdorff_mesh`` and ``chamfer_mesh`` — Eq. 5 and Eq. 7 in mesh units (CSV and JSON).

Noisy meshes made elsewhere (the original NoiseMaker3D's outputs, say) are measured with
``noisy_paths`` (``--noisy FILE``): a file belongs to the clean mesh whose file stem starts its own stem
(``block_noise_Exponential_7.obj`` → ``block.obj``), and the rest of its stem names the noise.

One Markdown table per noise (one row per method, one column group per model family,
values averaged over the family's models) goes to ``DIR/probe.md``, and, with more than
one noise, a last table averaged over all of them (the paper's Tables 3–5 average over its
whole dataset); every single measurement goes to ``DIR/probe.csv``; the seeds and
parameters used to ``DIR/probe.json``. The row ``noisy`` is the noisy mesh itself, before
any denoiser.
"""

from __future__ import annotations

import csv
import json
import re
import shlex
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import pymeshlab

from .. import registry
from ..errors import NMFilterError, ParameterError
from ..lazy import lazy_import
from ..loading import load
from ..pipelines.pipeline import Pipeline, Step
from ..randomness import child_seed
from ..registry import parse_params

metrics = lazy_import("nm_filters.evaluation.metrics")   # scipy: imported when a probe runs
pipeline_files = lazy_import("nm_filters.pipelines.pipeline_files")   # the .mlx reader: when a file is named

__all__ = ["Method", "parse_call", "command_method", "probe", "write_results",
           "markdown_tables", "DEFAULT_NOISES", "DEFAULT_DENOISERS", "MEASURES"]

DEFAULT_NOISES = ("apply_coord_noise_gaussian:sigma=0.3", "apply_coord_noise_exponential:rate=7",
                  "apply_coord_noise_impulsive:sigma=0.3,fraction=0.3")
DEFAULT_DENOISERS = ("apply_coord_denoise_bilateral_normal", "apply_coord_denoise_guided_normal",
                     "apply_coord_denoise_feature_preserving", "apply_coord_laplacian_smoothing",
                     "apply_coord_taubin_smoothing", "apply_coord_hc_laplacian_smoothing",
                     "apply_coord_two_steps_smoothing")
COLUMNS = (("hausdorff_e3", "Hausdorff ×10⁻³"), ("angle_deg", "angle (°)"), ("chamfer_e4", "Chamfer ×10⁻⁴"))
MESH_COLUMNS = (("hausdorff_mesh", "Eq. 5 (mesh units)"), ("chamfer_mesh", "Eq. 7 (mesh units²)"))
_MESH_KEYS = {key for key, _ in MESH_COLUMNS}
CSV_NAME, MD_NAME, JSON_NAME = "probe.csv", "probe.md", "probe.json"


@dataclass
class Method:
    """One denoiser of the probe: a filter call (``filter`` + ``params``) or a command."""

    label: str
    filter: str | None = None
    params: dict = field(default_factory=dict)
    command: str | None = None

    def apply(self, ms, workdir: Path) -> None:
        """Denoise the current mesh of ``ms`` in place."""
        if self.filter:
            registry.apply_filter(ms, self.filter, **self.params)
            return
        source, target = workdir / "probe_input.obj", workdir / "probe_output.obj"
        target.unlink(missing_ok=True)
        ms.save_current_mesh(str(source))
        command = self.command.format(input=shlex.quote(str(source)), output=shlex.quote(str(target)))
        done = subprocess.run(command, shell=True, capture_output=True, text=True)
        if done.returncode != 0 or not target.is_file():
            raise NMFilterError(self.label, f"command failed (exit {done.returncode}): "
                                + (done.stderr.strip()[-300:] or "no output file"))
        load(target, ms)


def parse_call(text: str) -> tuple[str, dict]:
    """``name`` or ``name:key=value,key=value`` → (name, params); values read as JSON.

    Examples
    --------
    >>> parse_call("apply_coord_noise_gaussian:sigma=0.3,direction=random")
    ('apply_coord_noise_gaussian', {'sigma': 0.3, 'direction': 'random'})
    """
    name, _, rest = text.partition(":")
    try:
        params = parse_params(item for item in rest.split(",") if item.strip())
    except ValueError as error:
        raise ParameterError("probe", str(error), "call") from None
    return name.strip(), params


def _noise_pipeline(text: str) -> tuple[str, Pipeline]:
    path = Path(text)
    if path.suffix.lower() in (".json", ".toml", ".mlx", ".py") and path.is_file():
        return path.stem, pipeline_files.load_pipeline(path)
    name, params = parse_call(text)
    return text, Pipeline.chain([Step(name, params)])


def command_method(text: str) -> Method:
    """An external denoiser from ``[LABEL=]COMMAND``; the command has ``{input}`` and ``{output}``.

    Examples
    --------
    >>> command_method("mine=prog --strong {input} {output}").label
    'mine'
    >>> command_method("/opt/bin/prog {input} {output}").label
    'prog'
    """
    label, sep, command = text.partition("=")
    if not sep or not re.fullmatch(r"[\w.\-]+", label.strip()):
        label, command = Path(shlex.split(text)[0]).name, text
    if "{input}" not in command or "{output}" not in command:
        raise ParameterError("probe", f"a denoiser command needs {{input}} and {{output}}: {text!r}",
                             "--denoiser-cmd")
    return Method(label.strip(), command=command.strip())


MEASURES = ("hausdorff_e3", "angle_deg", "chamfer_e4", "hausdorff_mesh", "chamfer_mesh")


def _measure(result, clean, diagonal: float) -> dict:
    errors = metrics.paper_errors(result, clean, box=diagonal, mesh_units=True)
    return {"hausdorff_e3": 1e3 * errors["hausdorff_eq5"], "angle_deg": errors["angle_deg"],
            "chamfer_e4": 1e4 * errors["chamfer"], "hausdorff_mesh": errors["hausdorff_mesh"],
            "chamfer_mesh": errors["chamfer_mesh"]}


def _clean_of(noisy: Path, clean_paths) -> tuple[Path, str]:
    """The clean mesh a noisy file belongs to (longest stem prefix) and the noise's label."""
    best = None
    for path in map(Path, clean_paths):
        stem = path.stem
        if noisy.stem.startswith(stem + "_") and (best is None or len(stem) > len(best.stem)):
            best = path
    if best is None:
        raise ParameterError("probe", f"no clean mesh's name starts the name of {noisy.name} "
                             "(expected CLEAN_STEM_<noise>.ext)", "--noisy")
    return best, noisy.stem[len(best.stem) + 1:]


def probe(clean_paths, *, noises=DEFAULT_NOISES, methods=None, families=None, seed=0,
          noisy_paths=(), progress=None) -> list[dict]:
    """Run the probe and return one row per (model, noise, method).

    Parameters
    ----------
    clean_paths : sequence of path
    noises : sequence of str
        Filter calls (``name:key=value,...``) or pipeline files (.json/.toml/.mlx/script).
    methods : sequence of Method, optional
        Default: :data:`DEFAULT_DENOISERS` with their defaults.
    families : dict, optional
        Model (file stem) → family; default the name of the file's folder.
    seed : int
        Noise seeds are ``child_seed(seed, file name, noise)``.
    noisy_paths : sequence of path
        Noisy meshes made elsewhere, each measured against its clean mesh (the one of
        ``clean_paths`` whose stem starts its stem followed by ``_``); seed empty.
    progress : callable, optional
        Called with a short text before each step: for every model and noise (or noisy
        file), the noise (with the measure of the noisy mesh), then each method; e.g. a
        :class:`nm_filters.progress.Steps` of
        ``(len(clean_paths) * len(noises) + len(noisy_paths)) * (1 + len(methods))``.

    Returns
    -------
    list of dict
        ``model``, ``family``, ``noise``, ``method``, ``seed``, the :data:`MEASURES`, ``error``.

    Examples
    --------
    >>> import pymeshlab, tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp()); ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=2)
    >>> ms.save_current_mesh(str(folder / "ball.ply"))
    >>> rows = probe([folder / "ball.ply"], noises=["apply_coord_noise_gaussian:sigma=0.3"],
    ...              methods=[Method("apply_coord_laplacian_smoothing", "apply_coord_laplacian_smoothing")])
    >>> [r["method"] for r in rows]
    ['noisy', 'apply_coord_laplacian_smoothing']
    """
    methods = list(methods) if methods is not None else [Method(d, d) for d in DEFAULT_DENOISERS]
    families = dict(families or {})
    noise_pipelines = [_noise_pipeline(text) for text in noises]
    for _, pipeline in noise_pipelines:
        pipeline.validate()
    jobs = []   # (clean path, noise label, seed, noisy MeshSet maker)
    for path in map(Path, clean_paths):
        if not path.is_file():
            raise FileNotFoundError(f"clean mesh {path} not found")
        for label, pipeline in noise_pipelines:
            jobs.append((path, label, child_seed(seed, path.name, label), pipeline))
    for noisy_path in map(Path, noisy_paths):
        if not noisy_path.is_file():
            raise FileNotFoundError(f"noisy mesh {noisy_path} not found")
        path, label = _clean_of(noisy_path, clean_paths)
        jobs.append((path, label, None, noisy_path))
    rows = []
    with tempfile.TemporaryDirectory(prefix="nm_probe_") as tmp:
        workdir = Path(tmp)
        cleans = {}   # each clean mesh read once, however many noises it gets
        for path, label, noise_seed, source in jobs:
            clean = cleans.get(path)
            if clean is None:
                clean = cleans[path] = metrics.as_arrays(path)
            family = families.get(path.stem, path.resolve().parent.name)
            if progress:
                progress(f"{path.stem} / {label} / noisy")
            if isinstance(source, Path):
                noisy = load(source)
            else:
                noisy = load(path)
                source.with_seed(noise_seed).apply(noisy, key=path.name)
            noisy_arrays = metrics.as_arrays(noisy)
            diagonal = metrics.obb_diagonal(noisy_arrays)
            base = {"model": path.stem, "family": family, "noise": label, "seed": noise_seed}
            rows.append({**base, "method": "noisy", **_measure(noisy_arrays, clean, diagonal), "error": ""})
            for method in methods:
                if progress:
                    progress(f"{path.stem} / {label} / {method.label}")
                work = pymeshlab.MeshSet()
                work.add_mesh(pymeshlab.Mesh(*noisy_arrays))
                try:
                    method.apply(work, workdir)
                    rows.append({**base, "method": method.label, **_measure(work, clean, diagonal), "error": ""})
                except (NMFilterError, pymeshlab.PyMeshLabException, OSError) as error:
                    rows.append({**base, "method": method.label, **dict.fromkeys(MEASURES),
                                 "error": str(error)})
    return rows


def _mean(values):
    values = [v for v in values if v is not None]
    return sum(values) / len(values) if values else None


def markdown_tables(rows: list[dict]) -> str:
    """The paper's Tables 3–5: one table per noise, rows = methods, column groups = families.

    Examples
    --------
    >>> rows = [{"noise": "g", "family": "cad", "method": "noisy", "hausdorff_e3": 1.0,
    ...          "angle_deg": 2.0, "chamfer_e4": 3.0}]
    >>> print(markdown_tables(rows).splitlines()[2])
    | Method | cad Hausdorff ×10⁻³ | cad angle (°) | cad Chamfer ×10⁻⁴ |
    """
    noises = list(dict.fromkeys(r["noise"] for r in rows))
    out = []
    for noise in noises:
        out += _table(f"### Noise: `{noise}`", [r for r in rows if r["noise"] == noise])
    if len(noises) > 1:
        out += _table(f"### Mean over all {len(noises)} noises (Eq. 5 / Eq. 7 also in mesh units)", rows,
                      COLUMNS + MESH_COLUMNS)
    return "\n".join(out)


def _table(title: str, subset: list[dict], columns=COLUMNS) -> list[str]:
    families = list(dict.fromkeys(r["family"] for r in subset))
    header = ["Method"] + [f"{fam} {name}" for fam in families for _, name in columns]
    lines = [title, "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for method in dict.fromkeys(r["method"] for r in subset):
        cells = [method]
        for fam in families:
            group = [r for r in subset if r["method"] == method and r["family"] == fam]
            for key, _ in columns:
                value = _mean([r.get(key) for r in group])
                cells.append("–" if value is None else f"{value:.4g}" if key in _MESH_KEYS else f"{value:.3f}")
        lines.append("| " + " | ".join(cells) + " |")
    return lines + [""]


def write_results(rows: list[dict], output: Path, *, settings: dict) -> list[Path]:
    """Write ``probe.csv``, ``probe.md`` and ``probe.json`` into ``output``; return the paths.

    Examples
    --------
    >>> import tempfile
    >>> rows = [{"model": "m", "family": "f", "noise": "g", "seed": 1, "method": "noisy",
    ...          "hausdorff_e3": 1.0, "angle_deg": 2.0, "chamfer_e4": 3.0, "error": ""}]
    >>> [p.name for p in write_results(rows, Path(tempfile.mkdtemp()), settings={})]
    ['probe.csv', 'probe.md', 'probe.json']
    """
    output = Path(output)
    output.mkdir(parents=True, exist_ok=True)
    fields = ["model", "family", "noise", "seed", "method", *MEASURES, "error"]
    csv_path = output / CSV_NAME
    with open(csv_path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: ("" if row.get(k) is None else
                                 (f"{row[k]:.6g}" if isinstance(row[k], float) else row[k])) for k in fields})
    md_path = output / MD_NAME
    md_path.write_text("# Denoising probe\n\n" + markdown_tables(rows), encoding="utf-8")
    json_path = output / JSON_NAME
    json_path.write_text(json.dumps({"settings": settings, "rows": rows}, indent=2) + "\n", encoding="utf-8")
    return [csv_path, md_path, json_path]
