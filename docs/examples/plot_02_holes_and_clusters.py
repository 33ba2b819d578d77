"""
Holes: random removal, BFS clusters, separated and merged sets
==============================================================

The topological noise of Noisemaker 3D, on pymeshlab's bundled cow: random vertex
removal (each vertex with its faces), one BFS cluster hole, and sets of three clusters
whose centres are chosen far apart (``strategy="separated"``) or close together
(``"merged"``). The removed faces are drawn in red on the clean mesh, each panel from the
view that shows most of its damage, then the holed meshes are measured.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import pymeshlab

import nm_filters
from nm_filters.evaluation.render import best_view, label_colors, render_meshes

out = Path(tempfile.mkdtemp())
cases = {
    "random vertices, p = 0.03": ("meshing_remove_random_vertices", {"probability": 0.03}),
    "one cluster": ("meshing_remove_vertex_cluster", {}),
    "3 clusters, separated": ("meshing_remove_vertex_cluster_set", {"count": 3, "strategy": "separated"}),
    "3 clusters, merged": ("meshing_remove_vertex_cluster_set", {"count": 3, "strategy": "merged"}),
}
clean = pymeshlab.MeshSet()
clean.load_new_mesh(nm_filters.sample_mesh("cow"))
V, F = clean.current_mesh().vertex_matrix(), clean.current_mesh().face_matrix()
holed, removed = {}, {}
for title, (name, params) in cases.items():
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(nm_filters.sample_mesh("cow"))
    nm_filters.apply_filter(ms, name, seed=4, **params)
    holed[title], removed[title] = ms, nm_filters.ground_truth(ms)["removed_faces"]

# %%
# Removed faces in red on the clean cow.
picture = render_meshes([clean] * len(cases), out / "removed.png", width=300, height=260,
                        titles=list(cases), face_colors=[label_colors(m.astype(int)) for m in removed.values()],
                        views=[best_view(V, F, m) for m in removed.values()])
plt.figure(figsize=(12, 2.6))
plt.imshow(plt.imread(picture))
plt.axis("off")

# %%
# What each hole did to the mesh: removed faces, and the holes (boundary loops,
# :func:`nm_filters.evaluation.metrics.hole_count`): random removal makes many small ones.
from nm_filters.evaluation.metrics import hole_count

for title, ms in holed.items():
    print(f"{title:28s} {int(removed[title].sum()):5d} faces removed, {hole_count(ms):4d} holes, "
          f"{ms.current_mesh().face_number()} faces left")
