"""Hole-filling probe (the Noisemaker 3D paper's future work): make holes with our topology
filters, close them with pymeshlab's ``meshing_close_holes`` and measure how well the
filled surface matches the clean one.

Usage::

    python meshlab_scripts/hole_filling_probe.py CLEAN [CLEAN ...] --output DIR
        [--damage FILTER[:key=value,...]] ... [--maxholesize N] [--samples N] [--seed N]

For every clean mesh and damage (default: one BFS cluster, and three separated clusters)
the table gives, before and after closing: the number of holes (boundary loops beyond the
clean mesh's own) and the boundary length; then the area the filler added relative to
the area removed, and the distances (in units of the clean mesh's mean edge length ℓ)

* ``fill→clean``: from seeded samples on the faces the filler made to the clean surface
  (is the patch where the surface was?), mean and max;
* ``clean→fill``: from seeded samples on the clean faces that were removed to the filled
  mesh (is the missing surface back?), mean and max.

Writes ``DIR/hole_filling.csv`` and ``DIR/hole_filling.md``.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

import nm_filters
from nm_filters.evaluation import metrics
from nm_filters import records
from nm_filters.evaluation.probe import parse_call
from nm_filters.errors import NMFilterError
from nm_filters.kernels.geometry import mean_edge_length
from nm_filters.randomness import child_seed
from nm_filters.registry import get_spec, list_filters

DEFAULT_DAMAGES = ("meshing_remove_vertex_cluster",
                   "meshing_remove_vertex_cluster_set:count=3,strategy=separated")
FIELDS = ("model", "damage", "seed", "holes_before", "holes_after", "boundary_before", "boundary_after",
          "removed_area", "filled_area_ratio", "fill_to_clean_mean", "fill_to_clean_max",
          "clean_to_fill_mean", "clean_to_fill_max")


def probe_one(path: Path, damage: str, *, seed: int, maxholesize: int, samples: int) -> dict:
    """Damage, measure, close the holes and measure again, for one mesh and one damage."""
    clean = nm_filters.load(path)
    clean_arrays = metrics.as_arrays(clean)
    unit = mean_edge_length(*clean_arrays)
    clean_holes = metrics.hole_count(clean_arrays)
    ms = nm_filters.load(path)
    records.stamp(ms)  # ground truth also for a pymeshlab damage filter
    name, params = parse_call(damage)
    if name in list_filters() and get_spec(name).random:
        params.setdefault("seed", seed)
    nm_filters.apply_filter(ms, name, **params)
    removed = nm_filters.ground_truth(ms)["removed_faces"]
    damaged = metrics.topology_measures(ms, clean_arrays)
    nm_filters.apply_filter(ms, "meshing_close_holes", maxholesize=maxholesize, newfaceselected=True)
    filled = metrics.as_arrays(ms)
    new_faces = nm_filters.ground_truth(ms)["face_index"] < 0
    row = {"model": path.stem, "damage": damage, "seed": params.get("seed"),
           "holes_before": damaged["new_holes"], "holes_after": metrics.hole_count(filled) - clean_holes,
           "boundary_before": damaged["boundary_length"] / unit,
           "boundary_after": metrics.boundary_length(filled) / unit,
           "removed_area": damaged["removed_area"] / unit ** 2}
    patch = (filled[0], filled[1][new_faces])
    region = (clean_arrays[0], clean_arrays[1][removed])
    fill = metrics.surface_fit(patch, clean_arrays, samples=samples, seed=child_seed(seed, "fill"))
    back = metrics.surface_fit(region, filled, samples=samples, seed=child_seed(seed, "clean"))
    removed_area = metrics.surface_area(region)
    row.update({
        "filled_area_ratio": fill["area"] / removed_area if removed_area > 0 else float("nan"),
        "fill_to_clean_mean": fill["mean"] / unit, "fill_to_clean_max": fill["max"] / unit,
        "clean_to_fill_mean": back["mean"] / unit, "clean_to_fill_max": back["max"] / unit,
    })
    return row


def markdown(rows: list[dict]) -> str:
    """The rows as one Markdown table (lengths in ℓ, areas in ℓ²)."""
    head = ["model", "damage", "holes before", "holes after", "boundary before (ℓ)", "boundary after (ℓ)",
            "removed area (ℓ²)", "filled/removed area", "fill→clean mean", "fill→clean max",
            "clean→fill mean", "clean→fill max"]
    keys = [k for k in FIELDS if k != "seed"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in rows:
        lines.append("| " + " | ".join(_text(row[k]) for k in keys) + " |")
    return "\n".join(lines) + "\n"


def _text(value) -> str:
    if isinstance(value, float):
        return "–" if np.isnan(value) else f"{value:.4g}"
    return str(value)


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv``, run the probe, print and write the table; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("clean", nargs="+", type=Path, metavar="CLEAN", help="clean (closed) mesh files")
    parser.add_argument("--output", type=Path, default=Path("."), metavar="DIR")
    parser.add_argument("--damage", action="append", metavar="FILTER[:key=value,...]",
                        help="a filter that removes part of the mesh (repeatable; default: "
                             + "; ".join(DEFAULT_DAMAGES) + ")")
    parser.add_argument("--maxholesize", type=int, default=1_000_000,
                        help="meshing_close_holes' maxholesize, in boundary edges (default 1000000)")
    parser.add_argument("--samples", type=int, default=20000, help="surface samples per measurement")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    try:
        rows = []
        for path in args.clean:
            if not path.is_file():
                raise FileNotFoundError(f"clean mesh {path} not found")
            for damage in args.damage or DEFAULT_DAMAGES:
                rows.append(probe_one(path, damage, seed=child_seed(args.seed, path.name, damage),
                                      maxholesize=args.maxholesize, samples=args.samples))
    except (NMFilterError, FileNotFoundError) as error:
        print(f"hole_filling_probe: error: {error}", file=sys.stderr)
        return 1
    args.output.mkdir(parents=True, exist_ok=True)
    with open(args.output / "hole_filling.csv", "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    (args.output / "hole_filling.md").write_text("# Hole-filling probe\n\n" + markdown(rows), encoding="utf-8")
    print(markdown(rows))
    print(f"wrote {args.output / 'hole_filling.csv'} and {args.output / 'hole_filling.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
