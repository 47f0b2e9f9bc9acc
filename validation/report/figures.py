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

DPI = 100                 # a 13.5 in figure is 1350 px: shown 1:1 on a 1400 px page, 8 pt text is 11 px
WIDTH_IN = 13.5           # the full page width; every figure is at most this wide
NAN = float("nan")

# Okabe & Ito (2008) colour-blind-safe palette: one colour per method across the whole report.
PALETTE = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#D55E00", "#56B4E9", "#F0E442", "#000000")
MASKED_COLOUR = "#b0b0b0"   # masked (invalid) pixels in every map, with a legend patch
THESIS_BAND = (10.3, 13.3)  # the thesis's D_max,l (m of path), shaded wherever path is an axis
THESIS_COLOUR = "#f3e6c4"

RC = {"font.size": 10, "axes.titlesize": 10, "axes.labelsize": 10, "xtick.labelsize": 9,
      "ytick.labelsize": 9, "legend.fontsize": 9, "figure.titlesize": 11, "lines.antialiased": True,
      "savefig.facecolor": "white"}


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    plt.rcParams.update(RC)
    return plt


def colours(names) -> dict:
    """A fixed colour per name, in first-seen order (call with every method of the report once)."""
    return {n: PALETTE[i % len(PALETTE)] for i, n in enumerate(dict.fromkeys(names))}


def water_colours(waters) -> dict:
    """Jerlov types from clearest to most turbid, a sequential colour map (clear = blue)."""
    plt = _plt()
    w = list(dict.fromkeys(waters))
    cmap = plt.get_cmap("viridis")
    return {x: cmap(0.15 + 0.7 * i / max(1, len(w) - 1)) for i, x in enumerate(w)}


def text_colour(rgba) -> str:
    """Black or white, whichever reads on a cell of colour ``rgba`` (relative luminance)."""
    r, g, b = (float(c) for c in rgba[:3])
    lum = 0.2126 * r + 0.7152 * g + 0.0722 * b
    return "black" if lum > 0.45 else "white"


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
    fig, ax = plt.subplots(1, 3, figsize=(WIDTH_IN, 3.4), layout="constrained")
    ax[0].imshow(u)
    ax[0].set_title("unfiltered")
    ax[1].imshow(f)
    ax[1].set_title("filtered (" + ", ".join(s.meta.get("filters", [])) + ")")
    d = f[..., 0] - u[..., 0]
    lim = max(float(np.abs(d).max()), 1e-6)
    h = ax[2].imshow(d, cmap="RdBu_r", vmin=-lim, vmax=lim)
    ax[2].set_title("red channel: filtered - unfiltered")
    fig.colorbar(h, ax=ax[2], fraction=0.05, label="display value")
    for a in ax:
        a.set_axis_off()
    return png(fig)


OBJECT_NAMES = {0: "none (water)", 1: "wall", 2: "bottom", 3: "relief"}


def _mask_patch(label="masked / no value"):
    from matplotlib.patches import Patch

    return Patch(facecolor=MASKED_COLOUR, edgecolor="0.3", label=label)


def truth_figure(s: Sample) -> bytes:
    """The true range, path and depth (m) and the object ids with a legend of the classes."""
    plt = _plt()
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    keys = [k for k in ("range", "path", "depth", "object_id") if k in s.truth]
    fig, ax = plt.subplots(1, len(keys), figsize=(WIDTH_IN, 3.0), layout="constrained", squeeze=False)
    for a, k in zip(ax[0], keys):
        z = np.asarray(s.truth[k], float)
        if k == "object_id":
            ids = sorted({int(x) for x in np.unique(z[np.isfinite(z)])})
            cmap = ListedColormap([PALETTE[i % len(PALETTE)] for i in range(max(ids, default=0) + 1)])
            a.imshow(z, cmap=cmap, vmin=-0.5, vmax=max(ids, default=0) + 0.5, interpolation="nearest")
            a.set_title("true object id")
            names = {int(k): v.get("name") or v.get("kind") for k, v in (s.meta.get("objects") or {}).items()
                     if str(k).isdigit() and isinstance(v, dict)} or OBJECT_NAMES
            names.setdefault(0, "none (water)")
            handles = [Patch(facecolor=PALETTE[i % len(PALETTE)], label=f"{i} {names.get(i, '')}")
                       for i in ids]
            a.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
        else:
            cm = plt.get_cmap("viridis").with_extremes(bad=MASKED_COLOUR)
            h = a.imshow(np.ma.masked_invalid(z), cmap=cm)
            a.set_title(f"true {k} (m)")
            fig.colorbar(h, ax=a, fraction=0.05, label="m")
        a.set_axis_off()
    return png(fig)


def _masked(m: np.ndarray, valid: np.ndarray) -> np.ndarray:
    return np.ma.masked_where(~(np.asarray(valid, bool) & np.isfinite(m)), m)


def truth_for(s: Sample, d: dict, relative_truth: str = "range") -> tuple[str, np.ndarray]:
    """The ground-truth map a method's primary map is judged against (as the sweep does): its own
    quantity (path, range) for absolute maps, the sweep's ``relative_truth`` for relative ones."""
    q = str(d.get("quantity", ""))
    key = q if q in ("path", "range") else relative_truth
    return key, np.asarray(s.truth[key if key in s.truth else "range"], float)


def aligned_map(s: Sample, m: str, relative_truth: str = "range") -> tuple[np.ndarray, str, np.ndarray, str]:
    """(prediction in m, how it was put in m, truth, truth key) of method ``m``: absolute maps as
    they are; relative ones after the signed least-squares scale and shift the metrics use."""
    from colorshift.validation.metrics import align_prediction

    d = s.methods[m]
    p = np.asarray(d["maps"][d["primary"]], float)
    key, g = truth_for(s, d, relative_truth)
    ok = np.asarray(d["valid"], bool) & np.isfinite(p) & np.isfinite(g)
    if "valid" in s.truth:
        ok &= np.asarray(s.truth["valid"], bool)
    out = np.full(p.shape, np.nan)
    if ok.sum() < 2:
        return out, "no valid pixels", g, key
    if d.get("quantity") in ("path", "range"):
        out[ok] = p[ok]
        return out, "as estimated (m)", g, key
    a, sc, sh = align_prediction(int(d.get("sense", 1)) * p[ok], g[ok], align="scale_shift")
    out[ok] = a
    return out, f"aligned ({sc:.3g} x + {sh:.3g} m)", g, key


def maps_figure(s: Sample, method_colour: dict | None = None, relative_truth: str = "range") -> bytes:
    """Per method one row: its primary map as estimated, the same in metres (aligned where
    relative) beside the ground truth on one colour scale, and the error (prediction - truth)."""
    plt = _plt()
    methods = list(s.methods)
    fig, ax = plt.subplots(len(methods), 4, figsize=(WIDTH_IN, 2.9 * len(methods)), squeeze=False,
                           layout="constrained")
    cm = plt.get_cmap("viridis").with_extremes(bad=MASKED_COLOUR)
    cd = plt.get_cmap("RdBu_r").with_extremes(bad=MASKED_COLOUR)
    for row, m in zip(ax, methods):
        d = s.methods[m]
        raw = _masked(np.asarray(d["maps"][d["primary"]], float), d["valid"])
        lo, hi = (np.percentile(raw.compressed(), [1, 99]) if raw.count() else (None, None))
        h = row[0].imshow(raw, cmap=cm, vmin=lo, vmax=hi)
        sense = "larger = farther" if d["sense"] == 1 else "larger = nearer"
        row[0].set_title(f"{m}: {d['primary']}\n({d['quantity']}, {sense})", loc="left",
                         color=(method_colour or {}).get(m, "black"))
        fig.colorbar(h, ax=row[0], fraction=0.05)
        pred, how, g, key = aligned_map(s, m, relative_truth)
        gv = np.ma.masked_invalid(g)
        vlo, vhi = (np.percentile(gv.compressed(), [1, 99]) if gv.count() else (None, None))
        row[1].imshow(np.ma.masked_invalid(pred), cmap=cm, vmin=vlo, vmax=vhi)
        row[1].set_title(f"prediction in m\n{how}", loc="left")
        h2 = row[2].imshow(gv, cmap=cm, vmin=vlo, vmax=vhi)
        row[2].set_title(f"ground truth: {key} (m)", loc="left")
        fig.colorbar(h2, ax=row[1:3], fraction=0.03, label="m")
        err = np.ma.masked_invalid(pred - g)
        lim = float(np.percentile(np.abs(err.compressed()), 99)) if err.count() else 1.0
        h3 = row[3].imshow(err, cmap=cd, vmin=-lim or -1, vmax=lim or 1)
        med = float(np.median(np.abs(err.compressed()))) if err.count() else NAN
        row[3].set_title(f"error: prediction - truth\n(median |error| {med:.2g} m)", loc="left")
        fig.colorbar(h3, ax=row[3], fraction=0.05, label="m")
        for a in row:
            a.set_axis_off()
    fig.legend(handles=[_mask_patch()], loc="outside lower left", frameon=False)
    return png(fig)


MESH_CELLS = (24, 14)      # a mesh shows shape: block medians on at most this many cells (x, y)


def decimate(z: np.ndarray, valid, cells=MESH_CELLS) -> np.ndarray:
    """Block medians of the valid values of ``z`` on at most ``cells`` (x, y) blocks; NaN where a
    block has no valid pixel."""
    z = np.where(np.asarray(valid, bool) & np.isfinite(z), z, np.nan)
    h, w = z.shape
    by, bx = max(1, math.ceil(h / cells[1])), max(1, math.ceil(w / cells[0]))
    ny, nx = math.ceil(h / by), math.ceil(w / bx)
    pad = np.full((ny * by, nx * bx), np.nan)
    pad[:h, :w] = z
    blocks = pad.reshape(ny, by, nx, bx)
    b = blocks.transpose(0, 2, 1, 3).reshape(ny, nx, by * bx)
    out = np.full((ny, nx), np.nan)
    has = np.isfinite(b).any(axis=2)
    if has.any():
        out[has] = np.nanmedian(b[has], axis=1)     # a median: a few noisy pixels are no spike
    return out


def _mesh(ax, z: np.ndarray, valid, title: str, zlabel: str = "value"):
    """Height = value, block medians (:func:`decimate`) and clipped to its 1st-99th percentile
    (the thesis likewise set outlying pixels to a nominal value); empty blocks at the lowest value."""
    h, w = z.shape
    zz = decimate(np.asarray(z, float), valid)
    if np.all(np.isnan(zz)):
        ax.set_title(title + " (no valid pixels)")
        return
    lo, hi = np.nanpercentile(zz, [1, 99])
    zz = np.clip(np.where(np.isnan(zz), lo, zz), lo, hi)
    ny, nx = zz.shape
    x, y = np.meshgrid(np.linspace(0, w, nx), np.linspace(h, 0, ny))
    ax.plot_surface(x, y, zz, cmap="viridis", linewidth=0.2, edgecolor=(0, 0, 0, 0.25), antialiased=True)
    ax.set_title(title)
    ax.view_init(elev=30, azim=-65)
    ax.set_xlabel("x (px)", labelpad=-6)
    ax.set_ylabel("y (px)", labelpad=-6)
    ax.set_zlabel(zlabel, labelpad=2)
    ax.tick_params(axis="both", labelsize=8, pad=-2)


def meshes_figure(s: Sample) -> bytes:
    """Thesis-style 3-D meshes (its Figs. 8, 14, 20): each method's primary map as height, next
    to the true nearness (-range) for comparison."""
    plt = _plt()
    methods = list(s.methods)
    n = len(methods) + 1
    cols = min(n, 4)
    rows = math.ceil(n / cols)
    fig = plt.figure(figsize=(WIDTH_IN, 3.6 * rows), layout="constrained")
    ax = fig.add_subplot(rows, cols, 1, projection="3d")
    _mesh(ax, -np.asarray(s.truth["range"], float), s.truth["valid"], "truth: -range (up = nearer)",
          "-range (m)")
    for i, m in enumerate(methods):
        d = s.methods[m]
        ax = fig.add_subplot(rows, cols, i + 2, projection="3d")
        _mesh(ax, np.asarray(d["maps"][d["primary"]], float), d["valid"],
              f"{m}: {d['primary']}\n(" + ("up = farther" if d["sense"] == 1 else "up = nearer") + ")",
              f"{d['primary']}")
    return png(fig)


CHANNELS = ("green", "blue", "red", "rgb")          # the thesis's Fig. 35 order (a)-(d)
CHANNEL_COLOURS = {"red": "#D55E00", "green": "#009E73", "blue": "#0072B2", "rgb": "#000000"}


def channels_figure(s: Sample, method: str) -> bytes | None:
    """Fig. 35 of the thesis: the per-channel maps of one method as meshes."""
    d = s.methods[method]
    have = [c for c in CHANNELS if c in d["maps"]]
    if not have:
        return None
    plt = _plt()
    fig = plt.figure(figsize=(WIDTH_IN, 3.6), layout="constrained")
    for i, c in enumerate(have):
        ax = fig.add_subplot(1, len(have), i + 1, projection="3d")
        _mesh(ax, np.asarray(d["maps"][c], float), d["valid"], f"({'abcd'[i]}) {method}: {c}", c)
    return png(fig)


# The result-table and D_max figures live in table_figures.py (one job each); imported last, once
# every shared helper above exists, so that ``figures.X`` keeps working for all of them.
from colorshift.validation.report.table_figures import *  # noqa: E402,F401,F403
from colorshift.validation.report.table_figures import _num, _setting_label  # noqa: E402,F401
