"""
Patch noise: normal-voting-tensor face classes
==============================================

Every face gets a class from the eigenvalues of its normal voting tensor (plane, edge,
corner, transitional; :func:`nm_filters.compute_scalar_nvt_class_per_face`), and patch
noise removes faces of the chosen classes, grown by rings
(:func:`nm_filters.meshing_remove_nvt_patches`). Here on pymeshlab's bundled airplane,
which has sharp edges and corners.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pymeshlab

import nm_filters
from nm_filters.evaluation.render import label_colors, render_meshes

out = Path(tempfile.mkdtemp())
classes = ["plane", "edge", "corner", "transitional"]
colors = ["#c8ccd8", "#c8ccd8", "#1f77b4", "#d62728", "#ff7f0e"]  # label 0 unused

ms = pymeshlab.MeshSet()
ms.load_new_mesh(nm_filters.sample_mesh("airplane"))
ms.meshing_remove_unreferenced_vertices()
nm_filters.compute_scalar_nvt_class_per_face(ms)
label = nm_filters.ground_truth(ms)["nvt_class"]
print({name: f"{np.mean(label == k + 1):.1%}" for k, name in enumerate(classes)})

holed = pymeshlab.MeshSet()
holed.load_new_mesh(nm_filters.sample_mesh("airplane"))
holed.meshing_remove_unreferenced_vertices()
nm_filters.meshing_remove_nvt_patches(holed, classes=["corner"], probability=0.3, grow_rings=2, seed=3)
removed = nm_filters.ground_truth(holed)["removed_faces"]

# %%
# The classes, then the corner patches the removal picks (red), then the result.
picture = render_meshes([ms, ms, holed], out / "nvt.png", width=340, height=300, same_frame=True,
                        titles=["face classes", f"{int(removed.sum())} faces removed", "after"],
                        face_colors=[label_colors(label.astype(int), colors), label_colors(removed.astype(int)), None],
                        legend=list(zip(classes, colors[1:])))
plt.figure(figsize=(12, 3.4))
plt.imshow(plt.imread(picture))
plt.axis("off")
