"""The thesis's figures: 3-D meshes of a distance map, straight on and rotated, as PNG.

The MATLAB appendix draws ``mesh(fliplr(map))`` with ``shading interp``, axes
``[0, W, 0, H, zmin, zmax]``, labels 'x (pixel)', 'y (pixel)', 'z (mm)', a colour bar, and
either ``view(180, 90)`` (straight on: from above, x to the left, so the fliplr'd map reads like
the image) or ``view(150, 70)`` (rotated to show depth). MATLAB's azimuth is measured from the
-y axis, matplotlib's from +x, so ``azim = az - 90``. MATLAB's default colour map (parula) is
not in matplotlib; viridis, which it resembles (dark blue low, yellow high), stands in. Large
maps are decimated to at most ``max_grid`` nodes a side for drawing (the appendix draws every
pixel; at 1920 x 1080 the lines merge anyway).

matplotlib is imported only when a figure is drawn, with the non-interactive Agg backend.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from colorshift.errors import InputError, check_choice

VIEWS = {"straight": (180.0, 90.0), "rotated": (150.0, 70.0)}   # MATLAB view(az, el)


def _decimate(z: np.ndarray, max_grid: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    h, w = z.shape
    sy = max(1, int(np.ceil(h / max_grid)))
    sx = max(1, int(np.ceil(w / max_grid)))
    rows = np.arange(0, h, sy)
    cols = np.arange(0, w, sx)
    return rows, cols, z[np.ix_(rows, cols)]


def mesh_png(values, path, *, view: str = "rotated", limits=None, title: str = "",
             zlabel: str = "z (mm)", max_grid: int = 160, dpi: int = 100) -> Path:
    """Draw ``mesh(fliplr(values))`` seen from ``view`` ("straight" or "rotated") to ``path``.

    ``limits`` (zmin, zmax) as the appendix's ``axis`` call; NaN pixels are left out of the
    surface. Returns the path written.
    """
    check_choice(view, tuple(VIEWS), name="figure view")
    z = np.asarray(values, dtype=float)
    if z.ndim != 2 or z.size == 0:
        raise InputError(f"a mesh figure needs a non-empty H x W map, not shape {z.shape}")
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib import pyplot as plt
    from matplotlib.figure import Figure

    mframe = np.fliplr(z)
    rows, cols, zz = _decimate(mframe, max_grid)
    x, y = np.meshgrid(cols + 1, rows + 1)          # MATLAB's 1-based pixel coordinates
    finite = np.isfinite(zz)
    if limits is None or not np.all(np.isfinite(limits)) or limits[0] >= limits[1]:
        lo, hi = (float(zz[finite].min()), float(zz[finite].max())) if finite.any() else (0.0, 1.0)
        if lo == hi:
            lo, hi = lo - 0.5, hi + 0.5
    else:
        lo, hi = float(limits[0]), float(limits[1])
    fig = Figure(figsize=(8, 6), dpi=dpi)
    ax = fig.add_subplot(projection="3d")
    zplot = np.ma.masked_invalid(np.clip(zz, lo, hi))
    surf = ax.plot_surface(x, y, zplot, cmap="viridis", vmin=lo, vmax=hi, rstride=1, cstride=1,
                           linewidth=0.3, antialiased=False, shade=False)
    h, w = z.shape
    ax.set_xlim(0, w)
    ax.set_ylim(0, h)
    ax.set_zlim(lo, hi)
    ax.set_xlabel("x (pixel)")
    ax.set_ylabel("y (pixel)")
    ax.set_zlabel(zlabel)
    az, el = VIEWS[view]
    ax.view_init(elev=el, azim=az - 90.0)
    if title:
        ax.set_title(title)
    fig.colorbar(surf, ax=ax, shrink=0.7)
    out = Path(path)
    fig.savefig(out, format="png")
    plt.close("all")
    return out


def image_png(image, path) -> Path:
    """An H x W x 3 image as MATLAB's ``imshow(uint8(x))`` shows it: rounded, clipped to 0-255."""
    arr = np.asarray(image, dtype=float)
    from PIL import Image

    u8 = np.clip(np.round(arr), 0, 255).astype(np.uint8)
    out = Path(path)
    Image.fromarray(u8, "RGB").save(out, format="PNG")
    return out


def thesis_figures(maps, out_dir, *, unfiltered=None, filtered=None, prefix: str = "",
                   max_grid: int = 160) -> list[Path]:
    """The appendix's figure set for :class:`colorshift.estimator.thesis.ThesisMaps` ``maps``:
    figures 1-3 (unfiltered, filtered, difference as ``uint8`` images; the first two only when
    given, 8-bit) and 4-8 (Red straight on, Red, Green, Blue and RGB rotated)."""
    d = Path(out_dir)
    written = []
    if unfiltered is not None:
        written.append(image_png(unfiltered, d / f"{prefix}unfiltered.png"))
    if filtered is not None:
        written.append(image_png(filtered, d / f"{prefix}filtered.png"))
    written.append(image_png(maps["difference"], d / f"{prefix}difference.png"))
    lim = maps.limits
    for key, view, name in (("red", "straight", "Red1"), ("red", "rotated", "Red2"),
                            ("green", "rotated", "Green"), ("blue", "rotated", "Blue"),
                            ("rgb", "rotated", "RGB")):
        written.append(mesh_png(maps[key], d / f"{prefix}{name}.png", view=view, limits=lim[key],
                                title=f"{key} ({view})", max_grid=max_grid))
    return written


def result_figures(result, out_dir, *, prefix: str = "", max_grid: int = 160) -> list[Path]:
    """Meshes of an :class:`~colorshift.estimator.result.EstimateResult`'s maps: the primary one straight on
    and rotated, every other map rotated. Masked pixels are left out."""
    d = Path(out_dir)
    written = []
    for key, m in result.maps.items():
        z = np.where(result.valid, m, np.nan) if key == result.primary else m
        unit = "m" if key.endswith("_m") else "relative"
        views = ("straight", "rotated") if key == result.primary else ("rotated",)
        for view in views:
            name = f"{prefix}{key}_{view}.png"
            written.append(mesh_png(z, d / name, view=view, title=f"{result.method}: {key}",
                                    zlabel=f"{key} ({unit})", max_grid=max_grid))
    return written
