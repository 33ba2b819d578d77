"""Scan, reconstruct, then denoise: denoising data whose noisy inputs look like real scans.

Each mesh is scanned by a Kinect v1 from 6 cameras spread evenly around it and
reconstructed (``generate_virtual_scan``, ``output="mesh"``: per-pixel sensor noise,
occlusion holes, screened Poisson); then each of the package's denoisers runs on the
reconstruction with its defaults. Variant ``scan`` is the reconstruction itself (the noisy
input); ``scan_<denoiser>`` the denoised one. Every output's ``.npz`` keeps, per vertex, the
nearest clean point (``scan_clean_point``) and the signed distance of the reconstruction to
the clean surface (``scan_distance``), so the denoised meshes can be scored against the
clean one.

    python meshlab_scripts/scan_then_denoise.py MESH_OR_DIR... --output DIR
"""

import sys

from nm_filters.pipelines.pipeline import Pipeline, Step

SCAN = [Step("generate_virtual_scan", {"model": "kinect_v1", "view_count": 6, "output": "mesh"})]
DENOISERS = ("bilateral_normal", "guided_normal", "feature_preserving")

PIPELINE = Pipeline(
    name="scan_then_denoise",
    description=__doc__.splitlines()[0],
    seed=0,
    variants={"scan": SCAN,
              **{f"scan_{name}": SCAN + [Step(f"apply_coord_denoise_{name}")] for name in DENOISERS}},
)

if __name__ == "__main__":
    from nm_filters.pipelines.batch import script_main
    sys.exit(script_main(PIPELINE))
