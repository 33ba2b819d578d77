"""``nm-filters list``, ``describe NAME`` and ``apply NAME INPUT OUTPUT``."""

from __future__ import annotations

import json
from pathlib import Path

from .. import registry
from ..errors import NMFilterError, ParameterError, suggest
from ..pipelines.one_mesh import transform_file
from ..pipelines.outputs import check_paths
from ..registry import parse_params

__all__ = ["register"]


def register(subparsers) -> None:
    p = subparsers.add_parser("list", help="list the nm filters",
                              description="List the registered nm filters, one a line: name and summary. "
                                          "Any pymeshlab filter can be applied too (nm-filters apply NAME ...).")
    p.add_argument("--category", help="only this category (node, topology, patch, ...)")
    p.set_defaults(func=_list)

    p = subparsers.add_parser("describe", help="describe one nm filter: parameters, defaults, levels",
                              description="Describe one nm filter: its summary, every parameter with its "
                                          "default, allowed values and meaning, and its severity levels.")
    p.add_argument("name", help="an nm filter name, as printed by nm-filters list")
    p.add_argument("--json", action="store_true", help="print the description as JSON")
    p.set_defaults(func=_describe)

    p = subparsers.add_parser("apply", help="apply one filter to a mesh file and save the result")
    p.add_argument("name", help="an nm filter or any pymeshlab filter")
    p.add_argument("input", type=Path, help="any mesh format pymeshlab reads")
    p.add_argument("output", type=Path, help="output mesh; OUTPUT.json is written beside it, and OUTPUT.npz "
                        "(the ground truth) for an nm filter")
    p.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                   help="a filter parameter (repeatable); values are read as JSON, else as text")
    p.add_argument("--seed", type=int, help="random seed (nm filters)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing OUTPUT, OUTPUT.json or OUTPUT.npz")
    p.add_argument("--compress", action="store_true",
                   help="deflate OUTPUT.npz: about 40 %% smaller, about ten times slower to write")
    p.set_defaults(func=_apply)


def _list(args) -> int:
    categories = sorted({spec.category for spec in registry.specs()})
    if args.category is not None and args.category not in categories:
        close = suggest(args.category, categories)
        raise ParameterError("list", f"unknown category {args.category!r}; the categories are "
                             + ", ".join(categories)
                             + (f" (did you mean {close[0]!r}?)" if close else ""), "--category")
    for spec in registry.specs(args.category):
        print(f"{spec.name:45s} {spec.summary}")
    return 0


def _describe(args) -> int:
    info = registry.filter_info(args.name)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    print(f"{info['name']} ({info['category']}): {info['summary']}\n")
    defaults = [_shown(p["default"]) for p in info["parameters"]]
    names = max((len(p["name"]) for p in info["parameters"]), default=0)
    width = max(map(len, defaults), default=0)
    for p, default in zip(info["parameters"], defaults):
        print(f"  {p['name']:{names}s}  default {default:{width}s}  allowed: {p['allowed']}")
        print(f"  {'':{names}s}  {p['description']}")
    if info["severity"]:
        print("\nseverity levels:")
        for level, params in sorted(info["severity"].items()):
            print(f"  {level}: " + ", ".join(f"{k}={_shown(v)}" for k, v in params.items()))
    return 0


def _shown(value) -> str:
    """A value as ``describe`` prints it: floats to 6 significant digits (``--json`` has them all)."""
    if isinstance(value, float):
        text = f"{value:.6g}"
        return text + ".0" if text.lstrip("-").isdigit() else text
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(map(_shown, value)) + "]"
    return repr(value)


def _apply(args) -> int:
    check_paths(args.input, args.output, overwrite=args.overwrite)
    try:
        params = parse_params(args.param)
    except ValueError as error:
        raise NMFilterError(args.name, str(error), "--param") from None
    if args.seed is not None:
        if "seed" in params:
            raise NMFilterError(args.name, f"the seed is given twice (--seed {args.seed} and --param "
                                f"seed={params['seed']!r}); give one", "--seed")
        params["seed"] = args.seed
    nm_filter = registry.is_nm_filter(args.name)
    # a pymeshlab filter is recorded too; it leaves no ground truth
    extra = {} if nm_filter else {"pymeshlab_filter": {"filter": args.name, "parameters": params}}

    def change(ms) -> bool:
        registry.apply_filter(ms, args.name, **params)
        return nm_filter
    return transform_file(args, args.name, change, extra)
