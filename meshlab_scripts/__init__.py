"""The meshlab scripts: pipelines (a module-level ``PIPELINE``) and probes, each runnable as
``python meshlab_scripts/<name>.py``; ``nm-filters run <name>`` finds the pipelines by name.

Installed, this folder is the package ``nm_filters.meshlab_scripts`` (see pyproject.toml).
"""
