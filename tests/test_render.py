"""Pictures: the z-buffer renderer, render_mesh / render_meshes, the render CLI, the plots."""

from __future__ import annotations

import numpy as np
import pymeshlab
import pytest
from matplotlib.image import imread

import nm_filters
from nm_filters import meshset
from nm_filters.cli import main as cli_main
from nm_filters.errors import MeshError, ParameterError
from nm_filters.evaluation.render import BASE_COLOR, label_colors, plot_cluster_probability, plot_shift_histograms, rasterize, render_mesh, render_meshes
from nm_filters.evaluation.stats import compare_noise

from helpers import sphere

WHITE = np.ones(3)


def _png(path) -> np.ndarray:
    image = imread(str(path))
    return image[..., :3]


def _quad(z=0.0):
    V = np.array([[-1., -1, z], [1, -1, z], [1, 1, z], [-1, 1, z]])
    return V, np.array([[0, 1, 2], [0, 2, 3]])


def test_rasterize_fills_a_facing_square():
    V, F = _quad()
    image = rasterize(V, F, width=100, height=100, azimuth=0, elevation=0)
    covered = np.any(np.abs(image - WHITE) > 1e-6, axis=2)
    # the square is fitted into 92 % of the smaller side: 92 x 92 pixels
    assert covered.sum() == pytest.approx(92 * 92, rel=0.03)
    assert not covered[0].any() and not covered[:, 0].any()


def test_rasterize_nearest_face_wins():
    V0, F0 = _quad(0.0)
    V1, F1 = _quad(1.0)   # in front: the viewer looks down -z
    V = np.vstack([V0, V1 * [0.5, 0.5, 1]])
    F = np.vstack([F0, F1 + 4])
    colors = np.array([[0, 0, 1]] * 2 + [[1, 0, 0]] * 2, dtype=float)
    for order in (np.arange(4), np.arange(4)[::-1]):   # independent of the face order
        image = rasterize(V, F[order], width=60, height=60, azimuth=0, elevation=0,
                          face_colors=colors[order], supersample=1)
        centre, corner = image[30, 30], image[5, 5]
        assert centre[0] > 0.5 and centre[2] == 0      # red front face
        assert corner[2] > 0.5 and corner[0] == 0      # blue back face around it


def test_vertex_colors_are_interpolated():
    V, F = _quad()
    colors = np.array([[1, 0, 0], [1, 0, 0], [0, 0, 1], [0, 0, 1]], dtype=float)
    image = rasterize(V, F, width=50, height=50, azimuth=0, elevation=0, vertex_colors=colors)
    assert image[45, 25, 0] > image[45, 25, 2]   # bottom rows (y = -1) red
    assert image[5, 25, 2] > image[5, 25, 0]     # top rows (y = +1) blue


def test_render_mesh_writes_png_of_the_right_size(tmp_path):
    out = render_mesh(sphere(3), tmp_path / "s.png", width=240, height=180)
    image = _png(out)
    assert image.shape == (180, 240, 3)
    assert np.any(np.abs(image - WHITE) > 0.05)
    assert np.abs(image[0, 0] - WHITE).max() < 1e-6


def test_removed_faces_are_coloured(tmp_path):
    ms = sphere(3)
    V, F = meshset.vertex_matrix(ms), meshset.face_matrix(ms)
    upper = V[F].mean(axis=1)[:, 1] > 0.3
    image = _png(render_mesh(ms, tmp_path / "c.png", face_colors=label_colors(upper), width=200, height=200))
    reddish = (image[..., 0] > 0.4) & (image[..., 0] > 2 * image[..., 2])
    assert reddish[:90].sum() > 500 and reddish[130:].sum() == 0


def test_render_meshes_side_by_side_and_reproducible(tmp_path, bunny_path):
    a = render_meshes([sphere(2), bunny_path], tmp_path / "a.png", titles=["sphere", "bunny"],
                      width=160, height=120)
    assert _png(a).shape == (120, 320, 3)
    b = render_meshes([sphere(2), bunny_path], tmp_path / "b.png", titles=["sphere", "bunny"],
                      width=160, height=120)
    assert a.read_bytes() == b.read_bytes()


def test_render_leaves_the_meshset_alone(tmp_path):
    ms = sphere(3)
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.2, seed=1)
    before = meshset.vertex_matrix(ms)
    render_mesh(ms, tmp_path / "n.png", width=64, height=64)
    assert ms.mesh_number() == 1 and np.array_equal(meshset.vertex_matrix(ms), before)


def test_render_errors(tmp_path):
    cloud = pymeshlab.MeshSet()
    cloud.add_mesh(pymeshlab.Mesh(vertex_matrix=np.eye(3)))
    with pytest.raises(MeshError, match="no faces"):
        render_mesh(cloud, tmp_path / "x.png")
    with pytest.raises(ParameterError, match="colours"):
        render_mesh(sphere(2), tmp_path / "x.png", face_colors=np.zeros((3, 3)))
    with pytest.raises(MeshError, match="not found"):
        render_mesh(tmp_path / "missing.obj", tmp_path / "x.png")
    with pytest.raises(ParameterError):
        render_meshes([], tmp_path / "x.png")


def test_render_cli(tmp_path, bunny_path):
    ms = sphere(3)
    mesh = tmp_path / "sphere.ply"
    ms.save_current_mesh(str(mesh))
    out = tmp_path / "pic.png"
    assert cli_main(["render", str(mesh), str(bunny_path), "--output", str(out),
                     "--width", "200", "--height", "100"]) == 0
    image = _png(out)
    assert image.shape == (100, 400, 3)
    assert np.any(np.abs(image[:, :200] - WHITE) > 0.05) and np.any(np.abs(image[:, 200:] - WHITE) > 0.05)
    assert cli_main(["render", str(tmp_path / "none.obj"), "--output", str(out)]) == 1


def test_plots(tmp_path):
    curve = _png(plot_cluster_probability(tmp_path / "p.png", dividers=(10, 40)))
    assert curve.shape[0] > 100 and np.any(np.abs(curve - WHITE) > 0.05)
    clean, noisy = sphere(3), sphere(3)
    nm_filters.apply_coord_noise_laplace(noisy, scale=0.2, seed=4)
    hist = _png(plot_shift_histograms(compare_noise([(clean, noisy)]), tmp_path / "h.png"))
    assert np.any(np.abs(hist - WHITE) > 0.05)


def test_default_colour_is_shaded():
    V, F = _quad()
    image = rasterize(V, F, width=20, height=20, azimuth=0, elevation=0, supersample=1)
    pixel = image[10, 10]
    ratio = pixel / np.array(BASE_COLOR)
    assert np.allclose(ratio, ratio[0]) and 0.2 < ratio[0] <= 1.0


def test_render_writes_the_format_its_name_says(tmp_path, capsys):
    bunny = nm_filters.sample_mesh("bunny")
    assert cli_main(["render", bunny, "--output", str(tmp_path / "b.jpg"), "--width", "120", "--height", "90"]) == 0
    assert (tmp_path / "b.jpg").read_bytes()[:3] == b"\xff\xd8\xff"            # JPEG, not PNG
    assert cli_main(["render", bunny, "--output", str(tmp_path / "b.gif")]) == 1
    assert "a picture is written as .png or .jpg" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.jpg"]


def test_render_meshes_grid_legend_caption_and_views(tmp_path):
    ms = sphere(3)
    V, F = meshset.vertex_matrix(ms), meshset.face_matrix(ms)
    back = V[F].mean(1)[:, 2] < -0.5
    colours = label_colors(back)
    views = [None, nm_filters.evaluation.render.best_view(V, F, back), (0.0, 25.0)]
    out = render_meshes([ms] * 3, tmp_path / "g.png", titles=["a", "b", "c"], face_colors=[colours] * 3,
                        views=views, columns=2, legend=[("back", "red")], caption="three spheres",
                        width=120, height=100)
    image = _png(out)
    assert image.shape[:2] == (2 * 100 + 2 * 3 * 7, 2 * 120)   # 2 rows; legend and caption lines
    red = (image[..., 0] > 0.6) & (image[..., 1] < 0.3)
    front, best = red[:100, :120].sum(), red[:100, 120:].sum()
    assert best > 5 * max(front, 1)                              # the chosen view shows the back
    with pytest.raises(ParameterError, match="columns"):
        render_meshes([ms], tmp_path / "x.png", columns=0)
