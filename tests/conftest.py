"""Shared fixtures: meshes pymeshlab ships or generates (helpers in helpers.py)."""

from __future__ import annotations

from pathlib import Path

import pymeshlab
import pytest

from helpers import SAMPLE_MESHES, load, sphere


@pytest.fixture
def sphere_ms() -> pymeshlab.MeshSet:
    return sphere(3)


@pytest.fixture
def bunny_path() -> Path:
    return SAMPLE_MESHES / "bunny.obj"


@pytest.fixture
def bunny_ms(bunny_path) -> pymeshlab.MeshSet:
    return load(bunny_path)


@pytest.fixture(autouse=True)
def _pymeshlab_as_shipped():
    """Every test starts and ends with pymeshlab's classes as pymeshlab made them: a test (or
    a document block) that calls ``nm_filters.install()`` does not change the tests after it."""
    import nm_filters
    yield
    nm_filters.uninstall()
