"""The documentation site: built by ``python docs/build.py`` and opened in headless Chromium.

The build runs once for this module (a few minutes: it runs the gallery's examples and
renders a picture per filter). Any Sphinx warning fails it.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

import nm_filters
from nm_filters import arrays
from browser import find_chromium, visit

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow

pytest.importorskip("sphinx", reason="the docs extra is not installed (pip install '.[docs]')")
pytest.importorskip("sphinx_gallery", reason="the docs extra is not installed (pip install '.[docs]')")

PUBLIC_API = ["apply_filter", "corrupt", "ground_truth", "history", "load", "install", "uninstall", "sample_mesh",
              "evaluation.benchmark.run", "pipelines.pipeline.Pipeline", "pipelines.pipeline.Step"]


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    done = subprocess.run([sys.executable, str(ROOT / "docs" / "build.py"), "--output", str(out)],
                          cwd=tmp_path_factory.mktemp("cwd"), capture_output=True, text=True, timeout=1500)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-4000:]
    return out


class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.links, self.ids = [], set()

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.add(attrs["id"])
        for key in ("href", "src"):
            if attrs.get(key):
                self.links.append(attrs[key])


def _parse(page: Path) -> _Links:
    parser = _Links()
    parser.feed(page.read_text(encoding="utf-8"))
    return parser


def test_every_filter_has_a_page_with_its_parameters_and_a_picture(site):
    for name in nm_filters.list_filters():
        page = site / "api" / "filters" / f"{name}.html"
        text = page.read_text(encoding="utf-8")
        for parameter in nm_filters.filter_info(name)["parameters"]:
            assert f">{parameter['name']}<" in text, (name, parameter["name"])
        assert f"nm_filters.{name}(ms" in text.replace("<span class=\"o\">.</span>", ".") or "Examples" in text
        assert re.search(rf'<img [^>]*src="_images/{name}\.png"', text) or \
            re.search(rf'<img [^>]*src="[^"]*{name}\.png"', text), f"{name}: no picture"
        assert (site / "api" / "filters" / "_images").exists() or (site / "_images" / f"{name}.png").exists()
        if nm_filters.filter_info(name)["category"] in arrays.CATEGORIES:
            assert f"nm_filters.arrays.{name}(vertices" in text, f"{name}: its array twin is not named"


def test_the_python_api_page_documents_every_public_function(site):
    text = (site / "api" / "index.html").read_text(encoding="utf-8")
    for name in PUBLIC_API:
        assert f'id="nm_filters.{name}"' in text, name


def test_the_gallery_has_at_least_six_examples_each_with_its_pictures(site):
    examples = sorted((site / "auto_examples").glob("plot_*.html"))
    assert len(examples) >= 6
    for page in examples:
        images = [link for link in _parse(page).links if link.endswith(".png") and "sphx_glr_plot_" in link]
        assert images, f"{page.name} shows no picture"


def _pages(site: Path) -> list[Path]:
    """The site's pages (not the theme's HTML templates under ``_static``)."""
    return [p for p in site.rglob("*.html") if "_static" not in p.relative_to(site).parts]


def test_no_local_link_or_image_is_broken(site):
    pages = _pages(site)
    ids = {page: _parse(page).ids for page in pages}
    broken = []
    for page in pages:
        for link in _parse(page).links:
            parts = urlparse(link)
            if parts.scheme or link.startswith(("//", "mailto:", "javascript:")):
                continue
            target = (page.parent / unquote(parts.path)).resolve() if parts.path else page
            if not target.exists():
                broken.append(f"{page.relative_to(site)} -> {link}")
            elif parts.fragment and target.suffix == ".html" and parts.fragment not in ids.get(target, set()) \
                    and target in ids:
                broken.append(f"{page.relative_to(site)} -> {link} (no such anchor)")
    assert not broken, "\n".join(broken[:30])


def test_no_page_asks_the_network_for_anything(site):
    remote = set()
    for page in _pages(site):
        for link in _parse(page).links:
            if link.startswith(("http://", "https://", "//")) and re.search(r"\.(js|css|png|svg|woff2?)(\?|$)", link):
                remote.add(link)
    assert not remote, sorted(remote)[:10]


def test_the_search_index_holds_every_filter_by_name(site):
    text = (site / "searchindex.js").read_text(encoding="utf-8")
    index = json.loads(text[text.index("(") + 1: text.rindex(")")])
    objects = {f"{module}.{entry[4]}" for module, entries in index["objects"].items() for entry in entries}
    for name in nm_filters.list_filters():
        assert name in index["titles"], f"{name}: no page titled by its name"
        assert f"nm_filters.{name}" in objects, f"{name}: not in the search's object index"
    assert {f"nm_filters.{n}" for n in PUBLIC_API} <= objects


needs_chromium = pytest.mark.skipif(find_chromium() is None, reason="no chromium on PATH (apt-get install chromium)")


@needs_chromium
@pytest.mark.parametrize("page", ["index.html", "api/filters/index.html", "api/filters/apply_coord_noise_gaussian.html",
                                  "api/filters/meshing_remove_vertex_cluster_set.html", "api/index.html",
                                  "auto_examples/index.html", "auto_examples/plot_03_patch_classes.html", "quickstart.html",
                                  "gallery.html"])
def test_pages_open_from_file_urls_without_errors_and_every_image_loads(site, page):
    seen = visit(site / page)
    assert not seen.errors, seen.errors
    assert not seen.broken, seen.broken
    assert seen.images > 0 or page in ("api/index.html", "api/filters/index.html", "quickstart.html")


@needs_chromium
def test_the_search_finds_a_filter_by_name(site):
    seen = visit(site / "search.html", query="?q=apply_coord_noise_gaussian", load_all_images=False,
                 until="[...document.querySelectorAll('#search-results li a')].map(a => a.getAttribute('href'))"
                       ".filter(h => h.includes('apply_coord_noise_gaussian')).length > 0 && "
                       "[...document.querySelectorAll('#search-results li a')].map(a => a.getAttribute('href'))",
                 timeout=60)
    assert not seen.errors, seen.errors
    assert seen.until, "the search listed no page for apply_coord_noise_gaussian"
    assert any("api/filters/apply_coord_noise_gaussian.html" in href for href in seen.until), seen.until
