"""Pipelines from files: JSON, TOML, MeshLab ``.mlx`` scripts and meshlab scripts.

A meshlab script is a Python file of the project's ``meshlab_scripts/`` folder (or any
path) defining a module-level ``PIPELINE``; it can be named without its folder
(``load_pipeline("paper_table1")``). Installed, that folder is the package
``nm_filters.meshlab_scripts`` (:data:`SCRIPTS_PACKAGE`), where the names are looked up. The pipeline model itself is
:mod:`nm_filters.pipelines.pipeline`, the ``.mlx`` format :mod:`nm_filters.pipelines.mlx`.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

from ..errors import NMFilterError, suggest
from .mlx import load_mlx
from .pipeline import Pipeline

__all__ = ["load_pipeline", "script_path", "SCRIPTS_DIR", "SCRIPTS_PACKAGE"]

#: The package of the meshlab scripts: the repository's top-level ``meshlab_scripts/`` folder,
#: installed inside nm_filters (pyproject.toml maps it; nothing else is installed at the top).
SCRIPTS_PACKAGE = "nm_filters.meshlab_scripts"


def _scripts_dir() -> Path:
    """The folder of :data:`SCRIPTS_PACKAGE`; in a source checkout used without installing
    it (only on ``PYTHONPATH``), where that package does not exist, the folder itself."""
    spec = importlib.util.find_spec(SCRIPTS_PACKAGE)
    if spec is not None and spec.submodule_search_locations:
        return Path(next(iter(spec.submodule_search_locations)))
    return Path(__file__).resolve().parents[2] / "meshlab_scripts"


SCRIPTS_DIR = _scripts_dir()


def script_path(name_or_path) -> Path:
    """The file of a meshlab script given by path or by name (``paper_table1``).

    Names are looked up in the package of the scripts (:data:`SCRIPTS_PACKAGE`).

    Examples
    --------
    >>> script_path("paper_table1").name
    'paper_table1.py'
    """
    path = Path(name_or_path)
    if path.is_file():
        return path
    candidate = SCRIPTS_DIR / f"{path.stem if path.suffix == '.py' else path.name}.py"
    if candidate.is_file():
        return candidate
    available = sorted(p.stem for p in SCRIPTS_DIR.glob("[!_]*.py")) if SCRIPTS_DIR.is_dir() else []
    close = suggest(candidate.stem, available)
    raise FileNotFoundError(f"no pipeline file or meshlab script {name_or_path!r}"
                            + ("; did you mean " + " or ".join(map(repr, close)) + "?" if close else "")
                            + (f" (scripts: {', '.join(available)})" if available else ""))


def load_pipeline(source) -> Pipeline:
    """A pipeline from a ``.json``/``.toml``/``.mlx`` file, a meshlab script path or name.

    A meshlab script is a Python file defining a module-level ``PIPELINE``.

    Examples
    --------
    >>> load_pipeline("paper_table1").name
    'paper_table1'
    """
    if isinstance(source, Pipeline):
        return source
    path = Path(source)
    suffix = path.suffix.lower()
    if suffix in (".json", ".toml", ".mlx"):
        if not path.is_file():
            raise FileNotFoundError(f"pipeline file {path} not found")
        if suffix == ".mlx":
            return load_mlx(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8")) if suffix == ".json" else _read_toml(path)
            return Pipeline.from_dict(data)
        except UnicodeDecodeError:
            raise NMFilterError("pipeline", f"{path} is not a {suffix[1:].upper()} text file "
                                "(binary bytes)") from None
        except RecursionError:
            raise NMFilterError("pipeline", f"{path} nests lists or tables too deeply") from None
        except (ValueError, TypeError, AttributeError, KeyError) as error:   # JSON/TOML decode, odd shapes
            if isinstance(error, NMFilterError):   # the same error, naming the file
                raise type(error)(error.filter_name, f"{path}: {error.message}", error.parameter) from None
            raise NMFilterError("pipeline", f"{path} is not valid {suffix[1:].upper()}: {error}") from None
    if suffix not in ("", ".py"):
        raise NMFilterError("pipeline", f"{path} is not a pipeline: give a .json, .toml or .mlx file, "
                            "a meshlab script (.py) or a script name")
    path = script_path(source)
    spec = importlib.util.spec_from_file_location(f"nm_meshlab_script_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except Exception as error:   # the script's own error, in one line (--debug shows where)
        raise NMFilterError("pipeline", f"the meshlab script {path} failed: {type(error).__name__}: "
                            + " ".join(str(error).split())) from error
    pipeline = getattr(module, "PIPELINE", None)
    if not isinstance(pipeline, Pipeline):
        raise NMFilterError("pipeline", f"{path} defines no module-level PIPELINE (a Pipeline)")
    return pipeline


def _read_toml(path: Path) -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        try:
            import tomli as tomllib
        except ModuleNotFoundError:
            raise NMFilterError("pipeline", "reading TOML on Python 3.10 needs 'tomli' "
                                "(pip install tomli), or use a .json pipeline") from None
    with open(path, "rb") as handle:
        return tomllib.load(handle)
