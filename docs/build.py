"""Build the documentation site: ``python docs/build.py --output DIR``.

The site is Sphinx (numpydoc for the docstrings, sphinx-gallery for the examples, MyST for
the hand-written Markdown pages, the PyData theme). It is staged in a temporary source
folder: ``docs/site/`` (configuration, home page, Python API), every Markdown page of
``docs/`` with its pictures, the examples of ``docs/examples/`` (run while the site is
built, their pictures captured), and one page per registered filter generated here from the
registry, each with a picture of the filter's effect rendered now. Any Sphinx warning fails
the build; nothing is fetched from the network; the pages work opened from ``file://``
(the search index is a local script). ``pip install ".[docs]"`` installs what it needs.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS))

import filter_pages  # noqa: E402  (docs/filter_pages.py, beside this file)


def stage(source: Path, *, pictures: bool = True) -> None:
    """Lay out the site's source folder in ``source`` (which must be empty or absent)."""
    shutil.copytree(DOCS / "site", source, ignore=shutil.ignore_patterns("__pycache__"))
    for page in sorted(DOCS.glob("*.md")):
        shutil.copy2(page, source / page.name)
    shutil.copytree(DOCS / "gallery", source / "gallery")
    shutil.copytree(DOCS / "examples", source / "examples", ignore=shutil.ignore_patterns("__pycache__"))
    filter_pages.write(source / "api" / "filters", pictures=pictures)


def build(output: Path, *, pictures: bool = True, keep_source: Path | None = None) -> int:
    """Stage the source and run Sphinx into ``output``; the exit status (0: no warning)."""
    try:
        from sphinx.cmd.build import build_main
    except ImportError:
        print("error: building the site needs the docs extra: pip install \".[docs]\"", file=sys.stderr)
        return 1
    work = Path(tempfile.mkdtemp(prefix="nm_site_"))
    source = keep_source or work / "source"
    if source.exists():
        shutil.rmtree(source)
    try:
        stage(source, pictures=pictures)
        os.environ.setdefault("MPLBACKEND", "Agg")
        status = build_main(["-b", "html", "-W", "--keep-going", "-q", "-d", str(work / "doctrees"),
                             str(source), str(output)])
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return status


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", required=True, type=Path, help="folder the HTML site is written into")
    parser.add_argument("--no-pictures", action="store_true",
                        help="leave out the per-filter pictures (a faster build for checking links)")
    parser.add_argument("--keep-source", type=Path, help="stage the Sphinx source here and keep it")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    status = build(args.output.resolve(), pictures=not args.no_pictures,
                   keep_source=args.keep_source.resolve() if args.keep_source else None)
    if status == 0:
        print(f"site written to {args.output / 'index.html'} in {time.perf_counter() - start:.0f} s")
    else:
        print("error: the site did not build without warnings (see above)", file=sys.stderr)
    return 1 if status else 0


if __name__ == "__main__":
    sys.exit(main())
