"""Cleanup and isotropic remeshing to a target edge length, then node noise.

The usual way to make training data uniform: every model is cleaned (duplicate and
unreferenced vertices, null faces, non-manifold edges and vertices), remeshed to edges of
1 % of its bounding-box diagonal (resolved on each mesh), then given Gaussian noise
(σ = 0.2 ℓ) or impulsive noise (20 % of the vertices, σ = 0.3 ℓ) along the normal, ℓ
measured on the remeshed mesh.

    python meshlab_scripts/remesh_then_noise.py MESH_OR_DIR... --output DIR
"""

import sys

from nm_filters.pipelines.pipeline import Pipeline, Step, percent

CLEANUP = [
    Step("meshing_remove_duplicate_vertices"),
    Step("meshing_remove_unreferenced_vertices"),
    Step("meshing_remove_null_faces"),
    Step("meshing_repair_non_manifold_edges"),
    Step("meshing_repair_non_manifold_vertices"),
]
REMESH = [
    Step("meshing_isotropic_explicit_remeshing", {"iterations": 5, "targetlen": percent(1.0)}),
]

PIPELINE = Pipeline(
    name="remesh_then_noise",
    description=__doc__.splitlines()[0],
    seed=0,
    variants={
        "gaussian_sigma0.2": CLEANUP + REMESH + [
            Step("apply_coord_noise_gaussian", {"sigma": 0.2}),
        ],
        "impulsive_fraction0.2_sigma0.3": CLEANUP + REMESH + [
            Step("apply_coord_noise_impulsive", {"fraction": 0.2, "sigma": 0.3}),
        ],
    },
)

if __name__ == "__main__":
    from nm_filters.pipelines.batch import script_main
    sys.exit(script_main(PIPELINE))
