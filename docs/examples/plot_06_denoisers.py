"""
Denoisers and the paper's metrics
=================================

The paper probes denoisers on its noisy meshes. nm_filters has three of them (bilateral
normal filtering, guided normal filtering, Sun et al.'s feature-preserving denoising) and
the paper's metrics (:mod:`nm_filters.evaluation.metrics`). Here Gaussian noise of 0.3 ℓ on the cow,
each denoiser with its defaults, and the paper's three errors against the clean mesh
(Eq. 5 vertex distance, Eq. 6 normal angle, Eq. 7 Chamfer; :func:`nm_filters.evaluation.metrics.paper_errors`).
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import pymeshlab

import nm_filters
from nm_filters.evaluation import metrics
from nm_filters.evaluation.render import render_meshes

out = Path(tempfile.mkdtemp())
clean = pymeshlab.MeshSet()
clean.load_new_mesh(nm_filters.sample_mesh("cow"))


def noisy_cow():
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(nm_filters.sample_mesh("cow"))
    nm_filters.apply_coord_noise_gaussian(ms, sigma=0.3, seed=5)
    return ms


meshes = {"clean": clean, "noisy": noisy_cow()}
for name in ("apply_coord_denoise_bilateral_normal", "apply_coord_denoise_guided_normal",
             "apply_coord_denoise_feature_preserving"):
    ms = noisy_cow()
    nm_filters.apply_filter(ms, name)
    meshes[name.removeprefix("apply_coord_denoise_")] = ms

noisy = meshes["noisy"]
for label, ms in meshes.items():
    errors = metrics.paper_errors(ms, clean, box=noisy)
    print(f"{label:20s} Eq. 5 {errors['hausdorff_eq5'] * 1e3:6.3f} e-3   Eq. 6 {errors['angle_deg']:6.2f}°   "
          f"Eq. 7 {errors['chamfer'] * 1e4:7.3f} e-4")

picture = render_meshes(list(meshes.values()), out / "denoised.png", width=260, height=240, titles=list(meshes))
plt.figure(figsize=(13, 2.5))
plt.imshow(plt.imread(picture))
plt.axis("off")
