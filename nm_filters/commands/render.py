"""``nm-filters render MESH [MESH ...] --output PNG``: shaded pictures of meshes, side by side."""

from __future__ import annotations

from pathlib import Path

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser("render", help="render meshes side by side into a PNG or JPEG (headless)")
    p.add_argument("meshes", nargs="+", type=Path, metavar="MESH", help="mesh files pymeshlab reads")
    p.add_argument("--output", type=Path, required=True, metavar="PICTURE",
                   help="the picture to write: .png, or .jpg / .jpeg for JPEG")
    p.add_argument("--width", type=int, default=800, help="width of one panel in pixels (default 800)")
    p.add_argument("--height", type=int, default=600, help="height in pixels (default 600)")
    p.add_argument("--azimuth", type=float, default=35.0, help="view turn about the up axis, degrees")
    p.add_argument("--elevation", type=float, default=25.0, help="view tilt, degrees")
    p.add_argument("--no-titles", action="store_true", help="do not caption panels with file names")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr (shown for inputs over 20 MB)")
    p.set_defaults(func=run)


def run(args) -> int:
    """Render the parsed ``args``; returns 0."""
    from ..pipelines.one_mesh import isolated
    from ..progress import Steps, is_big_input
    from ..evaluation.render import picture_format, render_meshes

    picture_format(args.output, "--output")   # before any mesh is loaded
    for path in args.meshes:
        if not path.is_file():
            raise FileNotFoundError(f"mesh {path} not found")
    titles = None if args.no_titles else [p.name for p in args.meshes]
    show = not args.quiet and is_big_input(args.meshes)

    def draw(_) -> int:   # in a child process: a crash of pymeshlab is one line, exit status 1
        with Steps(2 * len(args.meshes), desc="render", enabled=show) as steps:
            out = render_meshes(args.meshes, args.output, titles=titles, width=args.width, height=args.height,
                                azimuth=args.azimuth, elevation=args.elevation, progress=steps)
        print(f"wrote {out}")
        return 0
    return isolated("render", draw, None, [args.output.parent])
