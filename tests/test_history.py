"""The history never misses a change: pymeshlab's classes as they ship unless ``install()``;
after it every pymeshlab filter call on a recorded mesh is in the history; without it, a
change made outside nm_filters is an entry of its own and a ground truth that cannot follow
is refused."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pymeshlab
import pytest

import nm_filters
from nm_filters import records
from nm_filters.errors import MeshError
from nm_filters.filters._units import resolve_unit
from nm_filters.pipelines.outputs import save_result, sidecar_path

from helpers import coords, sphere


def outside_entry(entry: dict) -> tuple:
    info = entry["info"]
    return (entry["filter"], info["kind"], info["changed"], info["vertices"]["before"],
            info["vertices"]["after"], info["faces"]["before"], info["faces"]["after"], info["ground_truth"])


# --- pymeshlab's classes ---------------------------------------------------------------------

_CLASSES_UNCHANGED = r"""
import sys, tempfile, os
import pymeshlab
def snapshot():
    return {name: dict(vars(cls)) for name, cls in vars(pymeshlab).items() if isinstance(cls, type)}
def same(a, b):
    return a.keys() == b.keys() and all(a[k].keys() == b[k].keys() and all(a[k][n] is b[k][n] for n in a[k]) for k in a)
before = snapshot()
import nm_filters
ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=1)
nm_filters.meshing_remove_random_vertices(ms, probability=0.1, seed=2)
nm_filters.apply_filter(ms, "meshing_close_holes", maxholesize=30)
ms.apply_coord_laplacian_smoothing(stepsmoothnum=1)
nm_filters.corrupt(ms, "meshing_remove_vertex_cluster", 2, seed=3)
nm_filters.history(ms); nm_filters.ground_truth(ms); nm_filters.write_ground_truth_attributes(ms)
from nm_filters.pipelines.outputs import save_result
save_result(ms, os.path.join(tempfile.mkdtemp(), "out.ply"))
print(same(snapshot(), before), len(before["MeshSet"]) > 100)
"""


def test_importing_and_running_filters_leaves_pymeshlab_classes_as_they_are():
    done = subprocess.run([sys.executable, "-c", _CLASSES_UNCHANGED], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["True", "True"]


def test_install_changes_only_the_nm_methods_and_apply_filter_and_uninstall_restores_them():
    before = dict(vars(pymeshlab.MeshSet))
    nm_filters.install()
    after = dict(vars(pymeshlab.MeshSet))
    changed = {name for name in set(before) | set(after) if before.get(name) is not after.get(name)}
    assert changed == set(nm_filters.list_filters()) | {"apply_filter"}
    nm_filters.install()                                  # idempotent: one layer, not two
    assert pymeshlab.MeshSet.apply_filter is after["apply_filter"]
    nm_filters.uninstall()
    assert dict(vars(pymeshlab.MeshSet)) == before


# --- after install(): every pymeshlab call recorded ----------------------------------------------

def test_after_install_every_pymeshlab_call_is_in_the_history_with_its_resolved_parameters(tmp_path):
    calls = [("meshing_close_holes", {"maxholesize": 30}),
             ("apply_coord_laplacian_smoothing", {}),
             ("apply_coord_taubin_smoothing", {"stepsmoothnum": 2})]
    expected = sphere(3)                                   # the same calls through nm_filters.apply_filter
    nm_filters.meshing_remove_vertex_cluster(expected, radius=0.05, seed=1)
    for name, params in calls:
        nm_filters.apply_filter(expected, name, **params)
    nm_filters.install()
    ms = sphere(3)
    nm_filters.meshing_remove_vertex_cluster(ms, radius=0.05, seed=1)
    ms.meshing_close_holes(maxholesize=30)                 # a pymeshlab method, as pymeshlab binds it
    ms.apply_coord_laplacian_smoothing()
    ms.apply_filter("apply_coord_taubin_smoothing", stepsmoothnum=2)   # by name
    steps = nm_filters.history(ms)
    assert [s["filter"] for s in steps] == ["meshing_remove_vertex_cluster"] + [name for name, _ in calls]
    assert steps == nm_filters.history(expected)          # parameters given and resolved, alike
    holes = steps[1]
    assert holes["parameters"] == {"maxholesize": 30} and holes["info"]["kind"] == "pymeshlab"
    assert holes["info"]["resolved"]["maxholesize"] == 30 and "refinehole" in holes["info"]["resolved"]
    assert coords(ms).tobytes() == coords(expected).tobytes()
    truth = nm_filters.ground_truth(ms)                   # followed through the faces closing the hole
    assert ms.current_mesh().face_number() > 1280 - truth["removed_faces"].sum()
    assert (truth["face_index"] < 0).sum() == ms.current_mesh().face_number() - (~truth["removed_faces"]).sum()
    save_result(ms, tmp_path / "out.ply")                 # the sidecar carries the same history
    assert json.loads(sidecar_path(tmp_path / "out.ply").read_text())["steps"] == steps


def test_after_install_apply_filter_runs_an_nm_filter_by_name():
    nm_filters.install()
    by_name, direct = sphere(3), sphere(3)
    result = by_name.apply_filter("apply_coord_noise_gaussian", sigma=0.3, seed=4)
    nm_filters.apply_coord_noise_gaussian(direct, sigma=0.3, seed=4)
    assert result is by_name
    assert coords(by_name).tobytes() == coords(direct).tobytes()
    assert nm_filters.history(by_name) == nm_filters.history(direct)


def test_after_install_a_pymeshlab_call_on_a_recorded_mesh_is_checked_and_returns_what_pymeshlab_returns():
    nm_filters.install()
    ms = sphere(3)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=1)
    with pytest.raises(nm_filters.ParameterError, match="'iteration'.*did you mean 'iterations'"):
        ms.meshing_isotropic_explicit_remeshing(iteration=2)       # checked as apply_filter checks
    measures = ms.get_geometric_measures()
    direct = pymeshlab.MeshSet.apply_filter._nm_original(ms, "get_geometric_measures")   # pymeshlab's own
    assert sorted(measures) == sorted(direct) and measures["surface_area"] == direct["surface_area"]
    assert [s["filter"] for s in nm_filters.history(ms)] == ["apply_coord_noise_gaussian", "get_geometric_measures"]


def test_after_install_an_unrecorded_mesh_and_nm_filters_own_calls_go_straight_to_pymeshlab():
    nm_filters.install()
    ms = sphere(2)
    ms.apply_coord_laplacian_smoothing()                  # no nm filter touched it: nothing recorded
    assert nm_filters.history(ms) == []
    nm_filters.meshing_remove_random_vertices(ms, probability=0.2, seed=1)   # selects, removes inside
    assert [s["filter"] for s in nm_filters.history(ms)] == ["meshing_remove_random_vertices"]
    with pytest.raises(pymeshlab.PyMeshLabException, match="does not exist"):
        ms.apply_filter("no_such_filter")


# --- without install(): changes outside nm_filters are entries of their own ----------------------

def test_nm_filters_own_changes_are_never_taken_for_outside_ones():
    source = sphere(2)                                     # vertex 0 referenced by no face: removing it
    vertices = np.vstack([[5.0, 5.0, 5.0], coords(source)])   # renumbers every face, same face count
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertices, source.current_mesh().face_matrix() + 1))
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=1)
    nm_filters.meshing_remove_random_faces(ms, probability=0.0, seed=1)
    nm_filters.apply_filter(ms, "apply_coord_laplacian_smoothing")
    nm_filters.meshing_remove_random_vertices(ms, probability=0.1, seed=2)
    assert ms.current_mesh().face_number() < 320
    assert [s["filter"] for s in nm_filters.history(ms)] == [
        "apply_coord_noise_gaussian", "meshing_remove_random_faces", "apply_coord_laplacian_smoothing",
        "meshing_remove_random_vertices"]
    assert nm_filters.ground_truth(ms)["removed_vertices"][0]



def test_after_an_element_keeping_pymeshlab_step_an_outside_change_of_faces_is_still_seen():
    """The step's fingerprint reuses the faces' CRC taken before it (pymeshlab's naming says
    it keeps the elements): a face rewrite after it is found as before."""
    ms = sphere(3)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=1)
    nm_filters.apply_filter(ms, "compute_selection_by_condition_per_vertex", condselect="x > 0")
    nm_filters.apply_filter(ms, "apply_coord_laplacian_smoothing")
    assert [s["filter"] for s in nm_filters.history(ms)][-2:] == [
        "compute_selection_by_condition_per_vertex", "apply_coord_laplacian_smoothing"]   # no outside entry
    ms.meshing_invert_face_orientation()
    assert outside_entry(nm_filters.history(ms)[-1]) == (records.OUTSIDE, "outside", ["faces"], 642, 642,
                                                         1280, 1280, "lost")


def test_an_outside_coordinate_change_is_an_entry_and_the_ground_truth_follows():
    ms = sphere(3)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=1)
    clean = nm_filters.ground_truth(ms)["clean_vertices"]
    ms.apply_coord_laplacian_smoothing()
    steps = nm_filters.history(ms)
    assert len(steps) == 2
    assert outside_entry(steps[1]) == (records.OUTSIDE, "outside", ["coordinates"], 642, 642, 1280, 1280, "kept")
    truth = nm_filters.ground_truth(ms)
    assert np.array_equal(truth["clean_vertices"], clean)
    assert np.array_equal(truth["displacement"], coords(ms) - clean)
    assert len(nm_filters.history(ms)) == 2               # seen once, not again


def test_an_outside_change_is_seen_by_the_next_nm_filter_too():
    ms = sphere(3)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=1)
    ms.apply_coord_laplacian_smoothing()
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=2)
    assert [s["filter"] for s in nm_filters.history(ms)] == [
        "apply_coord_noise_gaussian", records.OUTSIDE, "apply_coord_noise_gaussian"]


@pytest.mark.parametrize("change, changed, counts", [
    (lambda ms: ms.meshing_decimation_quadric_edge_collapse(targetfacenum=500),
     ["vertex count", "face count"], (642, 252, 1280, 500)),
    (lambda ms: ms.meshing_invert_face_orientation(), ["faces"], (642, 642, 1280, 1280)),
], ids=["counts", "faces"])
def test_an_outside_change_of_elements_is_an_entry_and_the_ground_truth_is_refused(change, changed, counts, tmp_path):
    ms = sphere(3)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=1)
    change(ms)
    steps = nm_filters.history(ms)
    assert outside_entry(steps[-1]) == (records.OUTSIDE, "outside", changed, *counts, "lost")
    v0, v1, f0, f1 = counts
    with pytest.raises(MeshError, match=rf"^ground_truth: the mesh was changed outside nm_filters "
                                        rf"\({', '.join(changed)}: vertices {v0} -> {v1}, faces {f0} -> {f1}\)"):
        nm_filters.ground_truth(ms)
    with pytest.raises(MeshError, match="changed outside nm_filters"):
        save_result(ms, tmp_path / "refused.ply")
    assert not list(tmp_path.iterdir())
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=2)   # nm filters still run, recorded
    assert [s["filter"] for s in nm_filters.history(ms)][1:] == [records.OUTSIDE, "apply_coord_noise_gaussian"]
    with pytest.raises(MeshError, match="changed outside nm_filters"):   # lost for good
        nm_filters.ground_truth(ms)
    sidecar = save_result(ms, tmp_path / "out.ply", with_ground_truth=False)
    assert sidecar["steps"] == nm_filters.history(ms) and outside_entry(sidecar["steps"][1])[-1] == "lost"


def test_an_outside_change_of_counts_is_followed_when_the_ground_truth_is_in_attributes():
    ms = sphere(3)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=1)
    nm_filters.write_ground_truth_attributes(ms)
    ms.compute_selection_by_condition_per_vertex(condselect="x > 0.5")
    removed = np.array(ms.current_mesh().vertex_selection_array())
    ms.meshing_remove_selected_vertices()
    assert outside_entry(nm_filters.history(ms)[-1])[2:] == (
        ["vertex count", "face count"], 642, 642 - removed.sum(), 1280, ms.current_mesh().face_number(), "kept")
    assert np.array_equal(nm_filters.ground_truth(ms)["vertex_index"], np.flatnonzero(~removed))


def test_history_and_ground_truth_of_an_empty_meshset_are_one_line_mesh_errors():
    with pytest.raises(MeshError, match=r"^ground_truth: the MeshSet is empty"):
        nm_filters.ground_truth(pymeshlab.MeshSet())
    with pytest.raises(MeshError, match=r"^history: the MeshSet is empty"):
        nm_filters.history(pymeshlab.MeshSet())


# --- clean positions: where the first nm filter that moves vertices found them ------------------

def test_what_pymeshlab_did_before_the_first_nm_move_is_part_of_the_clean_mesh():
    ms = sphere(3)
    nm_filters.apply_filter(ms, "meshing_surface_subdivision_loop", iterations=1)   # new vertices, old ones moved
    remeshed = coords(ms)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=1)
    truth = nm_filters.ground_truth(ms)
    assert np.array_equal(truth["clean_vertices"], remeshed)          # every vertex, made later or not
    assert np.array_equal(truth["displacement"], coords(ms) - remeshed)
    assert (np.abs(truth["displacement"]).sum(axis=1) > 0).all()      # the noise moved them all
    assert (truth["vertex_index"] < 0).sum() == 2562 - 642 and set(truth["vertex_index"][:642]) == set(range(642))


def test_vertices_made_after_the_first_move_are_clean_where_the_next_move_found_them():
    ms = sphere(3)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=1)
    first_clean = nm_filters.ground_truth(ms)["clean_vertices"]
    nm_filters.apply_filter(ms, "meshing_surface_subdivision_loop", iterations=1)
    assert np.array_equal(nm_filters.ground_truth(ms)["clean_vertices"][642:], coords(ms)[642:])  # not yet recorded
    before_second = coords(ms)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=2)
    truth = nm_filters.ground_truth(ms)
    assert np.array_equal(truth["clean_vertices"][:642], first_clean)        # the originals keep theirs
    assert np.array_equal(truth["clean_vertices"][642:], before_second[642:])
    assert (truth["vertex_index"][642:] == -1).all()
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=3)             # recorded once, kept
    assert np.array_equal(nm_filters.ground_truth(ms)["clean_vertices"][642:], before_second[642:])


@pytest.mark.parametrize("move", [
    lambda ms: nm_filters.apply_filter(ms, "apply_coord_laplacian_smoothing"),   # recorded pymeshlab call
    lambda ms: ms.apply_coord_laplacian_smoothing(),                            # outside nm_filters
], ids=["recorded", "outside"])
def test_a_move_before_the_first_nm_move_is_clean_on_a_mesh_stamped_earlier(move):
    ms = sphere(3)
    nm_filters.meshing_remove_random_faces(ms, probability=0.1, seed=1)   # stamped; ground truth in the record
    move(ms)
    smoothed = coords(ms)
    in_record = not records.mesh_record(ms).in_mesh
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=2)
    truth = nm_filters.ground_truth(ms)
    assert in_record and np.array_equal(truth["clean_vertices"], smoothed)
    assert nm_filters.history(ms)[-1]["info"]["unit_length"] == pytest.approx(   # ℓ of the smoothed surface
        resolve_unit("f", "mean_edge", smoothed, ms.current_mesh().face_matrix()), rel=1e-12)


def test_moves_after_the_first_nm_move_are_displacement():
    ms = sphere(3)
    nm_filters.meshing_remove_random_faces(ms, probability=0.1, seed=1)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=2)
    clean = nm_filters.ground_truth(ms)["clean_vertices"]
    nm_filters.apply_filter(ms, "apply_coord_laplacian_smoothing")
    truth = nm_filters.ground_truth(ms)
    assert np.array_equal(truth["clean_vertices"], clean)
    assert np.array_equal(truth["displacement"], coords(ms) - clean)


def test_remesh_then_noise_ground_truth_is_the_noise_alone():
    """The paper's dataset pipeline: cleanup, isotropic remeshing, Gaussian noise along the
    normals. The ground truth's displacements are the noise: |d| / ℓ is half-normal with
    scale σ = 0.2 (Kolmogorov–Smirnov), for every vertex, those the remesher made included."""
    from scipy import stats
    from nm_filters.meshlab_scripts.remesh_then_noise import PIPELINE
    ms = sphere(4)
    PIPELINE.apply(ms, variant="gaussian_sigma0.2")
    truth = nm_filters.ground_truth(ms)
    length = nm_filters.history(ms)[-1]["info"]["unit_length"]
    size = np.linalg.norm(truth["displacement"], axis=1) / length
    assert (truth["vertex_index"] < 0).any() and (size > 0).all()
    assert stats.kstest(size, stats.halfnorm(scale=0.2).cdf).pvalue > 1e-3


def test_pymeshlab_noise_is_displacement_and_a_smoothing_before_it_is_clean():
    ms = sphere(3)
    nm_filters.apply_filter(ms, "apply_coord_laplacian_smoothing", stepsmoothnum=3)
    smoothed = coords(ms)
    nm_filters.apply_filter(ms, "apply_coord_random_displacement", displacement=pymeshlab.PercentageValue(1.0))
    truth = nm_filters.ground_truth(ms)
    assert np.array_equal(truth["clean_vertices"], smoothed)
    assert np.array_equal(truth["displacement"], coords(ms) - smoothed) and np.abs(truth["displacement"]).max() > 0


def test_an_expression_on_the_clean_attributes_before_the_first_move_reads_the_ground_truth():
    ms = sphere(3)
    nm_filters.apply_filter(ms, "meshing_surface_subdivision_loop", iterations=1)   # attributes written
    nm_filters.apply_filter(ms, "apply_coord_laplacian_smoothing", stepsmoothnum=3)   # moves: still clean
    nm_filters.apply_filter(ms, "compute_scalar_by_function_per_vertex", q="x - nm_clean_x")
    assert np.abs(ms.current_mesh().vertex_scalar_array()).max() == 0
    assert np.abs(nm_filters.ground_truth(ms)["displacement"]).max() == 0


_COPY = """
import pymeshlab, nm_filters
ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=3)
nm_filters.apply_coord_noise_gaussian(ms, sigma=0.05, seed=1)
nm_filters.apply_filter(ms, "meshing_surface_subdivision_midpoint", iterations=1)   # attributes written
for name in nm_filters.list_filters():
    copy = pymeshlab.MeshSet(); copy.add_mesh(ms.current_mesh())
    print(name, end=" ", flush=True)
    try:
        nm_filters.apply_filter(copy, name, **({"seed": 3} if nm_filters.filter_info(name)["random"] else {}))
        print("ran", int((nm_filters.ground_truth(copy)["vertex_index"] < 0).sum()), flush=True)
    except nm_filters.NMFilterError as error:
        print("refused", str(error).splitlines()[0][:60].replace(" ", "_"), flush=True)
"""


def test_every_filter_on_a_copy_carrying_the_attributes_runs_or_refuses_in_one_line():
    """pymeshlab segfaults evaluating selections and conditions on a mesh copied by
    ``add_mesh`` with custom vertex attributes. Every nm filter either runs (those that only
    move vertices: node noise, sensors, denoisers) or refuses the copy in one line, before
    changing it. In a child process, so that a crash cannot take the test run with it."""
    done = subprocess.run([sys.executable, "-c", _COPY], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"crashed after: {done.stdout.splitlines()[-1:]} {done.stderr[-300:]}"
    outcome = {line.split()[0]: line.split()[1:] for line in done.stdout.splitlines()}
    assert set(outcome) == set(nm_filters.list_filters())
    copies = "nm_filters:_the_current_mesh_is_a_copy_(MeshSet.add_mesh)_of"
    assert outcome["apply_coord_noise_gaussian"] == ["ran", "1920"]
    for name in ("compute_selection_random_vertices", "meshing_remove_random_faces", "compute_scalar_nvt_class_per_face"):
        assert outcome[name] == ["refused", copies]
