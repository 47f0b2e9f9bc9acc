"""D_max with a confidence interval, and the next point at which to refine it.

:func:`colorshift.validation.dmax.d_max` finds *where* the criterion crosses (isotonic fit,
bracketing paths). This module turns that into a number with an interval:

**Estimate.** Around the isotonic crossing D0 the (per-case) metric is fitted by a straight line
in path, by least squares over the ``window`` cases nearest D0 (default 8; in the metric for
``spearman``/``abs_rel``, in its logarithm for the resolutions, as in the interpolation of
:mod:`~colorshift.validation.dmax`). D_max is where that line meets the threshold (classical
inverse regression, 'calibration'). Cases whose metric is not finite (NaN: no valid pixels; an
infinite resolution) are failures that a line cannot hold: they take no part in the fit.

**Interval.** A *residual bootstrap* of that fit (Davison & Hinkley, 'Bootstrap Methods and their
Application', Cambridge University Press 1997, sec. 6.2.3, DOI 10.1017/CBO9780511802843):
resampled are the per-case residuals about the line, leverage-adjusted (r_i / sqrt(1 - h_ii),
centred), i.e. the scatter of one case's metric about the trend, which holds the sensor-noise
realisations of the case, the wall it sees and the split of a path into depth and range. Each of
``n_boot`` replicates refits the line and inverts it; replicates whose line does not cross within
the data are clipped to the shortest/longest path. The interval is the *expanded percentile*
interval (T. C. Hesterberg, 'What teachers should know about the bootstrap', The American
Statistician 69(4), 371-386 (2015), DOI 10.1080/00031305.2015.1089789): the percentile interval
at the level whose normal quantile is sqrt(n / (n - 2)) t_(n-2), which corrects the narrowness of
plain percentiles for the few (n) cases of a window. The level is stated (default 90 %); the
replicates are drawn from :func:`colorshift.seeds.rng` under the given seed and setting label, so
the same results give the same interval.

Coverage was checked on synthetic problems with a known D_max (``tests/validation/test_dmax_ci.py``:
a straight and a logistic metric, noise sd 0.02-0.1 in Spearman, 7 grid points + 4 refinement
steps, 100 seeds: 90-98 of 100 at the nominal 90 %); it is lower when the noise is as large as
the metric's whole change across the window (then the line is hardly determined).

Outcomes other than ``crossed`` get no interval from the fit: ``crossed-not-interpolable`` (and
a crossing whose window has under 4 finite cases, 3 distinct paths, or a slope in the wrong
sense) gets the *ambiguity range* (``ci_method = "bracket"``): from the shortest path at which the
raw (combined, unfitted) metric fails to the longest at which it passes, which is the bracket
``[path_pass_m, path_fail_m]`` for a monotone metric and wider where the metric recovers after
failing (``n_fail_below`` > 0); ``not-reached`` and ``fails-everywhere`` get none (NaN; D_max is
a bound only).

**Refinement.** :func:`next_point` is the bisection step: the midpoint of the current bracket,
while it is wider than ``min_step_m``. The sweep (:mod:`colorshift.validation.sweeps.refine`)
evaluates a new case there and asks again.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from colorshift import seeds
from colorshift.errors import InputError

from colorshift.validation.dmax import _combine, criterion, d_max

DEFAULT_LEVEL = 0.9
DEFAULT_BOOT = 400
DEFAULT_WINDOW = 8


@dataclass(frozen=True)
class DmaxInterval:
    """D_max's point estimate and interval (the ``d_max_*`` columns of ``dmax.csv``)."""

    d_max_m: float           # the local-fit estimate (crossed), else NaN
    d_max_lo_m: float
    d_max_hi_m: float
    d_max_isotonic_m: float  # the isotonic interpolation of colorshift.validation.dmax
    ci_level: float
    ci_method: str           # "residual-bootstrap", "bracket" or "none"
    n_window: int
    n_boot: int

    def as_row(self) -> dict:
        return asdict(self)


def _transform(v: np.ndarray, how: str) -> np.ndarray:
    if how == "log":
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(v > 0, np.log(np.where(v > 0, v, 1.0)), np.nan)
    return v


def expanded_alpha(alpha: float, n: int) -> float:
    """Hesterberg's (2015) expanded percentile level for a two-parameter fit of ``n`` points:
    the alpha' with z_(1 - alpha'/2) = sqrt(n / (n - 2)) t_(1 - alpha/2, n - 2)."""
    from scipy import stats

    if n <= 2:
        return 0.0
    z = math.sqrt(n / (n - 2)) * float(stats.t.ppf(1 - alpha / 2, n - 2))
    return float(2 * (1 - stats.norm.cdf(z)))


def dmax_interval(path_m, values, *, criterion_name: str, threshold: float | None = None,
                  aggregate: str = "median", fit: str = "isotonic", level: float = DEFAULT_LEVEL,
                  n_boot: int = DEFAULT_BOOT, window: int = DEFAULT_WINDOW, seed: int = 0,
                  label: str = "") -> tuple:
    """``(DmaxResult, DmaxInterval)`` of one setting (module docstring); ``label`` names the
    setting in the bootstrap's seed stream."""
    if not 0.5 <= float(level) < 1.0:
        raise InputError(f"the D_max interval level must be from 0.5 to below 1, not {level!r}")
    if not 50 <= int(n_boot) <= 100000:
        raise InputError(f"the D_max bootstrap needs 50 to 100000 replicates, not {n_boot!r}")
    if int(window) < 4:
        raise InputError(f"the D_max fit window must hold at least 4 cases, not {window!r}")
    res = d_max(path_m, values, criterion_name=criterion_name, threshold=threshold,
                aggregate=aggregate, fit=fit)
    nan = float("nan")
    iso = res.d_max_m
    none = DmaxInterval(nan, nan, nan, iso, float(level), "none", 0, 0)
    if res.outcome not in ("crossed", "crossed-not-interpolable"):
        return res, none
    crit = criterion(criterion_name)
    paths, raw, _ = _combine(np.asarray(path_m, float).ravel(), np.asarray(values, float).ravel(), crit,
                             aggregate)
    ok_raw = np.array([crit.passes(x, res.threshold) for x in raw])
    amb_lo = min(res.path_pass_m, float(paths[~ok_raw].min()) if (~ok_raw).any() else res.path_pass_m)
    amb_hi = max(res.path_fail_m, float(paths[ok_raw].max()) if ok_raw.any() else res.path_fail_m)
    bracket = DmaxInterval(iso, amb_lo, amb_hi, iso, float(level), "bracket", 0, 0)
    if res.outcome == "crossed-not-interpolable" or aggregate != "median":
        # The local fit runs through every case, i.e. the typical one: it answers the median's
        # question, not the least favourable case's (aggregate = "worst" keeps the isotonic value).
        return res, bracket
    p = np.asarray(path_m, float).ravel()
    y = _transform(np.asarray(values, float).ravel(), crit.interpolation)
    keep = np.isfinite(y)
    p, y = p[keep], y[keep]
    if p.size < 4:
        return res, bracket
    d0 = float(iso)
    order = np.lexsort((p, np.abs(p - d0)))[:int(window)]
    x, yw = p[order] - d0, y[order]
    if np.unique(np.round(x, 9)).size < 3:
        return res, bracket
    thr = float(_transform(np.array([res.threshold]), crit.interpolation)[0])
    X = np.column_stack([np.ones_like(x), x])
    pinv = np.linalg.pinv(X)
    beta = pinv @ yw
    fails_up = crit.direction == "at_least"          # the metric falls with path (Spearman)
    if (beta[1] >= 0) if fails_up else (beta[1] <= 0):
        return res, bracket
    lo_p, hi_p = float(p.min()), float(p.max())
    est = float(np.clip(d0 + (thr - beta[0]) / beta[1], lo_p, hi_p))
    lev = np.einsum("ij,ji->i", X, pinv)
    r = (yw - X @ beta) / np.sqrt(1.0 - np.minimum(lev, 0.99))
    r -= r.mean()
    n = yw.size
    gen = seeds.rng(int(seed), "dmax-bootstrap", str(label), crit.name)
    yb = (X @ beta)[None, :] + r[gen.integers(0, n, size=(int(n_boot), n))]
    bb = yb @ pinv.T                                  # (n_boot, 2): intercept, slope
    a, b = bb[:, 0], bb[:, 1]
    ok = (b < 0) if fails_up else (b > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        dbs = np.where(ok, d0 + (thr - a) / np.where(b == 0, 1.0, b), nan)
    # A replicate line that never fails (or always fails) within the data: D_max at that end.
    passes_at_d0 = (a >= thr) if fails_up else (a <= thr)
    dbs = np.where(ok, dbs, np.where(passes_at_d0, hi_p, lo_p))
    dbs = np.clip(dbs, lo_p, hi_p)
    alpha = expanded_alpha(1.0 - float(level), n)
    lo, hi = np.percentile(dbs, [100 * alpha / 2, 100 * (1 - alpha / 2)])
    return res, DmaxInterval(est, float(min(lo, est)), float(max(hi, est)), iso, float(level),
                             "residual-bootstrap", int(n), int(n_boot))


def next_point(path_m, values, *, criterion_name: str, threshold: float | None = None,
               aggregate: str = "median", fit: str = "isotonic", min_step_m: float = 0.05):
    """The bisection step: the midpoint of the bracket around the crossing, or None where there
    is no bracket (not reached, fails everywhere) or it is already narrower than ``min_step_m``."""
    res = d_max(path_m, values, criterion_name=criterion_name, threshold=threshold,
                aggregate=aggregate, fit=fit)
    if res.outcome not in ("crossed", "crossed-not-interpolable"):
        return None
    if not res.path_fail_m - res.path_pass_m > 2 * float(min_step_m):
        return None
    return 0.5 * (res.path_pass_m + res.path_fail_m)


def refine_curve(path_m, values, evaluate, *, steps: int, criterion_name: str,
                 threshold: float | None = None, min_step_m: float = 0.05, **kw):
    """Bisection on a function: ``evaluate(path) -> value`` is called at :func:`next_point` up to
    ``steps`` times. Returns (paths, values) with the new points appended."""
    p, v = [float(x) for x in path_m], [float(x) for x in values]
    for _ in range(int(steps)):
        nxt = next_point(p, v, criterion_name=criterion_name, threshold=threshold,
                         min_step_m=min_step_m, **kw)
        if nxt is None:
            break
        p.append(float(nxt))
        v.append(float(evaluate(float(nxt))))
    return np.array(p), np.array(v)
