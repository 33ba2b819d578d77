"""Topological noise: holes of every kind the paper describes, one output each.

Random vertex removal (each vertex with its faces, probability 5 %), one BFS cluster,
a set of clusters with separated and with merged holes, and patch holes (faces of
chosen normal-voting-tensor classes, picked and grown). Each hole filter runs with its
defaults apart from the strategy; unreferenced vertices are removed afterwards.

    python meshlab_scripts/topology_holes.py MESH_OR_DIR... --output DIR
"""

import sys

from nm_filters.pipelines.pipeline import Pipeline, Step

TIDY = [Step("meshing_remove_unreferenced_vertices")]

PIPELINE = Pipeline(
    name="topology_holes",
    description=__doc__.splitlines()[0],
    seed=0,
    variants={
        "random_vertices": [Step("meshing_remove_random_vertices", {"probability": 0.05})] + TIDY,
        "cluster": [Step("meshing_remove_vertex_cluster")] + TIDY,
        "cluster_set_separated": [
            Step("meshing_remove_vertex_cluster_set", {"strategy": "separated"})] + TIDY,
        "cluster_set_merged": [
            Step("meshing_remove_vertex_cluster_set", {"strategy": "merged"})] + TIDY,
        "patches": [Step("meshing_remove_nvt_patches")] + TIDY,
    },
)

if __name__ == "__main__":
    from nm_filters.pipelines.batch import script_main
    sys.exit(script_main(PIPELINE))
