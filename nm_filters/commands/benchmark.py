"""``nm-filters benchmark --input MESHES... --output DIR --families F... --denoisers NAME...``:
the denoiser robustness benchmark (corruption × severity, mCE; :mod:`nm_filters.evaluation.benchmark`)."""

from __future__ import annotations

from pathlib import Path

from ..pipelines.batch_options import add_limit_arguments, limits_from_args

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "benchmark", help="denoiser robustness benchmark: families x severities x methods, mCE, report.html",
        description="Every clean mesh gets every family at every severity once (recorded seeds); every "
                    "method (always 'none', the noisy mesh itself) runs on the same noisy meshes and on "
                    "the clean ones (severity 0). Writes results.csv, summary.csv (CE per family, mCE, "
                    "relative mCE against --baseline), removal.csv (plain CSV; their columns explained "
                    "in datapackage.json), plots/ and report.html. A rerun "
                    "skips finished rows. Exit status 1 when a row failed.")
    p.add_argument("--input", "-i", nargs="+", type=Path, required=True, metavar="MESH|DIR",
                   help="clean mesh files and folders (searched recursively)")
    p.add_argument("--output", "-o", type=Path, required=True, metavar="DIR", help="benchmark folder")
    p.add_argument("--families", nargs="+", required=True, metavar="FILTER",
                   help="noise filters with severity levels, e.g. apply_coord_noise_gaussian "
                        "apply_coord_noise_impulsive meshing_remove_vertex_cluster")
    p.add_argument("--severities", nargs="+", type=int, default=[1, 2, 3, 4, 5], metavar="S",
                   help="levels 1..5 (default all; severity 0, the clean mesh, is always added)")
    p.add_argument("--denoisers", nargs="*", default=[], metavar="FILTER[:key=value,...]",
                   help="nm or pymeshlab filters, each with its defaults unless overridden")
    p.add_argument("--denoiser-cmd", action="append", default=[], metavar="[LABEL=]COMMAND",
                   help="an external denoiser, e.g. \"mine=prog {input} {output}\" (OBJ files; repeatable)")
    p.add_argument("--baseline", default="none", metavar="METHOD",
                   help="the method whose mCE is 100 (a --denoisers text, a command label, or none; "
                        "default none)")
    p.add_argument("--jobs", "-j", type=int, default=1, help="worker processes (default 1)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on Dask: 'local-dask' or tcp://HOST:PORT (extra 'dask')")
    p.add_argument("--seed", type=int, default=0, help="seed of the noisy meshes (default 0)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    add_limit_arguments(p)
    p.set_defaults(func=run)


def run(args) -> int:
    """Run the benchmark for parsed ``args``; 0 when no row failed, else 1."""
    from ..evaluation.benchmark import run as run_benchmark
    summary = run_benchmark(args.input, args.output, families=args.families, severities=args.severities,
                            denoisers=args.denoisers, commands=args.denoiser_cmd, baseline=args.baseline,
                            jobs=args.jobs, scheduler=args.scheduler, seed=args.seed,
                            show_progress=not args.quiet, limits=limits_from_args(args))
    print(summary)
    print(f"wrote {args.output / 'summary.csv'}, {args.output / 'results.csv'}, {args.output / 'report.html'}")
    return 1 if summary.failed else 0
