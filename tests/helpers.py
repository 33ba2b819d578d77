"""Helpers for the tests: meshes pymeshlab ships or generates, and the real data in ../shared/data.

Imported by the test modules (``from helpers import load, sphere``); the fixtures built on
them are in conftest.py.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pymeshlab
import pytest

SHARED_DATA = Path(os.environ.get("NM_SHARED_DATA", Path(__file__).resolve().parents[2] / "shared" / "data"))
SAMPLE_MESHES = Path(pymeshlab.__file__).parent / "tests" / "sample_meshes"


def shared_file(relative: str) -> Path:
    """A file of ../shared/data, or skip the test with a reason when it is absent."""
    path = SHARED_DATA / relative
    if not path.exists():
        pytest.skip(f"real test data {relative} not found (expected ../shared/data beside the project)")
    return path


def load(path) -> pymeshlab.MeshSet:
    """A MeshSet with ``path`` loaded as its current mesh."""
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(path))
    return ms


def sphere(subdiv: int = 3) -> pymeshlab.MeshSet:
    """A MeshSet holding pymeshlab's icosphere (subdiv 3: 642 vertices, 1280 faces)."""
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=subdiv)
    return ms


def coords(ms) -> np.ndarray:
    """A copy of the current mesh's vertex coordinates."""
    return np.array(ms.current_mesh().vertex_matrix())


def assert_refused_untouched(filter_function, params: dict, parameter: str, error=None, *,
                             unstamped: bool = True):
    """``filter_function(sphere(3), seed=0, **params)`` raises ``error`` (default any
    NMFilterError) naming ``parameter``, and the MeshSet is as it was: one mesh, the same
    coordinates and faces, and (``unstamped``) no ground truth."""
    import nm_filters
    ms = sphere(3)
    before, faces = coords(ms), np.array(ms.current_mesh().face_matrix())
    with pytest.raises(error or nm_filters.NMFilterError) as err:
        filter_function(ms, seed=0, **params)
    assert err.value.parameter == parameter
    assert ms.mesh_number() == 1 and np.array_equal(coords(ms), before)
    assert np.array_equal(ms.current_mesh().face_matrix(), faces)
    assert not unstamped or nm_filters.ground_truth(ms) == {}
