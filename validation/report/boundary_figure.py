"""The measured depth-range boundary (``boundary.csv``, :mod:`colorshift.validation.boundary`):
range_max against camera depth with its interval, per water type, beside the lines of constant
total path that the thesis's single D_max,l would draw, and the verdict of the slope test.

Plain rows in, PNG bytes out (the report inlines them; ``docs/figures/`` keeps one for the README).
"""

from __future__ import annotations

import math

import numpy as np

from colorshift.validation.report.figures import THESIS_BAND, THESIS_COLOUR, WIDTH_IN, _plt, png, water_colours


def _num(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return float("nan")


def boundary_figure(brows: list, frows: list, *, criterion: str, method: str, panel_key: str | None,
                    water_key: str = "water", title: str = "") -> bytes | None:
    """One panel per ``panel_key`` value (the pipeline; one panel if None): range_max(depth) with
    its interval per water type (solid), the lines depth + range = 10.3 and 13.3 m (the thesis's
    band, shaded), and where the criterion holds at every range run, an open triangle at the
    longest (range_max is more: a bound only); depths where it fails at every range have no mark."""
    sel = [b for b in brows if b.get("criterion") == criterion and b.get("method") == method]
    if not any(b.get("outcome") in ("crossed", "not-reached") for b in sel):
        return None
    panels = list(dict.fromkeys(str(b.get(panel_key, "")) for b in sel)) if panel_key else [""]
    waters = list(dict.fromkeys(str(b.get(water_key, "")) for b in sel))
    wc = water_colours(waters)
    depths = np.array(sorted({_num(b["depth_m"]) for b in sel}))
    plt = _plt()
    cols = min(len(panels), 3)
    nrow = math.ceil(len(panels) / cols)
    fig, ax = plt.subplots(nrow, cols, figsize=(min(WIDTH_IN, 4.6 * cols + 1.5), 3.6 * nrow + 0.8),
                           squeeze=False, layout="constrained", sharex=True, sharey=True)
    for a in ax.flat[len(panels):]:
        a.set_visible(False)
    dx = np.linspace(0.0, float(depths.max()) * 1.08, 50)
    for i, pl in enumerate(panels):
        a = ax.flat[i]
        a.fill_between(dx, np.clip(THESIS_BAND[0] - dx, 0, None), np.clip(THESIS_BAND[1] - dx, 0, None),
                       color=THESIS_COLOUR, zorder=0, label="thesis D_max,l: depth + range = 10.3-13.3 m")
        for k, w in enumerate(waters):
            bs = sorted((b for b in sel if str(b.get(water_key, "")) == w
                         and (not panel_key or str(b.get(panel_key, "")) == pl)), key=lambda b: _num(b["depth_m"]))
            x = np.array([_num(b["depth_m"]) for b in bs]) + 0.08 * (k - (len(waters) - 1) / 2)
            y = np.array([_num(b["range_max_m"]) if b["outcome"] == "crossed" else np.nan for b in bs])
            lo = np.array([_num(b["range_max_lo_m"]) for b in bs])
            hi = np.array([_num(b["range_max_hi_m"]) for b in bs])
            fit = [f for f in frows if f.get("criterion") == criterion and f.get("method") == method
                   and str(f.get(water_key, "")) == w and (not panel_key or str(f.get(panel_key, "")) == pl)]
            lab = f"Jerlov {w}"
            if fit and math.isfinite(_num(fit[0].get("slope"))):
                lab += (f": slope {_num(fit[0]['slope']):.2f} [{_num(fit[0]['slope_lo']):.2f}, "
                        f"{_num(fit[0]['slope_hi']):.2f}], depth + range = const {fit[0]['const_path']}")
            ok = np.isfinite(y)
            a.errorbar(x[ok], y[ok], yerr=[np.maximum(0, y - lo)[ok], np.maximum(0, hi - y)[ok]], fmt="o-",
                       color=wc[w], capsize=3, lw=1.6, label=lab)
            for b, xx in zip(bs, x):
                if b["outcome"] == "not-reached":     # range_max > the longest range run: a lower bound
                    a.plot(xx, _num(b.get("range_tested_max_m")), "^", color=wc[w], ms=8, mfc="none")
        a.set_xlim(0, float(dx.max()))
        a.set_ylim(bottom=0)
        a.set_title(pl or method)
        a.set_xlabel("camera depth (m)")
        if i % cols == 0:
            a.set_ylabel("largest working range, range_max (m)")
        a.grid(alpha=0.3)
        a.legend(loc="upper right", fontsize=7.5, frameon=True, framealpha=0.85)
    fig.suptitle(title or f"Depth-range boundary by {criterion}, {method}: range_max with its interval "
                 "(a line of slope -1 is depth + range = const)")
    return png(fig)


def boundary_table(frows: list, *, setting: list) -> tuple[list, list]:
    """(rows, columns) of the slope test per setting and criterion, for the report's table."""
    cols = [*setting, "method", "criterion", "n_depths", "slope", "slope_lo", "slope_hi", "const_path",
            "path_max_median_m", "path_max_min_m", "path_max_max_m", "note"]
    return [{k: f.get(k, "") for k in cols} for f in frows], cols


def write_png(results_dir, out, *, criterion: str, method: str, panel_key: str | None = None):
    """The boundary figure of a finished sweep (its ``boundary.csv``) as a PNG file (the README's
    ``docs/figures/dmax-boundary.png``)."""
    from pathlib import Path

    from colorshift.errors import InputError
    from colorshift.files import atomic_write_bytes, read_csv

    d = Path(results_dir)
    if not (d / "boundary.csv").exists():
        raise InputError(f"{d} has no boundary.csv: run a sweep with [dmax] boundary = true")
    frows = read_csv(d / "boundary-fit.csv") if (d / "boundary-fit.csv").exists() else []
    fig = boundary_figure(read_csv(d / "boundary.csv"), frows, criterion=criterion, method=method,
                          panel_key=panel_key)
    if fig is None:
        raise InputError(f"{d}/boundary.csv has no crossing for {method} by {criterion}")
    return atomic_write_bytes(Path(out), fig)
