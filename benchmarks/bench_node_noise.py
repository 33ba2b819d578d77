"""Node-noise speed against pymeshlab's own apply_coord_random_displacement, in one run.

In the MeshSet: every node-noise filter on the 1.3 M-face sphere, as a ratio to pymeshlab's
displacement, the two run in turn. Every timed call gets a fresh copy of the sphere
(loaded, untimed, from a binary PLY), so both sides always act on the sphere itself and an
nm filter pays for its first-call work (stamping the ground truth); then a second nm filter
on an already-stamped mesh, and the pymeshlab steps a node-noise call needs with no work
of its own (normals, coordinate write: :func:`common.glue_steps`), the floor of the
filters' ratio. File to file: load OBJ, noise, save OBJ, against pymeshlab's load +
displacement + save.
``--steps`` also times each of those pymeshlab steps alone.
Run: ``python benchmarks/bench_node_noise.py [--repeat N] [--skip-files] [--steps]``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import pymeshlab

sys.path.insert(0, str(Path(__file__).parent))
import nm_filters  # noqa: E402
from common import best_of, big_sphere, glue_step_list, glue_steps  # noqa: E402


def timed_on_fresh_copy(source: Path, function, prepare=None) -> float:
    """Wall time of ``function(ms)`` on a fresh copy of ``source`` (``prepare(ms)``, if given,
    runs on it first, untimed)."""
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(source))
    if prepare is not None:
        prepare(ms)
    start = time.perf_counter()
    function(ms)
    return time.perf_counter() - start


def paired_best(source: Path, reference, function, repeat: int, prepare=None) -> tuple[float, float]:
    """Best times of ``reference`` and ``function``, each on fresh copies, run in turn
    ``repeat`` times (so both see the same load)."""
    pairs = [(timed_on_fresh_copy(source, reference), timed_on_fresh_copy(source, function, prepare))
             for _ in range(repeat)]
    return min(p[0] for p in pairs), min(p[1] for p in pairs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--skip-files", action="store_true", help="only the in-MeshSet ratios")
    parser.add_argument("--steps", action="store_true",
                        help="also each pymeshlab step of the floor alone, as a ratio to the displacement")
    args = parser.parse_args()
    sphere = big_sphere()
    mesh = sphere.current_mesh()
    print(f"mesh: {mesh.vertex_number()} vertices, {mesh.face_number()} faces; best of {args.repeat}")

    def reference(ms):
        ms.apply_coord_random_displacement(randomseed=1)

    with tempfile.TemporaryDirectory() as folder:
        source = Path(folder) / "sphere.ply"
        sphere.save_current_mesh(str(source), binary=True)

        print("in the MeshSet, each call on a fresh copy of the sphere; pymeshlab's displacement and "
              "the filter are run in turn, so that both see the same load")
        print(f"{'filter':45s} {'nm s':>7s} {'pymeshlab s':>11s} {'ratio':>6s}")
        for name in nm_filters.list_filters("node"):
            pm, nm = paired_best(source, reference, lambda ms: nm_filters.apply_filter(ms, name, seed=1),
                                 args.repeat)
            print(f"{name:45s} {nm:7.3f} {pm:11.3f} {nm / pm:5.2f}x   target <= 4.00x")
        pm, nm = paired_best(source, reference, lambda ms: nm_filters.apply_coord_noise_gaussian(ms, seed=2),
                             args.repeat, prepare=lambda ms: nm_filters.apply_coord_noise_gaussian(ms, seed=1))
        print(f"{'gaussian again (mesh already stamped)':45s} {nm:7.3f} {pm:11.3f} {nm / pm:5.2f}x")
        moved = {}
        pm, floor = paired_best(source, reference, lambda ms: glue_steps(ms, moved["v"]), args.repeat,
                                prepare=lambda ms: moved.update(v=ms.current_mesh().vertex_matrix() * 1.001))
        print(f"{'pymeshlab steps alone (normals + write)':45s} {floor:7.3f} {pm:11.3f} {floor / pm:5.2f}x"
              "   the floor of the filters' ratio")
        if args.steps:
            moved_v = sphere.current_mesh().vertex_matrix() * 1.001
            total = 0.0
            for label, prepare, step in glue_step_list(moved_v):
                pm, alone = paired_best(source, reference, step, args.repeat, prepare=prepare)
                total += alone / pm
                print(f"  {label:43s} {alone:7.3f} {pm:11.3f} {alone / pm:5.2f}x")
            print(f"  {'sum of the steps':43s} {'':7s} {'':11s} {total:5.2f}x")
        if args.skip_files:
            return

        obj = Path(folder) / "sphere.obj"
        sphere.save_current_mesh(str(obj))

        def pymeshlab_file_to_file():
            other = pymeshlab.MeshSet()
            other.load_new_mesh(str(obj))
            other.apply_coord_random_displacement(randomseed=1)
            other.save_current_mesh(str(Path(folder) / "pymeshlab.obj"))

        def nm_file_to_file():
            other = pymeshlab.MeshSet()
            other.load_new_mesh(str(obj))
            nm_filters.apply_coord_noise_gaussian(other, seed=1)
            other.save_current_mesh(str(Path(folder) / "nm.obj"))

        pm = best_of(pymeshlab_file_to_file, args.repeat)
        nm = best_of(nm_file_to_file, args.repeat)
        print("\nfile to file (load OBJ, noise, save OBJ):")
        print(f"{'pymeshlab load + displacement + save':45s} {pm:7.3f} s   1.00x")
        print(f"{'nm_filters load + gaussian + save':45s} {nm:7.3f} s  {nm / pm:5.2f}x")


if __name__ == "__main__":
    main()
