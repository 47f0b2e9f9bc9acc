"""Error metrics of a distance map against ground truth.

:func:`compute` compares a predicted map ``p`` with the true map ``g`` over the pixels a mask
admits (n pixels, the *valid* set). It first aligns ``p`` to ``g`` (see *Alignment*), then
reports, with ``a`` the aligned prediction:

=================  ==========================================================================
``abs_rel``        mean |a - g| / g                                   (Eigen et al. 2014)
``sq_rel``         mean (a - g)^2 / g                                 (Eigen et al. 2014)
``rmse``           sqrt(mean (a - g)^2), in the units of g (m)        (Eigen et al. 2014)
``rmse_log``       sqrt(mean (ln a - ln g)^2)                         (Eigen et al. 2014)
``delta1..3``      fraction of pixels with max(a/g, g/a) < 1.25^k, k = 1, 2, 3
                                                                      (Eigen et al. 2014)
``spearman``       Spearman's rank correlation rho of sense * p and g, *before* alignment
                   (C. Spearman, Am. J. Psychol. 15, 72-101 (1904), DOI 10.2307/1412159):
                   the Pearson correlation of the ranks, ties given their average rank
``pearson``        Pearson's product-moment correlation r of sense * p and g, before alignment
                   (K. Pearson, Proc. R. Soc. Lond. 58, 240-242 (1895),
                   DOI 10.1098/rspl.1895.0041)
``valid_fraction`` n / (number of pixels in the map)
=================  ==========================================================================

D. Eigen, C. Puhrsch and R. Fergus, 'Depth map prediction from a single image using a
multi-scale deep network', NeurIPS 2014, arXiv:1406.2283, section 4 (the error measures used
throughout the monocular depth literature since).

Sign convention (``sense``). An estimator says which way its numbers run: ``sense = +1`` when a
larger value means farther, ``-1`` when a larger value means nearer (the thesis's relative
distance is plotted 'yellow = close'). Both correlations are computed on ``sense * p``, so a
positive value means the estimator ranks distance the way it claims to, and a **negative
``spearman`` means it ranks distance backwards**. Both are invariant to any increasing affine map
of ``p`` and so need no alignment; they are reported as NaN when ``p`` or ``g`` is constant over
the valid pixels (no ranking information at all), which :mod:`colorshift.validation.dmax` counts as a
failure.

Alignment (``align``):

``"scale_shift"``  a = s * (sense * p) + t with (s, t) the least-squares fit to g over the valid
                   pixels. The scale is *signed*: an estimator that ranks distance backwards
                   gets s < 0 rather than being silently flipped. If sense * p is constant,
                   s = 0 and t = mean(g). For relative estimators.
``"median"``       a = (sense * p) * median(g) / median(sense * p) (s = that ratio, t = 0);
                   refused when median(sense * p) <= 0.
``"none"``         a = p (s = 1, t = 0), for estimators that claim metric path or range.

Pixels where the ratio and log metrics are undefined are excluded from them and counted:
``n_truth_nonpositive`` (g <= 0: excluded from abs_rel, sq_rel, rmse_log and the deltas) and
``n_pred_nonpositive`` (a <= 0 where g > 0: excluded from rmse_log; counted as failing every
delta threshold, since a non-positive distance is wrong by any ratio).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np

from colorshift.errors import InputError, check_choice

ALIGNMENTS = ("scale_shift", "median", "none")

#: The metric keys of :class:`Metrics` in the order of the issue, then the bookkeeping.
METRIC_KEYS = ("abs_rel", "sq_rel", "rmse", "rmse_log", "delta1", "delta2", "delta3",
               "spearman", "pearson", "valid_fraction")
DELTA_BASE = 1.25


@dataclass(frozen=True)
class Metrics(Mapping):
    """The result of :func:`compute`; a read-only mapping of every field by name."""

    abs_rel: float
    sq_rel: float
    rmse: float
    rmse_log: float
    delta1: float
    delta2: float
    delta3: float
    spearman: float
    pearson: float
    valid_fraction: float
    align: str
    sense: int
    scale: float
    shift: float
    n_valid: int
    n_truth_nonpositive: int
    n_pred_nonpositive: int

    def __getitem__(self, key):
        if key not in self._keys():
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self):
        return iter(self._keys())

    def __len__(self):
        return len(self._keys())

    @classmethod
    def _keys(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    @property
    def ranks_backwards(self) -> bool:
        """True when the estimator orders distance opposite to its declared sense."""
        return bool(np.isfinite(self.spearman) and self.spearman < 0)

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in self._keys()}


def _as_map(x, name: str) -> np.ndarray:
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be an array of numbers") from None
    if arr.ndim == 0:
        raise InputError(f"{name} must be an array (a map), not a scalar")
    return arr


def _rank(x: np.ndarray) -> np.ndarray:
    """Ranks 1..n, tied values sharing their average rank (scipy's rankdata 'average')."""
    order = np.argsort(x, kind="mergesort")
    ranks = np.empty(len(x))
    ranks[order] = np.arange(1, len(x) + 1)
    _, inverse, counts = np.unique(x, return_inverse=True, return_counts=True)
    return (np.bincount(inverse, weights=ranks) / counts)[inverse]


def _pearson(x: np.ndarray, y: np.ndarray) -> float:
    if len(x) < 2:
        return float("nan")
    dx = x - x.mean()
    dy = y - y.mean()
    sxx = float(dx @ dx)
    syy = float(dy @ dy)
    # Constant input (to rounding): no correlation is defined.
    if sxx <= 1e-300 or syy <= 1e-300 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return float("nan")
    return float(np.clip((dx @ dy) / np.sqrt(sxx * syy), -1.0, 1.0))


def spearman(x, y) -> float:
    """Spearman's rho of two 1-D samples (average ranks for ties); NaN if either is constant."""
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise InputError(f"spearman needs samples of equal length, not {x.size} and {y.size}")
    if len(x) < 2 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return float("nan")
    return _pearson(_rank(x), _rank(y))


def pearson(x, y) -> float:
    """Pearson's r of two 1-D samples; NaN if either is constant."""
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise InputError(f"pearson needs samples of equal length, not {x.size} and {y.size}")
    return _pearson(x, y)


def align_prediction(p: np.ndarray, g: np.ndarray, *, align: str) -> tuple[np.ndarray, float, float]:
    """Aligned prediction and (scale, shift) for 1-D valid samples ``p`` (already times sense)."""
    check_choice(align, ALIGNMENTS, name="alignment")
    if align == "none":
        return p.copy(), 1.0, 0.0
    if align == "median":
        mp = float(np.median(p))
        if not mp > 0:
            raise InputError(f"median alignment needs a positive median prediction (sense * p), "
                             f"got {mp:g}; use align='scale_shift' for signed relative maps")
        s = float(np.median(g)) / mp
        return s * p, s, 0.0
    dp = p - p.mean()
    var = float(dp @ dp)
    if var <= 0 or np.ptp(p) == 0:
        t = float(g.mean())
        return np.full_like(p, t), 0.0, t
    s = float(dp @ (g - g.mean())) / var
    t = float(g.mean() - s * p.mean())
    return s * p + t, s, t


def compute(pred, truth, *, mask=None, align: str = "scale_shift", sense: int = 1) -> Metrics:
    """Metrics of ``pred`` against ``truth`` over ``mask`` (see the module docstring).

    ``pred`` and ``truth`` are maps of equal shape; ``mask`` (same shape, bool) selects the
    pixels to judge (default: all). NaN or infinite values where the mask is True are refused,
    as is an empty mask. ``sense`` is +1 (larger = farther) or -1 (larger = nearer).
    Inputs are not modified.
    """
    check_choice(align, ALIGNMENTS, name="alignment")
    if sense not in (1, -1):
        raise InputError(f"sense must be +1 (larger = farther) or -1 (larger = nearer), not {sense!r}")
    p_all = _as_map(pred, "pred")
    g_all = _as_map(truth, "truth")
    if p_all.shape != g_all.shape:
        raise InputError(f"pred has shape {p_all.shape} but truth has {g_all.shape}; they must match")
    if mask is None:
        m = np.ones(p_all.shape, dtype=bool)
    else:
        m = np.asarray(mask)
        if m.shape != p_all.shape:
            raise InputError(f"mask has shape {m.shape} but the maps have {p_all.shape}")
        if m.dtype != bool:
            raise InputError(f"mask must be boolean, not {m.dtype}")
    n = int(m.sum())
    if n == 0:
        raise InputError("the mask selects no pixels: nothing to judge")
    p = p_all[m]
    g = g_all[m]
    if not np.all(np.isfinite(p)):
        raise InputError(f"pred has {int((~np.isfinite(p)).sum())} NaN or infinite value(s) at "
                         "masked-in pixels; mask them out")
    if not np.all(np.isfinite(g)):
        raise InputError(f"truth has {int((~np.isfinite(g)).sum())} NaN or infinite value(s) at "
                         "masked-in pixels; mask them out")
    ps = sense * p
    a, s, t = align_prediction(ps, g, align=align)

    err = a - g
    rmse = float(np.sqrt(np.mean(err**2)))
    gpos = g > 0
    n_truth_bad = int((~gpos).sum())
    nan = float("nan")
    if gpos.any():
        gg, aa, ee = g[gpos], a[gpos], err[gpos]
        abs_rel = float(np.mean(np.abs(ee) / gg))
        sq_rel = float(np.mean(ee**2 / gg))
        apos = aa > 0
        n_pred_bad = int((~apos).sum())
        if apos.any():
            rmse_log = float(np.sqrt(np.mean((np.log(aa[apos]) - np.log(gg[apos])) ** 2)))
        else:
            rmse_log = nan
        ratio = np.full(gg.shape, np.inf)
        ratio[apos] = np.maximum(aa[apos] / gg[apos], gg[apos] / aa[apos])
        deltas = [float(np.mean(ratio < DELTA_BASE**k)) for k in (1, 2, 3)]
    else:
        abs_rel = sq_rel = rmse_log = nan
        n_pred_bad = 0
        deltas = [nan, nan, nan]
    return Metrics(abs_rel=abs_rel, sq_rel=sq_rel, rmse=rmse, rmse_log=rmse_log,
                   delta1=deltas[0], delta2=deltas[1], delta3=deltas[2],
                   spearman=spearman(ps, g), pearson=_pearson(ps, g),
                   valid_fraction=n / p_all.size, align=align, sense=int(sense),
                   scale=float(s), shift=float(t), n_valid=n,
                   n_truth_nonpositive=n_truth_bad, n_pred_nonpositive=n_pred_bad)
