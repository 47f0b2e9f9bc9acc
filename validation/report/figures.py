"""Figures for :mod:`colorshift.validation.report` (matplotlib, Agg backend, returned as PNG bytes).

Every function takes plain data (a :class:`Sample` loaded from ``samples/*.npz``, or result rows
as dicts of floats and strings) and returns PNG bytes; none writes files.
"""

from __future__ import annotations

import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

DPI = 80
NAN = float("nan")


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight")
    _plt().close(fig)
    return buf.getvalue()


@dataclass(frozen=True, eq=False)
class Sample:
    """One saved case: its processed pair, linear pair, truth maps and every method's maps."""

    case_id: str
    values: dict
    meta: dict
    unfiltered: np.ndarray
    filtered: np.ndarray
    truth: dict
    methods: dict            # method -> {"primary", "sense", "quantity", "maps": {name: map}, "valid"}

    @property
    def title(self) -> str:
        v = self.values
        return (f"{v.get('water')} water, depth {v.get('depth_m')} m, range {v.get('range_m')} m, "
                f"ISP {v.get('isp')}, filter {v.get('filter')}")


def load_sample(path) -> Sample:
    with np.load(Path(path), allow_pickle=False) as z:
        info = json.loads(bytes(z["info_json"]).decode())
        truth = {k.split("__", 1)[1]: z[k] for k in z.files if k.startswith("truth__")}
        methods = {}
        for m, d in info["methods"].items():
            methods[m] = {**d, "valid": z[f"valid__{m}"],
                          "maps": {name: z[f"map__{m}__{name}"] for name in d["maps"]}}
        return Sample(case_id=info["case_id"], values=info["values"], meta=info["meta"],
                      unfiltered=z["unfiltered"], filtered=z["filtered"], truth=truth, methods=methods)


def display_rgb(pixels: np.ndarray, image_meta: dict) -> np.ndarray:
    """An encoded image for the screen: integer pixels to [0, 1]; linear data through sRGB,
    scaled so that its 99th percentile is white."""
    from colorshift.sim.camera.isp import srgb_encode

    bits = int(image_meta.get("bit_depth", 8))
    x = np.asarray(pixels, float) / (2**bits - 1)
    if image_meta.get("encoding") == "linear":
        top = np.percentile(x, 99) or 1.0
        x = srgb_encode(np.clip(x / top, 0, 1))
    return np.clip(x, 0, 1)


def pair_figure(s: Sample) -> bytes:
    plt = _plt()
    im = s.meta.get("images", {})
    u = display_rgb(s.unfiltered, im.get("unfiltered", {}))
    f = display_rgb(s.filtered, im.get("filtered", {}))
    fig, ax = plt.subplots(1, 3, figsize=(12, 2.8))
    ax[0].imshow(u)
    ax[0].set_title("unfiltered")
    ax[1].imshow(f)
    ax[1].set_title("filtered (" + ", ".join(s.meta.get("filters", [])) + ")")
    d = f[..., 0] - u[..., 0]
    lim = max(float(np.abs(d).max()), 1e-6)
    h = ax[2].imshow(d, cmap="RdBu_r", vmin=-lim, vmax=lim)
    ax[2].set_title("difference, red: filtered - unfiltered")
    fig.colorbar(h, ax=ax[2], fraction=0.03)
    for a in ax:
        a.set_axis_off()
    return png(fig)


def truth_figure(s: Sample) -> bytes:
    plt = _plt()
    keys = [k for k in ("range", "path", "depth", "object_id") if k in s.truth]
    fig, ax = plt.subplots(1, len(keys), figsize=(3.4 * len(keys), 2.4))
    ax = np.atleast_1d(ax)
    units = {"range": "m", "path": "m", "depth": "m", "object_id": "0 none 1 wall 2 bottom 3 relief"}
    for a, k in zip(ax, keys):
        h = a.imshow(np.asarray(s.truth[k], float), cmap="viridis" if k != "object_id" else "tab10",
                     vmin=0 if k == "object_id" else None, vmax=9 if k == "object_id" else None)
        a.set_title(f"true {k} ({units[k]})", fontsize=9)
        a.set_axis_off()
        fig.colorbar(h, ax=a, fraction=0.04)
    return png(fig)


def _masked(m: np.ndarray, valid: np.ndarray) -> np.ndarray:
    return np.ma.masked_where(~(np.asarray(valid, bool) & np.isfinite(m)), m)


def maps_figure(s: Sample) -> bytes:
    plt = _plt()
    methods = list(s.methods)
    fig, ax = plt.subplots(1, len(methods), figsize=(3.6 * len(methods), 2.5), squeeze=False)
    for a, m in zip(ax[0], methods):
        d = s.methods[m]
        mp = _masked(np.asarray(d["maps"][d["primary"]], float), d["valid"])
        # Colours span the 1st-99th percentile: a few outlying pixels must not flatten the map.
        lo, hi = (np.percentile(mp.compressed(), [1, 99]) if mp.count() else (None, None))
        h = a.imshow(mp, cmap="viridis", vmin=lo, vmax=hi)
        sense = "larger = farther" if d["sense"] == 1 else "larger = nearer"
        a.set_title(f"{m}: {d['primary']} ({d['quantity']}, {sense})", fontsize=8)
        a.set_axis_off()
        fig.colorbar(h, ax=a, fraction=0.04)
    return png(fig)


def _mesh(ax, z: np.ndarray, valid, title: str):
    """Height = value, clipped to its 1st-99th percentile (the thesis likewise set outlying
    pixels to a nominal value); invalid pixels at the lowest value."""
    h, w = z.shape
    zz = np.where(np.asarray(valid, bool) & np.isfinite(z), z, np.nan)
    if np.all(np.isnan(zz)):
        ax.set_title(title + " (no valid pixels)", fontsize=8)
        return
    lo, hi = np.nanpercentile(zz, [1, 99])
    zz = np.clip(np.where(np.isnan(zz), lo, zz), lo, hi)
    x, y = np.meshgrid(np.arange(w), np.arange(h)[::-1])
    ax.plot_surface(x, y, zz, cmap="viridis", linewidth=0.1, edgecolor=(0, 0, 0, 0.3),
                    antialiased=False, rstride=max(1, math.ceil(h / 30)), cstride=max(1, math.ceil(w / 50)))
    ax.set_title(title, fontsize=8)
    ax.view_init(elev=35, azim=-70)
    ax.set_xticks([])
    ax.set_yticks([])


def meshes_figure(s: Sample) -> bytes:
    """Thesis-style 3-D meshes (its Figs. 8, 14, 20): each method's primary map as height, next
    to the true nearness (-range) for comparison."""
    plt = _plt()
    methods = list(s.methods)
    n = len(methods) + 1
    fig = plt.figure(figsize=(3.6 * n, 3.2))
    ax = fig.add_subplot(1, n, 1, projection="3d")
    _mesh(ax, -np.asarray(s.truth["range"], float), s.truth["valid"], "truth: -range (up = nearer)")
    for i, m in enumerate(methods):
        d = s.methods[m]
        ax = fig.add_subplot(1, n, i + 2, projection="3d")
        _mesh(ax, np.asarray(d["maps"][d["primary"]], float), d["valid"],
              f"{m}: {d['primary']} (" + ("up = farther" if d["sense"] == 1 else "up = nearer") + ")")
    return png(fig)


CHANNELS = ("green", "blue", "red", "rgb")          # the thesis's Fig. 35 order (a)-(d)


def channels_figure(s: Sample, method: str) -> bytes | None:
    """Fig. 35 of the thesis: the per-channel maps of one method as meshes."""
    d = s.methods[method]
    have = [c for c in CHANNELS if c in d["maps"]]
    if not have:
        return None
    plt = _plt()
    fig = plt.figure(figsize=(3.6 * len(have), 3.2))
    for i, c in enumerate(have):
        ax = fig.add_subplot(1, len(have), i + 1, projection="3d")
        _mesh(ax, np.asarray(d["maps"][c], float), d["valid"], f"({'abcd'[i]}) {method}: {c}")
    return png(fig)


# --- from the results table -------------------------------------------------------------------

def _num(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return NAN


def _setting_label(row: dict, keys) -> str:
    return ", ".join(f"{k} {row[k]}" for k in keys) if keys else "all"


def heatmap_figure(rows: list, *, method: str, metric: str, panel_keys, water_key: str = "water",
                   cmap: str = "viridis", vmin=None, vmax=None) -> bytes | None:
    """``metric`` over depth x range: one panel per water type (columns) and setting (rows)."""
    rows = [r for r in rows if r["method"] == method]
    if not rows:
        return None
    waters = list(dict.fromkeys(r.get(water_key, "") for r in rows))
    panels = list(dict.fromkeys(_setting_label(r, panel_keys) for r in rows))
    depths = sorted({_num(r["depth_m"]) for r in rows})
    ranges = sorted({_num(r["range_m"]) for r in rows})
    plt = _plt()
    fig, ax = plt.subplots(len(panels), len(waters), figsize=(2.6 * len(waters) + 1, 2.2 * len(panels)),
                           squeeze=False)
    vals = np.array([_num(r[metric]) for r in rows])
    finite = vals[np.isfinite(vals)]
    lo = vmin if vmin is not None else (float(finite.min()) if finite.size else 0.0)
    hi = vmax if vmax is not None else (float(finite.max()) if finite.size else 1.0)
    h = None
    for i, pl in enumerate(panels):
        for j, w in enumerate(waters):
            grid = np.full((len(depths), len(ranges)), np.nan)
            for r in rows:
                if r.get(water_key, "") == w and _setting_label(r, panel_keys) == pl:
                    grid[depths.index(_num(r["depth_m"])), ranges.index(_num(r["range_m"]))] = _num(r[metric])
            a = ax[i, j]
            h = a.imshow(np.ma.masked_invalid(grid), origin="lower", cmap=cmap, vmin=lo, vmax=hi,
                         aspect="auto")
            a.set_xticks(range(len(ranges)), [f"{x:g}" for x in ranges], fontsize=7)
            a.set_yticks(range(len(depths)), [f"{x:g}" for x in depths], fontsize=7)
            if i == len(panels) - 1:
                a.set_xlabel("range (m)", fontsize=8)
            if j == 0:
                a.set_ylabel(f"{pl}\ndepth (m)", fontsize=7)
            if i == 0:
                a.set_title(f"Jerlov {w}" if w else "", fontsize=9)
            for (y, x), v in np.ndenumerate(grid):
                a.text(x, y, "nan" if np.isnan(v) else f"{v:.2f}", ha="center", va="center", fontsize=6,
                       color="k", bbox=dict(boxstyle="round,pad=0.1", fc="w", ec="none", alpha=0.5))
    fig.suptitle(f"{method}: {metric} over depth x range", fontsize=10, y=1.02)
    if h is not None:
        fig.colorbar(h, ax=ax, fraction=0.02)
    return png(fig)


def path_figure(rows: list, dmax_rows: list, *, method: str, metric: str, criterion: str,
                panel_keys, water_key: str = "water", log: bool = False, path_key: str = "depth_plus_range_m",
                threshold: float | None = None) -> bytes | None:
    """``metric`` against total path, one line per water type, D_max marked (dashed) and the
    criterion's threshold (dotted)."""
    rows = [r for r in rows if r["method"] == method]
    if not rows:
        return None
    panels = list(dict.fromkeys(_setting_label(r, panel_keys) for r in rows))
    waters = list(dict.fromkeys(r.get(water_key, "") for r in rows))
    plt = _plt()
    fig, ax = plt.subplots(1, len(panels), figsize=(4.0 * len(panels), 3.0), squeeze=False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, pl in enumerate(panels):
        a = ax[0, i]
        for j, w in enumerate(waters):
            sel = [r for r in rows if r.get(water_key, "") == w and _setting_label(r, panel_keys) == pl]
            p = np.array([_num(r[path_key]) for r in sel])
            v = np.array([_num(r[metric]) for r in sel])
            if log:
                v = np.where(v > 0, v, np.nan)
            order = np.argsort(p)
            c = colours[j % len(colours)]
            a.plot(p[order], v[order], "o", ms=3, color=c, alpha=0.6, label=f"{w}")
            # median per path
            up = np.unique(p)
            med = [np.nanmedian(v[p == x]) if np.isfinite(v[p == x]).any() else np.nan for x in up]
            a.plot(up, med, "-", color=c, lw=1)
            for d in dmax_rows:
                if d["method"] == method and d["criterion"] == criterion and d.get(water_key, "") == w \
                        and _setting_label(d, panel_keys) == pl:
                    dm = _num(d["d_max_m"])
                    if math.isfinite(dm):
                        a.axvline(dm, color=c, ls="--", lw=1)
        if log and not any(_num(r[metric]) > 0 for r in rows if _setting_label(r, panel_keys) == pl):
            a.text(0.5, 0.5, f"no positive {metric}\n(0 = no noise)", transform=a.transAxes,
                   ha="center", va="center", fontsize=8)
        if threshold is not None:
            a.axhline(threshold, color="k", ls=":", lw=1)
        a.axvspan(10.3, 13.3, color="0.85", zorder=0, label="thesis D_max,l 10.3-13.3 m")
        if log:
            a.set_yscale("log")
        a.set_xlabel(f"{path_key} (m)", fontsize=8)
        a.set_ylabel(metric, fontsize=8)
        a.set_title(pl, fontsize=8)
        if i == 0:
            a.legend(fontsize=6)
    fig.suptitle(f"{method}: {metric} against path (dashed: D_max by {criterion})", fontsize=10, y=1.03)
    return png(fig)


def channel_path_figure(rows: list, *, method: str, path_key: str = "depth_plus_range_m") -> bytes | None:
    """Spearman of each per-channel map against path (the quantitative side of Fig. 35)."""
    rows = [r for r in rows if r["method"] == method]
    cols = sorted({k for r in rows for k in r if k.startswith("spearman_map_")})
    if not rows or not cols:
        return None
    plt = _plt()
    fig, a = plt.subplots(figsize=(5.5, 3.2))
    for c in cols:
        p = np.array([_num(r[path_key]) for r in rows])
        v = np.array([_num(r.get(c)) for r in rows])
        up = np.unique(p)
        med = [np.nanmedian(v[p == x]) if np.isfinite(v[p == x]).any() else np.nan for x in up]
        name = c[len("spearman_map_"):]
        colour = {"red": "tab:red", "green": "tab:green", "blue": "tab:blue", "rgb": "k"}.get(name)
        a.plot(up, med, "-o", ms=3, label=name, color=colour)
    a.axhline(0, color="0.5", lw=0.8)
    a.axvspan(10.3, 13.3, color="0.85", zorder=0)
    a.set_xlabel(f"{path_key} (m)")
    a.set_ylabel("Spearman (median over cases)")
    a.set_title(f"{method}: per-map rank correlation with true distance", fontsize=9)
    a.legend(fontsize=7)
    return png(fig)
