"""What watching for changes made outside nm_filters costs (records' fingerprint), in one run.

On ``create_sphere(subdiv=8)`` (655 362 vertices, 1 310 720 faces): a chained node-noise
call on an already-stamped mesh (the fingerprint checked when it begins and taken when it
ends) against the same call with the fingerprint made free, the two in turn; then the
pieces alone: the check at a filter's start (the vertex matrix already read), the
fingerprint at its end (faces unchanged), a full fingerprint (what ``history()`` pays).
Run: ``python benchmarks/bench_history.py [--repeat N] [--subdiv S]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import pymeshlab

sys.path.insert(0, str(Path(__file__).parent))
import nm_filters  # noqa: E402
from common import best_of  # noqa: E402
from nm_filters import records  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--subdiv", type=int, default=8)
    args = parser.parse_args()
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=args.subdiv)
    mesh = ms.current_mesh()
    print(f"mesh: {mesh.vertex_number()} vertices, {mesh.face_number()} faces; best of {args.repeat}")
    nm_filters.apply_coord_noise_gaussian(ms, seed=0)          # stamped: later calls are chained
    real = records._fingerprint

    def node_noise(free: bool) -> float:
        records._fingerprint = (lambda *_, **__: (0, 0, 0, 0)) if free else real
        try:
            start = time.perf_counter()
            nm_filters.apply_coord_noise_gaussian(ms, seed=1)
            return time.perf_counter() - start
        finally:
            records._fingerprint = real

    pairs = [(node_noise(True), node_noise(False)) for _ in range(args.repeat)]
    free, watched = min(p[0] for p in pairs), min(p[1] for p in pairs)
    print(f"chained node noise: {free:.3f} s without the fingerprint, {watched:.3f} s with it "
          f"(ratio {watched / free:.3f})")
    positions = mesh.vertex_matrix()
    faces_crc = records._lookup(ms).fingerprint[3]
    for label, piece in [("check at a filter's start", lambda: real(ms, positions)),
                         ("fingerprint at its end", lambda: real(ms, faces_crc=faces_crc)),
                         ("full fingerprint (history())", lambda: real(ms))]:
        seconds = best_of(piece, args.repeat)
        print(f"{label}: {1000 * seconds:.1f} ms ({seconds / free:.1%} of the call)")


if __name__ == "__main__":
    main()
