"""The table of the 12 node-noise distributions.

One :class:`Distribution` per entry: its parameters (numpy's names where numpy has
them), its sampler on a ``numpy.random.Generator`` and the matching ``scipy.stats``
distribution, used by the tests and by noise fitting. Samples are in units of the
filter's ``unit``; they are used signed, as drawn.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

__all__ = ["Distribution", "DISTRIBUTIONS", "sample", "scipy_distribution"]


@dataclass(frozen=True)
class Distribution:
    """One node-noise distribution.

    Attributes
    ----------
    name : str
        Filter suffix: ``apply_coord_noise_<name>``.
    title : str
        Human name.
    params : tuple of (name, default, lower bound, strict, description)
        ``strict`` means the bound is exclusive; None means unbounded.
    sampler : callable
        ``sampler(rng, size, **params) -> ndarray``.
    scipy : callable
        ``scipy(**params) -> scipy.stats frozen distribution`` of the same law.
    levels : dict
        The filter's five severity levels as columns (a list of five values for a parameter
        that changes, one value for one that does not; :func:`nm_filters.registry.Levels`):
        mean |x| = 0.0399, 0.0798, 0.160, 0.239, 0.399 (median |x| for Cauchy), see
        :mod:`nm_filters.severity`.
    """

    name: str
    title: str
    params: tuple
    sampler: Callable
    scipy: Callable
    reference: str = ""
    levels: dict = field(default_factory=dict)

    def defaults(self) -> dict:
        return {p[0]: p[1] for p in self.params}


def _stats():
    """``scipy.stats``, imported on first use (it is slow to import and only the fitting and
    the tests need it)."""
    from scipy import stats
    return stats


def _p(name, default, low, strict, doc):
    return (name, default, low, strict, doc)


_POS = 0.0  # lower bound of positive-only parameters (strict)

DISTRIBUTIONS: dict[str, Distribution] = {d.name: d for d in [
    Distribution(
        "gaussian", "Gaussian",
        (_p("mean", 0.0, None, False, "Mean of the shift."),
         _p("sigma", 0.2, _POS, True, "Standard deviation.")),
        lambda rng, size, mean, sigma: rng.normal(mean, sigma, size),
        lambda mean, sigma: _stats().norm(mean, sigma),
        levels=dict(mean=0.0, sigma=[0.05, 0.1, 0.2, 0.3, 0.5])),
    Distribution(
        "laplace", "Laplace",
        (_p("loc", 0.0, None, False, "Location (median)."),
         _p("scale", 0.2, _POS, True, "Scale b (variance 2b²).")),
        lambda rng, size, loc, scale: rng.laplace(loc, scale, size),
        lambda loc, scale: _stats().laplace(loc, scale),
        levels=dict(loc=0.0, scale=[0.03989, 0.07979, 0.1596, 0.2394, 0.3989])),
    Distribution(
        "exponential", "Exponential",
        (_p("rate", 7.0, _POS, True, "Rate λ (mean 1/λ)."),),
        lambda rng, size, rate: rng.exponential(1.0 / rate, size),
        lambda rate: _stats().expon(scale=1.0 / rate),
        levels=dict(rate=[25.07, 12.53, 6.267, 4.178, 2.507])),
    Distribution(
        "extreme_value", "Extreme value (Gumbel, maximum)",
        (_p("loc", 0.0, None, False, "Location (mode)."),
         _p("scale", 0.3, _POS, True, "Scale β.")),
        lambda rng, size, loc, scale: rng.gumbel(loc, scale, size),
        lambda loc, scale: _stats().gumbel_r(loc, scale),
        levels=dict(loc=0.0, scale=[0.03927, 0.07853, 0.1571, 0.2356, 0.3927])),
    Distribution(
        "gamma", "Gamma",
        (_p("shape", 2.0, _POS, True, "Shape α (k)."),
         _p("scale", 0.1, _POS, True, "Scale θ (mean αθ).")),
        lambda rng, size, shape, scale: rng.gamma(shape, scale, size),
        lambda shape, scale: _stats().gamma(shape, scale=scale),
        levels=dict(shape=2.0, scale=[0.01995, 0.03989, 0.07979, 0.1197, 0.1995])),
    Distribution(
        "lognormal", "Log-normal",
        (_p("mean", -2.0, None, False, "Mean of the underlying normal (log of the median)."),
         _p("sigma", 0.5, _POS, True, "Standard deviation of the underlying normal.")),
        lambda rng, size, mean, sigma: rng.lognormal(mean, sigma, size),
        lambda mean, sigma: _stats().lognorm(s=sigma, scale=np.exp(mean)),
        levels=dict(mean=[-3.347, -2.653, -1.96, -1.555, -1.044], sigma=0.5)),
    Distribution(
        "uniform", "Uniform",
        (_p("low", -0.3, None, False, "Lower end."),
         _p("high", 0.3, None, False, "Upper end (> low).")),
        lambda rng, size, low, high: rng.uniform(low, high, size),
        lambda low, high: _stats().uniform(low, high - low),
        levels=dict(low=[-0.07979, -0.1596, -0.3192, -0.4787, -0.7979],
             high=[0.07979, 0.1596, 0.3192, 0.4787, 0.7979])),
    Distribution(
        "weibull", "Weibull",
        (_p("shape", 1.0, _POS, True, "Shape k."),
         _p("scale", 0.2, _POS, True, "Scale λ.")),
        lambda rng, size, shape, scale: scale * rng.weibull(shape, size),
        lambda shape, scale: _stats().weibull_min(shape, scale=scale),
        levels=dict(shape=1.0, scale=[0.03989, 0.07979, 0.1596, 0.2394, 0.3989])),
    Distribution(
        "cauchy", "Cauchy",
        (_p("loc", 0.0, None, False, "Location (median)."),
         _p("scale", 0.05, _POS, True, "Scale γ (half width at half maximum).")),
        lambda rng, size, loc, scale: loc + scale * rng.standard_cauchy(size),
        lambda loc, scale: _stats().cauchy(loc, scale),
        levels=dict(loc=0.0, scale=[0.03989, 0.07979, 0.1596, 0.2394, 0.3989])),
    Distribution(
        "fisher", "Fisher (F)",
        (_p("dfn", 10.0, _POS, True, "Numerator degrees of freedom."),
         _p("dfd", 10.0, _POS, True, "Denominator degrees of freedom."),
         _p("scale", 0.1, _POS, True, "Multiplier of the F variate.")),
        lambda rng, size, dfn, dfd, scale: scale * rng.f(dfn, dfd, size),
        lambda dfn, dfd, scale: _stats().f(dfn, dfd, scale=scale),
        levels=dict(dfn=10.0, dfd=10.0, scale=[0.03192, 0.06383, 0.1277, 0.1915, 0.3192])),
    Distribution(
        "student", "Student t",
        (_p("df", 5.0, _POS, True, "Degrees of freedom ν."),
         _p("scale", 0.2, _POS, True, "Multiplier of the t variate.")),
        lambda rng, size, df, scale: scale * rng.standard_t(df, size),
        lambda df, scale: _stats().t(df, scale=scale),
        levels=dict(df=5.0, scale=[0.04204, 0.08407, 0.1681, 0.2522, 0.4204])),
    Distribution(
        "chi_squared", "Chi-squared",
        (_p("df", 1.0, _POS, True, "Degrees of freedom k."),
         _p("scale", 0.1, _POS, True, "Multiplier of the χ² variate (mean k·scale).")),
        lambda rng, size, df, scale: scale * rng.chisquare(df, size),
        lambda df, scale: _stats().chi2(df, scale=scale),
        levels=dict(df=1.0, scale=[0.03989, 0.07979, 0.1596, 0.2394, 0.3989])),
]}


def sample(name: str, rng: np.random.Generator, size: int, **params) -> np.ndarray:
    """Draw ``size`` samples of distribution ``name``.

    Examples
    --------
    >>> x = sample("exponential", np.random.default_rng(0), 1000, rate=4.0)
    >>> bool(0.2 < x.mean() < 0.3)
    True
    """
    return np.asarray(DISTRIBUTIONS[name].sampler(rng, size, **params), dtype=np.float64)


def scipy_distribution(name: str, **params):
    """The ``scipy.stats`` frozen distribution of ``name`` with ``params``.

    Examples
    --------
    >>> round(float(scipy_distribution("gamma", shape=2.0, scale=0.1).mean()), 3)
    0.2
    """
    return DISTRIBUTIONS[name].scipy(**params)
