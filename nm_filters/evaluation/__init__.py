"""Evaluation: measuring what the filters did and what denoisers undo.

:mod:`nm_filters.evaluation.probe` is the denoising probe (the paper's Tables 3–5) that
``nm-filters probe``, ``meshlab_scripts/denoising_probe.py`` and the benchmark run. The
command modules in :mod:`nm_filters.commands` only read their arguments and call this
package; nothing in the library imports the command line.
"""
