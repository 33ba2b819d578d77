"""Virtual scan: each mesh scanned by a depth sensor from N views, fused and reconstructed.

The whole scanner imitation in one step, ``generate_virtual_scan`` with ``output="mesh"``:
every camera samples the surface on its pixel grid (what no pixel sees is a hole), each
sample gets the noise of the view that took it (the sensor's published model, per pixel;
grazing pixels drop out), and the views are fused and reconstructed by screened Poisson,
trimmed where no sample is near and cleaned up. The clean mesh is 1.5 m from the cameras.

Variants ``<model>_<n>views``: the Kinect v1, Kinect v2, structured-light, Redwood and
Azure-Kinect-class time-of-flight models, each from 3 and 6 cameras spread evenly around
the mesh. The output's ``.npz`` holds, per vertex, the nearest clean point and face and the
signed distance to the clean surface (``scan_clean_point``, ``scan_face``,
``scan_distance``).

    python meshlab_scripts/virtual_scan.py MESH_OR_DIR... --output DIR
"""

import sys

from nm_filters.pipelines.pipeline import Pipeline, Step

MODELS = ("kinect_v1", "kinect_v2", "structured_light", "redwood", "tof")
VIEW_COUNTS = (3, 6)


def scan(model: str, views: int) -> list:
    """The one step of a virtual scan."""
    return [Step("generate_virtual_scan", {"model": model, "view_count": views, "output": "mesh",
                                           "working_distance": 1.5})]


PIPELINE = Pipeline(
    name="virtual_scan",
    description=__doc__.splitlines()[0],
    seed=0,
    variants={f"{model}_{n}views": scan(model, n) for model in MODELS for n in VIEW_COUNTS},
)

if __name__ == "__main__":
    from nm_filters.pipelines.batch import script_main
    sys.exit(script_main(PIPELINE))
