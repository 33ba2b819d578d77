"""Property-based robustness: every registered filter on small messy meshes with random valid parameters.

Each call must either give a valid mesh (finite coordinates, valid face indices) or raise the
library's own error; a crash of the interpreter would end the test run.
"""

from __future__ import annotations

import numpy as np
import pymeshlab
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import nm_filters
from nm_filters.errors import NMFilterError
from nm_filters.registry import get_spec


@st.composite
def messy_meshes(draw):
    """Small meshes: open or closed pieces, degenerate faces, duplicated and unreferenced vertices,
    several components."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    pieces_v, pieces_f, offset = [], [], 0
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["sphere", "grid", "soup", "cube"]))
        ms = pymeshlab.MeshSet()
        if kind == "sphere":
            ms.create_sphere(subdiv=draw(st.integers(0, 2)))
        elif kind == "cube":
            ms.create_cube()
        elif kind == "grid":
            ms.create_grid(numvertx=draw(st.integers(2, 6)), numverty=draw(st.integers(2, 6)))
        if kind == "soup":
            v = rng.normal(size=(draw(st.integers(3, 12)), 3))
            f = rng.integers(0, len(v), size=(draw(st.integers(1, 10)), 3))
        else:
            v, f = ms.current_mesh().vertex_matrix(), ms.current_mesh().face_matrix()
        v = v * draw(st.sampled_from([1e-3, 1.0, 1e3])) + rng.normal(size=3)
        pieces_v.append(v)
        pieces_f.append(f + offset)
        offset += len(v)
    vertices, faces = np.vstack(pieces_v), np.vstack(pieces_f)
    if draw(st.booleans()):   # duplicated vertices
        vertices = np.vstack([vertices, vertices[: draw(st.integers(1, 3))]])
    if draw(st.booleans()):   # unreferenced vertices
        vertices = np.vstack([vertices, rng.normal(size=(draw(st.integers(1, 3)), 3))])
    if draw(st.booleans()):   # degenerate faces: repeated index, and collinear
        faces = np.vstack([faces, [[0, 0, 1]]])
        vertices = np.vstack([vertices, [[0, 0, 0], [1, 1, 1], [2, 2, 2]]])
        n = len(vertices)
        faces = np.vstack([faces, [[n - 3, n - 2, n - 1]]])
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(np.ascontiguousarray(vertices, float), np.ascontiguousarray(faces, np.int32)))
    return ms


def value_strategy(param):
    if param.kind == "bool":
        return st.booleans()
    if param.kind == "choice":
        return st.sampled_from(param.choices)
    if param.kind == "subset":
        return st.lists(st.sampled_from(param.choices), min_size=1, unique=True)
    if param.kind == "point":
        point = st.tuples(*[st.floats(-5, 5, allow_nan=False)] * 3)
        return st.one_of(st.none(), point) if param.allow_none else point
    if param.name == "seed":
        return st.integers(0, 2**32)
    default = param.default if isinstance(param.default, (int, float)) and param.default is not None else 1
    low = param.low if param.low is not None else min(-abs(default) * 4 - 1, default)
    high = param.high if param.high is not None else max(abs(default) * 4 + 1, low + 1)
    if param.kind == "int":
        high = min(high, max(int(low) + 6, 2 * int(default)))   # keep rings, iterations and hops small
        base = st.integers(int(np.ceil(low + (1 if param.low_open else 0))), int(high))
    else:
        high = min(high, low + max(4 * abs(default), 1.0))
        base = st.floats(low, high, exclude_min=param.low_open, exclude_max=param.high_open,
                         allow_nan=False, allow_infinity=False)
    return st.one_of(st.none(), base) if param.allow_none else base


def params_strategy(name):
    return st.fixed_dictionaries({p.name: value_strategy(p) for p in get_spec(name).params})


@pytest.mark.filterwarnings("ignore:.*beyond the cluster's reach:nm_filters.errors.NMFilterWarning")
@pytest.mark.parametrize("name", nm_filters.list_filters())
def test_filter_on_messy_meshes_gives_valid_mesh_or_own_error(name):
    @settings(max_examples=12, deadline=None, database=None, derandomize=True,   # the same examples every run
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(ms=messy_meshes(), params=params_strategy(name))
    def check(ms, params):
        before = ms.current_mesh().vertex_matrix().copy(), ms.current_mesh().face_matrix().copy()
        try:
            nm_filters.apply_filter(ms, name, **params)
        except NMFilterError as error:
            assert name in str(error)
            # refused: coordinates and faces exactly as they were
            assert np.array_equal(ms.current_mesh().vertex_matrix(), before[0])
            assert np.array_equal(ms.current_mesh().face_matrix(), before[1])
            return
        mesh = ms.current_mesh()
        assert np.all(np.isfinite(mesh.vertex_matrix()))
        if mesh.face_number():
            faces = mesh.face_matrix()
            assert faces.min() >= 0 and faces.max() < mesh.vertex_number()
        truth = nm_filters.ground_truth(ms)
        assert all(np.all(np.isfinite(v)) for v in truth.values()
                   if isinstance(v, np.ndarray) and v.dtype.kind == "f")

    check()
