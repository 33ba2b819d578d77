"""The package's structure: an import graph without cycles, and light start-up.

Every import counts, also those inside functions and those of :func:`nm_filters.lazy.lazy_import`;
only the discovery of filter and command modules by name through ``importlib`` is left out.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import nm_filters

PACKAGE = Path(nm_filters.__file__).resolve().parent
BUNNY = Path(nm_filters.sample_mesh("bunny"))


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in PACKAGE.rglob("*.py")}


def imported_modules(name: str, path: Path) -> set[str]:
    """Every module that ``name`` imports, wherever the import statement stands."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([node.module] if node.module else []))
            for alias in node.names:
                found.add(f"{base}.{alias.name}" if f"{base}.{alias.name}" in MODULES else base)
        elif (isinstance(node, ast.Call) and getattr(node.func, "id", None) == "lazy_import"
              and node.args and isinstance(node.args[0], ast.Constant)):
            found.add(node.args[0].value)
    return found - {name}


IMPORTS = {name: imported_modules(name, path) for name, path in MODULES.items()}
GRAPH = {name: {m for m in imports if m in MODULES} for name, imports in IMPORTS.items()}


def find_cycle(graph: dict) -> list | None:
    state, stack = {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                cycle = visit(nxt)
                if cycle:
                    return cycle
        state[node] = "done"
        stack.pop()
        return None

    for node in sorted(graph):
        if node not in state:
            cycle = visit(node)
            if cycle:
                return cycle
    return None


def test_the_graph_sees_imports_inside_functions():
    assert "nm_filters.meshset" in GRAPH["nm_filters.registry.catalogue"]
    assert find_cycle({"a": {"b"}, "b": {"a"}}) == ["a", "b", "a"]


def test_no_import_cycle_in_the_package():
    assert find_cycle(GRAPH) is None


def test_batch_does_not_import_the_command_line():
    assert "nm_filters.cli" not in GRAPH["nm_filters.pipelines.batch"]


def test_kernels_never_import_pymeshlab_or_the_glue():
    for name in MODULES:
        if name.startswith("nm_filters.kernels"):
            assert not any(m.split(".")[0] == "pymeshlab" for m in IMPORTS[name]), name
            assert not {m for m in GRAPH[name]
                        if not m.startswith("nm_filters.kernels") and m != "nm_filters.lazy"}, name


def test_import_is_light_and_filters_load_when_first_used():
    code = ("import sys, nm_filters; heavy = sorted(m for m in sys.modules if m.startswith(('scipy', 'numba')) "
            "or m.startswith('nm_filters.filters.') or m.startswith('nm_filters.kernels.')); "
            "print(heavy); nm_filters.apply_coord_noise_gaussian; "
            "print(sorted(m for m in sys.modules if m.startswith('nm_filters.filters.'))); "
            "print(sorted(m for m in sys.modules if m.startswith(('scipy', 'numba'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    before, after, scipy_after = out.splitlines()
    assert before == "[]"
    assert "'nm_filters.filters.node'" in after and "'nm_filters.filters.topology'" in after
    assert scipy_after == "[]"   # every filter declared, no scipy (or Numba) kernel imported yet


def test_the_command_line_imports_nothing_heavy_to_apply_node_noise(tmp_path):
    """Not scipy, nor the batch engine and its worker pool, nor importlib.metadata (the
    sidecar's versions are read from the METADATA files)."""
    heavy = ("scipy", "numba", "nm_filters.pipelines.batch", "nm_filters.pipelines.workers", "nm_filters.pipelines.pipeline_files",
             "multiprocessing", "importlib.metadata")
    code = ("import sys; from nm_filters.cli import main; "
            f"main(['apply', 'apply_coord_noise_gaussian', {str(BUNNY)!r}, {str(tmp_path / 'o.ply')!r}, "
            f"'--seed', '1']); print(sorted(m for m in sys.modules if m in {heavy!r} "
            f"or m.startswith({tuple(h + '.' for h in heavy)!r})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.splitlines()[-1] == "[]"
    sidecar = json.loads((tmp_path / "o.ply.json").read_text())
    assert sidecar["versions"]["pymeshlab"] not in ("", "unknown")


def test_the_developer_guides_example_filter_runs_as_written():
    """docs/developer.md's "How to add a filter" example, in a fresh process: it registers,
    its check refuses crossed bounds, and its docstring gets the generated Parameters."""
    guide = (PACKAGE.parent / "docs" / "developer.md").read_text(encoding="utf-8")
    code = guide.split("```python\n", 1)[1].split("```", 1)[0]
    code = code.replace("from .. import", "from nm_filters import").replace("from ..", "from nm_filters.")
    code = code.replace("from ._", "from nm_filters.filters._")   # the filters' helpers beside them
    code += (
        "\nimport pymeshlab, nm_filters\n"
        "ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)\n"
        "nm_filters.apply_coord_noise_band(ms, low=0.1, high=0.2, seed=0)\n"
        "assert nm_filters.history(ms)[-1]['info']['unit_length'] > 0\n"
        "try:\n    nm_filters.apply_coord_noise_band(ms, low=0.3, high=0.2)\n"
        "except nm_filters.ParameterError as error:\n    assert error.parameter == 'low'\n"
        "else:\n    raise AssertionError('crossed bounds accepted')\n"
        "assert 'high : float, default 0.3' in nm_filters.apply_coord_noise_band.__doc__\n")
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)


ROOT = PACKAGE.parent
#: the scripts beside the package: they use the library as any user would
SCRIPTS = {f"{folder}/{p.name}": p for folder in ("meshlab_scripts", "benchmarks", "docs")
           for p in sorted((ROOT / folder).glob("*.py"))}


def _imports_of_script(path: Path) -> set[str]:
    return {m for m in imported_modules("__script__", path) if m.startswith("nm_filters")}


def test_only_the_command_line_imports_the_command_modules():
    """The library (and the scripts beside it) never imports ``nm_filters.commands``: a command
    module reads its arguments and calls the library, not the other way round."""
    def commands(imports):
        return sorted(m for m in imports if m == "nm_filters.commands" or m.startswith("nm_filters.commands."))

    offenders = {name: commands(IMPORTS[name]) for name in MODULES
                 if name != "nm_filters.cli" and not name.startswith("nm_filters.commands")}
    offenders.update({name: commands(_imports_of_script(path)) for name, path in SCRIPTS.items()})
    assert {name: found for name, found in offenders.items() if found} == {}
    assert SCRIPTS and "nm_filters.commands" in IMPORTS["nm_filters.cli"]


def meshset_uses(path: Path) -> list[str]:
    """pymeshlab imports and MeshSet method calls of a module: every call of a method of
    ``ms`` (the name every filter gives its MeshSet) and every ``.current_mesh()``."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            found += [f"line {node.lineno}: import {n}" for n in names if n.split(".")[0] == "pymeshlab"]
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            receiver = node.func.value
            if (isinstance(receiver, ast.Name) and receiver.id == "ms") or node.func.attr == "current_mesh":
                found.append(f"line {node.lineno}: .{node.func.attr}()")
    return found


def test_filter_modules_leave_the_meshset_to_the_glue_module():
    """Only meshset.py reads or writes a MeshSet: no module in filters/ imports pymeshlab or
    calls a MeshSet method (helpers included)."""
    assert meshset_uses(PACKAGE / "meshset.py")            # the detector finds what is there
    modules = {name: path for name, path in MODULES.items() if name.startswith("nm_filters.filters.")}
    uses = {name: meshset_uses(path) for name, path in modules.items()}
    assert {name: found for name, found in uses.items() if found} == {}


#: filter modules written against a target (nm_filters/filters/_targets.py): no MeshSet in them
TARGET_MODULES = ["nm_filters.filters.node", "nm_filters.filters.topology", "nm_filters.filters.patch",
                  "nm_filters.filters.sensor", "nm_filters.filters._selection_pairs", "nm_filters.arrays",
                  "nm_filters.arrays._target"]


def test_filters_written_against_a_target_import_no_pymeshlab_and_call_no_meshset_method():
    import pymeshlab
    methods = {n for n in dir(pymeshlab.MeshSet) + dir(pymeshlab.Mesh) if not n.startswith("_")}
    for name in TARGET_MODULES:
        assert not any(m.split(".")[0] == "pymeshlab" for m in IMPORTS[name]), name
        tree = ast.parse(MODULES[name].read_text(encoding="utf-8"))
        called = {node.func.attr for node in ast.walk(tree)
                  if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                  and node.func.attr in methods
                  and getattr(node.func.value, "id", None) != "meshset"}   # the glue's own helpers
        assert not called, f"{name} calls MeshSet methods {sorted(called)}"


def test_the_package_root_holds_at_most_sixteen_modules_and_the_layers_are_subpackages():
    root = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert len(root) <= 16, root
    for layer in ("pipelines", "evaluation", "filters", "kernels", "commands", "arrays"):
        assert (PACKAGE / layer / "__init__.py").exists(), layer
    assert not [m for m in MODULES if m.startswith("nm_filters.filters._") and
                any(f"nm_filters.filters.{c}" in GRAPH[m] for c in ("node", "topology", "patch", "sensor"))]


def test_the_old_module_paths_still_import_the_moved_modules():
    code = ("import nm_filters, sys\n"
            "from nm_filters.pipeline import Pipeline\n"
            "from nm_filters.pipelines.pipeline import Pipeline as moved\n"
            "import nm_filters.batch, nm_filters.stats\n"
            "assert Pipeline is moved and nm_filters.batch is sys.modules['nm_filters.pipelines.batch']\n"
            "assert nm_filters.stats is sys.modules['nm_filters.evaluation.stats']\n"
            "print(nm_filters.benchmark.run.__module__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "nm_filters.evaluation.benchmark"
    aliases = {p.stem for p in (PACKAGE / "_moved").glob("*.py")}
    assert aliases and all(f"nm_filters.pipelines.{a}" in MODULES or f"nm_filters.evaluation.{a}" in MODULES
                           for a in aliases)


def test_no_module_of_the_registry_is_over_350_lines():
    """The registry is a package of one module a job (issue 20): each says its job in a
    docstring and none is over 350 lines."""
    modules = sorted((PACKAGE / "registry").glob("*.py"))
    assert len(modules) >= 4
    lengths = {p.name: len(p.read_text(encoding="utf-8").splitlines()) for p in modules}
    assert {name: n for name, n in lengths.items() if n > 350} == {}
    assert [p.name for p in modules if ast.get_docstring(ast.parse(p.read_text(encoding="utf-8"))) is None] == []


def test_the_module_map_names_every_module():
    guide = (PACKAGE.parent / "docs" / "developer.md").read_text(encoding="utf-8")
    layered = [p for p in PACKAGE.glob("*.py")] + [p for sub in ("pipelines", "evaluation", "registry")
                                                  for p in (PACKAGE / sub).glob("*.py") if p.name != "__init__.py"]
    layered += [p for p in (PACKAGE / "filters").glob("_*.py") if p.name != "__init__.py"]
    missing = [str(p.relative_to(PACKAGE)) for p in layered if f"`{p.name}`" not in guide and p.name not in guide]
    assert not missing, f"docs/developer.md's module map does not name {missing}"
