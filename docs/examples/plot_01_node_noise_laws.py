"""
Node noise: the twelve laws along the normal
============================================

Noisemaker 3D moves every vertex along its unit normal by ``unit × x``, with ``x`` drawn
from one of twelve distributions, in units of ℓ (the mean unique-edge length of the clean
mesh). Here four of them on pymeshlab's bundled bunny, rendered side by side, and the
measured shift of every vertex along its clean normal, in ℓ, against the law it was drawn
from.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pymeshlab
from scipy import stats

import nm_filters
from nm_filters.evaluation.render import render_meshes

out = Path(tempfile.mkdtemp())
laws = {
    "apply_coord_noise_gaussian": {"sigma": 0.3},
    "apply_coord_noise_exponential": {"rate": 4.0},
    "apply_coord_noise_laplace": {"loc": 0.0, "scale": 0.2},
    "apply_coord_noise_student": {"df": 5.0, "scale": 0.2},
}
noisy = {}
for name, params in laws.items():
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(nm_filters.sample_mesh("bunny10k"))
    nm_filters.apply_filter(ms, name, seed=1, **params)
    noisy[name] = ms

# %%
# The meshes, each seen from the same direction (the Exponential law only pushes outwards).
picture = render_meshes(list(noisy.values()), out / "laws.png", width=300, height=280,
                        titles=[n.removeprefix("apply_coord_noise_") for n in noisy])
plt.figure(figsize=(12, 2.8))
plt.imshow(plt.imread(picture))
plt.axis("off")

# %%
# The shifts, measured as the paper does (:func:`nm_filters.evaluation.stats.noise_shifts`): the
# displacement of every vertex along its clean normal, in ℓ.
from nm_filters.evaluation.stats import noise_shifts

clean = pymeshlab.MeshSet()
clean.load_new_mesh(nm_filters.sample_mesh("bunny10k"))
frozen = {"apply_coord_noise_gaussian": stats.norm(0, 0.3), "apply_coord_noise_exponential": stats.expon(scale=0.25),
          "apply_coord_noise_laplace": stats.laplace(0, 0.2), "apply_coord_noise_student": stats.t(5, scale=0.2)}
figure, axes = plt.subplots(1, 4, figsize=(12, 2.8))
grid = np.linspace(-1.2, 1.2, 200)
for axis, (name, ms) in zip(axes, noisy.items()):
    along = noise_shifts(clean, ms).along
    axis.hist(along, bins=80, range=(-1.2, 1.2), density=True, color="#9ab", label="measured")
    axis.plot(grid, frozen[name].pdf(grid), color="black", lw=1, label="law")
    axis.set_title(name.removeprefix("apply_coord_noise_"), fontsize=10)
    axis.set_xlabel("shift / ℓ")
axes[0].legend(fontsize=8)
figure.tight_layout()
