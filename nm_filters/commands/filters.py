"""``nm-filters list``, ``describe NAME`` and ``apply NAME INPUT OUTPUT``."""

from __future__ import annotations

import json
from pathlib import Path

from .. import registry
from ..errors import NMFilterError, ParameterError, suggest
from ..loading import load
from ..outputs import check_paths, file_sha256, further_outputs, save_result
from ..progress import Steps, is_big_input

__all__ = ["register", "parse_param", "parse_params"]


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
    p.add_argument("--overwrite", action="store_true", help="replace an existing OUTPUT")
    p.add_argument("--compress", action="store_true",
                   help="deflate OUTPUT.npz: about 40 %% smaller, about ten times slower to write")
    p.set_defaults(func=_apply)


def parse_param(text: str) -> tuple[str, object]:
    """Split ``key=value``; the value is JSON if it parses (numbers, true, lists), else text.

    Examples
    --------
    >>> parse_param("sigma=0.3"), parse_param("direction=random"), parse_param("classes=[\\"edge\\"]")
    (('sigma', 0.3), ('direction', 'random'), ('classes', ['edge']))
    """
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise ValueError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key.strip(), json.loads(value)
    except json.JSONDecodeError:
        return key.strip(), value


def parse_params(texts) -> dict:
    """``key=value`` texts as a dict (see :func:`parse_param`); a key given twice is refused
    (ValueError naming it) rather than silently keeping one of the values.

    Examples
    --------
    >>> parse_params(["sigma=0.3", "seed=1"])
    {'sigma': 0.3, 'seed': 1}
    >>> parse_params(["sigma=0.3", "sigma=0.4"])
    Traceback (most recent call last):
    ...
    ValueError: sigma is given twice (0.3 and 0.4); give each parameter once
    """
    params = {}
    for text in texts:
        key, value = parse_param(text)
        if key in params:
            raise ValueError(f"{key} is given twice ({params[key]!r} and {value!r}); give each "
                             "parameter once")
        params[key] = value
    return params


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
    with Steps(3, desc="apply", enabled=is_big_input([args.input])) as steps:
        steps(f"reading {args.input.name}")
        ms = load(args.input)
        steps(args.name)
        registry.apply_filter(ms, args.name, **params)
        steps(f"writing {args.output.name}")
        extra = {"input": {"path": str(args.input), "sha256": file_sha256(args.input)}}
        nm_filter = registry.is_nm_filter(args.name)
        if not nm_filter:  # a pymeshlab filter: record it too; it leaves no ground truth
            extra["pymeshlab_filter"] = {"filter": args.name, "parameters": params}
        further = further_outputs(ms, args.output)   # e.g. one range mesh per view of a scan
        taken = [path for _, path in further if path.exists()]
        if taken and not args.overwrite:
            raise FileExistsError(f"{taken[0]} exists (use --overwrite to replace it)")
        save_result(ms, args.output, extra=extra, overwrite=args.overwrite, with_ground_truth=nm_filter,
                    compress_ground_truth=args.compress)
        for mesh_id, path in further:
            ms.set_current_mesh(mesh_id)
            save_result(ms, path, extra=extra, overwrite=True, compress_ground_truth=args.compress)
    for path in [args.output, *(path for _, path in further)]:
        print(f"wrote {path}")
    return 0
