"""``nm_filters.limits``: the module's path before the package was grouped by layer; it is
:mod:`nm_filters.pipelines.limits` now, and this alias keeps old imports working."""

import importlib
import sys

sys.modules[__name__] = importlib.import_module("nm_filters.pipelines.limits")
