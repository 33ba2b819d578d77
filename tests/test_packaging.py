"""The wheel: one top-level package, the meshlab scripts inside it, found when installed.

Builds a wheel of the checkout, installs it into a fresh virtual environment (the system's
site-packages give the dependencies; nm_filters itself must come from the wheel) and runs
``nm-filters run remesh_then_noise`` there, outside the repository.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pymeshlab
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _build_isolation() -> list[str]:
    """pip's build flags: the installed setuptools when it can build a wheel itself (70.1 and
    later have bdist_wheel, older ones with the wheel package), which needs no network; else
    pip's isolated build, which fetches setuptools."""
    import importlib.util

    import setuptools
    version = tuple(int(part) for part in setuptools.__version__.split(".")[:2] if part.isdigit())
    return ["--no-build-isolation"] if version >= (70, 1) or importlib.util.find_spec("wheel") else []


def _environment() -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    return env


@pytest.mark.slow
def test_the_installed_wheel_ships_the_scripts_inside_nm_filters_and_finds_them(tmp_path):
    env = _environment()
    source = tmp_path / "source"   # a copy: pip builds in the tree, and a stale build/ would ship
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "nm_filters", "meshlab_scripts"):
        copy = shutil.copytree if (ROOT / name).is_dir() else shutil.copy2
        copy(ROOT / name, source / name, **({"ignore": shutil.ignore_patterns("__pycache__")}
                                            if (ROOT / name).is_dir() else {}))
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(source), "--no-deps", *_build_isolation(),
                    "-q", "-w", str(wheels)], check=True, capture_output=True, text=True, env=env, cwd=tmp_path)
    wheel = next(wheels.glob("nm_filters-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assert {n.split("/")[0] for n in names if not n.split("/")[0].endswith((".dist-info", ".data"))} \
        == {"nm_filters"}                                 # no second top-level package
    tree = {str(p.relative_to(ROOT)) for p in (ROOT / "nm_filters").rglob("*.py")}
    tree |= {"nm_filters/meshlab_scripts/" + p.name for p in (ROOT / "meshlab_scripts").glob("*.py")}
    tree |= {"nm_filters/__init__.pyi", "nm_filters/py.typed"}
    assert tree - set(names) == set()                    # every module, script and the stub

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", "--without-pip", str(venv)],
                   check=True, env=env)
    python = venv / "bin" / "python"
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "--no-index",
                    "-q", str(wheel)],
                   check=True, capture_output=True, text=True, env=env, cwd=tmp_path)
    work = tmp_path / "elsewhere"
    (work / "in").mkdir(parents=True)
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=2)
    ms.save_current_mesh(str(work / "in" / "ball.ply"))
    where = subprocess.run([str(python), "-c", "import nm_filters, nm_filters.pipelines.pipeline_files as p; "
                            "print(nm_filters.__file__); print(p.SCRIPTS_DIR)"],
                           check=True, capture_output=True, text=True, env=env, cwd=work).stdout.split()
    site = str(venv / "lib")
    assert where[0].startswith(site) and where[1].startswith(site), where   # the wheel's copy
    assert Path(where[1]).name == "meshlab_scripts" and Path(where[1]).parent.name == "nm_filters"
    done = subprocess.run([str(venv / "bin" / "nm-filters"), "run", "remesh_then_noise",
                           "--input", "in", "--output", "out"],
                          capture_output=True, text=True, env=env, cwd=work, timeout=120)
    assert done.returncode == 0, done.stderr
    outputs = sorted(p.name for p in (work / "out").rglob("*.ply"))
    assert len(outputs) == 2, outputs                   # the script's two variants of ball.ply
