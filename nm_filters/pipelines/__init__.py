"""Pipelines and batches: recipes of filters, their files, and runs over many meshes.

:mod:`~nm_filters.pipelines.pipeline` (``Pipeline`` / ``Step`` as data, derived seeds),
:mod:`~nm_filters.pipelines.pipeline_files` (JSON, TOML, ``.mlx`` and the meshlab scripts),
:mod:`~nm_filters.pipelines.mlx` with :mod:`~nm_filters.pipelines.legacy_filters` /
:mod:`~nm_filters.pipelines.legacy_table` (MeshLab's ``.mlx`` scripts, old filter names
included), :mod:`~nm_filters.pipelines.batch`, :mod:`~nm_filters.pipelines.workers`,
:mod:`~nm_filters.pipelines.batch_options` and :mod:`~nm_filters.pipelines.limits` (a
pipeline over many files on a process pool or Dask), :mod:`~nm_filters.pipelines.outputs`
(mesh, sidecar and ground truth written atomically), :mod:`~nm_filters.pipelines.one_mesh`
(one file's work in a child process, for the one-mesh commands),
:mod:`~nm_filters.pipelines.meshlabserver` (``nm-meshlabserver``) and
:mod:`~nm_filters.pipelines.demo` (``nm-filters demo``). They use the filters through the
registry; the filters never import this package.
"""
