"""The code blocks of README.md, docs/quickstart.md, docs/meshlabserver.md and docs/on_the_fly.md run
as written in an empty folder.

Each document runs in its own fresh temporary folder, its blocks in order: the ``python``
blocks as one session (one namespace), each line of a ``bash`` block as a command, and an
``xml`` block whose first line is ``<!-- save as NAME -->`` is written to NAME. An
``nm-filters ...`` (``nm-meshlabserver ...``) command runs in this process through
:func:`nm_filters.cli.main` (:func:`nm_filters.pipelines.meshlabserver.main`; the console scripts call the
same functions) and must exit with 0. Installation lines and the
commands other tests run already are not repeated here, each for the reason in
:data:`NOT_RUN_HERE`.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from nm_filters.pipelines import meshlabserver
from nm_filters.cli import main

ROOT = Path(__file__).resolve().parents[1]
NOT_RUN_HERE = {
    "pip install": "installation: the test environment is the installed package",
    "python -m pytest": "the test suite itself",
    "nm-filters demo": "about 20 s: tests/test_demo.py runs the same command",
    "python docs/build.py": "a few minutes: tests/test_site.py builds the site and opens it in Chromium",
}
# what each document's blocks leave in the folder: proof that they really ran
LEFT_BEHIND = {
    "README.md": ["noisy.ply", "noisy.ply.json", "noisy.ply.npz"],
    "docs/quickstart.md": ["bunny_noisy.ply", "bunny_noisy.ply.json", "bunny_noisy.ply.npz", "in.obj", "out.ply",
                           "out.ply.json", "out.ply.npz"],
    "docs/on_the_fly.md": ["holed.ply"],
    "docs/site/index.md": [],  # the site's home page: its block only computes
    "docs/meshlabserver.md": ["bunny.obj", "bunny_clean.ply", "bunny_noisy.ply", "clean.mlx",
                              "clean_and_noise.mlx", "cleaned", "log.txt"],
}
COMMANDS = {"nm-filters": main, "nm-meshlabserver": meshlabserver.main}
_SAVE_AS = re.compile(r"^<!-- save as (\S+) -->\n")
_BLOCK = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)


def code_blocks(text: str) -> list[tuple[str, str]]:
    """The fenced code blocks of a Markdown text as (language, code), in order."""
    return [(m.group(1), m.group(2)) for m in _BLOCK.finditer(text)]


def shell_commands(code: str) -> list[list[str]]:
    """The commands of a bash block: one per line or ``&&`` part, comments dropped."""
    commands = []
    for line in code.splitlines():
        for part in line.split("&&"):
            words = shlex.split(part, comments=True)
            if words:
                commands.append(words)
    return commands


def _reason_not_run(words: list[str]) -> str | None:
    line = " ".join(words)
    return next((why for start, why in NOT_RUN_HERE.items() if line.startswith(start)), None)


def test_the_blocks_are_found():
    blocks = code_blocks((ROOT / "docs/quickstart.md").read_text(encoding="utf-8"))
    assert [lang for lang, _ in blocks] == ["bash", "python", "python", "bash"]
    assert shell_commands("a x && b 'y z'  # c\n\nd")[:3] == [["a", "x"], ["b", "y z"], ["d"]]


@pytest.mark.parametrize("document", sorted(LEFT_BEHIND))
def test_document_runs_verbatim_in_an_empty_folder(document, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    session: dict = {"__name__": "__doc_session__"}
    ran = 0
    for lang, code in code_blocks((ROOT / document).read_text(encoding="utf-8")):
        if lang == "python":
            exec(compile(code, f"{document} python block", "exec"), session)
            ran += 1
        elif lang == "bash":
            for words in shell_commands(code):
                if _reason_not_run(words):
                    continue
                assert words[0] in COMMANDS, f"{document}: no way to run {words} here"
                assert COMMANDS[words[0]](words[1:]) == 0, f"{document}: {shlex.join(words)} failed"
                ran += 1
        elif lang == "xml" and _SAVE_AS.match(code):
            (tmp_path / _SAVE_AS.match(code).group(1)).write_text(code[_SAVE_AS.match(code).end():],
                                                                  encoding="utf-8")
    capsys.readouterr()
    assert ran and sorted(p.name for p in tmp_path.iterdir()) == LEFT_BEHIND[document]



def test_the_quickstart_hole_is_one_hole(tmp_path, monkeypatch):
    """``# one hole`` makes one hole: the mesh stays one face-connected piece with one
    boundary loop (bunny is closed), and the ground truth saved beside it says so."""
    import numpy as np
    from nm_filters.evaluation.metrics import hole_count
    monkeypatch.chdir(tmp_path)
    session: dict = {"__name__": "__doc_session__"}
    first = next(code for lang, code in code_blocks((ROOT / "docs/quickstart.md").read_text(encoding="utf-8"))
                 if lang == "python")
    assert "# one hole" in first
    exec(compile(first, "quickstart first python block", "exec"), session)
    ms = session["ms"]
    assert ms.get_topological_measures()["connected_components_number"] == 1
    assert hole_count(ms) == 1
    with np.load(tmp_path / "bunny_noisy.ply.npz") as truth:
        assert truth["removed_faces"].sum() > 1000
        assert truth["removed_faces"].size - truth["removed_faces"].sum() == ms.current_mesh().face_number()


def test_the_gallery_topology_figure_shows_what_its_caption_says():
    """docs/gallery.md: one solid hole per cluster call, and the separated chain reaches
    farther than the merged one (the difference the picture shows)."""
    import sys
    import numpy as np
    from nm_filters.evaluation.metrics import hole_count
    sys.path.insert(0, str(ROOT / "docs"))
    try:
        import make_gallery as gallery
    finally:
        sys.path.remove(str(ROOT / "docs"))
    calls = gallery.topology_calls(gallery.facing_vertex(gallery.BUNNY, **gallery.TOPOLOGY_VIEW))
    results = [gallery.removed_on_clean(gallery.BUNNY, name, **params) for _, name, params in calls]
    holes = [hole_count(holed) for _, _, holed in results]
    assert holes[0] > 100 and holes[1:] == [1, 1, 1]
    clean = results[0][0].current_mesh()
    vertices, faces = clean.vertex_matrix(), clean.face_matrix()

    def reach(colors):   # diagonal of the box of the removed faces (red, label 1)
        removed = vertices[faces[np.flatnonzero(colors[:, 0] > colors[:, 2])].ravel()]
        return float(np.linalg.norm(np.ptp(removed, axis=0)))
    merged, separated = reach(results[2][1]), reach(results[3][1])
    assert separated > 1.4 * merged
    rims = gallery.rim_colors(results[1][2])     # the one hole's outline is red, the rest grey
    assert 0 < (rims[:, 0] > rims[:, 2]).sum() < 0.05 * len(rims)


def test_old_filter_table_of_meshlabserver_page_is_up_to_date():
    import subprocess
    import sys
    result = subprocess.run([sys.executable, str(ROOT / "docs" / "generate_legacy.py"), "--check"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_the_developer_guide_stays_a_guide():
    """At most 240 lines (measurements live in docs/performance.md, pymeshlab's facts in
    docs/pymeshlab.md), and every page it links to exists."""
    guide = (ROOT / "docs" / "developer.md").read_text(encoding="utf-8")
    assert len(guide.splitlines()) <= 240
    links = re.findall(r"\]\(([\w./-]+\.md)\)", guide)
    assert {"performance.md", "pymeshlab.md", "severity.md"} <= set(links)
    assert [link for link in links if not (ROOT / "docs" / link).is_file()] == []


def test_the_code_points_at_no_document_outside_the_repository():
    """Docstrings name pages of docs/, not a DESIGN.md that only the authors' machine holds."""
    assert [str(p.relative_to(ROOT)) for p in (ROOT / "nm_filters").rglob("*.py")
            if "DESIGN.md" in p.read_text(encoding="utf-8")] == []


def test_the_type_stub_is_fresh():
    """nm_filters/__init__.pyi is what docs/generate_stub.py makes from today's registry."""
    import subprocess
    import sys
    result = subprocess.run([sys.executable, str(ROOT / "docs" / "generate_stub.py"), "--check"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_the_type_stub_declares_every_public_name_and_each_filters_signature():
    import ast
    import inspect

    import nm_filters
    tree = ast.parse((ROOT / "nm_filters" / "__init__.pyi").read_text(encoding="utf-8"))
    declared = {alias.asname for node in tree.body if isinstance(node, ast.ImportFrom) for alias in node.names}
    functions = {node.name: node for node in tree.body if isinstance(node, ast.FunctionDef)}
    assert set(nm_filters.__all__) <= declared | set(functions)
    assert set(functions) == set(nm_filters.list_filters())
    for name, node in functions.items():
        real = inspect.signature(getattr(nm_filters, name)).parameters
        stub = [a.arg for a in node.args.posonlyargs + node.args.kwonlyargs]
        assert stub == list(real), name
        defaults = [ast.literal_eval(d) for d in node.args.kw_defaults]
        assert defaults == [list(p.default) if isinstance(p.default, tuple) else p.default
                            for p in list(real.values())[1:]], name
        assert ast.get_docstring(node) == nm_filters.filter_info(name)["summary"]
