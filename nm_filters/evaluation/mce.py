"""Corruption errors of a robustness benchmark, as ImageNet-C defines them.

With E(m, f, s) the error of method m on corruption family f at severity s (averaged over
the meshes first) and b the baseline method, over the severities S run (1..5 at most):

* corruption error      CE(m, f) = 100 · Σ_{s∈S} E(m, f, s) / Σ_{s∈S} E(b, f, s)
* relative CE       relCE(m, f) = 100 · Σ_{s∈S} (E(m, f, s) − E(m, f, 0)) / Σ_{s∈S} (E(b, f, s) − E(b, f, 0))
* mCE and relative mCE are the means of CE and relCE over the families.

Severity 0 is the clean mesh (each method applied to it), so the relative CE measures how
much a method *degrades* under corruption, apart from what it does to clean input. The
baseline's CE is 100 for every family by construction. A value is NaN (written empty) when
an error it needs is missing — a failed row, a mesh without that row, a metric undefined for
that row — or when its denominator is 0: such a method has no mean over the families either.

Reference: D. Hendrycks and T. Dietterich, *Benchmarking Neural Network Robustness to Common
Corruptions and Perturbations*, ICLR 2019, section 3.
"""

from __future__ import annotations

import math
from collections import defaultdict

__all__ = ["mean_errors", "corruption_errors"]


def _number(value) -> float:
    if value is None or value == "":
        return math.nan
    return float(value)


def mean_errors(rows, *, metric: str = "angle_deg", meshes=None) -> dict:
    """E(method, family, severity): ``metric`` averaged over the meshes.

    Parameters
    ----------
    rows : iterable of dict
        Rows with ``mesh``, ``family``, ``severity``, ``method`` and ``metric`` (a number, or
        None / ``""`` when undefined or failed).
    metric : str
    meshes : collection of str, optional
        The meshes every mean must cover (default: every mesh in ``rows``); a mean that
        misses one, or has a NaN, is NaN.

    Returns
    -------
    dict
        ``{(method, family, severity): float}``.

    Examples
    --------
    >>> rows = [{"mesh": "a", "family": "g", "severity": 1, "method": "m", "angle_deg": 2.0},
    ...         {"mesh": "b", "family": "g", "severity": 1, "method": "m", "angle_deg": 4.0}]
    >>> mean_errors(rows)
    {('m', 'g', 1): 3.0}
    """
    rows = list(rows)
    meshes = set(meshes) if meshes is not None else {r["mesh"] for r in rows}
    groups = defaultdict(dict)
    for row in rows:
        groups[(row["method"], row["family"], int(row["severity"]))][row["mesh"]] = _number(row.get(metric))
    out = {}
    for key, values in groups.items():
        if set(values) != meshes:
            out[key] = math.nan
        else:
            out[key] = math.fsum(values.values()) / len(values)  # NaN stays NaN
    return out


def _ratio(numerator: float, denominator: float) -> float:
    if math.isnan(numerator) or math.isnan(denominator) or denominator == 0:
        return math.nan
    return 100.0 * numerator / denominator


def _mean(values) -> float:
    values = list(values)
    if not values or any(math.isnan(v) for v in values):
        return math.nan
    return math.fsum(values) / len(values)


def corruption_errors(errors: dict, *, baseline: str, families, severities) -> dict:
    """CE, relative CE, mCE and relative mCE of every method against ``baseline``.

    Parameters
    ----------
    errors : dict
        ``{(method, family, severity): E}`` as from :func:`mean_errors`, with severity 0 (the
        clean mesh) for the relative figures.
    baseline : str
        The method whose CE is 100.
    families : sequence of str
        The families averaged into mCE (node-noise families; removals take no part).
    severities : sequence of int
        The levels summed (without 0).

    Returns
    -------
    dict
        ``{method: {"CE": {family: x}, "relative_CE": {family: x}, "mCE": x,
        "relative_mCE": x}}`` in percent, NaN where undefined (see the module docstring).

    Examples
    --------
    >>> E = {("base", "g", 0): 0.0, ("base", "g", 1): 10.0, ("base", "g", 2): 30.0,
    ...      ("m", "g", 0): 1.0, ("m", "g", 1): 5.0, ("m", "g", 2): 15.0}
    >>> out = corruption_errors(E, baseline="base", families=["g"], severities=[1, 2])
    >>> out["m"]["mCE"], out["m"]["relative_mCE"], out["base"]["mCE"]
    (50.0, 45.0, 100.0)
    """
    families, severities = list(families), [int(s) for s in severities]
    methods = sorted({key[0] for key in errors})
    if baseline not in methods:
        raise ValueError(f"baseline {baseline!r} has no errors; methods are {methods}")

    def get(method, family, severity):
        return errors.get((method, family, severity), math.nan)

    def total(method, family):
        return math.fsum(get(method, family, s) for s in severities)

    def degradation(method, family):
        return math.fsum(get(method, family, s) - get(method, family, 0) for s in severities)

    out = {}
    for method in methods:
        ce = {f: _ratio(total(method, f), total(baseline, f)) for f in families}
        rel = {f: _ratio(degradation(method, f), degradation(baseline, f)) for f in families}
        out[method] = {"CE": ce, "relative_CE": rel, "mCE": _mean(ce.values()),
                       "relative_mCE": _mean(rel.values())}
    return out
