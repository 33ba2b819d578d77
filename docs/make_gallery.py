"""Make the pictures of docs/gallery.md into docs/gallery/ (headless, deterministic).

Usage::

    python docs/make_gallery.py [--output docs/gallery] [--shared ../shared/data]

Uses pymeshlab's bundled bunny; the CAD model fandisk and the real clean/noisy pairs are
taken from ``--shared`` when that folder exists (the NVT and real-pair pictures are
skipped otherwise). Filters that are not registered (yet) are skipped with a note.
Every random filter gets a fixed seed, so the pictures are the same on every run.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pymeshlab

import nm_filters
from nm_filters import meshset
from nm_filters.kernels.distances import boundary_edges
from nm_filters.evaluation.render import label_colors, plot_cluster_probability, plot_shift_histograms, render_meshes, view_rotation
from nm_filters.evaluation.stats import compare_noise

ROOT = Path(__file__).resolve().parents[1]
BUNNY = Path(nm_filters.sample_mesh("bunny"))
PANEL = {"width": 320, "height": 300}
MAX_BYTES = 300_000
NVT_COLORS = ["#c8ccd8", "#c8ccd8", "#1f77b4", "#d62728", "#ff7f0e"]  # -, plane, edge, corner, transitional
RED = "#d62728"   # label_colors' colour of label 1: removed faces, faces on a hole's rim


def load(path) -> pymeshlab.MeshSet:
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(path))
    return ms


def noisy(path, name, **params) -> pymeshlab.MeshSet:
    ms = load(path)
    nm_filters.apply_filter(ms, name, **params)
    return ms


def removed_on_clean(path, name, **params):
    """The clean mesh with the faces ``name`` removes in red, and the holed result."""
    ms = noisy(path, name, **params)
    removed = nm_filters.ground_truth(ms)["removed_faces"]
    return load(path), label_colors(removed.astype(int)), ms


def available(names) -> bool:
    missing = [n for n in names if n not in nm_filters.list_filters()]
    if missing:
        print(f"  skipped: filters not registered: {', '.join(missing)}")
    return not missing


def node_noise(out: Path) -> None:
    calls = [("clean", None, {}),
             ("Gaussian σ 0.5", "apply_coord_noise_gaussian", {"sigma": 0.5, "seed": 1}),
             ("Exponential λ 3", "apply_coord_noise_exponential", {"rate": 3.0, "seed": 1}),
             ("impulsive σ 1, 10 %", "apply_coord_noise_impulsive", {"sigma": 1.0, "fraction": 0.1, "seed": 1}),
             ("Gaussian σ 0.5, random dir.", "apply_coord_noise_gaussian",
              {"sigma": 0.5, "direction": "random", "seed": 1})]
    meshes = [load(BUNNY) if name is None else noisy(BUNNY, name, **p) for _, name, p in calls]
    render_meshes(meshes, out / "node_noise.png", titles=[t for t, _, _ in calls], azimuth=0,
                  elevation=10, **PANEL)


def facing_vertex(path, azimuth, elevation) -> int:
    """The vertex nearest to the viewer: a cluster centre that is in the picture."""
    return int(np.argmax(meshset.vertex_matrix(load(path)) @ view_rotation(azimuth, elevation)[2]))


def rim_colors(ms) -> np.ndarray:
    """Face colours of a holed mesh: red for the faces on a hole's rim (touching a boundary
    edge), so that every hole shows as a red outline, whatever its size."""
    vertices, faces = meshset.vertex_matrix(ms), meshset.face_matrix(ms)
    on_rim = np.zeros(len(vertices), dtype=bool)
    on_rim[boundary_edges(faces, len(vertices)).ravel()] = True
    return label_colors(on_rim[faces].any(axis=1).astype(int))


TOPOLOGY_VIEW = {"azimuth": -50.0, "elevation": 35.0}


def topology_calls(centre: int) -> list:
    """(title, filter, parameters) of the topology figures, clusters centred on ``centre``."""
    # solid holes (sigma below 0.399 and R / h = 0.2: every vertex within R goes) whose centres
    # are D = 0.1 apart, less than 2 R: 'merged' keeps returning near the first centres (one
    # compact hole), 'separated' walks away from them (one long chain of four)
    hole = {"radius": 0.07, "divider": 0.35, "sigma": 0.3}
    chain = {"center": centre, "count": 4, "spacing": 0.1, "seed": 2, **hole}
    return [("random vertices 3 %", "meshing_remove_random_vertices", {"probability": 0.03, "seed": 2}),
            ("one cluster", "meshing_remove_vertex_cluster", {"center": centre, "seed": 2, **hole}),
            ("4 clusters, merged", "meshing_remove_vertex_cluster_set", {"strategy": "merged", **chain}),
            ("4 clusters, separated", "meshing_remove_vertex_cluster_set", {"strategy": "separated", **chain})]


def topology_noise(out: Path) -> None:
    view = TOPOLOGY_VIEW
    calls = topology_calls(facing_vertex(BUNNY, **view))
    if not available([name for _, name, _ in calls]):
        return
    results = [removed_on_clean(BUNNY, name, **p) for _, name, p in calls]
    titles = [t for t, _, _ in calls]
    render_meshes([r[0] for r in results], out / "topology_removed.png", titles=titles,
                  face_colors=[r[1] for r in results], legend=[("removed faces", RED)],
                  **view, **PANEL)
    render_meshes([r[2] for r in results], out / "topology_holes.png", titles=titles,
                  face_colors=[rim_colors(r[2]) for r in results], same_frame=True,
                  legend=[("faces on the rim of a hole", RED)], **view, **PANEL)


def nvt(out: Path, shared: Path) -> None:
    mesh = shared / "meshes" / "fandisk.obj"
    if not mesh.is_file():
        print(f"  skipped: {mesh} not found")
        return
    if not available(["compute_scalar_nvt_class_per_face", "meshing_remove_nvt_patches"]):
        return
    classified = noisy(mesh, "compute_scalar_nvt_class_per_face")
    classes = label_colors(nm_filters.ground_truth(classified)["nvt_class"], NVT_COLORS)
    clean, removed, holed = removed_on_clean(mesh, "meshing_remove_nvt_patches", classes=["corner"], seed=3)
    legend = zip(["plane", "edge", "corner", "transitional"], NVT_COLORS[1:])
    render_meshes([classified, clean, holed], out / "nvt_patches.png", same_frame=True,
                  titles=["NVT classes", "corner patches (red)",
                          "after removal"],
                  face_colors=[classes, removed, None], azimuth=-140, elevation=25, width=420, height=360,
                  legend=[(f"class: {name}", colour) for name, colour in legend]
                  + [("removed (middle panel)", RED)])


def sensor(out: Path) -> None:
    if not available(["meshing_remove_occluded_faces", "apply_coord_noise_depth_sensor"]):
        return
    clean, occluded, holed = removed_on_clean(BUNNY, "meshing_remove_occluded_faces", viewpoints=["front"])
    depth = noisy(BUNNY, "apply_coord_noise_depth_sensor", seed=4)
    render_meshes([clean, holed, depth], out / "sensor.png", same_frame=True,
                  titles=["not seen from the front (red)", "occluded faces removed", "Kinect v1 depth noise"],
                  face_colors=[occluded, None, None], azimuth=-60, elevation=15, **PANEL)


def virtual_scan(out: Path) -> None:
    """The bunny scanned by a Kinect v1 from 6 cameras: one view's depth image and range mesh,
    the fused points coloured by view, the reconstruction and its signed error."""
    if not available(["generate_virtual_scan"]):
        return
    from matplotlib import colormaps
    from nm_filters.kernels.scan_camera import project
    from nm_filters.kernels.sensor_camera import camera_frame, to_camera
    from nm_filters.evaluation.render import _figure_class, _save, rasterize
    scan = {"model": "kinect_v1", "view_count": 6, "seed": 6}
    ranges = noisy(BUNNY, "generate_virtual_scan", output="range_meshes", **scan)
    info = nm_filters.history(ranges)[0]["info"]
    view = int(np.argmax(info["samples_per_view"]))          # the view that sees most
    ranges.set_current_mesh(info["generated_meshes"][view])
    camera, target = np.array(info["cameras"][view]), np.array(info["look_at"])
    range_mesh = (meshset.vertex_matrix(ranges), meshset.face_matrix(ranges))
    cam = to_camera(range_mesh[0], camera, camera_frame(camera, target))
    u, v = project(cam, info["width"], info["height"], info["focal_length"])
    depth = np.full((info["height"], info["width"]), np.nan)
    depth[v.astype(int), u.astype(int)] = cam[:, 2] * info["scene_scale"]
    points = noisy(BUNNY, "generate_virtual_scan", **scan)
    recon = noisy(BUNNY, "generate_virtual_scan", output="mesh", **scan)
    error = nm_filters.ground_truth(recon)["scan_distance"] * info["scene_scale"] * 1000   # mm
    limit = float(np.percentile(np.abs(error), 99))
    Figure, _ = _figure_class()
    width, height, count, keys = 330, 300, 5, 56      # keys: the strip below the panels
    total = height + keys
    fig = Figure(figsize=(count * width / 100, total / 100), dpi=100, facecolor="white")
    low = keys / total                                 # the panels' bottom, as a figure fraction
    # every 3-D panel seen from the camera of the depth image, the bunny's front
    towards = (camera - target) / np.linalg.norm(camera - target)   # view_rotation's viewer side
    look = {"azimuth": float(np.degrees(np.arctan2(-towards[0], towards[2]))),
            "elevation": float(np.degrees(np.arcsin(towards[1]))), "width": width, "height": height - 40}
    frame = meshset.vertex_matrix(load(BUNNY))
    ax = fig.add_axes([0.0, low + 0.03 * height / total, 0.8 / count, 0.8 * height / total])
    rows, cols = np.nonzero(np.isfinite(depth))
    shown = ax.imshow(depth[rows.min():rows.max() + 1, cols.min():cols.max() + 1], cmap="viridis")
    ax.set_axis_off()
    bar = fig.colorbar(shown, cax=fig.add_axes([0.81 / count, low + 0.1 * height / total, 0.02 / count * 2,
                                                0.65 * height / total]))
    bar.ax.tick_params(labelsize=7)
    bar.set_label("depth along the optical axis (m)", fontsize=7)
    panels = [rasterize(*range_mesh, frame=frame, **look)]
    # the fused points coloured by view: each point a small disc, nearest drawn last
    P = meshset.vertex_matrix(points)
    views = nm_filters.ground_truth(points)["scan_view"]
    palette = colormaps["tab10"](np.arange(10))[:, :3]
    panels.append(None)
    panels.append(rasterize(meshset.vertex_matrix(recon), meshset.face_matrix(recon), frame=frame, **look))
    colours = colormaps["RdBu_r"]((np.clip(error / limit, -1, 1) + 1) / 2)[:, :3]
    panels.append(rasterize(meshset.vertex_matrix(recon), meshset.face_matrix(recon), frame=frame,
                            vertex_colors=colours, **look))
    titles = [f"depth image, view {view + 1} of 6", "its range mesh", "fused points, coloured by view",
              "screened Poisson reconstruction", f"signed error (±{limit:.1f} mm)"]
    for k, image in enumerate(panels, start=1):
        ax = fig.add_axes([k / count, low, 1 / count, (height - 40) / total])
        ax.set_axis_off()
        if image is not None:
            ax.imshow(image, interpolation="nearest")
            continue
        from nm_filters.evaluation.render import view_rotation
        rotation = view_rotation(look["azimuth"], look["elevation"])
        middle = (frame.max(0) + frame.min(0)) / 2
        flat = (P - middle) @ rotation.T
        order = np.argsort(flat[:, 2])
        ax.scatter(flat[order, 0], flat[order, 1], s=1, marker="s", c=palette[views[order] % 10],
                   linewidths=0)
        framed = (frame - middle) @ rotation.T
        pad = 0.04 * np.ptp(framed[:, :2], axis=0)
        ax.set_xlim(framed[:, 0].min() - pad[0], framed[:, 0].max() + pad[0])
        ax.set_ylim(framed[:, 1].min() - pad[1], framed[:, 1].max() + pad[1])
        ax.set_aspect("equal")
    for k, title in enumerate(titles):
        fig.text((k + 0.5) / count, 1 - 0.03 * height / total, title, ha="center", va="top", fontsize=10)
    # under the fused points: which colour is which view; under the error: its colour bar
    from matplotlib.patches import Patch
    fig.legend(handles=[Patch(facecolor=palette[k % 10], label=f"view {k + 1}") for k in range(6)],
               loc="center", bbox_to_anchor=(2.5 / count, 0.5 * low), ncol=3, fontsize=7, frameon=False,
               handlelength=1.2, columnspacing=0.8, title="colour: the camera that saw the point",
               title_fontsize=7)
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    scale = ScalarMappable(norm=Normalize(-limit, limit), cmap=colormaps["RdBu_r"])
    bar = fig.colorbar(scale, cax=fig.add_axes([4.15 / count, 0.62 * low, 0.7 / count, 0.14 * low]),
                       orientation="horizontal")
    bar.ax.tick_params(labelsize=7)
    bar.set_label("signed distance to the clean surface, mm (red: outside)", fontsize=7)
    _save(fig, out / "virtual_scan.png")


def histograms(out: Path, shared: Path) -> None:
    laws = [("Gaussian σ 0.3", "apply_coord_noise_gaussian", {"sigma": 0.3}),
            ("Laplace b 0.2", "apply_coord_noise_laplace", {"scale": 0.2}),
            ("Exponential λ 7", "apply_coord_noise_exponential", {"rate": 7.0}),
            ("Student ν 5, 0.2", "apply_coord_noise_student", {"df": 5.0, "scale": 0.2}),
            ("Uniform ±0.3", "apply_coord_noise_uniform", {}),
            ("impulsive σ 0.3, 30 %", "apply_coord_noise_impulsive", {"sigma": 0.3, "fraction": 0.3})]
    if "apply_coord_noise_depth_sensor" in nm_filters.list_filters():
        laws.append(("Kinect v1 model (depth sensor)", "apply_coord_noise_depth_sensor", {}))
    pairs = [(load(BUNNY), noisy(BUNNY, name, seed=5, **p)) for _, name, p in laws]
    cmp = compare_noise(pairs, names=[t for t, _, _ in laws])
    plot_shift_histograms(cmp, out / "shift_histograms.png")
    print(cmp.table())
    for name, row in zip(cmp.names, cmp.rows):
        print(f"  {name}: {row['fit_call']}")
    real = [("pairs/igea.off", "pairs/igea_n3.off"), ("pairs/pierrot.off", "pairs/pierrot_i3.off"),
            ("meshes/trim-star.obj", "pairs/trim-star_gaus_n3.obj"),
            ("meshes/block.obj", "noisemaker3d/block_noise_Exponential_7.000000.obj"),
            ("meshes/block.obj", "noisemaker3d/block_noise_Weibull_1.000000_0.300000.obj"),
            ("meshes/fertility.obj", "noisemaker3d/fertility_noise_Gamma_0.100000_0.300000.obj")]
    real = [(shared / c, shared / n) for c, n in real if (shared / c).is_file() and (shared / n).is_file()]
    if real:
        cmp = compare_noise(real)
        plot_shift_histograms(cmp, out / "shift_histograms_real.png")
        print(cmp.table())


def compact(png: Path) -> None:
    """Rewrite a PNG with a 256-colour palette (renders of noisy meshes compress badly).

    Median cut refined by four k-means passes: median cut alone turned the top of the virtual
    scan's depth colour bar orange (a channel 113 of 255 off; 76 pixels more than 30 off with
    the passes, 536 without); maximum coverage posterises the depth image."""
    from PIL import Image
    with Image.open(png) as image:
        small = image.convert("RGB").quantize(colors=256, kmeans=4, dither=Image.Dither.NONE)
    small.save(png, optimize=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--output", type=Path, default=ROOT / "docs" / "gallery")
    parser.add_argument("--shared", type=Path, default=ROOT.parent / "shared" / "data")
    args = parser.parse_args(argv)
    args.output.mkdir(parents=True, exist_ok=True)
    steps = [("node noise", lambda: node_noise(args.output)),
             ("topology noise", lambda: topology_noise(args.output)),
             ("NVT patches", lambda: nvt(args.output, args.shared)),
             ("sensor", lambda: sensor(args.output)),
             ("virtual scan", lambda: virtual_scan(args.output)),
             ("cluster probability", lambda: plot_cluster_probability(args.output / "cluster_probability.png")),
             ("shift histograms", lambda: histograms(args.output, args.shared))]
    for title, step in steps:
        print(title)
        step()
    for png in sorted(args.output.glob("*.png")):
        if png.stat().st_size > MAX_BYTES // 2:
            compact(png)
        print(f"  {png.name}: {png.stat().st_size // 1024} kB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
