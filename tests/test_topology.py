"""Topological noise: random removal, BFS clusters, cluster sets (nm_filters.filters.topology)."""

from __future__ import annotations

import numpy as np
import pymeshlab
import pytest
import scipy.sparse as sp
from scipy.sparse import csgraph
from scipy.spatial import cKDTree
from scipy.stats import norm

import nm_filters
from nm_filters.errors import NMFilterWarning
from nm_filters.errors import MeshError, ParameterError
from nm_filters.kernels import topology as topo
from nm_filters.kernels.geometry import face_areas, unique_edges

from helpers import SAMPLE_MESHES, load, shared_file, sphere

SELECTION_FILTERS = ["compute_selection_random_vertices", "compute_selection_random_faces",
                     "compute_selection_vertex_cluster", "compute_selection_vertex_cluster_set"]
REMOVAL_FILTERS = ["meshing_remove_random_vertices", "meshing_remove_random_faces",
                   "meshing_remove_vertex_cluster", "meshing_remove_vertex_cluster_set"]
ALL_FILTERS = SELECTION_FILTERS + REMOVAL_FILTERS
SOLID = dict(sigma=0.2, divider=1000.0, hop_unit="hops")  # density clipped to 1 inside R


def arrays(ms):
    m = ms.current_mesh()
    return np.array(m.vertex_matrix()), np.array(m.face_matrix())


def graph_of(ms):
    v, f = arrays(ms)
    return topo.HopGraph(f, len(v))


def selected(ms):
    return np.array(ms.current_mesh().vertex_selection_array(), dtype=bool)


def boundary_loops(ms) -> int:
    """Number of boundary loops: connected components of the edges used by one face."""
    v, f = arrays(ms)
    edges, counts = unique_edges(f, len(v), return_counts=True)
    b = edges[counts == 1]
    if len(b) == 0:
        return 0
    graph = sp.coo_matrix((np.ones(len(b)), (b[:, 0], b[:, 1])), shape=(len(v), len(v)))
    _, labels = csgraph.connected_components(graph, directed=False)
    return np.unique(labels[b.ravel()]).size


def from_arrays(vertices, faces) -> pymeshlab.MeshSet:
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=np.asarray(vertices, float),
                               face_matrix=np.asarray(faces, np.int32)))
    return ms


def two_spheres_and_loose_vertices():
    """Two disjoint icospheres (162 vertices each) plus 3 unreferenced vertices at the end."""
    v, f = arrays(sphere(2))
    vertices = np.vstack([v, v + 5.0, [[9, 9, 9], [9, 9, 10], [9, 10, 9]]])
    return from_arrays(vertices, np.vstack([f, f + len(v)])), len(v)


# ---------------------------------------------------------------- random removal

def test_random_vertices_fraction_faces_and_survivors():
    ms = sphere(5)
    v0, f0 = arrays(ms)
    p = 0.1
    chosen = selected(nm_filters.compute_selection_random_vertices(sphere(5), probability=p, seed=3))
    nm_filters.meshing_remove_random_vertices(ms, probability=p, seed=3)
    gt = nm_filters.ground_truth(ms)
    n = len(v0)
    assert abs(chosen.mean() - p) < 4 * np.sqrt(p * (1 - p) / n)
    # the removed faces are exactly those touching a chosen vertex
    np.testing.assert_array_equal(gt["removed_faces"], topo.faces_touching(f0, chosen))
    # removed vertices: the chosen ones plus those left without faces
    orphans = ~topo.referenced_vertices(f0[~gt["removed_faces"]], n)
    np.testing.assert_array_equal(gt["removed_vertices"], chosen | orphans)
    # survivors: same coordinates, same relative order
    v1, f1 = arrays(ms)
    np.testing.assert_array_equal(v1, v0[~gt["removed_vertices"]])
    assert np.all(np.diff(gt["vertex_index"]) > 0)
    np.testing.assert_array_equal(gt["vertex_index"][f1], f0[~gt["removed_faces"]])


def test_random_vertices_selection_also_selects_touching_faces():
    ms = nm_filters.compute_selection_random_vertices(sphere(4), probability=0.2, seed=1)
    _, f = arrays(ms)
    faces = np.array(ms.current_mesh().face_selection_array(), dtype=bool)
    np.testing.assert_array_equal(faces, topo.faces_touching(f, selected(ms)))
    assert ms.current_mesh().vertex_number() == 2562  # only selects


def test_random_faces_fraction_and_unreferenced_cleanup():
    ms = sphere(5)
    v0, f0 = arrays(ms)
    p = 0.2
    picked = nm_filters.compute_selection_random_faces(sphere(5), probability=p, seed=4)
    chosen = np.array(picked.current_mesh().face_selection_array(), dtype=bool)
    nm_filters.meshing_remove_random_faces(ms, probability=p, seed=4)
    gt = nm_filters.ground_truth(ms)
    assert abs(chosen.mean() - p) < 4 * np.sqrt(p * (1 - p) / len(f0))
    np.testing.assert_array_equal(gt["removed_faces"], chosen)
    np.testing.assert_array_equal(gt["removed_vertices"], ~topo.referenced_vertices(f0[~chosen], len(v0)))
    np.testing.assert_array_equal(arrays(ms)[0], v0[~gt["removed_vertices"]])


def test_removal_also_cleans_up_unreferenced_vertices_the_mesh_had():
    ms, half = two_spheres_and_loose_vertices()
    nm_filters.meshing_remove_random_vertices(ms, probability=0.0, seed=0)
    gt = nm_filters.ground_truth(ms)
    assert ms.current_mesh().face_number() == 2 * 320
    np.testing.assert_array_equal(np.flatnonzero(gt["removed_vertices"]), 2 * half + np.arange(3))


@pytest.mark.parametrize("with_edges", [False, True])
def test_vertex_removal_equals_pymeshlabs_two_removal_filters(with_edges):
    """meshset.remove_vertices removes the chosen vertices with the vertices left without a
    face in one pymeshlab call: the same mesh (coordinates, faces, normals, selections) as
    meshing_remove_selected_vertices followed by meshing_remove_unreferenced_vertices, also
    around vertices no face used before; a mesh with edges takes both filters."""
    from nm_filters import meshset
    v0, f0 = arrays(sphere(4))
    loose = np.vstack([v0, [[3.0, 0, 0], [4.0, 0, 0]]])       # two vertices no face uses
    edges = np.array([[0, 1], [len(v0), len(v0) + 1]], np.int32) if with_edges else np.zeros((0, 2), np.int32)
    mask = np.random.default_rng(5).random(len(loose)) < 0.3

    def fresh():
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(loose, f0.astype(np.int32), edge_matrix=edges))
        return ms
    ours, theirs = fresh(), fresh()
    meshset.remove_vertices(ours, mask)
    meshset.set_vertex_selection(theirs, mask)
    theirs.meshing_remove_selected_vertices()
    theirs.meshing_remove_unreferenced_vertices()
    a, b = ours.current_mesh(), theirs.current_mesh()
    assert a.vertex_number() < len(loose) - mask.sum()    # orphans went too
    for get in ("vertex_matrix", "face_matrix", "vertex_normal_matrix", "face_normal_matrix",
                "vertex_selection_array", "face_selection_array", "edge_matrix"):
        np.testing.assert_array_equal(getattr(a, get)(), getattr(b, get)(), err_msg=get)


def test_random_faces_selection_clears_vertex_selection():
    ms = sphere(3)
    ms.compute_selection_by_condition_per_vertex(condselect="vi < 10")
    nm_filters.compute_selection_random_faces(ms, probability=0.3, seed=2)
    assert ms.current_mesh().selected_vertex_number() == 0
    assert ms.current_mesh().selected_face_number() > 0


# ---------------------------------------------------------------- one cluster

@pytest.mark.filterwarnings("ignore:.*beyond the cluster's reach:nm_filters.errors.NMFilterWarning")
@pytest.mark.parametrize("sigma, divider", [(0.5, 3.0), (0.2, 10.0)])
def test_cluster_removal_probability_matches_clipped_density(sigma, divider):
    radius, seeds = 7.0, 60
    base = sphere(4)
    distance = graph_of(base).distances(0)
    hits = np.zeros(len(distance))
    for seed in range(seeds):
        ms = nm_filters.compute_selection_vertex_cluster(sphere(4), center=0, sigma=sigma, divider=divider,
                                                         radius=radius, hop_unit="hops", seed=seed)
        hits += selected(ms)
    assert hits[0] == seeds and not hits[distance >= radius].any()
    for d in range(1, int(radius)):
        at = distance == d
        expected = min(1.0, norm.pdf(d / divider, scale=sigma))
        observed = hits[at].sum() / (at.sum() * seeds)
        tolerance = 4 * np.sqrt(expected * (1 - expected) / (at.sum() * seeds)) + 1e-9
        assert abs(observed - expected) <= tolerance, (d, observed, expected)


def test_cluster_with_high_density_is_one_solid_hop_ball():
    ms = sphere(5)
    distance = graph_of(ms).distances(17)
    A = graph_of(ms)
    nm_filters.meshing_remove_vertex_cluster(ms, center=17, radius=6, seed=0, **SOLID)
    removed = nm_filters.ground_truth(ms)["removed_vertices"]
    np.testing.assert_array_equal(removed, distance < 6)
    assert A.region_sizes(removed).size == 1
    assert boundary_loops(ms) == 1


def test_cluster_defaults_relative_to_the_hop_diameter(bunny_ms):
    A = graph_of(bunny_ms)
    nm_filters.compute_selection_vertex_cluster(bunny_ms, seed=5)
    info = nm_filters.history(bunny_ms)[-1]["info"]
    center = info["centers"][0]
    assert info["hop_diameter"] == topo.hop_diameter(A.adjacency, center)
    assert info["radius_hops"] == pytest.approx(0.15 * info["hop_diameter"])
    distance = A.distances(center)
    chosen = selected(bunny_ms)
    assert chosen[center] and np.all(distance[chosen] < info["radius_hops"])
    np.testing.assert_array_equal(nm_filters.ground_truth(bunny_ms)["cluster_centers"], [center])


def test_cluster_radius_beyond_the_reach_removes_nothing_more_and_says_so(bunny_path):
    """radius=1 and radius=5 remove the same on the bunny: f(d/h) < 1/n beyond the reach."""
    import warnings
    removed = {}
    for radius in (1.0, 5.0):
        ms = load(bunny_path)
        with pytest.warns(nm_filters.NMFilterWarning, match=r"parameter 'radius': R = .* beyond the "
                          r"cluster's reach, 42.43 hops.*enlarge those for a larger hole"):
            nm_filters.meshing_remove_vertex_cluster(ms, radius=radius, seed=3)
        removed[radius] = nm_filters.ground_truth(ms)["removed_vertices"]
        info = nm_filters.history(ms)[-1]["info"]
        assert info["reach_hops"] == pytest.approx(0.5 * info["divider_hops"]
                                                   * np.sqrt(2 * np.log(28088 / (0.5 * np.sqrt(2 * np.pi)))))
    np.testing.assert_array_equal(removed[1.0], removed[5.0])
    ms = load(bunny_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")        # the defaults lie within the reach: no warning
        nm_filters.meshing_remove_vertex_cluster(ms, seed=3)
    assert nm_filters.history(ms)[-1]["info"]["radius_hops"] < nm_filters.history(ms)[-1]["info"]["reach_hops"]


def test_cli_prints_a_filter_warning_as_one_line(bunny_path, tmp_path, capsys):
    from nm_filters.cli import main
    assert main(["apply", "meshing_remove_vertex_cluster", str(bunny_path), str(tmp_path / "o.ply"),
                 "--param", "radius=5", "--seed", "3"]) == 0
    err = capsys.readouterr().err
    assert err.startswith("nm-filters: warning: meshing_remove_vertex_cluster: parameter 'radius'")
    assert len(err.strip().splitlines()) == 1


def test_cluster_stays_in_its_component_and_never_picks_loose_vertices():
    for seed in range(8):
        ms, half = two_spheres_and_loose_vertices()
        with pytest.warns(NMFilterWarning, match="radius"):   # 1000 hops: beyond the reach
            nm_filters.meshing_remove_vertex_cluster(ms, radius=1000, seed=seed, **SOLID)
        gt = nm_filters.ground_truth(ms)
        center = gt["cluster_centers"][0]
        assert center < 2 * half
        component = np.arange(2 * half + 3) // half == center // half
        # the whole component goes (R is larger than it), the other one stays; loose vertices are cleaned up
        np.testing.assert_array_equal(gt["removed_vertices"][:2 * half], component[:2 * half])
        assert gt["removed_vertices"][2 * half:].all()


def test_cluster_on_open_mesh_with_holes():
    ms = load(SAMPLE_MESHES / "bunny10k_textured.obj")
    loops_before = boundary_loops(ms)
    nm_filters.meshing_remove_vertex_cluster(ms, center=100, radius=5, seed=0, **SOLID)
    assert boundary_loops(ms) in (loops_before, loops_before + 1)  # the hole may merge an existing one
    assert nm_filters.ground_truth(ms)["removed_vertices"][100]


def test_cluster_selection_composes_with_pymeshlab_dilation():
    ms = sphere(4)
    v0, f0 = arrays(ms)
    nm_filters.compute_selection_vertex_cluster(ms, center=3, radius=3, seed=0, **SOLID)
    faces_before = ms.current_mesh().selected_face_number()
    nm_filters.install()   # pymeshlab's methods on a recorded mesh then keep its ground truth
    ms.apply_selection_dilatation()
    assert ms.current_mesh().selected_face_number() > faces_before
    ms.meshing_remove_selected_faces()
    ms.meshing_remove_unreferenced_vertices()
    gt = nm_filters.ground_truth(ms)
    distance = topo.hop_distances(topo.vertex_adjacency(f0, len(v0)), 3)
    np.testing.assert_array_equal(gt["removed_vertices"], distance < 4)  # grown by one hop


# ---------------------------------------------------------------- hop_unit='area'

def removed_area_fraction(ms, name="meshing_remove_vertex_cluster", **params):
    """Area fraction of the faces a cluster filter removes from ``ms`` (in place)."""
    v, f = arrays(ms)
    getattr(nm_filters, name)(ms, hop_unit="area", **params)
    area = face_areas(v, f)
    return area[nm_filters.ground_truth(ms)["removed_faces"]].sum() / area.sum()


AREA_SOLID = dict(sigma=0.2, divider=1.0)  # clipped density out to 0.235 h: a solid hop ball


@pytest.mark.parametrize("shape, tolerance", [("solid", 0.15), ("ragged", 0.25)])
def test_area_unit_gives_the_same_removed_area_at_any_resolution(bunny_path, shape, tolerance):
    # radius=0.05: the hole region is the hop ball whose area is nearest 5 % of the surface. The
    # removed fractions of a 1 280-face sphere, an 81 920-face sphere and the bunny (56 k faces)
    # agree within `tolerance` (relative; 1 280 faces can only make balls of 4.3 % or 7.5 %); the
    # two fine meshes within 3 %. Measured means (seeds 0-3): solid 0.0428 / 0.0498 / 0.0497, ragged
    # (default σ, h = hop radius of 12 % area) 0.0350 / 0.0430 / 0.0425.
    params = AREA_SOLID if shape == "solid" else {}
    means = {}
    for key, factory in (("coarse", lambda: sphere(3)), ("fine", lambda: sphere(6)),
                         ("bunny", lambda: load(bunny_path))):
        means[key] = np.mean([removed_area_fraction(factory(), radius=0.05, seed=seed, **params)
                              for seed in range(4)])
    assert means["coarse"] == pytest.approx(means["fine"], rel=tolerance)
    assert means["bunny"] == pytest.approx(means["fine"], rel=0.03)
    if shape == "solid":
        for value in means.values():
            assert value == pytest.approx(0.05, rel=0.15)
    else:
        assert 0.6 * 0.05 < means["coarse"] < means["fine"] < 0.05  # a ragged hole inside the region


def test_area_unit_resolves_to_the_ball_of_nearest_area_and_records_it(bunny_ms):
    v, f = arrays(bunny_ms)
    A = topo.vertex_adjacency(f, len(v))
    fraction = removed_area_fraction(bunny_ms, "meshing_remove_vertex_cluster_set", count=2, radius=0.03,
                                     divider=1.0, spacing=0.2, sigma=0.2, strategy="separated", seed=7)
    info = nm_filters.history(bunny_ms)[-1]["info"]
    first = info["centers"][0]
    distance = topo.hop_distances(A, first)
    area = face_areas(v, f)
    level = distance[f].min(axis=1)
    balls = np.array([area[level <= L].sum() for L in range(int(distance.max()) + 1)]) / area.sum()
    inner = int(np.ceil(info["radius_hops"])) - 1                  # the ball d < R is d <= inner
    assert balls[inner] == pytest.approx(info["radius_area_covered"], abs=1e-12)
    assert np.argmin(np.abs(balls - 0.03)) == inner                # the nearest ball to 3 %
    assert info["radius_hops"] == pytest.approx(np.interp(0.03, np.r_[0, balls], np.r_[0, np.arange(len(balls)) + 0.5]))
    assert info["divider_hops"] == distance.max() + 0.5            # the whole component
    spacing = np.interp(0.2, np.r_[0, balls], np.r_[0, np.arange(len(balls)) + 0.5])
    assert info["spacing_hops"] == round(spacing) == info["spacing_used"][0]
    assert fraction == pytest.approx(2 * info["radius_area_covered"], rel=0.1)  # two separate balls


def test_area_unit_is_the_same_at_any_scale():
    runs = []
    for factor in (1e-3, 1.0, 1e3):
        v, f = arrays(sphere(4))
        ms = from_arrays(v * factor, f)
        nm_filters.meshing_remove_vertex_cluster(ms, radius=0.1, hop_unit="area", seed=3)
        info = nm_filters.history(ms)[-1]["info"]
        runs.append((info["radius_hops"], info["divider_hops"], arrays(ms)[1].tobytes()))
    assert runs[0][2] == runs[1][2] == runs[2][2]
    np.testing.assert_allclose([r[:2] for r in runs], [runs[1][:2]] * 3, rtol=1e-12)


@pytest.mark.parametrize("name, param", [(name, param) for name in ALL_FILTERS if "cluster" in name
                                         for param in ("radius", "divider", "spacing")
                                         if param != "spacing" or name.endswith("_set")])
def test_area_fractions_above_one_are_refused(name, param):
    ms = sphere(3)
    with pytest.raises(ParameterError, match="fraction of the area") as err:
        getattr(nm_filters, name)(ms, hop_unit="area", seed=0, **{param: 1.5})
    assert err.value.parameter == param and name in str(err.value)
    assert ms.current_mesh().vertex_number() == 642 and ms.current_mesh().selected_vertex_number() == 0


def test_area_unit_needs_a_component_with_area():
    # a sphere, and a separate triangle whose corners are collinear
    v, f = arrays(sphere(2))
    n = len(v)
    ms = from_arrays(np.vstack([v, [[5, 5, 5], [6, 6, 6], [7, 7, 7]]]), np.vstack([f, [[n, n + 1, n + 2]]]))
    with pytest.raises(ParameterError, match="without area") as err:
        nm_filters.meshing_remove_vertex_cluster(ms, center=n + 1, hop_unit="area", seed=0)
    assert err.value.parameter == "center" and ms.current_mesh().vertex_number() == n + 3
    for seed in range(20):  # a random centre is never on the degenerate triangle
        nm_filters.compute_selection_vertex_cluster(ms, hop_unit="area", seed=seed)
        assert nm_filters.history(ms)[-1]["info"]["centers"][0] < n
    flat = from_arrays([[0, 0, 0], [1, 1, 1], [2, 2, 2]], [[0, 1, 2]])
    with pytest.raises(MeshError, match="positive area"):
        nm_filters.meshing_remove_vertex_cluster(flat, hop_unit="area", seed=0)
    assert flat.current_mesh().vertex_number() == 3
    nm_filters.meshing_remove_vertex_cluster(flat, seed=0)  # other units: just the ball of hops
    assert flat.current_mesh().vertex_number() == 0
    # a centre whose own faces are degenerate, in a component with area: the nearest ball decides
    attached = [[0, 0, 0], [0, 0, 0], [1, 0, 0], [1, 1, 0], [2, 0, 0], [2, 1, 0]]
    for radius, covered in ((0.4, 0.0), (0.6, 1.0)):
        ms = from_arrays(attached, [[0, 1, 2], [2, 4, 5], [2, 5, 3]])
        nm_filters.compute_selection_vertex_cluster(ms, center=0, radius=radius, hop_unit="area", seed=0)
        assert nm_filters.history(ms)[-1]["info"]["radius_area_covered"] == covered


# ---------------------------------------------------------------- cluster sets

def test_cluster_set_separated_gives_count_holes_spacing_apart():
    ms = sphere(6)
    A = graph_of(ms)
    nm_filters.meshing_remove_vertex_cluster_set(ms, count=4, spacing=0.3, radius=0.05, strategy="separated",
                                                 sigma=0.2, divider=10.0, seed=11)
    info = nm_filters.history(ms)[-1]["info"]
    removed = nm_filters.ground_truth(ms)["removed_vertices"]
    centers = info["centers_original"]
    assert A.region_sizes(removed).size == 4
    assert boundary_loops(ms) == 4
    assert info["spacing_fallbacks"] == 0
    assert info["spacing_used"] == [info["spacing_hops"]] * 3
    for a, b in zip(centers, centers[1:]):
        assert A.distances(a)[b] == info["spacing_hops"]
    assert len(set(centers)) == 4


def test_cluster_set_merged_gives_one_region_and_stays_closer_than_separated():
    spread = {}
    for strategy in ("merged", "separated"):
        ms = sphere(6)
        A = graph_of(ms)
        nm_filters.meshing_remove_vertex_cluster_set(ms, count=3, spacing=0.05, radius=0.06, strategy=strategy,
                                                     sigma=0.2, divider=10.0, seed=2)
        centers = nm_filters.history(ms)[-1]["info"]["centers_original"]
        spread[strategy] = A.distances(centers[0])[centers[2]]
        if strategy == "merged":
            assert A.region_sizes(nm_filters.ground_truth(ms)["removed_vertices"]).size == 1
            assert boundary_loops(ms) == 1
    assert spread["merged"] < spread["separated"]


def test_cluster_set_same_seed_same_holes_and_selection_matches_removal():
    runs = []
    for _ in range(2):
        ms = nm_filters.meshing_remove_vertex_cluster_set(sphere(5), count=3, seed=123)
        runs.append(arrays(ms))
    assert runs[0][0].tobytes() == runs[1][0].tobytes() and runs[0][1].tobytes() == runs[1][1].tobytes()
    ms = nm_filters.compute_selection_vertex_cluster_set(sphere(5), count=3, seed=123)
    base = sphere(5)
    nm_filters.meshing_remove_vertex_cluster_set(base, count=3, seed=123)
    gt = nm_filters.ground_truth(base)
    assert np.all(gt["removed_vertices"][selected(ms)])
    np.testing.assert_array_equal(arrays(base)[0], arrays(ms)[0][~gt["removed_vertices"]])


def test_cluster_set_falls_back_when_spacing_is_unreachable():
    ms = sphere(3)
    nm_filters.compute_selection_vertex_cluster_set(ms, count=3, spacing=1000, hop_unit="hops", center=0, seed=0)
    info = nm_filters.history(ms)[-1]["info"]
    eccentricity = graph_of(ms).distances(0).max()
    assert info["spacing_used"][0] == eccentricity
    assert info["spacing_fallbacks"] == 2


def test_cluster_set_on_tiny_component_reuses_centres_without_crashing():
    ms = from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    nm_filters.meshing_remove_vertex_cluster_set(ms, count=5, seed=0)
    info = nm_filters.history(ms)[-1]["info"]
    assert len(info["centers"]) == 5 and set(info["centers"]) <= {0, 1, 2}
    assert ms.current_mesh().vertex_number() == 0  # the centre is always removed, with its only face


def test_cluster_centres_accumulate_in_ground_truth():
    ms = sphere(4)
    nm_filters.meshing_remove_vertex_cluster(ms, center=5, radius=2, seed=0, **SOLID)
    nm_filters.meshing_remove_vertex_cluster_set(ms, count=2, radius=2, spacing=10, seed=0, **SOLID)
    info = nm_filters.history(ms)[-1]["info"]
    np.testing.assert_array_equal(nm_filters.ground_truth(ms)["cluster_centers"], [5] + info["centers_original"])


# ---------------------------------------------------------------- bad input

BAD = [
    ("probability", [-0.1, 1.5, float("nan"), "0.1", None]),
]
CLUSTER_BAD = [
    ("center", [-1, 1.5, "3", 10 ** 6]),
    ("sigma", [0, -1.0, float("inf"), None]),
    ("divider", [0, -2.0, float("nan")]),
    ("radius", [0, -1.0, "big"]),
    ("hop_unit", ["meters", 3]),
]
SET_BAD = [
    ("count", [0, 2.5, 10 ** 6]),
    ("spacing", [0, -3.0]),
    ("strategy", ["max", None]),
]


def bad_cases():
    for name in ALL_FILTERS:
        table = BAD if "random" in name else CLUSTER_BAD + (SET_BAD if name.endswith("_set") else [])
        for param, values in table + [("seed", [-1, 1.5]), ("no_such_parameter", [1])]:
            for value in values:
                yield name, param, value
    for name in ("compute_selection_vertex_cluster_set", "meshing_remove_vertex_cluster_set"):
        yield name, "spacing", 2.5  # hop_unit='hops' needs whole hops (given below)


@pytest.mark.parametrize("name, param, value", list(bad_cases()))
def test_bad_parameter_is_refused_and_mesh_untouched(name, param, value):
    ms = sphere(3)
    ms.compute_selection_by_condition_per_vertex(condselect="vi < 10")
    before = arrays(ms), selected(ms)
    kwargs = {param: value}
    if param == "spacing" and value == 2.5:
        kwargs["hop_unit"] = "hops"
    with pytest.raises(ParameterError) as err:
        getattr(nm_filters, name)(ms, **kwargs)
    assert err.value.parameter == param and name in str(err.value)
    after = arrays(ms), selected(ms)
    for a, b in zip(before[0] + (before[1],), after[0] + (after[1],)):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("name", [n for n in ALL_FILTERS if "cluster" in n])
def test_unreferenced_centre_is_refused(name):
    ms, half = two_spheres_and_loose_vertices()
    with pytest.raises(ParameterError, match="not used by any face") as err:
        getattr(nm_filters, name)(ms, center=2 * half + 1, seed=0)
    assert err.value.parameter == "center"
    assert ms.current_mesh().vertex_number() == 2 * half + 3


@pytest.mark.parametrize("name", ALL_FILTERS)
def test_point_cloud_is_refused(name):
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=np.random.default_rng(0).random((50, 3))))
    with pytest.raises(MeshError, match="no faces"):
        getattr(nm_filters, name)(ms, seed=0)
    assert ms.current_mesh().vertex_number() == 50


# ---------------------------------------------------------------- against NoiseMaker3D's outputs

@pytest.fixture(scope="module")
def sharp():
    """The clean sharp_sphere, its hop graph, and a function giving an original output's removed mask."""
    clean = shared_file("meshes/sharp_sphere.obj")
    rnd = shared_file("noisemaker3d/sharp_sphere_topo_rnd.obj")
    v, f = arrays(load(clean))
    reference = arrays(load(rnd))[0]  # keeps the extreme vertices: its bbox gives the transform

    def normalised(x, box):
        return (x - box.min(0)) / (box.max(0) - box.min(0)).max()

    tree = cKDTree(normalised(v, v))

    def removed_by(tag):
        x = arrays(load(shared_file(f"noisemaker3d/sharp_sphere_topo_{tag}.obj")))[0]
        distance, index = tree.query(normalised(x, reference))
        assert distance.max() < 1e-5
        removed = np.ones(len(v), dtype=bool)
        removed[index] = False
        return removed

    return clean, topo.HopGraph(f, len(v)), removed_by


def run_on(path, name, **kwargs):
    ms = load(path)
    getattr(nm_filters, name)(ms, **kwargs)
    return ms, nm_filters.ground_truth(ms)["removed_vertices"]


def test_like_original_random_removal(sharp):
    # original: 530 of 10 443 vertices (5.1 %), 452 removed regions, 315 boundary loops
    clean, A, removed_by = sharp
    theirs = removed_by("rnd")
    p = theirs.mean()
    ms, ours = run_on(clean, "meshing_remove_random_vertices", probability=p, seed=0)
    chosen = selected(nm_filters.compute_selection_random_vertices(load(clean), probability=p, seed=0))
    assert abs(chosen.mean() - p) < 4 * np.sqrt(2 * p * (1 - p) / len(theirs))
    ours_regions, theirs_regions = A.region_sizes(ours).size, A.region_sizes(theirs).size
    assert abs(ours_regions - theirs_regions) < 0.1 * theirs_regions  # measured 450 vs 452
    assert abs(boundary_loops(ms) - 315) < 0.15 * 315  # measured 307 vs 315


def test_like_original_single_cluster_exactly(sharp):
    # the original's cluster is a solid ball of 7 hops around clean vertex 4742 (185 vertices):
    # a clipped density with a huge divider and R = 8 hops removes exactly the same vertices
    clean, A, removed_by = sharp
    theirs = removed_by("cls")
    ms, ours = run_on(clean, "meshing_remove_vertex_cluster", center=4742, radius=8, seed=0, **SOLID)
    np.testing.assert_array_equal(ours, theirs)
    assert boundary_loops(ms) == 1


def test_like_original_separated_set(sharp):
    # original: 4 holes, solid 7-hop balls of 185, 185, 179, 172 vertices, consecutive centres 20 hops
    # apart, the first around vertex 4742; ours: the same first hole, 4 separate solid balls
    clean, A, removed_by = sharp
    theirs = removed_by("cls_1")
    ms, ours = run_on(clean, "meshing_remove_vertex_cluster_set", center=4742, count=4, spacing=20, radius=8,
                      strategy="separated", seed=0, **SOLID)
    first = A.distances(4742) < 8
    assert np.all(ours[first]) and np.all(theirs[first])
    assert A.region_sizes(ours).size == A.region_sizes(theirs).size == 4
    assert boundary_loops(ms) == 4
    assert 0.75 < ours.sum() / theirs.sum() < 1.35  # measured 799 vs 721 (ball sizes vary on this mesh)


def test_like_original_merged_set(sharp):
    # original ("minimise"): 2 868 vertices (27.5 %) in 3 regions of 1 306, 804 and 758. Ours keeps the
    # merged holes together, as the paper describes: one region of similar total size.
    clean, A, removed_by = sharp
    theirs = removed_by("cls_0")
    ms, ours = run_on(clean, "meshing_remove_vertex_cluster_set", count=3, spacing=20, radius=19,
                      strategy="merged", seed=0, **SOLID)
    assert 0.75 < ours.sum() / theirs.sum() < 1.25
    assert A.region_sizes(ours).size == 1 < A.region_sizes(theirs).size


@pytest.mark.parametrize("strategy", ["separated", "merged"])
def test_cluster_set_kernel_equals_unbounded_searches(strategy):
    """kernels.topology.draw_cluster_set alone: stopping each search at max(R, (K-1-j)·D) hops
    gives the same centres, spacings and clusters as searching every vertex from every centre."""
    ms = sphere(5)
    faces = ms.current_mesh().face_matrix()
    adjacency = topo.vertex_adjacency(faces, ms.current_mesh().vertex_number())
    params = dict(count=4, sigma=0.5, divider=2.0, radius=3.0, spacing=6, strategy=strategy)
    graph = topo.HopGraph(faces, ms.current_mesh().vertex_number())   # bounded searches, ring by ring
    chosen, centers, used = topo.draw_cluster_set(np.random.default_rng(7), graph, 11, **params)
    assert "adjacency" not in graph.__dict__

    rng = np.random.default_rng(7)   # the same steps, written out with unbounded searches
    expected, score, naive = np.zeros(len(chosen), dtype=bool), np.zeros(len(chosen)), [11]
    for j in range(params["count"]):
        distance = topo.hop_distances(adjacency, naive[j])
        expected |= topo.draw_cluster(rng, distance, 0.5, 2.0, 3.0)
        if j + 1 < params["count"]:
            score += distance
            excluded = np.zeros(len(chosen), dtype=bool)
            excluded[naive] = True
            naive.append(topo.next_center(rng, distance, score, 6, excluded, strategy)[0])
    assert centers == naive and used == [6, 6, 6]
    np.testing.assert_array_equal(chosen, expected)
    assert chosen[centers].all() and len(set(centers)) == 4


@pytest.mark.parametrize("mesh", ["bunny10k_textured.obj", "airplane.obj", "rangemaps/face000.ply"])
def test_ring_searches_equal_scipys_search_on_the_vertex_adjacency(mesh):
    """HopGraph's bounded searches go ring by ring through the faces around each vertex: the
    same distances as scipy's breadth-first search of the vertex adjacency, on meshes with
    holes, unreferenced vertices and non-manifold parts, for whole and fractional limits."""
    v, f = arrays(load(SAMPLE_MESHES / mesh))
    adjacency = topo.vertex_adjacency(f, len(v))
    for source in np.random.default_rng(3).choice(np.flatnonzero(topo.referenced_vertices(f, len(v))), 4):
        for limit in (0, 1, 2.5, 17, 10**6):
            graph = topo.HopGraph(f, len(v))
            np.testing.assert_array_equal(graph.distances(source, limit),
                                          topo.hop_distances(adjacency, source, limit))
            assert "adjacency" not in graph.__dict__


def test_region_sizes_are_the_components_of_the_masked_vertices():
    """HopGraph.region_sizes from the face sides equals scipy's components of the vertex adjacency
    restricted to the masked vertices."""
    v, f = arrays(load(SAMPLE_MESHES / "bunny10k_textured.obj"))
    adjacency = topo.vertex_adjacency(f, len(v))
    for probability in (0.0, 0.3, 0.6, 1.0):
        mask = np.random.default_rng(1).random(len(v)) < probability
        index = np.flatnonzero(mask)
        expected = np.zeros(0, dtype=np.int64)
        if index.size:
            _, labels = csgraph.connected_components(adjacency[index][:, index], directed=False)
            expected = np.sort(np.bincount(labels))[::-1]
        np.testing.assert_array_equal(topo.HopGraph(f, len(v)).region_sizes(mask), expected)
