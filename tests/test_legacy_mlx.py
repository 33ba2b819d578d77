""".mlx scripts of MeshLab 1.2–2016.12 (nm_filters.pipelines.legacy_filters): every mapped old filter runs
on a shipped or built mesh with the EFFECT the old filter had, the table holds only filters and
parameters pymeshlab has, and bad old scripts are refused in one line.
"""

from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pymeshlab
import pytest

from nm_filters.errors import NMFilterError, ParameterError, UnknownFilterError
from nm_filters.pipelines.legacy_filters import LegacyFilterWarning, legacy_filters
from nm_filters.pipelines.mlx import load_mlx, python_filter_name
from nm_filters.pipelines.pipeline_files import load_pipeline
from nm_filters.pymeshlab_params import declared_parameters
from nm_filters.registry import pymeshlab_filter_names

from helpers import SAMPLE_MESHES, load

TABLE = legacy_filters()
MAPPED = sorted(name for name, entry in TABLE.items() if entry.kind == "mapped")


def old_filter(name: str, **values) -> str:
    """A ``<filter>`` element as MeshLab wrote it: each value with the old parameter's type."""
    params = TABLE[name].params if name in TABLE else {}
    lines = [f' <filter name="{name}">']
    for param, value in values.items():
        kind = params[param][0] if param in params else {bool: "Bool", int: "Int", str: "String"}.get(
            type(value), "AbsPerc" if isinstance(value, tuple) and len(value) == 2 else "Float")
        if kind == "Bool":
            attrs = f'value="{str(value).lower()}"'
        elif kind == "Point3f":
            attrs = 'x="{}" y="{}" z="{}"'.format(*value)
        elif kind == "AbsPerc":
            attrs = f'value="{value[0]}" min="0" max="{value[1]}"'
        else:
            attrs = f'value="{value}"'
        lines.append(f'  <Param type="Rich{kind}" name="{param}" {attrs}/>')
    return "\n".join(lines + [" </filter>"])


def script(tmp_path, *filters: str, name="old.mlx"):
    path = tmp_path / name
    path.write_text("<!DOCTYPE FilterScript>\n<FilterScript>\n" + "\n".join(filters) + "\n</FilterScript>\n",
                    encoding="utf-8")
    return path


def run_old(tmp_path, ms, *filters: str, warned: bool = True):
    """Load the old script (one LegacyFilterWarning per old filter, or none) and run it on ``ms``."""
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        pipeline = load_mlx(script(tmp_path, *filters))
    legacy = [w for w in seen if issubclass(w.category, LegacyFilterWarning)]
    assert len(legacy) == (len(filters) if warned else 0), [str(w.message) for w in seen]
    for warning, step in zip(legacy, pipeline.variants[""]):
        assert repr(step.filter) in str(warning.message)
    pipeline.apply(ms)
    return ms


def mesh_set(vertices, faces, **arrays) -> pymeshlab.MeshSet:
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(np.asarray(vertices, float), np.asarray(faces, np.int32), **arrays))
    return ms


def vf(ms):
    m = ms.current_mesh()
    return np.array(m.vertex_matrix()), np.array(m.face_matrix())


def direct(ms, filter_name, **params):
    ms.apply_filter(filter_name, **params)
    return ms


def same_mesh(a, b):
    (va, fa), (vb, fb) = vf(a), vf(b)
    return va.shape == vb.shape and fa.shape == fb.shape and np.allclose(va, vb) and np.array_equal(fa, fb)


def bunny():
    return load(SAMPLE_MESHES / "bunny.obj")


def grid(n=5):
    """A flat n × n grid of unit squares split into triangles, normals up."""
    xs, ys = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0))
    vertices = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)])
    faces = []
    for i in range(n):
        for j in range(n):
            a, b, c, d = i * (n + 1) + j, i * (n + 1) + j + 1, (i + 1) * (n + 1) + j + 1, (i + 1) * (n + 1) + j
            faces += [(a, b, c), (a, c, d)]
    return vertices, np.array(faces)


def face_normals(vertices, faces):
    n = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def signed_volume(ms):
    v, f = vf(ms)
    return float(np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6)


def topology(ms):
    return ms.get_topological_measures()


def diag(ms):
    return ms.current_mesh().bounding_box().diagonal()


# -- one effect check per mapped old filter --------------------------------------------------------

def _duplicated_vertices(tmp_path, name):
    v, f = vf(bunny())
    copies = f.copy()
    copies[1::2] += len(v)           # every second face on a copy of the vertices
    ms = run_old(tmp_path, mesh_set(np.vstack([v, v]), copies), old_filter(name))
    assert ms.current_mesh().vertex_number() == len(v)   # the copies merged into the originals


def _unreferenced(tmp_path, name):
    ms = load(SAMPLE_MESHES / "airplane.obj")
    referenced = len(np.unique(vf(ms)[1]))
    assert ms.current_mesh().vertex_number() > referenced
    run_old(tmp_path, ms, old_filter(name))
    assert ms.current_mesh().vertex_number() == referenced


def _non_manifold_edges(tmp_path, name):
    v, f = vf(bunny())
    apex = len(v)   # a third face on the edge of faces 0 and its neighbour: a non-manifold edge
    ms = mesh_set(np.vstack([v, v[f[0, :2]].mean(axis=0) + [0, 0, 0.01]]), np.vstack([f, [f[0, 1], f[0, 0], apex]]))
    assert topology(ms)["non_two_manifold_edges"] > 0
    run_old(tmp_path, ms, old_filter(name))
    assert topology(ms)["non_two_manifold_edges"] == 0 and ms.current_mesh().face_number() < len(f) + 1


def _non_manifold_vertices(tmp_path, name):
    ms = load(SAMPLE_MESHES / "rangemaps/face000.ply")
    assert topology(ms)["non_two_manifold_vertices"] == 6
    vertices = ms.current_mesh().vertex_number()
    run_old(tmp_path, ms, old_filter(name, VertDispRatio=0))
    assert topology(ms)["non_two_manifold_vertices"] == 0 and ms.current_mesh().vertex_number() > vertices


def _folded_face(tmp_path, name):
    v, f = grid()
    a, b, c = f[20]   # an interior face; move c just across the edge ab: only this face flips
    mid, inward = (v[a] + v[b]) / 2, (v[a] + v[b]) / 2 - v[c]
    v[c] = mid + 0.05 * inward / np.linalg.norm(inward)
    assert (face_normals(v, f)[:, 2] < 0).sum() == 1
    ms = run_old(tmp_path, mesh_set(v, f), old_filter(name))
    v2, f2 = vf(ms)
    assert len(f2) == len(f) and (face_normals(v2, f2)[:, 2] < 0).sum() == 0


def _with_small_piece():
    v, f = vf(bunny())
    piece = np.array([[1.0, 1, 1], [1.001, 1, 1], [1, 1.001, 1], [1, 1, 1.001]])
    tetra = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]) + len(v)
    return mesh_set(np.vstack([v, piece]), np.vstack([f, tetra])), len(v) + 4, len(f)


def _small_pieces_by_diameter(tmp_path, name):
    ms, vertices, faces = _with_small_piece()
    run_old(tmp_path, ms, old_filter(name, MinComponentDiag=(0.01, diag(ms))))
    # the piece's faces are gone; as in 1.3.0 its vertices stay (no removeUnref step)
    assert ms.current_mesh().face_number() == faces and ms.current_mesh().vertex_number() == vertices


def _small_pieces_by_face_number(tmp_path, name):
    ms, vertices, faces = _with_small_piece()
    run_old(tmp_path, ms, old_filter(name, MinComponentSize=10))
    assert ms.current_mesh().face_number() == faces and ms.current_mesh().vertex_number() == vertices


def _t_vertex_mesh():
    """A rectangle whose vertex M lies almost on the edge AB (the sliver ABM holds a T-vertex),
    and a triangle ABE below AB to flip it with."""
    v = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0], [1, 0.001, 0], [1, -1, 0]], float)
    f = np.array([[0, 4, 3], [4, 2, 3], [4, 1, 2], [0, 1, 4], [0, 5, 1]])
    return v, f


def _t_vertices(method):
    def check(tmp_path, name):
        v, f = _t_vertex_mesh()
        ms = run_old(tmp_path, mesh_set(v, f), old_filter(name, Threshold=40, Repeat=True))
        expected = direct(mesh_set(v, f), "meshing_remove_t_vertices", method=method, threshold=40, repeat=True)
        assert same_mesh(ms, expected) and not same_mesh(ms, mesh_set(v, f))
        if method == "Edge Collapse":
            assert ms.current_mesh().face_number() < len(f)
        else:   # a flip keeps the faces and vertices but the sliver ABM is gone
            faces = {tuple(sorted(face)) for face in vf(ms)[1]}
            assert len(faces) == len(f) and (0, 1, 4) not in faces
    return check


def _vertices_by_quality(tmp_path, name):
    ms = bunny()
    ms.compute_scalar_by_function_per_vertex(q="z")
    z = vf(ms)[0][:, 2]
    threshold = float(np.median(z))
    run_old(tmp_path, ms, old_filter(name, MaxQualityThr=(threshold, float(z.max()))))
    remaining = vf(ms)[0][:, 2]
    assert remaining.min() >= threshold - 1e-6 and abs(len(remaining) - len(z) / 2) < len(z) * 0.01


def _quadric(tmp_path, name, mesh="bunny.obj"):
    ms = load(SAMPLE_MESHES / mesh)
    faces = ms.current_mesh().face_number()
    run_old(tmp_path, ms, old_filter(name, TargetFaceNum=faces // 2, TargetPerc=0, QualityThr=0.3,
                                      PreserveBoundary=False, PreserveNormal=False, OptimalPlacement=True,
                                      PlanarQuadric=False, Selected=False))
    assert abs(ms.current_mesh().face_number() - faces // 2) <= 1   # halves the faces


def _clustering(tmp_path, name):
    ms = bunny()
    faces = ms.current_mesh().face_number()
    run_old(tmp_path, ms, old_filter(name, Threshold=(0.02 * diag(ms), diag(ms)), Selected=False))
    assert 0 < ms.current_mesh().face_number() < faces / 4
    with pytest.raises(ParameterError, match=r"Selected.*True has no counterpart"):
        load_mlx(script(tmp_path, old_filter(name, Threshold=(1, 100), Selected=True), name="sel.mlx"))


def _mc_edge_collapse(tmp_path, name):
    ms = bunny()
    ms.generate_resampled_uniform_mesh(cellsize=pymeshlab.PercentageValue(2))   # a marching-cubes mesh
    faces = ms.current_mesh().face_number()
    run_old(tmp_path, ms, old_filter(name))
    assert 0 < ms.current_mesh().face_number() < faces


def _ball_pivoting(tmp_path, name):
    ms = load(SAMPLE_MESHES / "bunny10k_textured.obj")
    vertices = ms.current_mesh().vertex_number()
    run_old(tmp_path, ms, old_filter(name, BallRadius=(0, 1), Clustering=20, CreaseThr=90, DeleteFaces=True))
    assert ms.current_mesh().vertex_number() == vertices and ms.current_mesh().face_number() > 0.8 * 2 * vertices


def _vcg_reconstruction(tmp_path, name):
    ms = bunny()
    run_old(tmp_path, ms, old_filter(name, voxSize=(0.02 * diag(ms), diag(ms)), subdiv=1, geodesic=2,
                                      openResult=True))
    assert ms.mesh_number() == 2 and ms.current_mesh().face_number() > 1000
    assert math.isclose(diag(ms), ms.mesh(0).bounding_box().diagonal(), rel_tol=0.05)


def _convex_hull(tmp_path, name):
    ms = bunny()
    volume = signed_volume(ms)
    run_old(tmp_path, ms, old_filter(name, reorient=True))
    assert ms.mesh_number() == 2 and signed_volume(ms) > volume > 0   # outward and enclosing


def _attribute_seam(tmp_path, name):
    ms = load(SAMPLE_MESHES / "bunny10k_textured.obj")
    vertices = ms.current_mesh().vertex_number()
    run_old(tmp_path, ms, old_filter(name, PositionMode=0, NormalMode=0, ColorMode=0, TexcoordMode=2))
    assert ms.current_mesh().vertex_number() > vertices   # split along the texture seams
    with pytest.raises(ParameterError, match="PositionMode"):
        load_mlx(script(tmp_path, old_filter(name, PositionMode=1), name="pos.mlx"))


def _one_subdivision(tmp_path, name):
    ms = bunny()
    faces = ms.current_mesh().face_number()
    run_old(tmp_path, ms, old_filter(name, Threshold=(0, diag(ms)), Selected=False))
    assert ms.current_mesh().face_number() == 4 * faces   # one pass per call, as then


def _taubin(tmp_path, name):
    # its parameter is 'lambda' in every MeshLab script, 'lambda_' in pymeshlab: no old convention, no warning
    ms = run_old(tmp_path, bunny(), old_filter(name, **{"lambda": 0.9, "mu": -0.93, "stepSmoothNum": 3,
                                                        "Selected": False}), warned=False)
    assert same_mesh(ms, direct(bunny(), "apply_coord_taubin_smoothing", lambda_=0.9, mu=-0.93, stepsmoothnum=3))
    assert not same_mesh(ms, direct(bunny(), "apply_coord_taubin_smoothing", stepsmoothnum=3))


def roughness(ms):
    """Mean distance of each vertex from the mean of its neighbours."""
    v, f = vf(ms)
    edges = np.vstack([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    total, count = np.zeros_like(v), np.zeros(len(v))
    np.add.at(total, edges[:, 0], v[edges[:, 1]])
    np.add.at(count, edges[:, 0], 1)
    return float(np.linalg.norm(v - total / count[:, None], axis=1).mean())


def _surface_preserving(tmp_path, name):
    ms = bunny()
    ms.apply_coord_random_displacement(displacement=pymeshlab.PercentageValue(0.3), randomseed=7)
    before = roughness(ms)
    noisy = vf(ms)
    run_old(tmp_path, ms, old_filter(name, selection=False, AngleDeg=10, iterations=3))
    expected = direct(mesh_set(*noisy), "apply_coord_laplacian_smoothing_surface_preserving", selection=False,
                      angledeg=10, iterations=3)
    assert same_mesh(ms, expected) and roughness(ms) < 0.97 * before


def _geometric_function(tmp_path, name):
    ms = bunny()
    box = ms.current_mesh().bounding_box()
    run_old(tmp_path, ms, old_filter(name, x="2*x", y="y", z="z"))
    assert math.isclose(ms.current_mesh().bounding_box().dim_x(), 2 * box.dim_x(), rel_tol=1e-6)
    assert math.isclose(ms.current_mesh().bounding_box().dim_y(), box.dim_y(), rel_tol=1e-6)


def _garbage_normals():
    v, f = vf(bunny())
    noise = np.random.default_rng(0).normal(size=f.shape)
    return mesh_set(v, f, f_normals_matrix=noise, v_normals_matrix=np.random.default_rng(1).normal(size=v.shape))


def _face_normals(tmp_path, name):
    ms = run_old(tmp_path, _garbage_normals(), old_filter(name))
    v, f = vf(ms)
    normals = np.array(ms.current_mesh().face_normal_matrix())
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    assert np.allclose(normals, face_normals(v, f), atol=1e-4)


def _vertex_normals(mode, **values):
    def check(tmp_path, name):
        ms = run_old(tmp_path, _garbage_normals(), old_filter(name, **values))
        expected = direct(_garbage_normals(), "compute_normal_per_vertex", weightmode=mode)
        got, want = (np.array(m.current_mesh().vertex_normal_matrix()) for m in (ms, expected))
        assert np.allclose(got, want)
        others = [direct(_garbage_normals(), "compute_normal_per_vertex", weightmode=other)
                  for other in ("Simple Average", "By Angle", "By Area") if other != mode]
        assert not any(np.allclose(got, np.array(o.current_mesh().vertex_normal_matrix())) for o in others)
    return check


def _point_normals(tmp_path, name):
    ms = bunny()
    ms.compute_normal_for_point_clouds(k=10)
    before = np.array(ms.current_mesh().vertex_normal_matrix())
    run_old(tmp_path, ms, old_filter(name, K=20, useDist=False))
    expected = bunny()
    expected.compute_normal_for_point_clouds(k=10)
    expected.apply_normal_point_cloud_smoothing(k=20, usedist=False)
    after = np.array(ms.current_mesh().vertex_normal_matrix())
    assert np.allclose(after, np.array(expected.current_mesh().vertex_normal_matrix()))
    assert not np.allclose(after, before)


def _reorient(tmp_path, name):
    v, f = vf(bunny())
    volume = signed_volume(bunny())
    flipped = f.copy()
    flipped[::3] = flipped[::3, ::-1]    # a third of the faces turned over
    ms = mesh_set(v, flipped)
    assert abs(signed_volume(ms)) < 0.5 * volume
    run_old(tmp_path, ms, old_filter(name))
    assert math.isclose(abs(signed_volume(ms)), volume, rel_tol=1e-6)


def _principal_curvature(tmp_path, name):
    ms = run_old(tmp_path, bunny(), old_filter(name, Method=3, CurvatureType=0, Autoclean=True))
    expected = direct(bunny(), "compute_curvature_principal_directions_per_vertex", method="Quadric Fitting",
                      curvcolormethod="Mean Curvature", autoclean=True)
    got, want = (m.current_mesh().vertex_scalar_array() for m in (ms, expected))
    assert np.allclose(got, want) and np.ptp(got) > 0


def _camera_normals(tmp_path, name):
    # needs a project with registered rasters: only the translation is checked here
    with pytest.warns(LegacyFilterWarning, match="compute_normal_from_cameras_per_vertex"):
        step = load_mlx(script(tmp_path, old_filter(name))).variants[""][0]
    assert step.filter == "compute_normal_from_cameras_per_vertex" and step.params == {}


def _scale(tmp_path, name):
    ms = bunny()
    before = diag(ms)
    run_old(tmp_path, ms, old_filter(name, axisX=2, axisY=1, axisZ=1, uniformFlag=True, scaleCenter=0,
                                      customCenter=(0, 0, 0), unitFlag=False, Freeze=True, ToAll=False))
    assert math.isclose(diag(ms), 2 * before, rel_tol=1e-6)   # doubles the bounding box


def _move_center(tmp_path, name):
    ms = run_old(tmp_path, bunny(), old_filter(name, axisX=0, axisY=0, axisZ=0, centerFlag=True, Freeze=True,
                                               ToAll=False))
    assert np.allclose(ms.current_mesh().bounding_box().center(), 0, atol=1e-6)
    ms = run_old(tmp_path, bunny(), old_filter(name, axisX=1, axisY=0, axisZ=0, centerFlag=False, Freeze=True))
    assert np.allclose(vf(ms)[0], vf(bunny())[0] + [1, 0, 0], atol=1e-6)


def _translate_origin(tmp_path, name):
    ms = run_old(tmp_path, bunny(), old_filter(name, traslMethod=2, axisX=0, axisY=0, axisZ=0,
                                               newOrigin=(1, 2, 3), Freeze=True, allLayers=False))
    assert np.allclose(vf(ms)[0], vf(bunny())[0] - [1, 2, 3], atol=1e-5)   # 2016.12's 2 = Set new Origin
    labelled = old_filter(name, traslMethod=2).replace('value="2"', 'value="2" enum_val2="Center on Layer BBox"')
    ms = direct(bunny(), "compute_matrix_from_translation", axisx=0.5)   # today's script: its own labels
    run_old(tmp_path, ms, labelled, warned=False)
    assert np.allclose(ms.current_mesh().bounding_box().center(), 0, atol=1e-6)


def _rotate(tmp_path, name):
    ms = run_old(tmp_path, bunny(), old_filter(name, rotAxis=2, rotCenter=0, angle=90, customAxis=(0, 0, 0),
                                               customCenter=(0, 0, 0), snapFlag=False, snapAngle=30,
                                               Freeze=True, ToAll=False))
    v, v0 = vf(ms)[0], vf(bunny())[0]
    assert np.allclose(v[:, 0], -v0[:, 1], atol=1e-5) and np.allclose(v[:, 1], v0[:, 0], atol=1e-5)


def _principal_axis(tmp_path, name):
    ms = run_old(tmp_path, bunny(), old_filter(name, pointsFlag=True, Freeze=True, ToAll=False))
    covariance = np.cov(vf(ms)[0].T)
    assert np.abs(covariance - np.diag(np.diag(covariance))).max() < 1e-6 * np.abs(covariance).max()
    assert np.abs(np.cov(vf(bunny())[0].T) - np.diag(np.diag(np.cov(vf(bunny())[0].T)))).max() > 1e-5


def _flip_swap(tmp_path, name):
    ms = run_old(tmp_path, bunny(), old_filter(name, flipX=False, flipY=False, flipZ=False, swapXY=True,
                                               swapXZ=False, swapYZ=False, Freeze=True, ToAll=False))
    v, v0 = vf(ms)[0], vf(bunny())[0]
    assert np.allclose(v[:, 0], v0[:, 1], atol=1e-6) and np.allclose(v[:, 1], v0[:, 0], atol=1e-6)


def _freeze(tmp_path, name):
    ms = direct(bunny(), "compute_matrix_from_scaling_or_normalization", axisx=2, freeze=False)
    assert np.allclose(vf(ms)[0], vf(bunny())[0])   # only the matrix changed
    run_old(tmp_path, ms, old_filter(name, allLayers=False))
    assert np.allclose(vf(ms)[0], 2 * vf(bunny())[0], atol=1e-5)


def _reset(tmp_path, name):
    ms = direct(bunny(), "compute_matrix_from_scaling_or_normalization", axisx=2, freeze=False)
    run_old(tmp_path, ms, old_filter(name, allLayers=False))
    ms.apply_matrix_freeze()
    assert np.allclose(vf(ms)[0], vf(bunny())[0])


EFFECTS = {
    "Remove Duplicated Vertex": _duplicated_vertices,
    "Remove Unreferenced Vertex": _unreferenced,
    "Remove Non Manifold Faces": _non_manifold_edges,
    "Remove Faces from Non Manifold Edges": _non_manifold_edges,
    "Split Vertexes Incident on Non Manifold Faces": _non_manifold_vertices,
    "Remove Isolated folded face by edge flip": _folded_face,
    "Remove isolated pieces (wrt diameter)": _small_pieces_by_diameter,
    "Remove isolated pieces (wrt face num)": _small_pieces_by_face_number,
    "Remove T-Vertices by edge collapse": _t_vertices("Edge Collapse"),
    "Remove T-Vertices by Edge Collapse": _t_vertices("Edge Collapse"),
    "Remove T-Vertices by edge flip": _t_vertices("Edge Flip"),
    "Remove T-Vertices by Edge Flip": _t_vertices("Edge Flip"),
    "Remove vertices wrt quality": _vertices_by_quality,
    "Quadric Edge Collapse Decimation": _quadric,
    "Quadric Edge Collapse Decimation (with texture)":
        lambda tmp_path, name: _quadric(tmp_path, name, "bunny10k_textured.obj"),
    "Clustering decimation": _clustering,
    "Simplification: Clustering Decimation": _clustering,
    "Simplfication: MC Edge Collapse": _mc_edge_collapse,
    "Ball Pivoting Surface Reconstruction": _ball_pivoting,
    "VCG Reconstruction": _vcg_reconstruction,
    "Convex Hull": _convex_hull,
    "Vertex Attribute Seam": _attribute_seam,
    "Loop Subdivision Surfaces": _one_subdivision,
    "Butterfly Subdivision Surfaces": _one_subdivision,
    "Midpoint Subdivision Surfaces": _one_subdivision,
    "Taubin Smooth": _taubin,
    "Laplacian smooth (surface preserve)": _surface_preserving,
    "Geometric Function": _geometric_function,
    "Recompute Face Normals": _face_normals,
    "Compute Face Normals": _face_normals,
    "Recompute Per-Quad Face Normals": _face_normals,
    "Compute Per-Quad Face Normals": _face_normals,
    "Compute Per-Polygon Face Normals": _face_normals,
    "Recompute Vertex Normals": _vertex_normals("Simple Average"),
    "Recompute Angle Weighted Vertex Normals": _vertex_normals("By Angle"),
    "Recompute Weighted Vertex Normals": _vertex_normals("As defined by N. Max"),
    "Compute Vertex Normals": _vertex_normals("By Angle", weightMode=1),
    "Re-Compute Vertex Normals": _vertex_normals("By Area", weightMode=2),   # 2016.12's 2 is today's 1
    "Smooths normals on a point sets": _point_normals,
    "Re-Orient all faces coherentely": _reorient,
    "Compute curvature principal directions": _principal_curvature,
    "Reorient vertex normals using cameras": _camera_normals,
    "Transform: Scale": _scale,
    "Transform: Move, Translate, Center": _move_center,
    "Transform: Translate, Center, set Origin": _translate_origin,
    "Transform: Rotate": _rotate,
    "Transform: Align to Principal Axis": _principal_axis,
    "Transform: Flip and/or swap axis": _flip_swap,
    "Freeze Current Matrix": _freeze,
    "Reset Current Matrix": _reset,
}


def test_every_mapped_filter_has_an_effect_check():
    assert sorted(EFFECTS) == MAPPED


@pytest.mark.parametrize("name", MAPPED)
def test_old_filter_has_its_effect(name, tmp_path):
    EFFECTS[name](tmp_path, name)


# -- the table ---------------------------------------------------------------------------------

def test_the_table_names_only_pymeshlab_filters_and_their_parameters():
    known = set(pymeshlab_filter_names())
    for entry in TABLE.values():
        if entry.filter is None:
            assert entry.kind in ("refused", "dropped")
            continue
        assert entry.filter in known, entry.name
        declared = declared_parameters(entry.filter)
        given = set(entry.fixed) | {today for old, (_, today) in entry.params.items() if old not in entry.when}
        given |= {k for values in entry.when.values() for extra in values.values() for k in extra}
        assert given <= set(declared), (entry.name, given - set(declared))
        assert set(entry.enums) <= set(entry.params) and set(entry.when) <= set(entry.params)


def test_names_marked_same_read_as_today_and_old_names_do_not():
    for entry in TABLE.values():
        resolved = python_filter_name(entry.name)
        if entry.same:
            assert resolved == entry.filter, entry.name
        elif entry.kind == "mapped" and resolved is not None:
            assert resolved == entry.filter, entry.name   # today's name, old parameters


def test_the_groups_of_2016_12_are_covered():
    groups = {entry.group for entry in TABLE.values()}
    assert groups == {"cleaning", "remeshing", "subdivision", "smoothing", "normals", "transform"}


@pytest.mark.parametrize("name", sorted(n for n, e in TABLE.items() if e.kind == "refused"))
def test_old_filter_without_successor_is_refused_in_one_line_naming_it(name, tmp_path):
    with pytest.raises(UnknownFilterError) as caught:
        load_mlx(script(tmp_path, old_filter(name)))
    message = str(caught.value)
    assert "\n" not in message and message.startswith(name) and "nothing was run" in message
    assert any(f in message for f in pymeshlab_filter_names()) or "nm filters" in message


def test_a_step_that_does_nothing_in_pymeshlab_is_dropped_with_a_warning(tmp_path):
    with pytest.warns(LegacyFilterWarning) as seen:
        pipeline = load_mlx(script(tmp_path, old_filter("Compact faces"), old_filter("Remove Unreferenced Vertex")))
    assert [s.filter for s in pipeline.variants[""]] == ["meshing_remove_unreferenced_vertices"]
    assert "Compact faces: a MeshLab 1.3.3–2016.12 filter; dropped: pymeshlab compacts" in str(seen[0].message)


# -- what is recorded, and bad old scripts ---------------------------------------------------------

def test_recipe_records_todays_names_and_resolved_parameters(tmp_path):
    path = script(tmp_path, old_filter("Quadric Edge Collapse Decimation", TargetFaceNum=1000, Selected=False),
                  old_filter("Transform: Scale", axisX=2, ToAll=False))
    with pytest.warns(LegacyFilterWarning):
        pipeline = load_pipeline(path)
    assert pipeline.to_dict()["variants"][""] == [
        {"filter": "meshing_decimation_quadric_edge_collapse", "params": {"targetfacenum": 1000, "selected": False}},
        {"filter": "compute_matrix_from_scaling_or_normalization", "params": {"axisx": 2.0, "alllayers": False}}]
    records = pipeline.apply(bunny())
    assert [r["filter"] for r in records] == [s["filter"] for s in pipeline.to_dict()["variants"][""]]
    assert records[0]["resolved"]["targetfacenum"] == 1000 and records[1]["resolved"]["axisx"] == 2.0


@pytest.mark.parametrize("xml, expected", [
    (old_filter("Quadric Edge Colapse Decimation"),
     "'Quadric Edge Colapse Decimation'; did you mean 'Quadric Edge Collapse Decimation'?"),
    (old_filter("Remove Duplicated Faces"), "did you mean 'Remove Duplicate Faces'?"),
    (old_filter("Quadric Edge Collapse Decimation", TargetFaceNums=10),
     "Quadric Edge Collapse Decimation: parameter 'TargetFaceNums': not a parameter of this MeshLab filter; "
     "did you mean 'TargetFaceNum'?"),
    (old_filter("Quadric Edge Collapse Decimation", TargetFaceNum="half"),
     "Quadric Edge Collapse Decimation: parameter 'TargetFaceNum': cannot read RichInt value 'half'"),
    (old_filter("Quadric Edge Collapse Decimation", PreserveBoundary="yes"),
     "parameter 'PreserveBoundary': cannot read RichBool value 'yes': expected true or false"),
    (old_filter("Quadric Edge Collapse Decimation", TargetFaceNum=10).replace("RichInt", "RichBool"),
     "parameter 'TargetFaceNum': declared 'Bool' in the script; MeshLab declared it RichInt"),
    (old_filter("Transform: Rotate", rotAxis=7),
     "Transform: Rotate: parameter 'rotAxis': enumeration index 7 out of range; MeshLab's values were "
     "0 = X axis, 1 = Y axis, 2 = Z axis, 3 = custom axis"),
])
def test_bad_old_script_gets_one_line_naming_filter_and_parameter(xml, expected, tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(NMFilterError) as caught:
            load_mlx(script(tmp_path, xml))
    assert expected in str(caught.value) and "\n" not in str(caught.value)


def test_todays_script_under_a_shared_name_reads_as_before(tmp_path):
    """pymeshlab's own script of 'Transform: Rotate' (today's name and parameters): no warning."""
    ms = bunny()
    ms.compute_matrix_from_rotation(rotaxis="Z axis", angle=90)
    ms.save_filter_script(str(tmp_path / "today.mlx"))
    with warnings.catch_warnings():
        warnings.simplefilter("error", LegacyFilterWarning)
        steps = load_mlx(tmp_path / "today.mlx").variants[""]
    assert steps[-1].filter == "compute_matrix_from_rotation" and steps[-1].params["rotaxis"] == "Z axis"
    assert ET.parse(tmp_path / "today.mlx").getroot()[-1].get("name") == "Transform: Rotate"


def test_nm_filters_run_on_the_issues_old_script_records_todays_names(tmp_path, capsys):
    """The issue's case: ``nm-filters run SCRIPT.mlx --input bunny.obj --output OUT``."""
    import json

    from nm_filters.cli import main
    path = script(tmp_path, old_filter("Remove Duplicated Vertex"), old_filter("Remove Unreferenced Vertex"),
                  old_filter("Quadric Edge Collapse Decimation", TargetPerc=0.5, QualityThr=0.3,
                             PreserveBoundary=False, Selected=False),
                  old_filter("Transform: Scale", axisX=2, axisY=2, axisZ=2, uniformFlag=True, ToAll=False),
                  old_filter("Remove Faces from Non Manifold Edges"), old_filter("Re-Orient all faces coherentely"),
                  old_filter("Butterfly Subdivision Surfaces", Threshold=(0, 1), Selected=False),
                  old_filter("Laplacian Smooth", stepSmoothNum=1), old_filter("Close Holes"))
    assert main(["run", str(path), "--input", str(SAMPLE_MESHES / "bunny.obj"), "--output", str(tmp_path / "out")]) == 0
    warned = [line for line in capsys.readouterr().err.splitlines() if "a MeshLab" in line]
    assert len(warned) == 7 and all(line.startswith("nm-filters: warning: ") for line in warned)
    sidecar = json.loads((tmp_path / "out" / "bunny.ply.json").read_text())
    today = ["meshing_remove_duplicate_vertices", "meshing_remove_unreferenced_vertices",
             "meshing_decimation_quadric_edge_collapse", "compute_matrix_from_scaling_or_normalization",
             "meshing_repair_non_manifold_edges", "meshing_re_orient_faces_coherently",
             "meshing_surface_subdivision_butterfly", "apply_coord_laplacian_smoothing", "meshing_close_holes"]
    assert [s["filter"] for s in sidecar["pipeline"]["steps"]] == today
    assert [s["filter"] for s in sidecar["chain"]] == today
    assert sidecar["chain"][2]["resolved"]["targetperc"] == 0.5
    assert sidecar["chain"][4]["resolved"]["method"] in ("Remove Faces", 0)
    assert sidecar["chain"][6]["resolved"]["iterations"] == 1
    assert sidecar["faces"] == 4 * 28086   # halved (56172 → 28086), then one butterfly pass


@pytest.mark.parametrize("name", sorted(n for n, e in TABLE.items() if e.same and not e.note))
def test_a_name_read_as_today_loads_without_warning(name, tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error", LegacyFilterWarning)
        steps = load_mlx(script(tmp_path, old_filter(name))).variants[""]
    assert [s.filter for s in steps] == [TABLE[name].filter]


def test_a_name_whose_meaning_changed_runs_today_s_filter_and_says_so(tmp_path):
    """2016.12's 'Subdivision Surfaces: Catmull-Clark' was a linear 4-8 refinement; the same
    name now runs a true Catmull-Clark: it runs as today, with one warning that says so."""
    name = "Subdivision Surfaces: Catmull-Clark"
    with pytest.warns(LegacyFilterWarning, match="not the same algorithm") as seen:
        steps = load_mlx(script(tmp_path, old_filter(name))).variants[""]
    assert len(seen) == 1 and [s.filter for s in steps] == ["meshing_surface_subdivision_catmull_clark"]
