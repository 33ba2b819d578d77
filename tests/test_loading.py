"""Mesh files are checked before pymeshlab parses them (nm_filters.loading).

Every hostile file is written small inside the test. The files that would crash the
interpreter (SIGSEGV, SIGBUS) are only ever handed to nm_filters here, whose checks must
refuse them before pymeshlab sees them; the CLI cases run in a child process, so that a
crash would show as its exit status instead of ending the test run.
"""

from __future__ import annotations

import os
import struct
import subprocess
import sys

import numpy as np
import pymeshlab
import pytest

import nm_filters
from nm_filters import loading
from nm_filters.loading import MeshFileError, check_mesh_file

from helpers import SAMPLE_MESHES

TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"


def write(tmp_path, name: str, content) -> str:
    path = tmp_path / name
    path.write_bytes(content.encode() if isinstance(content, str) else content)
    return str(path)


def binary_ply(vertices: np.ndarray, faces: np.ndarray, *, declared=None, order="<") -> bytes:
    nv, nf = declared or (len(vertices), len(faces))
    fmt = "binary_little_endian" if order == "<" else "binary_big_endian"
    header = (f"ply\nformat {fmt} 1.0\nelement vertex {nv}\nproperty float x\nproperty float y\n"
              f"property float z\nelement face {nf}\nproperty list uchar int vertex_indices\nend_header\n")
    rows = np.zeros(len(faces), dtype=[("n", "u1"), ("i", order + "i4", (3,))])
    rows["n"], rows["i"] = 3, faces
    return header.encode() + np.asarray(vertices, order + "f4").tobytes() + rows.tobytes()


def ascii_ply(vertices, faces, declared=None) -> str:
    nv, nf = declared or (len(vertices), len(faces))
    header = (f"ply\nformat ascii 1.0\nelement vertex {nv}\nproperty float x\nproperty float y\n"
              f"property float z\nelement face {nf}\nproperty list uchar int vertex_indices\nend_header\n")
    return header + "".join(" ".join(map(str, v)) + "\n" for v in vertices) \
        + "".join(f"{len(f)} " + " ".join(map(str, f)) + "\n" for f in faces)


def off(vertices, faces, declared=None) -> str:
    nv, nf = declared or (len(vertices), len(faces))
    return f"OFF\n{nv} {nf} 0\n" + "".join(" ".join(map(str, v)) + "\n" for v in vertices) \
        + "".join(f"{len(f)} " + " ".join(map(str, f)) + "\n" for f in faces)


V3 = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]

REFUSED = {
    # name: (file name, content, words the one-line message must contain)
    "obj index 2**31-1": ("a.obj", TRIANGLE + "f 1 2 2147483647\n", "2147483647 is out of range"),
    "obj index 0": ("a.obj", TRIANGLE + "f 0 1 2\n", "face index 0"),
    "obj index one past": ("a.obj", TRIANGLE + "f 1 2 4\n", "4 is out of range"),
    "obj huge index": ("a.obj", TRIANGLE + "f 1 2 99999999999999999999999\n", "out of range"),
    "obj negative before first": ("a.obj", TRIANGLE + "f -1 -2 -4\n", "before the first vertex"),
    "obj negative before defined": ("a.obj", "v 0 0 0\nf -1 -2 -3\n" + TRIANGLE, "before the first vertex"),
    "obj texture form out of range": ("a.obj", TRIANGLE + "vt 0 0\nf 1/1 2/1 9/1\n", "9 is out of range"),
    "obj normal form out of range": ("a.obj", TRIANGLE + "vn 0 0 1\nf 1//1 2//1 9//1\n", "9 is out of range"),
    "obj nan": ("a.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "NaN or infinite"),
    "obj inf": ("a.obj", "v 0 0 0\nv 1 -INF 0\nv 0 1 0\nf 1 2 3\n", "NaN or infinite"),
    "obj tabs, no last newline": ("a.obj", TRIANGLE + "f\t1\t2  9", "9 is out of range"),
    "obj crlf": ("a.obj", TRIANGLE.replace("\n", "\r\n") + "f 1 2 3 \r\nf 1 2 5\r\n", "5 is out of range"),
    "obj garbage index": ("a.obj", TRIANGLE + "f 1 2 x\n", "other than vertex indices"),
    "obj float index": ("a.obj", TRIANGLE + "f 1 2 3.5\n", "malformed"),
    "obj no vertices": ("a.obj", "# nothing\nf 1 2 3\n", "no vertex lines"),
    "obj binary garbage": ("a.obj", bytes(range(256)) * 4, "binary bytes"),
    "empty": ("a.obj", b"", "empty"),
    "extension": ("a.txt2", TRIANGLE, "not a mesh format"),
    "ply header bomb": ("a.ply", binary_ply(np.zeros((3, 3)), np.array([[0, 1, 2]]), declared=(10**8, 10**8)),
                        "declares 100000000 vertex"),
    "ply ascii header bomb": ("a.ply", ascii_ply(V3, [(0, 1, 2)], declared=(10**8, 10**8)), "declares"),
    "ply ascii missing rows": ("a.ply", ascii_ply(V3, [(0, 1, 2)], declared=(3, 5)), "lines after its header"),
    "ply index": ("a.ply", binary_ply(np.zeros((3, 3)), np.array([[0, 1, 2**31 - 1]])), "out of range"),
    "ply negative index": ("a.ply", binary_ply(np.zeros((3, 3)), np.array([[0, -1, 2]])), "-1 is out of range"),
    "ply big-endian index": ("a.ply", binary_ply(np.zeros((3, 3)), np.array([[0, 1, 3]]), order=">"),
                             "3 is out of range"),
    "ply nan": ("a.ply", binary_ply(np.array([[0, 0, 0], [np.nan, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]])),
                "NaN or infinite"),
    "ply ascii index": ("a.ply", ascii_ply(V3, [(0, 1, 3)]), "3 is out of range"),
    "ply ascii nan": ("a.ply", ascii_ply([(0, 0, 0), ("nan", 0, 0), (0, 1, 0)], [(0, 1, 2)]), "NaN"),
    "ply no end_header": ("a.ply", "ply\nformat ascii 1.0\nelement vertex 3\n", "end_header"),
    "ply not ply": ("a.ply", "hello world\n", "not a PLY"),
    "ply negative count": ("a.ply", "ply\nformat ascii 1.0\nelement vertex -3\nend_header\n", "'-3'"),
    "off bomb": ("a.off", off(V3, [(0, 1, 2)], declared=(10**8, 10**8)), "declares 100000000 vertices"),
    "off index": ("a.off", off(V3, [(0, 1, 7)]), "7 is out of range"),
    "off mixed polygons index": ("a.off", off(V3 + [(1.0, 1.0, 0.0)], [(0, 1, 2), (0, 1, 3, 9)]),
                                 "9 is out of range"),
    "off nan": ("a.off", off([(0, 0, 0), (0, "inf", 0), (0, 1, 0)], [(0, 1, 2)]), "NaN or infinite"),
    "off no counts": ("a.off", "OFF\nhello\n", "counts"),
    "stl wrong size": ("a.stl", b"\0" * 80 + struct.pack("<I", 10**6) + b"\0" * 50, "neither ascii STL"),
}


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_hostile_file_is_refused_in_one_line_naming_it(tmp_path, case):
    name, content, words = REFUSED[case]
    path = write(tmp_path, name, content)
    with pytest.raises(MeshFileError) as caught:
        nm_filters.load(path)
    message = str(caught.value)
    assert message.startswith(path + ": ") and words in message and "\n" not in message


def test_a_directory_is_refused_not_spun_on(tmp_path):
    folder = tmp_path / "folder.obj"
    folder.mkdir()
    with pytest.raises(MeshFileError, match="is a directory"):
        nm_filters.load(folder)


def test_a_missing_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="not found"):
        nm_filters.load(tmp_path / "none.obj")


SAMPLES = sorted(p for p in SAMPLE_MESHES.rglob("*")
                 if p.is_file() and p.suffix.lower() in loading.READABLE_SUFFIXES)


@pytest.mark.parametrize("path", SAMPLES, ids=lambda p: p.name)
def test_every_bundled_sample_loads_exactly_as_pymeshlab_loads_it(path):
    ours_ms, theirs_ms = nm_filters.load(path), pymeshlab.MeshSet()  # a mesh lives with its MeshSet
    theirs_ms.load_new_mesh(str(path))
    ours, theirs = ours_ms.current_mesh(), theirs_ms.current_mesh()
    assert (ours.vertex_number(), ours.face_number()) == (theirs.vertex_number(), theirs.face_number())
    np.testing.assert_array_equal(ours.vertex_matrix(), theirs.vertex_matrix())
    np.testing.assert_array_equal(ours.face_matrix(), theirs.face_matrix())


def _quad_grid_obj(form: str) -> str:
    """A 3 x 3 vertex grid of four quads, with texture and normal records, in one face form."""
    vertices = "".join(f"v {x} {y} 0\nvt {x / 2} {y / 2}\nvn 0 0 1\n" for y in range(3) for x in range(3))
    quads = [(0, 1, 4, 3), (1, 2, 5, 4), (3, 4, 7, 6), (4, 5, 8, 7)]
    token = {"v": "{i}", "v/t": "{i}/{i}", "v//n": "{i}//{i}", "v/t/n": "{i}/{i}/{i}",
             "negative": "{n}/{n}/{n}"}[form]
    faces = "".join("f " + " ".join(token.format(i=i + 1, n=i - 9) for i in quad) + "\n" for quad in quads)
    return vertices + "usemtl a\n" + faces


@pytest.mark.parametrize("form", ["v", "v/t", "v//n", "v/t/n", "negative"])
def test_valid_obj_face_forms_are_accepted_and_loaded_as_pymeshlab_does(tmp_path, form):
    path = write(tmp_path, "grid.obj", _quad_grid_obj(form))
    facts = check_mesh_file(path)
    assert (facts.vertices, facts.faces, facts.isolate) == (9, 4, False)
    theirs = pymeshlab.MeshSet()
    theirs.load_new_mesh(path)
    ours = nm_filters.load(path)
    assert ours.current_mesh().face_number() == theirs.current_mesh().face_number() == 8
    np.testing.assert_array_equal(ours.current_mesh().face_matrix(), theirs.current_mesh().face_matrix())


def test_obj_checks_span_chunks(tmp_path, monkeypatch):
    """Chunks cut at line ends: counts and relative indices stay exact across them."""
    monkeypatch.setattr(loading, "_CHUNK", 64)
    text = _quad_grid_obj("negative") + TRIANGLE + "f -1 -2 -3\nf 1 2 12\n"
    path = write(tmp_path, "grid.obj", text)
    facts = check_mesh_file(path)
    assert (facts.vertices, facts.faces) == (12, 6)
    path = write(tmp_path, "bad.obj", text + "f 1 2 13\n")
    with pytest.raises(MeshFileError, match="13 is out of range"):
        check_mesh_file(path)


def test_valid_ply_off_and_stl_are_checked_completely(tmp_path, sphere_ms):
    for name, options in (("s.ply", {"binary": True}), ("a.ply", {"binary": False}), ("s.off", {}),
                          ("s.stl", {"binary": True}), ("a.stl", {"binary": False})):
        path = str(tmp_path / name)
        sphere_ms.save_current_mesh(path, **options)
        facts = check_mesh_file(path)
        assert not facts.isolate, name
        assert nm_filters.load(path).current_mesh().face_number() == 1280


def test_big_endian_and_quad_plies_are_read(tmp_path):
    quad = ("ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty double x\nproperty double y\n"
            "property double z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n").encode()
    quad += np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], ">f8").tobytes() + b"\x04" + \
        np.arange(4, dtype=">u4").tobytes()
    path = write(tmp_path, "quad.ply", quad)
    assert not check_mesh_file(path).isolate
    assert nm_filters.load(path).current_mesh().face_number() == 2


def test_a_format_that_cannot_be_checked_is_loaded_in_a_child_first(tmp_path, sphere_ms, monkeypatch):
    path = str(tmp_path / "s.dae")
    sphere_ms.save_current_mesh(path)
    assert check_mesh_file(path).isolate
    assert nm_filters.load(path).current_mesh().vertex_number() == 642
    # the child's death becomes one line naming the file
    monkeypatch.setattr(loading, "_CHILD", "import os, signal; os.kill(os.getpid(), signal.SIGSEGV)")
    with pytest.raises(MeshFileError, match=r"s\.dae: pymeshlab crashed reading it \(SIGSEGV\)"):
        nm_filters.load(path)


def test_a_reader_that_never_ends_is_cut_in_one_line(tmp_path, monkeypatch):
    mesh = tmp_path / "spin.vmi"             # a format the check cannot finish: read in a child
    mesh.write_bytes(b"x")
    monkeypatch.setattr(loading, "_CHILD", "import time; time.sleep(60)")   # a reader that hangs
    monkeypatch.setattr(loading, "child_load_seconds", lambda size: 2.0)
    with pytest.raises(MeshFileError, match=r"spin\.vmi.*did not finish reading it in 2 s"):
        nm_filters.load(mesh)
    assert mesh.read_bytes() == b"x"


def test_a_one_byte_vmi_is_refused_in_one_line(tmp_path, monkeypatch):
    """pymeshlab 2025.7's reader mostly spins for ever on it, sometimes says it cannot open
    it (it reads memory the byte does not fill): either way one line naming the file."""
    garbage = tmp_path / "spin.vmi"
    garbage.write_bytes(b"x")
    monkeypatch.setattr(loading, "child_load_seconds", lambda size: 2.0)
    with pytest.raises(MeshFileError, match=r"spin\.vmi: pymeshlab (did not finish reading it in 2 s|cannot read it)"):
        nm_filters.load(garbage)
    assert garbage.read_bytes() == b"x"


def test_load_into_an_existing_meshset_adds_a_layer(sphere_ms):
    ms = nm_filters.load(SAMPLE_MESHES / "cube.obj", sphere_ms)
    assert ms is sphere_ms and ms.mesh_number() == 2 and ms.current_mesh().vertex_number() == 8


CRASHERS = {
    "segv.obj": TRIANGLE + "f 1 2 2147483647\n",
    "zero.obj": TRIANGLE + "f 0 1 2\n",
    "bomb.ply": binary_ply(np.zeros((3, 3)), np.array([[0, 1, 2]]), declared=(10**8, 10**8)),
    "nan.obj": "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
    "empty.off": b"",
    "garbage.ply": b"ply\n" + bytes(range(256)) * 3,
}


@pytest.mark.parametrize("command", ["apply", "corrupt", "render", "compare-noise", "probe"])
def test_cli_entry_points_refuse_a_crashing_file_with_one_line_and_exit_1(tmp_path, command):
    """In a child process: a crash would give 139 (SIGSEGV) or 135 (SIGBUS), not 1."""
    bad = write(tmp_path, "segv.obj", CRASHERS["segv.obj"])
    good = str(SAMPLE_MESHES / "cube.obj")
    argv = {"apply": ["apply", "apply_coord_noise_gaussian", bad, str(tmp_path / "o.ply")],
            "corrupt": ["corrupt", "apply_coord_noise_gaussian", "2", bad, str(tmp_path / "o.ply")],
            "render": ["render", good, bad, "--output", str(tmp_path / "o.png"), "--quiet"],
            "compare-noise": ["compare-noise", good, bad, "--output", str(tmp_path)],
            "probe": ["probe", bad, "--output", str(tmp_path), "--quiet", "--denoiser",
                      "apply_coord_laplacian_smoothing"]}
    done = subprocess.run([sys.executable, "-m", "nm_filters", *argv[command]], capture_output=True,
                          text=True, timeout=120)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 1, done.stderr
    assert len(lines) == 1 and "error:" in lines[0] and "segv.obj" in lines[0], done.stderr
    assert not (tmp_path / "o.ply").exists()


def test_cli_apply_refuses_every_crasher_in_one_line(tmp_path):
    script = ("import sys\nfrom nm_filters.cli import main\ncodes = []\n"
              "for path in sys.argv[1:]:\n"
              "    codes.append(main(['apply', 'apply_coord_noise_gaussian', path, path + '.out.ply']))\n"
              "print(codes)\n")
    paths = [write(tmp_path, name, content) for name, content in CRASHERS.items()]
    done = subprocess.run([sys.executable, "-c", script, *paths], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == str([1] * len(paths))
    lines = done.stderr.strip().splitlines()
    assert len(lines) == len(paths) and all(line.startswith("nm-filters: error: ") for line in lines)
    assert [name for name in CRASHERS if any(name in line for line in lines)] == list(CRASHERS)


def test_batch_task_loading_refuses_the_file_as_a_failed_row(tmp_path):
    from nm_filters.pipelines.batch import run_batch
    from nm_filters.pipelines.pipeline import Pipeline, Step
    inputs = tmp_path / "in"
    inputs.mkdir()
    write(inputs, "segv.obj", CRASHERS["segv.obj"])
    (inputs / "cube.obj").write_bytes((SAMPLE_MESHES / "cube.obj").read_bytes())
    summary = run_batch(Pipeline.chain([Step("apply_coord_noise_gaussian")]), [inputs], tmp_path / "out",
                        show_progress=False)
    assert (summary.done, summary.failed) == (1, 1)
    (output, error), = summary.failures
    assert output == "segv.ply" and "MeshFileError" in error and "out of range" in error
    assert "WorkerDied" not in error


def test_the_check_does_not_change_the_input(tmp_path):
    path = write(tmp_path, "a.obj", TRIANGLE + "f 1 2 3\n")
    before = os.stat(path)
    nm_filters.load(path)
    assert open(path).read() == TRIANGLE + "f 1 2 3\n" and os.stat(path).st_mtime_ns == before.st_mtime_ns



_DEGENERATE = {
    "all.ply": "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
               "element face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
               "3 0 1 1\n3 2 2 2\n",
    "all.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2\nf 3 3 3\nf 1 1 2\n",
    "some.off": "OFF\n4 3 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 2 3\n3 1 1 3\n",
}


@pytest.mark.parametrize("name, dropped, total", [("all.ply", 2, 2), ("all.obj", 3, 3), ("some.off", 1, 3)])
def test_faces_pymeshlab_drops_at_load_are_counted_with_the_reason(tmp_path, name, dropped, total):
    path = tmp_path / name
    path.write_text(_DEGENERATE[name])
    with pytest.warns(nm_filters.NMFilterWarning) as seen:
        ms = nm_filters.load(path)
    assert ms.current_mesh().face_number() == total - dropped
    message, = [str(w.message) for w in seen]
    assert message.startswith(f"{path}: pymeshlab dropped {dropped} of the {total} faces the file has at load: "
                              "degenerate faces, which use a vertex more than once, are not kept")
    assert message.endswith("so the mesh is a point cloud") == (dropped == total)


def test_a_mesh_without_degenerate_faces_loads_without_a_warning(tmp_path):
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert nm_filters.load(SAMPLE_MESHES / "bone.ply").current_mesh().face_number() > 0
