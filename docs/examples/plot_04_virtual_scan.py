"""
The virtual range scanner
=========================

:func:`nm_filters.generate_virtual_scan` scans a mesh on a sensor's pixel grid from
several cameras, with the sensor's depth noise, flying pixels and dropout, and keeps the
clean surface point behind every sample. Here a Kinect v2 scan of the cow from four views,
as points, with the distance of every sample from the clean point behind it.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pymeshlab

import nm_filters
from nm_filters.evaluation.render import render_meshes

out = Path(tempfile.mkdtemp())
ms = pymeshlab.MeshSet()
ms.load_new_mesh(nm_filters.sample_mesh("cow"))
nm_filters.generate_virtual_scan(ms, model="kinect_v2", view_count=4, resolution=320, output="points", seed=0)
truth = nm_filters.ground_truth(ms)
points = ms.current_mesh().vertex_matrix()
print(f"{len(points)} samples from {len(np.unique(truth['scan_view']))} views")
print("ground truth:", sorted(truth))

# %%
# The samples, coloured by the view that took them, and the distance of each sample from
# the clean point behind it.
error = np.linalg.norm(points - truth["scan_clean_point"], axis=1)
figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
left.scatter(points[:, 0], points[:, 1], s=0.3, c=truth["scan_view"], cmap="tab10")
left.set_title("samples by view")
hexes = right.scatter(points[:, 0], points[:, 1], s=0.3, c=error, cmap="magma")
figure.colorbar(hexes, ax=right, label="distance to the clean point (mesh units)")
right.set_title("error of each sample")
for axis in (left, right):
    axis.set_aspect("equal")
    axis.axis("off")
figure.tight_layout()
