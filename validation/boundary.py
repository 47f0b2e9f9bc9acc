"""The depth-range working boundary: the largest working range at each camera depth.

The thesis's D_max,l is one number of total path, depth + range. Depth and range do not cost the
same light (the sun's path to a point is depth / cos of the refracted zenith, range adds the
camera's own path), so this module measures the boundary itself: for every D_max setting
(``[dmax] setting``), criterion and camera depth of the grid, **range_max(depth)** is the range at
which the criterion crosses along range at that depth, with its interval, by the same estimator
as D_max (:func:`colorshift.validation.dmax_ci.dmax_interval`: isotonic crossing, local
inverse regression, residual-bootstrap expanded-percentile interval), over the grid's ranges
and the cases refinement added at that depth (``[dmax] refine_steps`` with ``boundary = true``).

**Is depth + range = const a description of it?** If it were, range_max would fall by 1 m per m
of depth. Over the depths where the criterion crossed (at least 3), the slope of range_max
against depth is fitted by weighted least squares, weights 1 / sigma_i^2 with sigma_i the half
width of depth i's interval over z_(1 - alpha/2) (its standard error if the interval were normal);
the slope's standard error is scaled by the Birge ratio sqrt(chi^2 / (n - 2)) where that is above
1 (scatter beyond the intervals, i.e. lack of fit, widens it; R. T. Birge, 'The calculation of
errors by the method of least squares', Phys. Rev. 40, 207-227 (1932), DOI 10.1103/PhysRev.40.207).
The slope's interval is slope +- t_(1 - alpha/2, n - 2) SE at the sweep's level; the verdict is
``consistent`` when it holds -1, ``rejected`` otherwise, ``too few depths`` with under 3.

Files (written by :func:`write`, atomically):

``boundary.csv``      one row per setting x criterion x depth: ``depth_m``, ``outcome``,
                      ``range_max_m`` and its interval ``range_max_lo_m``/``range_max_hi_m``,
                      ``path_max_m`` = depth + range_max (the thesis's total path at the boundary),
                      ``range_tested_min_m``/``range_tested_max_m`` (the bounds of a
                      ``fails-everywhere``/``not-reached`` depth),
                      ``ci_method``, ``n_cases`` and a ``note``
``boundary-fit.csv``  one row per setting x criterion: ``slope`` (m of range per m of depth),
                      ``slope_lo``/``slope_hi``, ``n_depths``, ``const_path`` (the verdict), and the
                      summary of depth + range_max: ``path_max_median_m``, ``path_max_min_m``,
                      ``path_max_max_m`` (the thesis's single number is their summary)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from colorshift.files import atomic_write_csv

from colorshift.validation.dmax import CRITERIA, interval_note
from colorshift.validation.dmax_ci import dmax_interval

BOUNDARY_COLUMNS = ("criterion", "threshold", "depth_m", "outcome", "range_max_m", "range_max_lo_m",
                    "range_max_hi_m", "path_max_m", "range_tested_min_m", "range_tested_max_m", "ci_method",
                    "ci_level", "n_cases", "note")
FIT_COLUMNS = ("criterion", "threshold", "n_depths", "slope", "slope_lo", "slope_hi", "const_path",
               "path_max_median_m", "path_max_min_m", "path_max_max_m", "ci_level", "note")


def _f(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return float("nan")


def boundary_rows(rows: Sequence[Mapping], *, setting_keys: Sequence[str], criteria, level: float = 0.9,
                  n_boot: int = 400, seed: int = 0, aggregate: str = "median",
                  fit: str = "isotonic", depths_m: Sequence[float] | None = None) -> list[dict]:
    """``boundary.csv``'s rows (module docstring); ``depths_m``: the camera depths to measure at
    (the grid's; default every depth with at least 2 cases)."""
    groups: dict = {}
    for r in rows:
        groups.setdefault(tuple(str(r.get(k)) for k in setting_keys), []).append(r)
    out = []
    for key, group in groups.items():
        depths = sorted({_f(r.get("depth_m")) for r in group})
        if depths_m is not None:      # the grid's depths (a path-refined case has a depth of its own)
            depths = sorted({float(d) for d in depths_m})
        else:
            depths = [d for d in depths if sum(abs(_f(r.get("depth_m")) - d) < 1e-9 for r in group) >= 2]
        for name, thr in criteria:
            metric = CRITERIA[name].metric
            for d in depths:
                at = [r for r in group if abs(_f(r.get("depth_m")) - d) < 1e-9]
                res, iv = dmax_interval([_f(r.get("range_m")) for r in at], [_f(r.get(metric)) for r in at],
                                        criterion_name=name, threshold=thr, level=level, n_boot=n_boot,
                                        seed=seed, label="boundary|" + "|".join(key) + f"|{d:g}",
                                        aggregate=aggregate, fit=fit)
                note = interval_note(res, iv).replace("D_max", "range_max").replace("every path", "every range")
                out.append({**dict(zip(setting_keys, key)), "criterion": name, "threshold": res.threshold,
                            "depth_m": d, "outcome": res.outcome, "range_max_m": iv.d_max_m,
                            "range_max_lo_m": iv.d_max_lo_m, "range_max_hi_m": iv.d_max_hi_m,
                            "path_max_m": d + iv.d_max_m, "range_tested_min_m": res.path_min_m,
                            "range_tested_max_m": res.path_max_m, "ci_method": iv.ci_method,
                            "ci_level": iv.ci_level, "n_cases": res.n_cases, "note": note})
    return out


def slope_test(depth_m, range_max_m, lo_m, hi_m, *, level: float = 0.9) -> dict:
    """The weighted slope of range_max against depth, its interval and the depth + range = const
    verdict (module docstring)."""
    from scipy import stats

    d, r, lo, hi = (np.asarray(x, float) for x in (depth_m, range_max_m, lo_m, hi_m))
    z = float(stats.norm.ppf(0.5 + level / 2))
    ok = np.isfinite(d) & np.isfinite(r) & np.isfinite(lo) & np.isfinite(hi)
    d, r, lo, hi = d[ok], r[ok], lo[ok], hi[ok]
    nan = float("nan")
    n = int(d.size)
    if n < 3 or np.unique(d).size < 3:
        return dict(n_depths=n, slope=nan, slope_lo=nan, slope_hi=nan, const_path="too few depths")
    sig = np.maximum((hi - lo) / (2 * z), 1e-3)          # 1 mm floor: a noise-free fit is exact
    w = 1.0 / sig ** 2
    X = np.column_stack([np.ones(n), d])
    W = np.diag(w)
    cov = np.linalg.inv(X.T @ W @ X)
    beta = cov @ X.T @ W @ r
    chi2 = float(np.sum(w * (r - X @ beta) ** 2))
    birge = max(1.0, math.sqrt(chi2 / (n - 2)))
    se = math.sqrt(cov[1, 1]) * birge
    t = float(stats.t.ppf(0.5 + level / 2, n - 2))
    s_lo, s_hi = float(beta[1] - t * se), float(beta[1] + t * se)
    return dict(n_depths=n, slope=float(beta[1]), slope_lo=s_lo, slope_hi=s_hi,
                const_path="consistent" if s_lo <= -1.0 <= s_hi else "rejected")


def fit_rows(brows: Sequence[Mapping], *, setting_keys: Sequence[str], level: float = 0.9) -> list[dict]:
    """``boundary-fit.csv``'s rows from ``boundary.csv``'s."""
    groups: dict = {}
    for b in brows:
        groups.setdefault((*(str(b.get(k)) for k in setting_keys), b["criterion"]), []).append(b)
    out = []
    for key, g in groups.items():
        crossed = [b for b in g if b["outcome"] == "crossed" and math.isfinite(_f(b["range_max_m"]))]
        st = slope_test([b["depth_m"] for b in crossed], [b["range_max_m"] for b in crossed],
                        [b["range_max_lo_m"] for b in crossed], [b["range_max_hi_m"] for b in crossed],
                        level=level)
        paths = np.array([_f(b["path_max_m"]) for b in crossed])
        med = float(np.median(paths)) if paths.size else float("nan")
        if st["const_path"] == "too few depths":
            note = (f"range_max crossed at {st['n_depths']} depth(s); at least 3 are needed to test "
                    "depth + range = const")
        else:
            note = (f"range_max falls {-st['slope']:.2f} m per m of depth ({100 * level:g} % interval "
                    f"[{-st['slope_hi']:.2f}, {-st['slope_lo']:.2f}]); depth + range = const (1 m per m) is "
                    + ("consistent with it" if st["const_path"] == "consistent" else "rejected"))
        out.append({**dict(zip(setting_keys, key[:-1])), "criterion": key[-1], "threshold": g[0]["threshold"],
                    **st, "path_max_median_m": med,
                    "path_max_min_m": float(paths.min()) if paths.size else float("nan"),
                    "path_max_max_m": float(paths.max()) if paths.size else float("nan"),
                    "ci_level": level, "note": note})
    return out


def write(out_dir, rows: Sequence[Mapping], spec) -> tuple[Path, Path]:
    """``boundary.csv`` and ``boundary-fit.csv`` of a sweep's result rows into ``out_dir``."""
    keys = list(spec.dmax_setting)
    brows = boundary_rows(rows, setting_keys=keys, criteria=spec.dmax_criteria, level=spec.dmax_level,
                          n_boot=spec.dmax_bootstrap, seed=spec.seed, aggregate=spec.dmax_aggregate,
                          fit=spec.dmax_fit, depths_m=spec.grid["depth_m"])
    frows = fit_rows(brows, setting_keys=keys, level=spec.dmax_level)
    out = Path(out_dir)
    return (atomic_write_csv(out / "boundary.csv", brows, [*keys, *BOUNDARY_COLUMNS]),
            atomic_write_csv(out / "boundary-fit.csv", frows, [*keys, *FIT_COLUMNS]))
