"""Sphinx configuration of the nm_filters documentation site (built by ``docs/build.py``).

The source folder is staged by ``docs/build.py``: this file, ``index.md`` and the API pages
beside it, the hand-written pages of ``docs/`` and the pages generated from the registry.
Nothing here reaches the network: no intersphinx, no remote images, the theme's assets are
bundled, and the search index is a local script that also works from ``file://``.
"""

from __future__ import annotations

import warnings

import nm_filters

project = "nm_filters"
author = "the nm_filters developers"
copyright = "the nm_filters developers; GPL-3.0-or-later"
release = version = nm_filters.__version__

extensions = [
    "myst_parser",            # the hand-written Markdown pages as they are
    "numpydoc",               # the registry's numpydoc docstrings
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "**.ipynb_checkpoints", "auto_examples/*.ipynb",
                    "auto_examples/*.py", "auto_examples/*.zip", "auto_examples/*.md5",
                    "auto_examples/*.json"]
suppress_warnings = ["myst.header"]  # pages that start below level 1 headings are fine

myst_heading_anchors = 4  # `page.md#a-heading` links resolve as on GitHub
myst_enable_extensions = ["colon_fence"]

numpydoc_show_class_members = False
numpydoc_validation_checks: set = set()
numpydoc_xref_param_type = False
autodoc_typehints = "none"  # the docstrings say the types
autodoc_member_order = "bysource"

sphinx_gallery_conf = {
    "examples_dirs": "examples",  # docs/examples, staged beside this file
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "within_subsection_order": "FileNameSortKey",
    "matplotlib_animations": False,
    "show_memory": False,
    "write_computation_times": False,  # its page loads jQuery and DataTables from a CDN
    "reset_modules": ("matplotlib",),
}

html_theme = "pydata_sphinx_theme"
html_title = f"nm_filters {release}"
html_static_path: list = []
html_show_sourcelink = False
html_copy_source = False
html_theme_options = {
    "navigation_with_keys": False,
    "header_links_before_dropdown": 5,
    "show_prev_next": True,
    "search_bar_text": "Search the docs (filters by name)…",
    "icon_links": [],
    "navbar_end": ["navbar-icon-links"],
    "footer_start": ["copyright"],
    "footer_end": [],
    "secondary_sidebar_items": ["page-toc"],
}
html_sidebars = {"**": ["sidebar-nav-bs"]}

warnings.filterwarnings("ignore", message="Matplotlib is currently using agg")

# Opened from file://, the pages must not fetch: the search lists titles without fetching each
# page for a summary (Chromium refuses fetches of file:// URLs), and the theme's light/dark
# mode comes from the page rather than from the browser's (empty) local storage.
html_show_search_summary = False
html_context = {"default_mode": "light"}
