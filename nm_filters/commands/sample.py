"""``nm-filters sample [NAME OUTPUT]``: write one of pymeshlab's bundled sample meshes.

Without arguments, lists the names (see :mod:`nm_filters.samples`). The output's
extension picks the format, so ``nm-filters sample bunny in.ply`` converts on the way.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["register", "run"]


def register(subparsers) -> None:
    from ..samples import SAMPLE_MESHES
    p = subparsers.add_parser(
        "sample", help="write a sample mesh bundled with pymeshlab (bunny, cow, ...) to a file",
        description="Write one of pymeshlab's bundled sample meshes to OUTPUT (any format "
                    "pymeshlab writes, chosen by the extension). Without arguments, list them. "
                    "Names: " + ", ".join(SAMPLE_MESHES) + ".")
    p.add_argument("name", nargs="?", help="sample mesh name, e.g. bunny")
    p.add_argument("output", nargs="?", type=Path, help="the mesh file to write, e.g. in.obj")
    p.add_argument("--overwrite", action="store_true", help="replace an existing OUTPUT")
    p.set_defaults(func=run, usage_error=p.error)


def run(args) -> int:
    """List the samples, or write ``args.name`` to ``args.output``; returns 0."""
    import pymeshlab

    from ..pipelines.outputs import check_paths
    from ..samples import SAMPLE_MESHES, sample_mesh

    if args.name is None:
        for name, file in SAMPLE_MESHES.items():
            print(f"{name:18s} {file}")
        return 0
    if args.output is None:  # a usage error: exit status 2, as argparse's own
        args.usage_error(f"give the file to write, e.g. nm-filters sample {args.name} {args.name}.obj")
    source = sample_mesh(args.name)
    check_paths(source, args.output, overwrite=args.overwrite)
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(source)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    ms.save_current_mesh(str(args.output))
    mesh = ms.current_mesh()
    print(f"wrote {args.output} ({args.name}: {mesh.vertex_number()} vertices, {mesh.face_number()} faces)")
    return 0
