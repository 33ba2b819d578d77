"""nm_filters: pymeshlab filters that corrupt triangle meshes the way real 3D scanning does.

Every filter is a plain function ``nm_filters.<name>(ms, **params) -> ms`` that acts on
the current mesh of a ``pymeshlab.MeshSet`` in place; :func:`install` also makes them
methods of ``pymeshlab.MeshSet``. The filter modules (and scipy) are imported when a
filter is first looked up, so ``import nm_filters`` costs little more than pymeshlab's.

Examples
--------
>>> import pymeshlab, nm_filters
>>> ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
>>> ms = nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=1)
>>> nm_filters.history(ms)[0]["filter"]
'apply_coord_noise_gaussian'
"""

from pathlib import Path as _Path

from ._version import __version__
from .errors import MeshError, NMFilterError, NMFilterWarning, ParameterError, UnknownFilterError
from .loading import MeshFileError, load
from .pipelines.outputs import save
from .records import ground_truth, history
from .records import write_attributes as write_ground_truth_attributes
from .registry import apply_filter, filter_info, get_spec, install, is_nm_filter, list_filters, uninstall
from .samples import sample_mesh
from .severity import corrupt

# The modules that moved into nm_filters.pipelines and nm_filters.evaluation keep their old
# import paths (``from nm_filters.pipeline import Pipeline`` in a user's pipeline script):
# the folder _moved/ holds one alias module per old name and is searched for submodules too.
__path__.append(str(_Path(__file__).with_name("_moved")))
_MOVED = frozenset(p.stem for p in _Path(__path__[-1]).glob("*.py"))

_API = [
    "__version__", "apply_filter", "filter_info", "install", "uninstall", "list_filters", "ground_truth",
    "history", "save", "write_ground_truth_attributes", "corrupt", "sample_mesh", "load", "NMFilterError",
    "NMFilterWarning", "ParameterError", "MeshError", "MeshFileError", "UnknownFilterError",
]


def __getattr__(name: str):
    """Every registered filter as ``nm_filters.<name>``, and ``__all__``, looked up lazily."""
    if name == "__all__":
        return _API + list_filters()
    if not name.startswith("_") and is_nm_filter(name):
        return get_spec(name).function
    if name in globals():  # a subpackage the filter lookup has just imported
        return globals()[name]
    if name in _MOVED:  # ``nm_filters.benchmark.run`` after a plain ``import nm_filters``
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module 'nm_filters' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(list_filters()))
