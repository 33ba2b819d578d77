"""
A small denoiser robustness benchmark and its report
====================================================

:func:`nm_filters.evaluation.benchmark.run` corrupts clean meshes by families of noise at severity
levels, runs denoisers on every noisy mesh, measures the paper's metrics and the
corruption error against a baseline (ImageNet-C's mCE), and writes tables, plots and an
HTML report. Here one mesh, two families, two levels, one pymeshlab smoother against doing
nothing.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import pymeshlab

import nm_filters
from nm_filters.evaluation import benchmark

folder = Path(tempfile.mkdtemp())
ms = pymeshlab.MeshSet()
ms.load_new_mesh(nm_filters.sample_mesh("cow"))
ms.save_current_mesh(str(folder / "cow.ply"))

summary = benchmark.run([folder / "cow.ply"], folder / "bench",
                        families=["apply_coord_noise_gaussian", "apply_coord_noise_impulsive"],
                        severities=[1, 3], denoisers=["apply_coord_laplacian_smoothing"],
                        baseline="none", show_progress=False)
print("failed rows:", summary.failed)
print("written:", ", ".join(sorted(Path(f).name for f in summary.files)))

# %%
# The summary table (one row per method, family and severity), then the plots it wrote: the
# error of each method over the severities of each family.
summary_csv = next(Path(f) for f in summary.files if Path(f).name == "summary.csv")
print(summary_csv.read_text(encoding="utf-8")[:1500])

for png in sorted(Path(f) for f in summary.files if str(f).endswith(".png")):
    plt.figure(figsize=(9, 4))
    plt.imshow(plt.imread(png))
    plt.title(png.name, fontsize=9)
    plt.axis("off")
