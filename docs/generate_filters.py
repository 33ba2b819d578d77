"""Generate docs/filters.md, the filter catalogue, from the registry.

Run ``python docs/generate_filters.py``; ``--check`` exits 1 when the file is stale
(tests/test_docs.py runs that check).
"""

from __future__ import annotations

import sys
from pathlib import Path

import nm_filters
from nm_filters.registry import filter_info

TARGET = Path(__file__).with_name("filters.md")

CATEGORY_TITLES = {
    "node": "Node noise", "topology": "Topological noise", "patch": "Patch noise",
    "sensor": "Sensor noise and occlusion", "scan": "Virtual range scanner", "denoise": "Denoisers",
}


def _cell(value) -> str:
    return str(value).replace("|", "\\|").replace("\n", " ")


def render() -> str:
    """The catalogue as Markdown text."""
    infos = [filter_info(name) for name in nm_filters.list_filters()]
    categories = sorted({i["category"] for i in infos},
                        key=lambda c: (list(CATEGORY_TITLES).index(c) if c in CATEGORY_TITLES else 99, c))
    lines = ["# Filter catalogue", "",
             "Generated from the registry by `python docs/generate_filters.py`; do not edit by hand.",
             "Every filter acts on the current mesh of a `pymeshlab.MeshSet` in place and returns the",
             "same MeshSet (a `generate_*` filter instead adds meshes, the last one current, and leaves",
             "the input mesh as it is). Call it as `nm_filters.<name>(ms, ...)`, `nm_filters.apply_filter(ms, name, ...)`,",
             "`ms.<name>(...)` after `nm_filters.install()`, or `nm-filters apply <name> IN OUT`.", ""]
    for category in categories:
        lines += [f"## {CATEGORY_TITLES.get(category, category.title())}", ""]
        for info in (i for i in infos if i["category"] == category):
            lines += [f"### `{info['name']}`", "", info["summary"], "",
                      "| parameter | type | default | allowed | description |",
                      "|---|---|---|---|---|"]
            for p in info["parameters"]:
                lines.append(f"| `{p['name']}` | {p['type']} | `{p['default']!r}` | {_cell(p['allowed'])} "
                             f"| {_cell(p['description'])} |")
            if info["severity"]:
                lines += ["", "Severity levels: " + "; ".join(
                    f"{level}: " + ", ".join(f"`{k}={v!r}`" for k, v in params.items())
                    for level, params in sorted(info["severity"].items()))]
            lines.append("")
    return "\n".join(lines)


def write_or_check(target: Path, text: str, argv: list[str]) -> int:
    """Write ``text`` to the generated file ``target``; with ``--check`` in ``argv`` only say
    (exit status 1) whether the file is stale. Shared by the docs' generators."""
    if "--check" in argv:
        if not target.exists() or target.read_text(encoding="utf-8") != text:
            print(f"{target} is stale: run python docs/{Path(sys.argv[0]).name}", file=sys.stderr)
            return 1
        return 0
    target.write_text(text, encoding="utf-8")
    print(f"wrote {target}")
    return 0


def main(argv: list[str]) -> int:
    return write_or_check(TARGET, render(), argv)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
