"""Figures of a sweep's result tables for :mod:`colorshift.validation.report`: metric heat maps, error
against path with the fit D_max is read from, per-channel Spearman, and D_max as a matrix, as bars
per water type and as the depth-range working boundary. Plain rows in, PNG bytes out; the sample
figures and the shared style (palette, sizes) are in :mod:`colorshift.validation.report.figures`,
which re-exports everything here.
"""

from __future__ import annotations

import math

import numpy as np

from colorshift.validation.report.figures import (CHANNEL_COLOURS, NAN, PALETTE, THESIS_BAND, THESIS_COLOUR,
                                                  WIDTH_IN, _plt, png, text_colour, water_colours)

# --- from the results table -------------------------------------------------------------------

def _num(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return NAN


def _setting_label(row: dict, keys) -> str:
    return ", ".join(f"{k} {row[k]}" for k in keys) if keys else "all"


def _short(label: str) -> str:
    return "" if label == "all" else label


def heatmap_figure(rows: list, *, method: str, metric: str, panel_keys, water_key: str = "water",
                   cmap: str = "viridis", vmin=None, vmax=None) -> bytes | None:
    """``metric`` over depth x range: one panel per water type (columns) and setting (rows);
    cells without a case are blank (grey) with no number; each number in a colour that reads on
    its cell."""
    rows = [r for r in rows if r["method"] == method]
    if not rows:
        return None
    waters = list(dict.fromkeys(r.get(water_key, "") for r in rows))
    panels = list(dict.fromkeys(_setting_label(r, panel_keys) for r in rows))
    depths = sorted({_num(r["depth_m"]) for r in rows})
    ranges = sorted({_num(r["range_m"]) for r in rows})
    plt = _plt()
    cols = len(waters)
    fig, ax = plt.subplots(len(panels), cols,
                           figsize=(min(WIDTH_IN, 2.4 * cols + 2.2), 0.35 * len(depths) * len(panels) + 1.4
                                    + 0.5 * len(panels)),
                           squeeze=False, layout="constrained")
    vals = np.array([_num(r[metric]) for r in rows])
    finite = vals[np.isfinite(vals)]
    lo = vmin if vmin is not None else (float(finite.min()) if finite.size else 0.0)
    hi = vmax if vmax is not None else (float(finite.max()) if finite.size else 1.0)
    cm = plt.get_cmap(cmap).with_extremes(bad="#eeeeee")
    norm = plt.Normalize(lo, hi if hi > lo else lo + 1)
    h = None
    for i, pl in enumerate(panels):
        for j, w in enumerate(waters):
            cells: dict = {}
            for r in rows:
                if r.get(water_key, "") == w and _setting_label(r, panel_keys) == pl:
                    cells.setdefault((depths.index(_num(r["depth_m"])), ranges.index(_num(r["range_m"]))),
                                     []).append(_num(r[metric]))
            grid = np.full((len(depths), len(ranges)), np.nan)
            for (y, x), v in cells.items():
                v = [q for q in v if math.isfinite(q)]
                grid[y, x] = float(np.median(v)) if v else np.nan
            a = ax[i, j]
            h = a.imshow(np.ma.masked_invalid(grid), origin="lower", cmap=cm, norm=norm, aspect="auto")
            a.set_xticks(range(len(ranges)), [f"{x:g}" for x in ranges])
            a.set_yticks(range(len(depths)), [f"{x:g}" for x in depths])
            if i == len(panels) - 1:
                a.set_xlabel("range (m)")
            if j == 0:
                a.set_ylabel((_short(pl) + "\n" if _short(pl) else "") + "depth (m)")
            if i == 0:
                a.set_title(f"Jerlov {w}" if w else "")
            for (y, x), v in np.ndenumerate(grid):
                if (y, x) not in cells:
                    continue
                txt = "n/a" if np.isnan(v) else f"{v:.2f}"
                col = "black" if np.isnan(v) else text_colour(cm(norm(v)))
                a.text(x, y, txt, ha="center", va="center", fontsize=8, color=col)
    fig.suptitle(f"{method}: {metric} over depth x range (grey: no case; n/a: case without a value)")
    if h is not None:
        fig.colorbar(h, ax=ax, fraction=0.03, label=metric)
    return png(fig)


def _quantiles(p: np.ndarray, v: np.ndarray):
    up = np.unique(p)
    q = np.full((len(up), 3), np.nan)
    for k, x in enumerate(up):
        vv = v[(p == x) & np.isfinite(v)]
        if vv.size:
            q[k] = np.percentile(vv, [25, 50, 75])
    return up, q


def _positive(x) -> bool:
    """A finite value > 0 (what a log axis can show; an infinite resolution cannot)."""
    v = _num(x)
    return math.isfinite(v) and v > 0


def path_figure(rows: list, dmax_rows: list, *, method: str, metric: str, criterion: str,
                panel_keys, water_key: str = "water", log: bool = False, path_key: str = "depth_plus_range_m",
                threshold: float | None = None, aggregate: str = "median", fit: str = "isotonic",
                method_colour: str | None = None) -> bytes | None:
    """``metric`` against total path, one colour per water type: the cases (dots), their median
    per path (line) with the interquartile band, the fit the D_max is read from (thick step
    line), the D_max (dashed, vertical) and the criterion's threshold (dotted)."""
    from colorshift.validation import dmax as dm

    rows = [r for r in rows if r["method"] == method]
    if not rows or not any(path_key in r for r in rows):
        return None
    panels = list(dict.fromkeys(_setting_label(r, panel_keys) for r in rows))
    waters = list(dict.fromkeys(r.get(water_key, "") for r in rows))
    wc = water_colours(waters)
    try:
        crit = dm.criterion(criterion)
    except Exception:
        crit = None
    plt = _plt()
    cols = min(len(panels), 4)
    nrow = math.ceil(len(panels) / cols)
    fig, ax = plt.subplots(nrow, cols, figsize=(WIDTH_IN, 3.4 * nrow + 0.8), squeeze=False,
                           layout="constrained", sharey=True)
    for a in ax.flat[len(panels):]:
        a.set_visible(False)
    for i, pl in enumerate(panels):
        a = ax.flat[i]
        for w in waters:
            sel = [r for r in rows if r.get(water_key, "") == w and _setting_label(r, panel_keys) == pl]
            if not sel:
                continue
            p = np.array([_num(r.get(path_key)) for r in sel])
            v = np.array([_num(r.get(metric)) for r in sel])
            if log:
                v = np.where(np.isfinite(v) & (v > 0), v, np.nan)
            c = wc[w]
            a.plot(p, v, "o", ms=3.5, color=c, alpha=0.45, mec="none")
            up, q = _quantiles(p, v)
            a.fill_between(up, q[:, 0], q[:, 2], color=c, alpha=0.18, lw=0)
            a.plot(up, q[:, 1], "-", color=c, lw=1.2, label=f"Jerlov {w}" if w else "cases")
            if crit is not None and fit == "isotonic" and np.isfinite(p).all() and p.size:
                raw_v = np.array([_num(r.get(crit.metric)) for r in sel])
                try:
                    paths, comb, counts = dm._combine(p, raw_v, crit, aggregate)
                    fitted = dm.isotonic_median(comb, counts, increasing=crit.direction == "at_most")
                    fitted = np.where(np.isfinite(fitted), fitted, np.nan)
                    if log:
                        fitted = np.where(fitted > 0, fitted, np.nan)
                    a.plot(paths, fitted, "s-", color=c, lw=2.6, ms=5, alpha=0.8)
                except Exception:
                    pass
            for d in dmax_rows:
                if d["method"] == method and d["criterion"] == criterion and d.get(water_key, "") == w \
                        and _setting_label(d, panel_keys) == pl:
                    dmx = _num(d["d_max_m"])
                    if math.isfinite(dmx):
                        a.axvline(dmx, color=c, ls="--", lw=1.2)
        if log and not any(_positive(r.get(metric)) for r in rows if _setting_label(r, panel_keys) == pl):
            a.text(0.5, 0.5, f"no positive {metric}\n(0 = no noise)", transform=a.transAxes,
                   ha="center", va="center")
        if threshold is not None:
            a.axhline(threshold, color="k", ls=":", lw=1.2)
        a.axvspan(*THESIS_BAND, color=THESIS_COLOUR, zorder=0)
        # What this panel draws decides: a panel with no finite value > 0 cannot be log-scaled.
        drawn = [np.asarray(ln.get_ydata(), dtype=float) for ln in a.get_lines()]
        if log and any(np.any(np.isfinite(y) & (y > 0)) for y in drawn if y.size > 2):
            a.set_yscale("log")
        a.set_xlabel(f"{path_key} (m)")
        if i % cols == 0:
            a.set_ylabel(metric)
        a.set_title(_short(pl) or method, color=method_colour or "black")
        a.grid(alpha=0.3)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [Line2D([], [], color=wc[w], lw=1.2, marker="o", ms=4, label=f"Jerlov {w}" if w else "cases")
               for w in waters]
    handles += [Patch(facecolor="0.5", alpha=0.3, label="25-75 % of cases"),
                Line2D([], [], color="0.3", lw=2.6, marker="s", ms=5, label=f"{fit} fit (D_max read here)"),
                Line2D([], [], color="0.3", ls="--", label="D_max"),
                Line2D([], [], color="k", ls=":", label=f"threshold {threshold:g}" if threshold is not None
                       else "threshold"),
                Patch(facecolor=THESIS_COLOUR, label="thesis D_max,l 10.3-13.3 m")]
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 6), frameon=False)
    fig.suptitle(f"{method}: {metric} against path (D_max by {criterion})")
    return png(fig)


def channel_path_figure(rows: list, *, method: str, path_key: str = "depth_plus_range_m") -> bytes | None:
    """Spearman of each of this method's per-channel maps against path (the quantitative side of
    Fig. 35); only the maps this method returned, each in its channel's colour."""
    rows = [r for r in rows if r["method"] == method]
    cols = sorted({k for r in rows for k, v in r.items() if k.startswith("spearman_map_")
                   and isinstance(v, float) and math.isfinite(v)})
    if not rows or not cols:
        return None
    plt = _plt()
    fig, a = plt.subplots(figsize=(8.0, 3.8), layout="constrained")
    extra = iter(PALETTE[3:])
    for c in cols:
        p = np.array([_num(r.get(path_key)) for r in rows])
        v = np.array([_num(r.get(c)) for r in rows])
        up, q = _quantiles(p, v)
        name = c[len("spearman_map_"):]
        colour = CHANNEL_COLOURS.get(name) or next(extra, "0.4")
        a.fill_between(up, q[:, 0], q[:, 2], color=colour, alpha=0.15, lw=0)
        a.plot(up, q[:, 1], "-o", ms=4, label=name, color=colour)
    a.axhline(0, color="0.5", lw=0.8)
    a.axvspan(*THESIS_BAND, color=THESIS_COLOUR, zorder=0)
    a.set_xlabel(f"{path_key} (m)")
    a.set_ylabel("Spearman (median, 25-75 % band)")
    a.set_title(f"{method}: per-map rank correlation with true distance")
    fig.legend(loc="outside right upper", frameon=False)
    a.grid(alpha=0.3)
    return png(fig)


# --- D_max ------------------------------------------------------------------------------------

def interval_columns(dmax_rows: list) -> tuple[str, str] | None:
    """The (low, high) columns of a D_max interval in ``dmax.csv`` where it has them (any pair of
    names starting with d_max/dmax and ending in lo/low/lower and hi/high/upper, ``_m`` allowed)."""
    keys = list(dict.fromkeys(k for r in dmax_rows for k in r))
    import re

    def find(ends):
        for k in keys:
            base = k[:-2] if k.endswith("_m") else k
            if re.match(r"^d_?max", base) and re.search(rf"[_-]({ends})$", base):
                return k
        return None

    lo, hi = find("lo|low|lower|ci_lo|ci_low"), find("hi|high|upper|ci_hi|ci_high")
    return (lo, hi) if lo and hi else None


def dmax_value(d: dict) -> tuple[float, str]:
    """(number to plot, words) of one dmax.csv row: the D_max where crossed; the longest path
    tested (a lower bound) where not reached; the shortest (an upper bound) where it fails
    everywhere; the bracketing paths (no number to plot) where crossed but not interpolable."""
    out = str(d.get("outcome", ""))
    v = _num(d.get("d_max_m"))
    if math.isfinite(v):
        return v, f"{v:.1f}"
    if out == "not-reached":
        p = _num(d.get("path_max_m"))
        return p, f"> {p:g}"
    if out == "fails-everywhere":
        p = _num(d.get("path_min_m"))
        return p, f"< {p:g}"
    a, b = _num(d.get("path_pass_m")), _num(d.get("path_fail_m"))
    if math.isfinite(a) and math.isfinite(b):       # crossed between two paths, not interpolable
        return NAN, f"{a:g}-{b:g}"
    return NAN, "n/a"


def dmax_matrix_figure(dmax_rows: list, *, criterion: str, row_key: str, col_key: str,
                       method: str | None = None, title: str = "") -> bytes | None:
    """D_max (m of path) as a matrix: ``row_key`` values down, ``col_key`` values across (e.g.
    pipeline x water type), the number (and interval where dmax.csv has one) in every cell."""
    sel = [d for d in dmax_rows if d.get("criterion") == criterion and (method is None or d["method"] == method)]
    if not sel:
        return None
    rk = list(dict.fromkeys(str(d.get(row_key, "")) for d in sel))
    ck = list(dict.fromkeys(str(d.get(col_key, "")) for d in sel))
    iv = interval_columns(sel)
    grid = np.full((len(rk), len(ck)), np.nan)
    text = [["" for _ in ck] for _ in rk]
    for d in sel:
        i, j = rk.index(str(d.get(row_key, ""))), ck.index(str(d.get(col_key, "")))
        v, t = dmax_value(d)
        grid[i, j] = v
        if iv and math.isfinite(_num(d.get(iv[0]))) and math.isfinite(_num(d.get(iv[1]))):
            t += f"\n[{_num(d[iv[0]]):.1f}, {_num(d[iv[1]]):.1f}]"
        text[i][j] = t
    plt = _plt()
    fig, a = plt.subplots(figsize=(min(WIDTH_IN, 1.3 * len(ck) + 3.2), 0.62 * len(rk) + 1.6),
                          layout="constrained")
    cm = plt.get_cmap("cividis").with_extremes(bad="#eeeeee")
    fin = grid[np.isfinite(grid)]
    norm = plt.Normalize(float(fin.min()) if fin.size else 0, float(fin.max()) if fin.size and
                         fin.max() > fin.min() else (float(fin.min()) + 1 if fin.size else 1))
    h = a.imshow(np.ma.masked_invalid(grid), cmap=cm, norm=norm, aspect="auto")
    for (i, j), v in np.ndenumerate(grid):
        a.text(j, i, text[i][j], ha="center", va="center", fontsize=9,
               color="black" if np.isnan(v) else text_colour(cm(norm(v))))
    a.set_xticks(range(len(ck)), [f"Jerlov {c}" if col_key == "water" else c for c in ck])
    a.set_yticks(range(len(rk)), rk)
    a.set_xlabel(col_key)
    a.set_ylabel(row_key)
    a.set_title(title or f"D_max (m of path) by {criterion}" + (f", {method}" if method else ""))
    fig.colorbar(h, ax=a, fraction=0.04, label="D_max (m)")
    return png(fig)


def dmax_bars_figure(dmax_rows: list, *, criterion: str, group_key: str, bar_key: str,
                     bar_colours: dict, method: str | None = None, title: str = "") -> bytes | None:
    """D_max per ``group_key`` (water type), one bar per ``bar_key`` (pipeline or method), with
    the interval as error bars where dmax.csv has one; a hatched bar ending in an arrow where
    D_max was not reached (the bar is a lower bound), a hatched stub where it fails everywhere."""
    sel = [d for d in dmax_rows if d.get("criterion") == criterion and (method is None or d["method"] == method)]
    if not sel:
        return None
    groups = list(dict.fromkeys(str(d.get(group_key, "")) for d in sel))
    bars = list(dict.fromkeys(str(d.get(bar_key, "")) for d in sel))
    iv = interval_columns(sel)
    plt = _plt()
    fig, a = plt.subplots(figsize=(min(WIDTH_IN, 1.6 * len(groups) * max(1, len(bars) / 3) + 3.5), 4.0),
                          layout="constrained")
    width = 0.8 / max(1, len(bars))
    for b_i, b in enumerate(bars):
        for g_i, g in enumerate(groups):
            ds = [d for d in sel if str(d.get(group_key, "")) == g and str(d.get(bar_key, "")) == b]
            if not ds:
                continue
            d = ds[0]
            v, _ = dmax_value(d)
            if not math.isfinite(v):
                continue
            x = g_i - 0.4 + width * (b_i + 0.5)
            out = str(d.get("outcome", ""))
            bound = out in ("not-reached", "fails-everywhere")
            a.bar(x, v, width * 0.92, color=bar_colours.get(b, "0.5"), alpha=0.45 if bound else 1.0,
                  hatch="//" if bound else None, edgecolor="0.2", lw=0.6)
            if out == "not-reached":
                a.annotate("", (x, v * 1.08), (x, v), arrowprops=dict(arrowstyle="->", color="0.2"))
            if iv:
                lo, hi = _num(d.get(iv[0])), _num(d.get(iv[1]))
                if math.isfinite(lo) and math.isfinite(hi):
                    a.errorbar(x, v, yerr=[[max(0.0, v - lo)], [max(0.0, hi - v)]], color="k", capsize=3, lw=1)
    from matplotlib.patches import Patch

    a.axhspan(*THESIS_BAND, color=THESIS_COLOUR, zorder=0)
    a.set_xticks(range(len(groups)), [f"Jerlov {g}" if group_key == "water" else g for g in groups])
    a.set_ylabel("D_max (m of path)")
    a.set_xlim(-0.5, len(groups) - 0.5)
    a.grid(axis="y", alpha=0.3)
    handles = [Patch(facecolor=bar_colours.get(b, "0.5"), edgecolor="0.2", label=b) for b in bars]
    handles += [Patch(facecolor="white", edgecolor="0.2", hatch="//", label="bound only (not reached / fails everywhere)"),
                Patch(facecolor=THESIS_COLOUR, label="thesis D_max,l 10.3-13.3 m")]
    fig.legend(handles=handles, loc="outside right upper", frameon=False)
    a.set_title(title or (f"D_max by {criterion}" + (f", {method}" if method else "")
                          + ("" if iv else " (no interval computed)")))
    return png(fig)


def boundary_figure(dmax_rows: list, rows: list, *, criterion: str, panel_key: str | None,
                    method: str | None = None, water_key: str = "water") -> bytes | None:
    """The depth-range working boundary: in each panel (a pipeline) one line per water type,
    depth + range = D_max, below which the criterion holds; the tested (depth, range) grid as
    grey dots."""
    sel = [d for d in dmax_rows if d.get("criterion") == criterion and (method is None or d["method"] == method)]
    if not sel or not rows:
        return None
    panels = list(dict.fromkeys(str(d.get(panel_key, "")) for d in sel)) if panel_key else [""]
    waters = list(dict.fromkeys(str(d.get(water_key, "")) for d in sel))
    wc = water_colours(waters)
    depths = np.array(sorted({_num(r.get("depth_m")) for r in rows}))
    ranges = np.array(sorted({_num(r.get("range_m")) for r in rows}))
    if not (np.isfinite(depths).all() and np.isfinite(ranges).all()) or not depths.size:
        return None
    plt = _plt()
    cols = min(len(panels), 4)
    nrow = math.ceil(len(panels) / cols)
    fig, ax = plt.subplots(nrow, cols, figsize=(WIDTH_IN, 3.3 * nrow + 0.7), squeeze=False,
                           layout="constrained", sharex=True, sharey=True)
    for a in ax.flat[len(panels):]:
        a.set_visible(False)
    rr, dd = np.meshgrid(ranges, depths)
    r_hi = float(ranges.max()) * 1.05
    for i, pl in enumerate(panels):
        a = ax.flat[i]
        a.plot(rr.ravel(), dd.ravel(), "o", color="0.6", ms=3)
        for w in waters:
            ds = [d for d in sel if str(d.get(water_key, "")) == w and (not panel_key or str(d.get(panel_key, "")) == pl)]
            if not ds:
                continue
            v, t = dmax_value(ds[0])
            if not math.isfinite(v):
                continue
            x = np.linspace(0, r_hi, 50)
            y = v - x
            ls = "-" if math.isfinite(_num(ds[0].get("d_max_m"))) else ":"
            a.plot(x, y, ls, color=wc[w], lw=2, label=f"Jerlov {w}: {t} m")
        a.set_xlim(0, r_hi)
        a.set_ylim(0, float(depths.max()) * 1.08)
        a.set_title(pl or "all")
        a.set_xlabel("range (m)")
        if i % cols == 0:
            a.set_ylabel("camera depth (m)")
        a.legend(loc="upper right", fontsize=8, frameon=True, framealpha=0.8)
        a.grid(alpha=0.3)
    fig.suptitle(f"Working boundary by {criterion}" + (f", {method}" if method else "")
                 + ": below each line, depth + range < D_max (dotted: bound only); grey dots: cases run")
    return png(fig)
