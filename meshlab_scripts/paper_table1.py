"""The paper's dataset (Noisemaker 3D, Table 1): 9 noisy meshes per input model.

Node noise along the unit vertex normal, in units of ℓ (mean unique-edge length):
Exponential λ ∈ {4, 7, 10}, Gamma α = 0.1 with β ∈ {0.2, 0.3, 0.4} (β a scale), Weibull
shape 1 with scale ∈ {0.1, 0.2, 0.3}. Outputs: ``<model>_exponential_rate4.ply`` ...
``<model>_weibull_shape1_scale0.3.ply``.

    python meshlab_scripts/paper_table1.py MESH_OR_DIR... --output DIR [--jobs 2]
    nm-filters run paper_table1 --input MESH_OR_DIR... --output DIR
"""

import sys

from nm_filters.pipelines.pipeline import Pipeline, Step

ALONG_NORMAL = {"direction": "normal", "unit": "mean_edge"}

PIPELINE = Pipeline(
    name="paper_table1",
    description=__doc__.splitlines()[0],
    seed=0,
    variants={
        **{f"exponential_rate{rate}": [
            Step("apply_coord_noise_exponential", {"rate": rate, **ALONG_NORMAL}),
        ] for rate in (4, 7, 10)},
        **{f"gamma_shape0.1_scale{scale}": [
            Step("apply_coord_noise_gamma", {"shape": 0.1, "scale": scale, **ALONG_NORMAL}),
        ] for scale in (0.2, 0.3, 0.4)},
        **{f"weibull_shape1_scale{scale}": [
            Step("apply_coord_noise_weibull", {"shape": 1.0, "scale": scale, **ALONG_NORMAL}),
        ] for scale in (0.1, 0.2, 0.3)},
    },
)

if __name__ == "__main__":
    from nm_filters.pipelines.batch import script_main
    sys.exit(script_main(PIPELINE))
