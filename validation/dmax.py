"""D_max: the total light path at which an estimator stops carrying range information.

The thesis (Jones 2017, ch. IV) defines a local limit D_max,l of total path (depth + range) past
which colour-shift ranging stops working, and places it between 10.3 and 13.3 m for clear Oahu
water and an 8-bit GoPro. Here it is *measured*, per setting (water x filter x camera x ISP x
method), by an explicit criterion on a per-case metric:

``spearman``    the case passes while Spearman's rho of the (sense-corrected) estimate with the
                true distance is >= threshold (default 0.5)
``spearman_within``  the same for the rank correlation within each material (colour held
                fixed; the sweep's ``spearman_within`` column)
``resolution``  the case passes while the 1-sigma range resolution (:mod:`colorshift.validation.resolution`)
                is <= threshold m (default 0.5 m)
``resolution_block``  the same for the resolution of a b x b pixel object (the sweep's
                ``resolution_block_px``; default 0.5 m)
``abs_rel``     the case passes while AbsRel after alignment is <= threshold (default 0.25)

A NaN metric (no valid pixels, a constant map) fails. Cases at the same path are combined by
``aggregate``: ``median`` (default) or ``worst`` (the least favourable case).

Per-case metrics are noisy (a few hundred pixels, a few noise realisations), so a single lucky
case at a long path would otherwise decide the answer. With ``fit = "isotonic"`` (default) the
combined values are first replaced by their L1 isotonic regression on path: the closest
sequence, in summed absolute deviation weighted by the number of cases, that never improves
with path (non-increasing for ``spearman``, non-decreasing for the resolutions and AbsRel). It
is computed by pool-adjacent-violators with block medians, which solves the L1 problem
(N. Chakravarti, 'Isotonic median regression: a linear programming approach', Math. Oper. Res.
14(2), 303-308 (1989), DOI 10.1287/moor.14.2.303); of two middle values the less favourable is
taken, and being an order statistic it is unchanged by the log used for interpolation. This
*assumes* that information can only be lost along the path, which is the physics (light only
decays) but not guaranteed for a given estimator: ``n_fail_below`` counts the raw violations.
``fit = "raw"`` uses the combined values as they are.

With the (fitted) values at paths p_1 < ... < p_n and k the last passing index, **D_max is the
smallest path beyond which the criterion fails**: it lies between p_k and p_(k+1) and is found
by interpolating the metric to the threshold, linearly in the metric for ``spearman`` and
``abs_rel`` and linearly in its logarithm for the resolutions (which grow roughly
exponentially with path). The outcome is always stated, never a silent number:

``crossed``                  D_max interpolated between the bracketing paths
``crossed-not-interpolable`` bracketed, but the failing value is not finite (e.g. NaN: no
                             valid pixels), so only the bracket is given
``not-reached``              every path up to the sweep's longest passes: D_max > path_max_m
``fails-everywhere``         even the shortest path fails: D_max < path_min_m
``no-data``                  no cases for the setting

``n_fail_below`` counts *raw* combined values that fail at paths below the last raw pass: a
non-zero value means the raw metric is not monotone in path (it recovered after failing).

:func:`d_max` is the isotonic crossing. :func:`dmax_table` (``dmax.csv``) adds its interval
from :mod:`colorshift.validation.dmax_ci`: there ``d_max_m`` is the local inverse-regression
estimate around that crossing, with ``d_max_lo_m``/``d_max_hi_m`` at ``ci_level``, and the
isotonic value is kept as ``d_max_isotonic_m``; ``vs_constant`` compares the method with the
constant predictor in words.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from colorshift.errors import InputError, check_choice

from colorshift.files import atomic_write_csv


@dataclass(frozen=True)
class Criterion:
    name: str
    metric: str               # column of results.csv
    direction: str            # "at_least" or "at_most"
    default_threshold: float
    interpolation: str        # "linear" or "log"
    description: str

    def passes(self, value: float, threshold: float) -> bool:
        if not math.isfinite(value):
            return False if math.isnan(value) else (value > 0) == (self.direction == "at_least")
        return value >= threshold if self.direction == "at_least" else value <= threshold

    @property
    def worst(self) -> float:
        return -math.inf if self.direction == "at_least" else math.inf


CRITERIA = {
    "spearman": Criterion("spearman", "spearman", "at_least", 0.5, "linear",
                          "Spearman rank correlation with true distance >= threshold"),
    "spearman_within": Criterion("spearman_within", "spearman_within", "at_least", 0.5, "linear",
                                 "Spearman within each material (colour held fixed) >= threshold"),
    "resolution": Criterion("resolution", "resolution_m", "at_most", 0.5, "log",
                            "1-sigma range resolution <= threshold m"),
    "resolution_block": Criterion("resolution_block", "resolution_block_m", "at_most", 0.5, "log",
                                  "1-sigma range resolution of a b x b pixel object <= threshold m"),
    "abs_rel": Criterion("abs_rel", "abs_rel", "at_most", 0.25, "linear",
                         "AbsRel after alignment <= threshold"),
}
AGGREGATES = ("median", "worst")
FITS = ("isotonic", "raw")
OUTCOMES = ("crossed", "crossed-not-interpolable", "not-reached", "fails-everywhere", "no-data")


def criterion(name: str) -> Criterion:
    check_choice(name, list(CRITERIA), name="D_max criterion")
    return CRITERIA[name]


@dataclass(frozen=True)
class DmaxResult:
    """One D_max finding (one row of ``dmax.csv`` without the setting columns)."""

    criterion: str
    metric: str
    direction: str
    threshold: float
    aggregate: str
    fit: str
    outcome: str
    d_max_m: float            # NaN unless outcome == "crossed"
    path_pass_m: float        # last passing path (NaN if none)
    path_fail_m: float        # first failing path after it (NaN if none)
    metric_pass: float        # the (fitted) metric at path_pass_m
    metric_fail: float        # the (fitted) metric at path_fail_m
    path_min_m: float
    path_max_m: float
    n_paths: int
    n_cases: int
    n_fail_below: int

    @property
    def note(self) -> str:
        op = ">=" if self.direction == "at_least" else "<="
        crit = f"{self.metric} {op} {self.threshold:g}"
        if self.outcome == "crossed":
            return (f"D_max = {self.d_max_m:.2f} m ({self.fit} fit; {crit} fails beyond it; bracket "
                    f"{self.path_pass_m:g}-{self.path_fail_m:g} m)")
        if self.outcome == "crossed-not-interpolable":
            return (f"D_max between {self.path_pass_m:g} and {self.path_fail_m:g} m ({crit}; the "
                    "failing value is not finite, so no interpolation)")
        if self.outcome == "not-reached":
            return f"D_max > {self.path_max_m:g} m: {crit} holds over the whole sweep"
        if self.outcome == "fails-everywhere":
            return f"D_max < {self.path_min_m:g} m: {crit} fails at every path in the sweep"
        return "no cases for this setting"

    def as_row(self) -> dict:
        return {**asdict(self), "note": self.note}


def _combine(paths: np.ndarray, values: np.ndarray, crit: Criterion, aggregate: str):
    key = np.round(paths, 9)
    uniq, counts = np.unique(key, return_counts=True)
    out = np.empty(len(uniq))
    for i, u in enumerate(uniq):
        v = values[key == u]
        v = np.where(np.isnan(v), crit.worst, v)
        if aggregate == "median":
            with np.errstate(invalid="ignore"):
                med = float(np.median(v))
            out[i] = crit.worst if math.isnan(med) else med   # -inf and +inf in the middle
        else:
            out[i] = float(v.min() if crit.direction == "at_least" else v.max())
    return uniq, out, counts


def _weighted_median(values: list, weights: list, *, prefer_low: bool) -> float:
    """Weighted median; between two middle values, the low one if ``prefer_low`` else the high."""
    order = sorted(range(len(values)), key=lambda i: values[i])
    total = float(sum(weights))
    cum = 0.0
    for n, i in enumerate(order):
        cum += weights[i]
        if cum > total / 2:
            return values[i]
        if cum == total / 2:
            return values[i] if prefer_low else values[order[n + 1]]
    return values[order[-1]]  # pragma: no cover


def isotonic_median(values, weights=None, *, increasing: bool) -> np.ndarray:
    """L1 isotonic regression of ``values`` (in path order) by pool-adjacent-violators with
    block medians (Chakravarti 1989). ``increasing``: non-decreasing fit, else non-increasing.
    Of two middle values the less favourable is taken: the higher one for a non-decreasing fit
    (a resolution), the lower one for a non-increasing fit (a correlation). Infinities are
    allowed and stay order statistics."""
    v = [float(x) for x in np.asarray(values, dtype=float).ravel()]
    w = [1.0] * len(v) if weights is None else [float(x) for x in np.asarray(weights, float).ravel()]
    if len(w) != len(v) or any(not (x > 0) for x in w):
        raise InputError("isotonic weights must be positive, one per value")
    if any(math.isnan(x) for x in v):
        raise InputError("isotonic regression needs values without NaN")
    blocks: list[list] = []          # [values, weights, fitted, count]
    for x, wx in zip(v, w):
        blocks.append([[x], [wx], x, 1])
        while len(blocks) > 1 and ((blocks[-2][2] > blocks[-1][2]) if increasing
                                   else (blocks[-2][2] < blocks[-1][2])):
            b = blocks.pop()
            a = blocks[-1]
            a[0] += b[0]
            a[1] += b[1]
            a[3] += b[3]
            a[2] = _weighted_median(a[0], a[1], prefer_low=not increasing)
    return np.array([b[2] for b in blocks for _ in range(b[3])])


def _interpolate(p0, v0, p1, v1, thr, how) -> float:
    if how == "log":
        if v0 <= 0 or v1 <= 0 or thr <= 0:
            return float("nan")
        v0, v1, thr = math.log(v0), math.log(v1), math.log(thr)
    if v1 == v0:
        return float(p0)
    f = min(max((thr - v0) / (v1 - v0), 0.0), 1.0)
    return float(p0 + f * (p1 - p0))


def d_max(path_m, values, *, criterion_name: str, threshold: float | None = None,
          aggregate: str = "median", fit: str = "isotonic") -> DmaxResult:
    """D_max of one setting from per-case ``path_m`` and metric ``values`` (module docstring)."""
    crit = criterion(criterion_name)
    check_choice(aggregate, AGGREGATES, name="D_max aggregate")
    check_choice(fit, FITS, name="D_max fit")
    thr = crit.default_threshold if threshold is None else float(threshold)
    if not math.isfinite(thr):
        raise InputError(f"D_max threshold for {crit.name} must be a finite number, not {threshold!r}")
    if crit.interpolation == "log" and thr <= 0:
        raise InputError(f"the {crit.name} threshold must be > 0 m, not {thr:g}")
    p = np.asarray(path_m, dtype=float).ravel()
    v = np.asarray(values, dtype=float).ravel()
    if p.shape != v.shape:
        raise InputError(f"{p.size} paths but {v.size} metric values")
    if np.any(~np.isfinite(p)):
        raise InputError("paths must be finite numbers in m")
    base = dict(criterion=crit.name, metric=crit.metric, direction=crit.direction, threshold=thr,
                aggregate=aggregate, fit=fit, n_cases=int(p.size))
    nan = float("nan")
    if p.size == 0:
        return DmaxResult(**base, outcome="no-data", d_max_m=nan, path_pass_m=nan, path_fail_m=nan,
                          metric_pass=nan, metric_fail=nan, path_min_m=nan, path_max_m=nan,
                          n_paths=0, n_fail_below=0)
    paths, raw, counts = _combine(p, v, crit, aggregate)
    raw_ok = np.array([crit.passes(x, thr) for x in raw])
    n_fail_below = int((~raw_ok[:int(np.flatnonzero(raw_ok)[-1])]).sum()) if raw_ok.any() else 0
    vals = raw if fit == "raw" else isotonic_median(raw, counts, increasing=crit.direction == "at_most")
    ok = np.array([crit.passes(x, thr) for x in vals])
    common = dict(base, path_min_m=float(paths[0]), path_max_m=float(paths[-1]), n_paths=len(paths),
                  n_fail_below=n_fail_below)
    if not ok.any():
        return DmaxResult(**common, outcome="fails-everywhere", d_max_m=nan, path_pass_m=nan,
                          path_fail_m=float(paths[0]), metric_pass=nan, metric_fail=float(vals[0]))
    k = int(np.flatnonzero(ok)[-1])
    if k == len(paths) - 1:
        return DmaxResult(**common, outcome="not-reached", d_max_m=nan, path_pass_m=float(paths[k]),
                          path_fail_m=nan, metric_pass=float(vals[k]), metric_fail=nan)
    p0, v0, p1, v1 = float(paths[k]), float(vals[k]), float(paths[k + 1]), float(vals[k + 1])
    dm = _interpolate(p0, v0, p1, v1, thr, crit.interpolation) if math.isfinite(v1) else nan
    outcome = "crossed" if math.isfinite(dm) else "crossed-not-interpolable"
    return DmaxResult(**common, outcome=outcome, d_max_m=dm, path_pass_m=p0, path_fail_m=p1,
                      metric_pass=v0, metric_fail=v1)


def _as_float(x) -> float:
    if x is None or x == "":
        return float("nan")
    try:
        return float(x)
    except (TypeError, ValueError):
        raise InputError(f"metric value {x!r} is not a number") from None


def _median_finite(vals) -> float:
    a = np.array([_as_float(x) for x in vals], float)
    a = a[np.isfinite(a)]
    return float(np.median(a)) if a.size else float("nan")


def vs_constant(method: str, outcome: str, abs_rel: float, abs_rel_constant: float) -> str:
    """The plain-words comparison with the constant (no-information) predictor, which predicts
    the mean distance everywhere and so fails every D_max criterion at every path."""
    if method == "constant":
        return "the constant predictor itself (no range information)"
    why = []
    if outcome == "fails-everywhere":
        why.append("fails this criterion at every path, as the constant does")
    if math.isfinite(abs_rel) and math.isfinite(abs_rel_constant) and abs_rel >= abs_rel_constant:
        why.append(f"median AbsRel {abs_rel:.3g} >= the constant's {abs_rel_constant:.3g}")
    if why:
        return "no better than the constant predictor: " + "; ".join(why)
    return "better than the constant predictor"


def dmax_table(rows: Sequence[Mapping], *, setting_keys: Sequence[str],
               criteria: Sequence[tuple[str, float | None]], path_key: str = "depth_plus_range_m",
               aggregate: str = "median", fit: str = "isotonic", level: float | None = None,
               n_boot: int | None = None, seed: int = 0) -> list[dict]:
    """D_max rows for every setting (distinct values of ``setting_keys``) and criterion.

    ``rows``: per-case results (mappings with ``path_key``, the setting keys and each
    criterion's metric column). Returns ``dmax.csv`` rows: the setting columns, then
    :class:`DmaxResult`'s fields, ``path_key`` and a one-line ``note``; then the interval of
    :func:`colorshift.validation.dmax_ci.dmax_interval` (``d_max_m`` becomes its local-fit
    estimate, the isotonic interpolation stays in ``d_max_isotonic_m``; ``level``/``n_boot``
    default to that module's, the bootstrap is seeded by ``seed`` and the setting) and the
    comparison with the constant predictor (``abs_rel_median``, ``abs_rel_constant_median``,
    ``vs_constant`` in words: :func:`vs_constant`).
    """
    from colorshift.validation import dmax_ci

    if not criteria:
        raise InputError("give at least one D_max criterion, e.g. ('spearman', 0.5)")
    for name, _ in criteria:
        criterion(name)
    groups: dict[tuple, list[Mapping]] = {}
    for row in rows:
        missing = [k for k in (*setting_keys, path_key) if k not in row]
        if missing:
            raise InputError(f"a result row lacks the column(s) {', '.join(missing)} needed for D_max")
        groups.setdefault(tuple(str(row[k]) for k in setting_keys), []).append(row)
    ci = dict(level=dmax_ci.DEFAULT_LEVEL if level is None else level,
              n_boot=dmax_ci.DEFAULT_BOOT if n_boot is None else n_boot, seed=seed)
    out = []
    for key, group in groups.items():
        paths = [_as_float(r[path_key]) for r in group]
        ar = _median_finite(r.get("abs_rel") for r in group)
        arc = _median_finite(r.get("abs_rel_constant") for r in group)
        method = str(dict(zip(setting_keys, key)).get("method", ""))
        label = "|".join(f"{k}={v}" for k, v in zip(setting_keys, key))
        for name, thr in criteria:
            crit = CRITERIA[name]
            vals = [_as_float(r.get(crit.metric)) for r in group]
            res, iv = dmax_ci.dmax_interval(paths, vals, criterion_name=name, threshold=thr,
                                            aggregate=aggregate, fit=fit, label=label, **ci)
            row = {**dict(zip(setting_keys, key)), **res.as_row(), "path_key": path_key,
                   **iv.as_row()}
            row["note"] = interval_note(res, iv)
            row.update(n_refined=sum(1 for r in group if str(r.get("refined", "")).lower() == "true"),
                       abs_rel_median=ar, abs_rel_constant_median=arc,
                       vs_constant=vs_constant(method, res.outcome, ar, arc))
            out.append(row)
    return out


def interval_note(res: DmaxResult, iv) -> str:
    """The one-line note of a D_max row, with its interval where it has one."""
    if res.outcome == "crossed" and iv.ci_method == "residual-bootstrap":
        op = ">=" if res.direction == "at_least" else "<="
        return (f"D_max = {iv.d_max_m:.2f} m, {100 * iv.ci_level:g} % interval "
                f"[{iv.d_max_lo_m:.2f}, {iv.d_max_hi_m:.2f}] m ({res.metric} {op} {res.threshold:g} "
                f"fails beyond it; local fit of {iv.n_window} cases; bracket "
                f"{res.path_pass_m:g}-{res.path_fail_m:g} m)")
    if res.outcome == "crossed":
        return (res.note + f"; no line could be fitted around the crossing, so the interval "
                f"[{iv.d_max_lo_m:g}, {iv.d_max_hi_m:g}] m is where the raw metric is ambiguous")
    return res.note


INTERVAL_COLUMNS = ("d_max_lo_m", "d_max_hi_m", "d_max_isotonic_m", "ci_level", "ci_method", "n_window",
                    "n_boot", "n_refined", "abs_rel_median", "abs_rel_constant_median", "vs_constant")


def dmax_columns(setting_keys: Sequence[str]) -> list[str]:
    fields = [f for f in DmaxResult.__dataclass_fields__]
    return [*setting_keys, *fields, *INTERVAL_COLUMNS, "path_key", "note"]


def write_dmax_csv(path, rows: Sequence[Mapping], *, setting_keys: Sequence[str]):
    """Write ``dmax.csv`` atomically."""
    return atomic_write_csv(path, rows, dmax_columns(setting_keys))
