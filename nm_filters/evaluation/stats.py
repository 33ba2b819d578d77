"""Noise statistics: how far a noisy mesh moved from its clean mesh, and which node-noise
filter with which parameters best imitates it (Noisemaker 3D, section 5).

* :func:`noise_shifts` — per-vertex shifts along the clean unit vertex normal (the
  simple average of the unit face normals, as in :func:`nm_filters.meshset.unit_vertex_normals`)
  and their off-normal parts, in units of ℓ (mean unique-edge length of the clean mesh).
  Meshes with the same vertex count are matched vertex by vertex; otherwise each noisy
  vertex is matched to its nearest point on the clean surface (see
  :mod:`nm_filters.kernels.shifts` for the exact correspondence).
* :func:`fit_noise` — fits the 12 node-noise laws and impulsive noise and ranks them, each with
  the ready-to-use filter call.
* :func:`compare_noise` — the paper's Table 2 for several clean/noisy pairs: the distances
  from each pair's shift histogram to the mean histogram of all pairs and to its fitted law.

Histogram bins, the smoothing of empty bins and the distances are those of
:mod:`nm_filters.kernels.histogram_distances`. The clean meshes' normals are recomputed
(as every nm filter does); nothing else in the given MeshSets changes.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pymeshlab

from .. import meshset, records
from ..errors import MeshError, ParameterError
from ..kernels import histogram_distances as hd
from ..kernels.noise_fit import CANDIDATES, DEFAULT_RESOLUTION, fit_distribution, frozen_law, parameter_names
from ..kernels.shifts import surface_shifts, vertex_shifts
from ..filters._units import UNITS, resolve_unit

__all__ = ["Shifts", "NoiseFit", "NoiseComparison", "noise_shifts", "fit_noise", "fit_sample",
           "compare_noise", "box_mismatch", "shift_mismatch", "RANKINGS"]

RANKINGS = ("kl", "chi2", "ks")
CORRESPONDENCES = ("auto", "vertex", "index", "surface")
#: A noisy mesh whose median vertex shift exceeds this many ℓ is not a noisy copy of the
#: clean one (the strongest severity levels move vertices by a fraction of ℓ).
MISMATCH_SHIFT = 5.0
#: Margin, as a fraction of the clean bounding-box diagonal, by which the noisy mesh's box
#: may stick out of the clean box (a partial scan lies inside it).
MISMATCH_BOX = 0.1


@dataclass(frozen=True)
class Shifts:
    """Per-vertex shifts of a noisy mesh against its clean mesh.

    Attributes
    ----------
    along : (n,) float64
        Signed shift of each noisy vertex along the clean normal, in ``unit``.
    off : (n,) float64
        Length of the off-normal part, in ``unit``.
    valid : (n,) bool
        Where a clean normal is defined (same-vertex matching: the clean vertex has a
        non-degenerate incident face; surface matching: always).
    unit_length : float
        Length of one unit in mesh units (ℓ of the clean mesh for ``mean_edge``).
    unit : str
    correspondence : {'vertex', 'index', 'surface'}
    """

    along: np.ndarray
    off: np.ndarray
    valid: np.ndarray
    unit_length: float
    unit: str
    correspondence: str

    @property
    def sample(self) -> np.ndarray:
        """The shifts along the normal of the vertices with a defined normal."""
        return self.along[self.valid]


@dataclass(frozen=True)
class NoiseFit:
    """One fitted node-noise law, with its filter call and distances to the sample.

    Attributes
    ----------
    distribution : str
        Key of the distribution table (e.g. ``'gaussian'``).
    filter : str
        The nm filter that draws this law (e.g. ``'apply_coord_noise_gaussian'``).
    parameters : dict
        Keyword arguments for that filter, in its own names and units (the law's
        parameters, ``direction='normal'`` and the ``unit`` the shifts were measured in).
    kl, chi2, ks : float
        KL divergence D(sample‖law), Chi-squared distance and KS statistic (NaN if the fit
        failed).
    error : str or None
        Why the law could not be fitted, if it could not.
    """

    distribution: str
    filter: str
    parameters: dict
    kl: float
    chi2: float
    ks: float
    error: str | None = None

    @property
    def law_parameters(self) -> dict:
        """Only the distribution's own parameters."""
        return {k: self.parameters[k] for k in parameter_names(self.distribution) if k in self.parameters}

    def call(self) -> str:
        """The filter call as Python text.

        Examples
        --------
        >>> fit = NoiseFit("gaussian", "apply_coord_noise_gaussian",
        ...                {"mean": 0.0, "sigma": 0.3, "direction": "normal", "unit": "mean_edge"},
        ...                0.01, 0.01, 0.01)
        >>> fit.call()
        "nm_filters.apply_coord_noise_gaussian(ms, mean=0.0, sigma=0.3, direction='normal', unit='mean_edge')"
        """
        args = ", ".join(f"{k}={_short(v)!r}" for k, v in self.parameters.items())
        return f"nm_filters.{self.filter}(ms, {args})"

    def apply(self, ms, *, seed=None):
        """Run the fitted filter on ``ms`` (in place, as the filter does) and return ``ms``."""
        from ..registry import get_spec
        return get_spec(self.filter).function(ms, **self.parameters, seed=seed)


def box_mismatch(clean_vertices: np.ndarray, noisy_vertices: np.ndarray) -> str | None:
    """Why the noisy mesh cannot be a noisy copy of the clean one by its bounding box, or None.

    A noisy copy — or a partial scan — lies within the clean box enlarged by
    :data:`MISMATCH_BOX` of its diagonal; another surface, or the same one in other
    coordinates, usually does not.

    Examples
    --------
    >>> cube = np.array([[0., 0, 0], [1, 1, 1]])
    >>> box_mismatch(cube, cube + 0.05) is None, box_mismatch(cube, cube * 3)
    (True, 'the noisy bounding box [0, 0, 0]..[3, 3, 3] sticks out of the clean one [0, 0, 0]..[1, 1, 1] by 2 (115 % of its diagonal)')
    """
    lo, hi = clean_vertices.min(0), clean_vertices.max(0)
    nlo, nhi = noisy_vertices.min(0), noisy_vertices.max(0)
    diagonal = float(np.linalg.norm(hi - lo))
    out = float(max(np.max(lo - nlo), np.max(nhi - hi), 0.0))
    if out <= MISMATCH_BOX * diagonal:
        return None
    def box(a, b):
        return f"[{', '.join(f'{v:.4g}' for v in a)}]..[{', '.join(f'{v:.4g}' for v in b)}]"
    return (f"the noisy bounding box {box(nlo, nhi)} sticks out of the clean one {box(lo, hi)} by "
            f"{out:.4g} ({100 * out / diagonal:.0f} % of its diagonal)")


def shift_mismatch(shifts: "Shifts") -> str | None:
    """Why the noisy mesh cannot be a noisy copy of the clean one by its shifts, or None:
    a median distance to the clean mesh beyond :data:`MISMATCH_SHIFT` ℓ (shifts in ℓ only).

    Examples
    --------
    >>> far = Shifts(np.full(4, 80.0), np.zeros(4), np.ones(4, bool), 1.0, "mean_edge", "surface")
    >>> shift_mismatch(far)
    'the median vertex is 80 ℓ from the clean mesh (noise moves vertices by a few ℓ at most)'
    """
    if shifts.unit != "mean_edge" or not shifts.valid.any():
        return None
    median = float(np.median(np.hypot(shifts.along, shifts.off)[shifts.valid]))
    if median <= MISMATCH_SHIFT:
        return None
    return (f"the median vertex is {median:.3g} ℓ from the clean mesh (noise moves vertices by a "
            "few ℓ at most)")


@dataclass
class NoiseComparison:
    """The paper's Table 2 for several pairs, with the histograms behind it.

    Attributes
    ----------
    names : list of str
        One label per pair (the noisy file's name, or ``pair <i>``).
    shifts : list of Shifts
    fits : list of list of NoiseFit
        Per pair, the ranked candidates of :func:`fit_sample`.
    edges : (B + 1,) float64
        Common bin edges of all pairs' shifts.
    histograms : (P, B) float64
        Each pair's bin probabilities.
    mean_histogram : (B,) float64
        The mean natural distribution: the average of the pairs' histograms.
    fitted_histograms : (P, B) float64
        Each pair's best fitted law on the same bins.
    rows : list of dict
        The table: ``pair``, ``vertices``, ``correspondence``, ``kl_mean``, ``chi2_mean``,
        ``best_fit``, ``kl_fit``, ``chi2_fit``, ``ks_fit``, ``filter``, ``parameters`` (JSON of
        the filter's keyword arguments) and ``fit_call`` (the call as Python text).
    mismatches : list of (str or None)
        Per pair, why it does not look like one surface, clean and noisy (None: it does);
        filled by ``compare_noise(..., mismatch='record')``.
    """

    names: list
    shifts: list
    fits: list
    edges: np.ndarray
    histograms: np.ndarray
    mean_histogram: np.ndarray
    fitted_histograms: np.ndarray
    rows: list = field(default_factory=list)
    mismatches: list = field(default_factory=list)

    COLUMNS = ("pair", "vertices", "correspondence", "kl_mean", "chi2_mean", "best_fit",
               "kl_fit", "chi2_fit", "ks_fit", "filter", "parameters", "fit_call")

    def table(self) -> str:
        """The table as aligned plain text (one line per pair)."""
        shown = [c for c in self.COLUMNS if c not in ("filter", "parameters", "fit_call")]
        cells = [[_cell(row[c]) for c in shown] for row in self.rows]
        widths = [max(len(c), *(len(r[i]) for r in cells)) for i, c in enumerate(shown)]
        lines = ["  ".join(c.ljust(w) for c, w in zip(shown, widths))]
        lines += ["  ".join(v.ljust(w) for v, w in zip(r, widths)) for r in cells]
        return "\n".join(lines)

    def write_csv(self, path) -> Path:
        """Write the table (all columns) as CSV; returns the path."""
        path = Path(path)
        with path.open("w", newline="", encoding="utf-8") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(self.COLUMNS))
            writer.writeheader()
            for row in self.rows:
                writer.writerow({c: row[c] for c in self.COLUMNS})
        return path


def _short(value):
    return float(f"{value:.6g}") if isinstance(value, float) else value


def _cell(value) -> str:
    return f"{value:.4f}" if isinstance(value, float) else str(value)


def noise_shifts(clean, noisy, *, correspondence: str = "auto", unit: str = "mean_edge") -> Shifts:
    """Per-vertex shifts of ``noisy`` against ``clean`` along the clean normals.

    Parameters
    ----------
    clean, noisy : pymeshlab.MeshSet or path
        The current mesh of a MeshSet, or a mesh file. ``clean`` needs faces.
    correspondence : {'auto', 'vertex', 'index', 'surface'}
        ``vertex``: vertex i of ``noisy`` is vertex i of ``clean`` (same counts required);
        ``index``: the noisy vertex with ground-truth attribute ``nm_vertex_index`` = i + 1
        is clean vertex i (a mesh made by nm filters from ``clean``, e.g. after removals;
        vertices made later, attribute 0 or -1, are not valid); ``surface``: nearest point of the clean
        surface (any counts); ``auto``: ``vertex`` when the counts agree, else ``index``
        when the noisy mesh was stamped in this process from a mesh with the clean
        mesh's vertex count and its ground truth still follows it, else ``surface``.
    unit : {'mean_edge', 'bbox_diag', 'absolute'}
        Unit of the returned shifts, measured on the clean mesh.

    Returns
    -------
    Shifts

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> clean = pymeshlab.MeshSet(); clean.create_sphere(subdiv=3)
    >>> noisy = pymeshlab.MeshSet(); noisy.create_sphere(subdiv=3)
    >>> _ = nm_filters.apply_coord_noise_gaussian(noisy, sigma=0.3, seed=1)
    >>> s = noise_shifts(clean, noisy)
    >>> s.correspondence, bool(abs(s.sample.std() - 0.3) < 0.03), bool(s.off.max() < 1e-9)
    ('vertex', True, True)
    """
    what = "noise_shifts"
    if correspondence not in CORRESPONDENCES:
        raise ParameterError(what, f"{correspondence!r} is not one of {CORRESPONDENCES}", "correspondence")
    if unit not in UNITS:
        raise ParameterError(what, f"{unit!r} is not one of {UNITS}", "unit")
    clean_ms, noisy_ms = meshset.as_meshset(what, clean), meshset.as_meshset(what, noisy)
    V, F = meshset.vertex_matrix(clean_ms), meshset.face_matrix(clean_ms)
    if len(F) == 0:
        raise MeshError(what, "the clean mesh has no faces; shifts need its normals", "clean")
    P = meshset.vertex_matrix(noisy_ms)
    length = resolve_unit(what, unit, V, F)
    if correspondence == "auto":
        rec = records.mesh_record(noisy_ms)
        correspondence = "vertex" if len(P) == len(V) else \
            "index" if rec is not None and not rec.lost and rec.vertices == len(V) else "surface"
    if correspondence == "vertex" and len(P) != len(V):
        raise MeshError(what, f"correspondence='vertex' needs the same vertex counts; clean has "
                        f"{len(V)}, noisy has {len(P)} (use 'surface')", "correspondence")
    if correspondence == "index":
        target, known = _original_indices(what, noisy_ms, len(V))
    with records.own_calls(clean_ms):   # the normals it computes are not a user's step
        normals, valid = meshset.unit_vertex_normals(clean_ms)
    if correspondence == "vertex":
        along, off = vertex_shifts(V, P, normals)
    elif correspondence == "index":
        along, off = vertex_shifts(V[target], P, normals[target])
        valid = known & valid[target]
    else:
        face_normals, _ = meshset.unit_face_normals(clean_ms, recompute=False)
        out = surface_shifts(V, F, normals, face_normals, P)
        along, off, valid = out["along"], out["off"], np.ones(len(P), dtype=bool)
    return Shifts(along / length, off / length, valid, length, unit, correspondence)


def _original_indices(what: str, noisy_ms, clean_count: int) -> tuple[np.ndarray, np.ndarray]:
    """Clean vertex of every noisy vertex from its ``nm_vertex_index``, and which are known."""
    rec = records.mesh_record(noisy_ms)
    if rec is None or rec.lost:
        raise MeshError(what, f"correspondence='index' needs the ground truth "
                        f"({records.VERTEX_INDEX}) of a mesh made by nm filters"
                        + (f" ({rec.lost})" if rec else "") + "; use 'vertex' or 'surface'",
                        "correspondence")
    original = records.original_vertex_index(noisy_ms)
    if original.max(initial=-1) >= clean_count:
        raise MeshError(what, f"the noisy mesh's {records.VERTEX_INDEX} refers to vertex "
                        f"{int(original.max())}, but the clean mesh has {clean_count} vertices "
                        "(is it the mesh the noisy one was made from?)", "correspondence")
    known = original >= 0
    return np.where(known, original, 0), known


def fit_sample(sample, *, bins: int = hd.DEFAULT_BINS, epsilon: float = hd.DEFAULT_EPSILON,
               rank_by: str = "kl", unit: str = "mean_edge",
               resolution: float = DEFAULT_RESOLUTION) -> list[NoiseFit]:
    """Fit the 12 node-noise laws and impulsive noise to a shift sample; rank them, best first.

    Each law is fitted by maximum likelihood (:func:`nm_filters.kernels.noise_fit.fit_distribution`)
    and scored against the sample: KL divergence and Chi-squared distance of the histograms
    (bins of :func:`~nm_filters.kernels.histogram_distances.common_edges` on the sample),
    and the KS statistic. Candidates are sorted by ``rank_by``; those within the sampling
    noise of the best score — (B − 1)/(2N) for KL and χ², 1/(2√N) for KS, B bins, N
    values — count as tied and are ordered by their number of parameters, fewer first,
    then by the order of the distribution table (so Exponential beats the equivalent
    Weibull with shape 1). Laws that cannot be fitted come last with NaN distances.
    Values with |x| <= ``resolution`` count as rounding noise (see
    :mod:`nm_filters.kernels.noise_fit`: censored for the positive-only laws).

    Examples
    --------
    >>> x = np.random.default_rng(0).exponential(1 / 7.0, 5000)
    >>> best = fit_sample(x)[0]
    >>> best.filter, bool(abs(best.parameters["rate"] - 7.0) < 0.3)
    ('apply_coord_noise_exponential', True)
    """
    what = "fit_sample"
    if rank_by not in RANKINGS:
        raise ParameterError(what, f"{rank_by!r} is not one of {RANKINGS}", "rank_by")
    if not (isinstance(bins, (int, np.integer)) and bins >= 2):
        raise ParameterError(what, f"bins must be a whole number >= 2, got {bins!r}", "bins")
    if not (epsilon >= 0):
        raise ParameterError(what, f"epsilon must be >= 0, got {epsilon!r}", "epsilon")
    if not (resolution >= 0):
        raise ParameterError(what, f"resolution must be >= 0, got {resolution!r}", "resolution")
    x = np.asarray(sample, dtype=np.float64).ravel()
    x = x[np.isfinite(x)]
    if x.size < 2:
        raise ParameterError(what, "the sample needs at least 2 finite values", "sample")
    edges = hd.common_edges(x, bins=bins)
    observed = hd.histogram(x, edges)
    fits = []
    for name in CANDIDATES:
        filter_name = f"apply_coord_noise_{name}"
        try:
            params = fit_distribution(name, x, resolution=resolution)
        except (ValueError, RuntimeError, FloatingPointError) as exc:
            fits.append(NoiseFit(name, filter_name, {}, np.nan, np.nan, np.nan, str(exc)))
            continue
        law = frozen_law(name, **params)
        fitted = hd.distribution_histogram(law, edges)
        fits.append(NoiseFit(
            name, filter_name, {**params, "direction": "normal", "unit": unit},
            hd.kl_divergence(observed, fitted, epsilon=epsilon), hd.chi2_distance(observed, fitted),
            hd.ks_statistic(x, law)))
    return _rank(fits, rank_by, tolerance=(bins - 1) / (2 * x.size) if rank_by != "ks" else 0.5 / np.sqrt(x.size))


def _rank(fits: list[NoiseFit], rank_by: str, tolerance: float) -> list[NoiseFit]:
    order = {name: i for i, name in enumerate(CANDIDATES)}
    ok = [f for f in fits if f.error is None and np.isfinite(getattr(f, rank_by))]
    failed = [f for f in fits if f not in ok]
    ok.sort(key=lambda f: getattr(f, rank_by))
    if ok:
        best = getattr(ok[0], rank_by)
        tied = [f for f in ok if getattr(f, rank_by) <= best + tolerance]
        rest = [f for f in ok if f not in tied]
        tied.sort(key=lambda f: (len(parameter_names(f.distribution)), order[f.distribution]))
        ok = tied + rest
    return ok + sorted(failed, key=lambda f: order[f.distribution])


def fit_noise(clean, noisy, *, correspondence: str = "auto", bins: int = hd.DEFAULT_BINS,
              epsilon: float = hd.DEFAULT_EPSILON, rank_by: str = "kl",
              unit: str = "mean_edge", resolution: float = DEFAULT_RESOLUTION) -> list[NoiseFit]:
    """Which node-noise filter, with which parameters, best imitates ``noisy``.

    Measures the shifts along the clean normals (:func:`noise_shifts`, in ``unit`` of the
    clean mesh, ℓ by default) and fits every node-noise law to them (:func:`fit_sample`).

    Parameters
    ----------
    clean, noisy : pymeshlab.MeshSet or path
    correspondence : {'auto', 'vertex', 'index', 'surface'}
        See :func:`noise_shifts`.
    bins : int
        Histogram bins for KL and χ².
    epsilon : float
        Smoothing added to every bin before KL.
    rank_by : {'kl', 'chi2', 'ks'}
    unit : {'mean_edge', 'bbox_diag', 'absolute'}
    resolution : float
        Shifts with |x| <= resolution (in ``unit``) are rounding noise of the mesh files
        (default 1e-5 ℓ; 0 turns censoring off).

    Returns
    -------
    list of NoiseFit
        Best first; ``result[0].call()`` is the filter call, ``result[0].apply(ms, seed=1)`` runs it.

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> clean = pymeshlab.MeshSet(); clean.create_sphere(subdiv=4)
    >>> noisy = pymeshlab.MeshSet(); noisy.create_sphere(subdiv=4)
    >>> _ = nm_filters.apply_coord_noise_laplace(noisy, scale=0.2, seed=3)
    >>> best = fit_noise(clean, noisy)[0]
    >>> best.filter, round(best.parameters["scale"], 1)
    ('apply_coord_noise_laplace', 0.2)
    """
    shifts = noise_shifts(clean, noisy, correspondence=correspondence, unit=unit)
    return fit_sample(shifts.sample, bins=bins, epsilon=epsilon, rank_by=rank_by, unit=unit,
                      resolution=resolution)


def _not_one_surface(name: str, reason: str) -> MeshError:
    return MeshError("compare_noise", f"{name}: the clean and noisy meshes are not one surface: "
                     f"{reason}. Is the first mesh of the pair the clean mesh the second was made "
                     "from, in the same coordinates? (nm-filters compare-noise --force compares it "
                     "anyway)", "pairs")


def compare_noise(pairs, *, names=None, bins: int = hd.DEFAULT_BINS,
                  epsilon: float = hd.DEFAULT_EPSILON, rank_by: str = "kl",
                  correspondence: str = "auto", resolution: float = DEFAULT_RESOLUTION,
                  mismatch: str = "raise", progress=None) -> NoiseComparison:
    """The paper's Table 2 for clean/noisy pairs (the natural noise of real scans, or any).

    For each pair: its shift histogram (in ℓ of its clean mesh, on bins common to all
    pairs) against the mean histogram of all pairs (KL, χ²) and against its best fitted
    node-noise law (KL, χ², KS).

    Parameters
    ----------
    pairs : sequence of (clean, noisy)
        MeshSets or paths.
    names : sequence of str, optional
        Row labels; default: the noisy file names (``pair <i>`` for MeshSets).
    bins, epsilon, rank_by, correspondence, resolution
        As in :func:`fit_noise`.
    mismatch : {'raise', 'record'}
        What to do with a pair that is not one surface, clean and noisy (the noisy bounding
        box sticks out of the clean one, :func:`box_mismatch`, checked before the costly
        shifts; or the median shift is beyond a few ℓ, :func:`shift_mismatch`): raise
        MeshError naming the pair, or go on and keep the reason in
        ``NoiseComparison.mismatches``.
    progress : callable, optional
        ``progress(items, total=..., desc=..., unit=...)`` wrapping the loop over the pairs
        (shifts and fits; e.g. :func:`nm_filters.progress.progress`).

    Returns
    -------
    NoiseComparison

    Examples
    --------
    >>> import pymeshlab, nm_filters
    >>> def pair(seed):
    ...     c = pymeshlab.MeshSet(); c.create_sphere(subdiv=3)
    ...     n = pymeshlab.MeshSet(); n.create_sphere(subdiv=3)
    ...     return c, nm_filters.apply_coord_noise_gaussian(n, sigma=0.2, seed=seed)
    >>> cmp = compare_noise([pair(1), pair(2)])
    >>> [row["best_fit"] for row in cmp.rows]
    ['gaussian', 'gaussian']
    """
    pairs = list(pairs)
    if not pairs:
        raise ParameterError("compare_noise", "give at least one (clean, noisy) pair", "pairs")
    if mismatch not in ("raise", "record"):
        raise ParameterError("compare_noise", f"{mismatch!r} is not one of ('raise', 'record')", "mismatch")
    if names is None:
        names = [Path(n).name if not isinstance(n, pymeshlab.MeshSet) else f"pair {i + 1}"
                 for i, (_, n) in enumerate(pairs)]
    loaded = [(meshset.as_meshset("compare_noise", c), meshset.as_meshset("compare_noise", n)) for c, n in pairs]
    # the bounding boxes first: a pair of two surfaces is refused before the costly shifts
    mismatches = [box_mismatch(meshset.vertex_matrix(c), meshset.vertex_matrix(n)) for c, n in loaded]
    for name, reason in zip(names, mismatches):
        if reason is not None and mismatch == "raise":
            raise _not_one_surface(name, reason)
    steps = iter(loaded) if progress is None else progress(loaded, total=len(loaded),
                                                            desc="compare-noise", unit="pair")
    shifts, fits = [], []
    try:
        for i, (clean, noisy) in enumerate(steps):
            shifts.append(noise_shifts(clean, noisy, correspondence=correspondence))
            mismatches[i] = mismatches[i] or shift_mismatch(shifts[-1])
            if mismatches[i] is not None and mismatch == "raise":
                break
            fits.append(fit_sample(shifts[-1].sample, bins=bins, epsilon=epsilon, rank_by=rank_by,
                                   resolution=resolution))
    finally:
        getattr(steps, "close", lambda: None)()   # end the progress line before any message
    for name, reason in zip(names, mismatches):
        if reason is not None and mismatch == "raise":
            raise _not_one_surface(name, reason)
    edges = hd.common_edges(*[s.sample for s in shifts], bins=bins)
    histograms = np.array([hd.histogram(s.sample, edges) for s in shifts])
    mean = histograms.mean(axis=0)
    fitted = np.array([hd.distribution_histogram(frozen_law(f[0].distribution, **f[0].law_parameters), edges)
                       if f[0].error is None else np.full(bins, np.nan) for f in fits])
    rows = []
    for name, s, f, h, g in zip(names, shifts, fits, histograms, fitted):
        best = f[0]
        ok = best.error is None
        rows.append({
            "pair": name, "vertices": int(s.sample.size), "correspondence": s.correspondence,
            "kl_mean": hd.kl_divergence(h, mean, epsilon=epsilon), "chi2_mean": hd.chi2_distance(h, mean),
            "best_fit": best.distribution if ok else "none",
            "kl_fit": hd.kl_divergence(h, g, epsilon=epsilon) if ok else np.nan,
            "chi2_fit": hd.chi2_distance(h, g) if ok else np.nan,
            "ks_fit": best.ks, "filter": best.filter if ok else "",
            "parameters": json.dumps(best.parameters) if ok else "",
            "fit_call": best.call() if ok else best.error,
        })
    return NoiseComparison(list(names), shifts, fits, edges, histograms, mean, fitted, rows, mismatches)
