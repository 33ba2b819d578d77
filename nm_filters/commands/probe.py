"""``nm-filters probe CLEAN... --output DIR``: the paper's denoising probe (Tables 3–5).

The arguments and their reading; the probe itself (noises, denoisers, measures, tables and
files) is :mod:`nm_filters.evaluation.probe`.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import ParameterError
from ..evaluation.probe import (CSV_NAME, DEFAULT_DENOISERS, DEFAULT_NOISES, JSON_NAME, MD_NAME, Method,
                                command_method, markdown_tables, parse_call, probe, write_results)
from ..progress import Steps

__all__ = ["register", "add_arguments", "run"]


def add_arguments(parser) -> None:
    """The arguments of ``nm-filters probe`` (also ``meshlab_scripts/denoising_probe.py``)."""
    parser.add_argument("clean", nargs="+", type=Path, metavar="CLEAN", help="clean mesh files")
    parser.add_argument("--output", type=Path, default=Path("."), metavar="DIR",
                        help=f"folder for {CSV_NAME}, {MD_NAME} and {JSON_NAME} (default: current folder)")
    parser.add_argument("--noise", action="append", metavar="SPEC",
                        help="noise as FILTER[:key=value,...] or a pipeline file (repeatable; default: "
                        + "; ".join(DEFAULT_NOISES) + ")")
    parser.add_argument("--denoiser", action="append", metavar="FILTER[:key=value,...]",
                        help="an nm or pymeshlab filter (repeatable; default: our three denoisers and "
                             "pymeshlab's four smoothers)")
    parser.add_argument("--denoiser-cmd", action="append", default=[], metavar="[LABEL=]COMMAND",
                        help="an external denoiser, e.g. \"mydenoiser {input} {output}\" (OBJ files; repeatable)")
    parser.add_argument("--family", action="append", default=[], metavar="MODEL=FAMILY",
                        help="model family of a clean file stem (default: its folder name)")
    parser.add_argument("--noisy", action="append", default=[], type=Path, metavar="FILE",
                        help="a noisy mesh made elsewhere, measured against the CLEAN file whose stem "
                             "starts its name (CLEAN_STEM_<noise>.ext; repeatable); without --noise, "
                             "no noise is made")
    parser.add_argument("--seed", type=int, default=0, help="probe seed (default 0)")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")


def register(subparsers) -> None:
    p = subparsers.add_parser("probe", help="noise clean meshes, run denoisers, measure them "
                              "(the paper's Tables 3-5, CSV and Markdown)")
    add_arguments(p)
    p.set_defaults(func=run)


def run(args) -> int:
    """Run the probe for parsed ``args``, print the tables and write the files; returns 0.

    The work runs in a child process (:func:`nm_filters.pipelines.one_mesh.isolated`): a crash of
    pymeshlab on one of the meshes is one line and exit status 1.
    """
    from ..pipelines.one_mesh import isolated
    return isolated("probe", _run, args, [args.output])


def _run(args) -> int:
    if args.seed < 0:
        raise ParameterError("probe", f"seed must be >= 0, got {args.seed}", "--seed")
    noises = args.noise or ([] if args.noisy else list(DEFAULT_NOISES))
    methods = []
    for text in args.denoiser or list(DEFAULT_DENOISERS):
        name, params = parse_call(text)
        methods.append(Method(text, name, params))
    methods += [command_method(text) for text in args.denoiser_cmd]
    families = {}
    for text in args.family:
        model, sep, family = text.partition("=")
        if not sep:
            raise ParameterError("probe", f"expected MODEL=FAMILY, got {text!r}", "--family")
        families[model.strip()] = family.strip()
    total = (len(args.clean) * len(noises) + len(args.noisy)) * (1 + len(methods))
    with Steps(total, desc="probe", enabled=not args.quiet) as steps:
        rows = probe(args.clean, noises=noises, methods=methods, families=families, seed=args.seed,
                     noisy_paths=args.noisy, progress=steps)
    settings = {"clean": [str(p) for p in args.clean], "noises": noises, "seed": args.seed,
                "noisy": [str(p) for p in args.noisy],
                "methods": [m.__dict__ for m in methods], "families": families}
    paths = write_results(rows, args.output, settings=settings)
    print(markdown_tables(rows))
    for row in rows:
        if row["error"]:
            print(f"{row['model']} / {row['noise']} / {row['method']}: {row['error']}")
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0
