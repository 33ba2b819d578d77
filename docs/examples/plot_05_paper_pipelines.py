"""
The paper's pipelines from ``meshlab_scripts/``
===============================================

The ``.mlx``-like Python recipes of ``meshlab_scripts/`` are pipelines: named chains of
nm and pymeshlab filters with derived seeds. ``paper_table1`` makes the paper's dataset
(Exponential, Gamma and Weibull node noise, nine meshes per model); ``remesh_then_noise``
cleans and remeshes a model to uniform edges before the noise. Here both on pymeshlab's
bundled cow, in this process (``nm-filters run paper_table1 --input DIR --output OUT`` does
the same over a folder, on a process pool).
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import pymeshlab

import nm_filters
from nm_filters.pipelines.pipeline_files import load_pipeline
from nm_filters.evaluation.render import render_meshes

out = Path(tempfile.mkdtemp())
table1 = load_pipeline("paper_table1")
print(table1.name, "—", table1.description)
print("variants:", ", ".join(table1.variants))

made = {}
for variant in ("exponential_rate4", "gamma_shape0.1_scale0.4", "weibull_shape1_scale0.3"):
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(nm_filters.sample_mesh("cow"))
    table1.apply(ms, variant, key="cow")
    made[variant] = ms

# %%
# The remeshing pipeline: its pymeshlab steps are recorded with every parameter resolved.
remesh = load_pipeline("remesh_then_noise")
ms = pymeshlab.MeshSet()
ms.load_new_mesh(nm_filters.sample_mesh("cow"))
steps = remesh.apply(ms, next(iter(remesh.variants)), key="cow")
for step in steps:
    print(step["filter"], "seed", step["seed"])
made["remeshed + noise"] = ms

picture = render_meshes(list(made.values()), out / "pipelines.png", width=300, height=260, titles=list(made))
plt.figure(figsize=(12, 2.6))
plt.imshow(plt.imread(picture))
plt.axis("off")
