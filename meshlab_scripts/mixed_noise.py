"""Node and topological noise together, as a real scan shows both.

Gaussian noise along the normal (σ = 0.15 ℓ) plus impulsive outliers (5 % of the
vertices, σ = 0.5 ℓ), then holes: a set of merged clusters, or random vertex removal;
unreferenced vertices and null faces are removed at the end.

    python meshlab_scripts/mixed_noise.py MESH_OR_DIR... --output DIR
"""

import sys

from nm_filters.pipelines.pipeline import Pipeline, Step

NODE = [
    Step("apply_coord_noise_gaussian", {"sigma": 0.15}),
    Step("apply_coord_noise_impulsive", {"fraction": 0.05, "sigma": 0.5}),
]
TIDY = [Step("meshing_remove_unreferenced_vertices"), Step("meshing_remove_null_faces")]

PIPELINE = Pipeline(
    name="mixed_noise",
    description=__doc__.splitlines()[0],
    seed=0,
    variants={
        "gaussian_impulsive_cluster_holes": NODE + [
            Step("meshing_remove_vertex_cluster_set", {"strategy": "merged"})] + TIDY,
        "gaussian_impulsive_random_holes": NODE + [
            Step("meshing_remove_random_vertices", {"probability": 0.02})] + TIDY,
    },
)

if __name__ == "__main__":
    from nm_filters.pipelines.batch import script_main
    sys.exit(script_main(PIPELINE))
