"""``nm-filters run PIPELINE --input DIR|FILE... --output DIR``: a pipeline over many meshes."""

from __future__ import annotations

from ..pipelines.batch_options import add_arguments

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "run", help="run a pipeline over mesh files and folders (process pool or Dask)",
        description="PIPELINE is a pipeline file (.json, .toml, .mlx), a meshlab script path, or a "
                    "script name from meshlab_scripts/ (paper_table1, topology_holes, ...). Writes "
                    "each output with its sidecar and ground truth, and manifest.jsonl; a rerun "
                    "skips what is complete.")
    p.add_argument("pipeline", metavar="PIPELINE")
    add_arguments(p)
    p.set_defaults(func=run)


def run(args) -> int:
    """Run the batch of parsed ``args`` (the engine is imported only now)."""
    from ..pipelines.batch import run_from_args
    return run_from_args(args.pipeline, args)
