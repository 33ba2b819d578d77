"""The MeshSet glue, the records and the docs catalogue."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pymeshlab
import pytest

import nm_filters
from nm_filters import background, meshset, records
from nm_filters.background import in_background
from nm_filters.errors import MeshError
from nm_filters.randomness import child_seed, resolve_seed
from nm_filters.filters._units import resolve_unit, resolve_unit_in_background

from helpers import SAMPLE_MESHES, load, sphere

ROOT = Path(__file__).resolve().parents[1]


def test_write_vertex_coordinates_keeps_id_label_selection_colours_attributes():
    ms = load(SAMPLE_MESHES / "bunny10k_textured.obj")
    ms.create_cube()
    ms.set_current_mesh(0)
    ms.compute_selection_by_condition_per_vertex(condselect="x > 0")
    mesh = ms.current_mesh()
    meshset.add_vertex_attribute(ms, "keep_me", np.arange(mesh.vertex_number(), dtype=float))
    label, selection = mesh.label(), meshset.vertex_selection(ms)
    wedge = mesh.wedge_tex_coord_matrix().copy()
    before = meshset.vertex_matrix(ms)
    target = before * 1.5 + 0.25
    meshset.write_vertex_coordinates(ms, target)
    mesh = ms.current_mesh()
    assert ms.current_mesh_id() == 0 and mesh.label() == label and ms.mesh_number() == 2
    # the morph computes a + (b - a): deterministic, within one ulp of the larger coordinate
    assert np.array_equal(mesh.vertex_matrix(), before + (target - before))
    assert np.allclose(mesh.vertex_matrix(), target, rtol=0, atol=4 * np.spacing(np.abs(target).max()))
    assert np.array_equal(meshset.vertex_selection(ms), selection)
    assert np.array_equal(mesh.wedge_tex_coord_matrix(), wedge)
    assert np.array_equal(meshset.vertex_attribute(ms, "keep_me"), np.arange(mesh.vertex_number()))
    # box and normals follow the new geometry as after MeshLab's own coordinate filters:
    # unit face normals, unit angle-weighted vertex normals
    box = mesh.bounding_box()
    assert np.allclose(box.min(), target.min(axis=0)) and np.allclose(box.max(), target.max(axis=0))
    normals, face_normals = mesh.vertex_normal_matrix().copy(), mesh.face_normal_matrix().copy()
    ms.compute_normal_per_face()
    ms.compute_normal_per_vertex(weightmode="By Angle")
    fresh = ms.current_mesh()
    assert np.allclose(face_normals, fresh.face_normal_matrix() / np.linalg.norm(fresh.face_normal_matrix(), axis=1, keepdims=True))
    assert np.allclose(normals, fresh.vertex_normal_matrix(), atol=1e-12)
    assert np.allclose(np.linalg.norm(normals, axis=1), 1)
    ms.compute_selection_by_condition_per_vertex(condselect="keep_me < 10")   # expressions still work
    assert ms.current_mesh().selected_vertex_number() == 10


def test_write_vertex_coordinates_is_exact_where_old_and_new_are_within_a_factor_of_two():
    ms = sphere(4)
    before = meshset.vertex_matrix(ms)
    target = before * np.random.default_rng(0).uniform(0.6, 1.9, size=before.shape)
    meshset.write_vertex_coordinates(ms, target)
    assert np.array_equal(meshset.vertex_matrix(ms), target)   # b - a is exact (Sterbenz)


def test_write_leaves_no_temporary_file_or_layer():
    ms = sphere(3)
    meshset.write_vertex_coordinates(ms, meshset.vertex_matrix(ms) * 2)
    assert os.listdir(meshset._temporary_folder()) == []
    assert ms.mesh_number() == 1 and ms.current_mesh_id() == 0


def _temporary_folders(pid):
    return list(Path(meshset._TEMP_ROOT).glob(f"nm_filters-{pid}-*"))


def test_temporary_folder_is_private_removed_at_exit_and_swept_after_a_kill():
    write = ("import os, signal, sys, pymeshlab; from nm_filters import meshset; "
             "ms = pymeshlab.MeshSet(); ms.create_sphere(subdiv=1); "
             "meshset.write_vertex_coordinates(ms, meshset.vertex_matrix(ms)); print(os.getpid(), flush=True); "
             "sys.argv[1:] == ['kill'] and os.kill(os.getpid(), signal.SIGKILL)")
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    clean = subprocess.run([sys.executable, "-c", write], capture_output=True, text=True, env=env, check=True)
    assert _temporary_folders(int(clean.stdout)) == []                     # removed at exit
    killed = subprocess.run([sys.executable, "-c", write, "kill"], capture_output=True, text=True, env=env)
    assert killed.returncode == -signal.SIGKILL and len(_temporary_folders(int(killed.stdout))) == 1
    alive = Path(tempfile.mkdtemp(prefix=f"nm_filters-{os.getpid()}-", dir=meshset._TEMP_ROOT))
    try:
        subprocess.run([sys.executable, "-c", write], capture_output=True, env=env, check=True)
        assert _temporary_folders(int(killed.stdout)) == []               # its owner is gone: swept
        assert alive.is_dir()                                             # its owner lives: kept
    finally:
        shutil.rmtree(alive)


def test_in_background_returns_the_value_or_raises_the_error():
    assert in_background(sum, [1, 2, 3])() == 6
    with pytest.raises(ZeroDivisionError):
        in_background(lambda: 1 / 0)()


def _background_threads() -> list:
    return [t for t in threading.enumerate() if t.name == "nm_filters-background"]


def test_in_background_keeps_two_idle_threads_and_runs_many_at_once():
    barrier = threading.Barrier(6)             # five computations and this thread wait for each other:
    waits = [in_background(barrier.wait, 10) for _ in range(5)]
    barrier.wait(10)                           # broken (an error) unless all five run at once
    assert len({wait() for wait in waits}) == 5
    for _ in range(100):                       # the extra threads end, two stay for the next call
        if len(_background_threads()) <= background.KEPT_THREADS:
            break
        time.sleep(0.01)
    assert len(_background_threads()) == background.KEPT_THREADS
    assert [in_background(int, "7")() for _ in range(50)] == [7] * 50
    assert len(_background_threads()) == background.KEPT_THREADS   # reused, none started


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")
def test_in_background_works_in_a_forked_child():
    in_background(int, 1)()                    # the parent has an idle thread
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:                               # the child: its parent's thread is not there
        try:
            os.write(write, b"ok" if in_background(sum, [2, 3])() == 5 else b"no")
        finally:
            os._exit(0)
    os.close(write)
    os.waitpid(pid, 0)
    assert os.read(read, 2) == b"ok"


def test_unit_in_background_equals_the_direct_unit_and_raises_up_front():
    ms = load(SAMPLE_MESHES / "bunny.obj")
    V, F = meshset.vertex_matrix(ms, native=True), meshset.face_matrix(ms, native=True)
    assert resolve_unit_in_background("f", "mean_edge", V, F)() == resolve_unit("f", "mean_edge", V, F)
    # first faces degenerate: computed in the caller's thread, same value
    degenerate = np.vstack([np.zeros((64, 3), dtype=F.dtype), F])
    assert resolve_unit_in_background("f", "mean_edge", V, degenerate)() == resolve_unit("f", "mean_edge", V, degenerate)
    with pytest.raises(MeshError, match="unit"):
        resolve_unit_in_background("f", "mean_edge", V, F[:0])


def test_node_noise_error_leaves_the_mesh_unstamped():
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(np.random.default_rng(0).normal(size=(50, 3))))
    with pytest.raises(MeshError, match="unit"):
        nm_filters.apply_coord_noise_gaussian(ms, direction="random", seed=0)
    assert meshset.vertex_attribute(ms, records.VERTEX_INDEX) is None


def test_the_positions_read_by_the_check_are_the_stamps_clean_positions_of_that_mesh_only():
    ms = sphere(2)
    first = meshset.vertex_matrix(ms)
    ms.add_mesh(pymeshlab.Mesh(first + [1.0, 0, 0], meshset.face_matrix(ms)))   # same counts
    ms.set_current_mesh(0)
    checked = meshset.check_meshset("demo", ms)
    with records.stamp_before_first_change(ms, checked):
        assert records.positions_before_change(ms) is checked and not checked.flags.writeable
        ms.set_current_mesh(1)   # the first change happens on the other mesh
        assert records.positions_before_change(ms) is not checked
        meshset.set_vertex_selection(ms, np.zeros(len(first), dtype=bool))
    assert np.array_equal(records.clean_positions(ms), first + [1.0, 0, 0])
    ms.set_current_mesh(0)
    with records.stamp_before_first_change(ms, checked):
        meshset.set_vertex_selection(ms, np.zeros(len(first), dtype=bool))
    assert records.mesh_record(ms).clean is checked
    assert np.array_equal(records.clean_positions(ms), first)


def test_the_recorded_clean_positions_serve_as_they_are_until_a_removal_and_stay_read_only():
    ms = sphere(3)
    clean = meshset.vertex_matrix(ms)
    nm_filters.apply_coord_noise_gaussian(ms, seed=0)
    nm_filters.apply_coord_noise_gaussian(ms, seed=1)
    served = records.clean_positions(ms)
    assert served is records.mesh_record(ms).clean and not served.flags.writeable
    assert np.array_equal(served, clean)
    truth = nm_filters.ground_truth(ms)["clean_vertices"]
    truth += 1.0   # the caller's own copy
    assert np.array_equal(records.clean_positions(ms), clean)
    nm_filters.meshing_remove_vertex_cluster(ms, seed=2)
    kept = records.original_vertex_index(ms)
    assert len(kept) < len(clean) and np.array_equal(records.clean_positions(ms), clean[kept])


def test_point_cloud_coordinates_are_written_exactly():
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(np.random.default_rng(0).normal(size=(50, 3))))
    target = meshset.vertex_matrix(ms) + 1.0
    meshset.write_vertex_coordinates(ms, target)
    assert np.array_equal(meshset.vertex_matrix(ms), target)


@pytest.mark.parametrize("fraction", [0.0, 0.3, 1.0])
def test_selection_round_trip(fraction):
    ms = sphere(3)
    rng = np.random.default_rng(1)
    vmask = rng.random(ms.current_mesh().vertex_number()) < fraction
    fmask = rng.random(ms.current_mesh().face_number()) < fraction
    meshset.set_vertex_selection(ms, vmask)
    meshset.set_face_selection(ms, fmask)
    assert np.array_equal(meshset.vertex_selection(ms), vmask)
    assert np.array_equal(meshset.face_selection(ms), fmask)
    meshset.set_vertex_selection(ms, ~vmask)          # a second write goes through a fresh attribute
    assert np.array_equal(meshset.vertex_selection(ms), ~vmask)


@pytest.mark.parametrize("element", ["vertex", "face"])
def test_selections_of_any_runs_add_no_attribute_and_keep_the_rest_of_the_mesh(element):
    ms = sphere(4)
    ms.compute_scalar_by_function_per_vertex(q="x + 2 * y")   # a quality, normals of its own
    ms.compute_selection_by_condition_per_vertex(condselect="z > 0.3")
    ms.compute_selection_by_condition_per_face(condselect="y0 > 0.2")
    mesh = ms.current_mesh()
    kept = {"normals": mesh.vertex_normal_matrix(), "face normals": mesh.face_normal_matrix(),
            "quality": mesh.vertex_scalar_array(), "coordinates": mesh.vertex_matrix(),
            "vertex selection": mesh.vertex_selection_array(), "face selection": mesh.face_selection_array()}
    kept.pop(f"{element} selection")
    count = mesh.vertex_number() if element == "vertex" else mesh.face_number()
    write, read = ((meshset.set_vertex_selection, meshset.vertex_selection) if element == "vertex"
                   else (meshset.set_face_selection, meshset.face_selection))
    attribute = (lambda name: meshset.vertex_attribute(ms, name)) if element == "vertex" else \
        (lambda name: meshset.face_attribute(ms, name))
    few = np.zeros(count, dtype=bool)
    few[100:200] = few[1000:1010] = few[-1] = True
    rng = np.random.default_rng(0)
    for mask in (few, rng.random(count) < 0.5, rng.random(count) < 0.02, rng.random(count) < 0.97):
        write(ms, mask)     # the random ones: over a thousand runs
        assert np.array_equal(read(ms), mask)
    assert attribute(f"nm_sel_{element[0]}0") is None
    assert ms.mesh_number() == 1 and ms.current_mesh_id() == 0
    for what, before in kept.items():
        after = {"normals": mesh.vertex_normal_matrix(), "face normals": mesh.face_normal_matrix(),
                 "quality": mesh.vertex_scalar_array(), "coordinates": mesh.vertex_matrix(),
                 "vertex selection": mesh.vertex_selection_array(),
                 "face selection": mesh.face_selection_array()}[what]
        assert np.ascontiguousarray(after).tobytes() == np.ascontiguousarray(before).tobytes(), what


@pytest.mark.parametrize("element", ["vertex", "face"])
def test_selections_on_coincident_vertices_are_exact(element):
    """Two copies of a sphere at the same place (every vertex has a twin, the copy's faces
    are reversed): the selection written through transfers by position is still exact, with
    an attribute only where nothing else can do (twins of different normals, for faces)."""
    base = sphere(3)
    vertices, faces = base.current_mesh().vertex_matrix(), base.current_mesh().face_matrix()
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(np.vstack([vertices, vertices]), np.vstack([faces, faces[:, ::-1] + len(vertices)])))
    count = ms.current_mesh().vertex_number() if element == "vertex" else ms.current_mesh().face_number()
    rng = np.random.default_rng(1)
    for fraction in (0.02, 0.5):
        mask = rng.random(count) < fraction
        (meshset.set_vertex_selection if element == "vertex" else meshset.set_face_selection)(ms, mask)
        assert np.array_equal((meshset.vertex_selection if element == "vertex" else meshset.face_selection)(ms), mask)


def test_unit_normals_are_the_simple_average_of_unit_face_normals():
    ms = load(SAMPLE_MESHES / "bunny.obj")
    normals, valid = meshset.unit_vertex_normals(ms)
    vertices, faces = meshset.vertex_matrix(ms), meshset.face_matrix(ms)
    face_normals = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    face_normals /= np.linalg.norm(face_normals, axis=1, keepdims=True)
    summed = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(summed, faces[:, k], face_normals)
    summed /= np.linalg.norm(summed, axis=1, keepdims=True)
    assert valid.all() and np.allclose(normals, summed, atol=1e-9)


@pytest.mark.parametrize("route", ["method", "apply_filter"])
def test_ground_truth_travels_through_pymeshlab_filters_and_removal(route):
    ms = sphere(3)
    nm_filters.apply_coord_noise_gaussian(ms, seed=1)
    clean = nm_filters.ground_truth(ms)["clean_vertices"].copy()
    if route == "method":   # pymeshlab's own methods, recorded after install()
        nm_filters.install()
        run = lambda name, **params: getattr(ms, name)(**params)  # noqa: E731
    else:
        run = lambda name, **params: nm_filters.apply_filter(ms, name, **params)  # noqa: E731
    run("compute_selection_by_condition_per_vertex", condselect="x > 0.5")
    removed = meshset.vertex_selection(ms)
    run("meshing_remove_selected_vertices")
    truth = nm_filters.ground_truth(ms)
    assert np.array_equal(truth["vertex_index"], np.flatnonzero(~removed))
    assert np.array_equal(truth["removed_vertices"], removed)
    assert np.array_equal(truth["clean_vertices"], clean[~removed])
    assert np.allclose(truth["displacement"], meshset.vertex_matrix(ms) - clean[~removed])
    run("meshing_surface_subdivision_midpoint", iterations=1, threshold=pymeshlab.PureValue(0))
    truth = nm_filters.ground_truth(ms)
    new = truth["vertex_index"] < 0                    # vertices made later are marked -1
    assert new.any() and np.all(truth["displacement"][new] == 0)


def test_ground_truth_stays_out_of_the_mesh_for_nm_filters_and_element_keeping_steps():
    ms = sphere(3)
    nm_filters.apply_coord_noise_gaussian(ms, seed=1)
    nm_filters.meshing_remove_random_vertices(ms, probability=0.2, seed=2)
    nm_filters.apply_filter(ms, "apply_coord_laplacian_smoothing", stepsmoothnum=1)
    nm_filters.apply_filter(ms, "meshing_remove_unreferenced_vertices")
    truth = nm_filters.ground_truth(ms)
    assert meshset.vertex_attribute(ms, records.VERTEX_INDEX) is None   # no attribute: nothing leaks
    assert truth["removed_vertices"].sum() == 642 - ms.current_mesh().vertex_number() > 0
    # the same chain with the ground truth in attributes from the start gives the same arrays
    other = sphere(3)
    nm_filters.write_ground_truth_attributes(other)
    nm_filters.apply_coord_noise_gaussian(other, seed=1)
    nm_filters.meshing_remove_random_vertices(other, probability=0.2, seed=2)
    other.apply_coord_laplacian_smoothing(stepsmoothnum=1)
    other.meshing_remove_unreferenced_vertices()
    expected = nm_filters.ground_truth(other)
    assert meshset.vertex_attribute(other, records.VERTEX_INDEX) is not None
    assert sorted(truth) == sorted(expected)
    for key in truth:
        assert truth[key].dtype == expected[key].dtype and np.array_equal(truth[key], expected[key]), key


def test_expressions_reach_the_clean_positions():
    ms = sphere(2)
    nm_filters.apply_coord_noise_gaussian(ms, seed=4)
    nm_filters.install()   # then a pymeshlab filter naming nm_ attributes gets them written first
    ms.compute_scalar_by_function_per_vertex(q="x - nm_clean_x")
    assert np.allclose(ms.current_mesh().vertex_scalar_array(), nm_filters.ground_truth(ms)["displacement"][:, 0])


def test_a_mesh_changed_behind_the_records_back_is_refused_not_misread():
    ms = sphere(2)
    nm_filters.apply_coord_noise_gaussian(ms, seed=1)
    ms.meshing_surface_subdivision_midpoint(iterations=1, threshold=pymeshlab.PureValue(0))
    with pytest.raises(MeshError, match="vertices 162 -> 642, faces 320 -> 1280.*write_ground_truth_attributes"):
        nm_filters.ground_truth(ms)


def test_history_accumulates_and_restarts_on_a_new_mesh():
    ms = sphere(2)
    assert nm_filters.history(ms) == [] and nm_filters.ground_truth(ms) == {}
    nm_filters.apply_coord_noise_gaussian(ms, seed=1)
    nm_filters.apply_coord_noise_impulsive(ms, seed=2)
    assert [h["filter"] for h in nm_filters.history(ms)] == ["apply_coord_noise_gaussian", "apply_coord_noise_impulsive"]
    nm_filters.history(ms).clear()                     # a copy: the record is not changed
    assert len(nm_filters.history(ms)) == 2
    ms.create_sphere(subdiv=1)                         # a new current mesh has no history
    assert nm_filters.history(ms) == []
    nm_filters.apply_coord_noise_gaussian(ms, seed=3)
    assert len(nm_filters.history(ms)) == 1 and records.original_counts(ms) == (42, 80)


def test_seeds():
    assert resolve_seed(5) == 5
    assert resolve_seed(None) != resolve_seed(None)
    assert child_seed(1, "a", 0) == child_seed(1, "a", 0) != child_seed(1, "a", 1) != child_seed(2, "a", 0)
    code = "from nm_filters.randomness import child_seed; print(child_seed(1, 'mesh.obj', 3))"
    other = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert int(other) == child_seed(1, "mesh.obj", 3)


def test_import_has_no_side_effects_on_pymeshlab():
    code = ("import pymeshlab, nm_filters; "
            "print(hasattr(pymeshlab.MeshSet, 'apply_coord_noise_gaussian'))")
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip() == "False"


def test_filter_catalogue_is_up_to_date():
    result = subprocess.run([sys.executable, str(ROOT / "docs" / "generate_filters.py"), "--check"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_install_refuses_to_shadow_a_pymeshlab_filter(monkeypatch):
    import dataclasses
    from nm_filters import registry
    from nm_filters.errors import NMFilterError
    shadow = dataclasses.replace(registry.get_spec("apply_coord_noise_gaussian"),
                                 name="meshing_remove_duplicate_vertices")
    monkeypatch.setitem(registry._FILTERS, shadow.name, shadow)
    with pytest.raises(NMFilterError, match="already has a filter"):
        nm_filters.install()


def test_point_cloud_coordinate_write_is_exact_keeps_normals_and_adds_no_attribute():
    base = sphere(4)
    vertices, normals = base.current_mesh().vertex_matrix(), base.current_mesh().vertex_normal_matrix() * 1.5
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertices, v_normals_matrix=normals))
    new = np.random.default_rng(0).normal(size=vertices.shape)
    meshset.write_vertex_coordinates(ms, new)
    mesh = ms.current_mesh()
    assert mesh.vertex_matrix().tobytes() == np.asfortranarray(new).tobytes()
    assert np.array_equal(mesh.vertex_normal_matrix(), normals)
    assert meshset.vertex_attribute(ms, "nm_coord_x0") is None and ms.mesh_number() == 1
    twins = pymeshlab.MeshSet()      # coincident points that move apart: the attributes still do it
    twins.add_mesh(pymeshlab.Mesh(np.vstack([vertices, vertices])))
    apart = np.vstack([new, new + 1])
    meshset.write_vertex_coordinates(twins, apart)
    assert np.array_equal(twins.current_mesh().vertex_matrix(), apart)
