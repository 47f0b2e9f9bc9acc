"""Range resolution: the range difference an estimator's noise makes indistinguishable.

Definition. Let E(x) be an estimator's output at pixel x (any units: a relative distance, a path
in m, a range in m), r(x) the true range and z(x) the true depth of the point it sees. Near a
set of pixels with similar total path P, model the noise-free estimate as locally linear,

    E = e_0 + b r + c z + noise,       b = dE/dr at fixed depth (E units per m),

so moving an object by dr along the camera's line of sight at constant depth moves the estimate
by b dr. Two ranges are then distinguishable at one standard deviation of the estimate's noise
when they differ by

    dr_min(P) = sigma_E(P) / |b(P)|          (m)

the 1-sigma range resolution, in metres and independent of the estimator's units and of any
alignment. It grows where the signal's slope collapses (red light is gone) or its noise grows
(few photons, coarse quantisation), which is what bounds the method's useful path (D_max).

For an object of b x b pixels the estimate is averaged over the object first
(:func:`block_mean`), which lowers uncorrelated noise by up to b but not noise that is correlated
between neighbouring pixels (JPEG blocks, demosaicking), nor any systematic error.

Noise sigma_E comes from one of two sources (``noise``):

``"realisations"``  K >= 2 maps of the same scene with independent sensor noise (different ISP
                    seeds): sigma_E^2 is the per-pixel sample variance (ddof = 1) averaged over
                    the bin's pixels. Pure noise; systematic errors do not count.
``"residual"``      one map: sigma_E^2 is the residual variance of the linear fit above
                    (ddof = number of fitted coefficients). Noise *plus* every deviation of
                    the estimator from a linear function of range and depth (reflectance-
                    dependent bias, clipping): a 'total' resolution, never smaller in
                    expectation than the noise-only one.
``"auto"``          ``realisations`` when K >= 2, else ``residual``.

The slope b is the least-squares coefficient of r in the fit of the mean map (over realisations)
against [1, r, z] over the bin's pixels. With ``groups`` (a material or object label per pixel)
the single intercept is replaced by one per group, E = e_g + b r + c z, so that b is the
response to moving *the same surface* by dr: an estimator whose output depends on colour
(every wide-band colour-shift estimator does) would otherwise have that colour dependence,
correlated with range by the scene's layout, leak into b. For block maps, pass the group
*fractions* of each block (H x W x G, from :func:`block_mean` of the one-hot labels): the block
mean of E is then sum_g f_g e_g + b r + c z exactly. When depth is not given the fit is against [1, r] and b
then includes whatever depth variation correlates with range. If r and z are nearly collinear in
a bin (|corr| above ``max_collinearity``; typical of a narrow path bin, where r + z / cos = P
holds almost exactly) the two effects cannot be separated and the bin reports NaN with
``fit = "collinear"``: pass wider bins or no bins.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from colorshift.errors import InputError, check_choice

NOISE_MODES = ("auto", "realisations", "residual")
FITS = ("range+depth", "range", "collinear", "too-few-pixels", "no-range-spread")
#: with groups, the fits are reported with a "+groups" suffix, e.g. "range+depth+groups"


@dataclass(frozen=True, eq=False)
class ResolutionCurve:
    """Range resolution per path bin (arrays of length n_bins)."""

    noise: str                      # "realisations" or "residual" (after resolving "auto")
    n_realisations: int
    path_edges_m: np.ndarray        # (n_bins + 1,)
    path_m: np.ndarray              # median true path of the bin's pixels
    n_pixels: np.ndarray
    noise_sigma: np.ndarray         # sigma_E, estimate units
    slope_per_m: np.ndarray         # b = dE/dr at fixed depth, estimate units per m (signed)
    resolution_m: np.ndarray        # sigma_E / |b|; inf where b = 0; NaN where no fit
    fit: tuple[str, ...]            # one of FITS per bin

    def rows(self) -> list[dict]:
        return [{"path_lo_m": float(self.path_edges_m[i]), "path_hi_m": float(self.path_edges_m[i + 1]),
                 "path_m": float(self.path_m[i]), "n_pixels": int(self.n_pixels[i]),
                 "noise_sigma": float(self.noise_sigma[i]), "slope_per_m": float(self.slope_per_m[i]),
                 "resolution_m": float(self.resolution_m[i]), "fit": self.fit[i]}
                for i in range(len(self.path_m))]


def _as_stack(estimates) -> np.ndarray:
    try:
        e = np.asarray(estimates, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("estimates must be an array of numbers") from None
    if e.ndim < 1:
        raise InputError("estimates must be a map or a stack of maps, not a scalar")
    return e


def one_hot(labels, mask=None) -> np.ndarray:
    """(H x W) integer labels to (H x W x G) indicators of the labels present (under ``mask``)."""
    lab = np.asarray(labels)
    m = np.ones(lab.shape, bool) if mask is None else np.asarray(mask, bool)
    values = np.unique(lab[m])
    return (lab[..., None] == values[None, None, :]).astype(np.float64)


def range_resolution(estimates, *, range_m, path_m, depth_m=None, mask=None, groups=None,
                     noise: str = "auto", path_edges_m=None, min_pixels: int = 20,
                     max_collinearity: float = 0.995) -> ResolutionCurve:
    """Range resolution (module docstring) of ``estimates`` binned by true path.

    ``estimates``: one map (H x W) or K realisations stacked (K x H x W) of the same scene.
    ``range_m``, ``path_m``, ``depth_m`` (optional): the true maps (H x W), m. ``mask``: pixels
    to use (default all); pixels non-finite in any realisation are dropped. ``groups``: integer
    labels (H x W) or group fractions (H x W x G) for per-group intercepts. ``path_edges_m``:
    increasing bin edges in m (default one bin over all pixels). Inputs are not modified.
    """
    check_choice(noise, NOISE_MODES, name="noise source")
    e = _as_stack(estimates)
    r = np.asarray(range_m, dtype=np.float64)
    p = np.asarray(path_m, dtype=np.float64)
    shape = r.shape
    if e.shape == shape:
        e = e[None]
    if e.shape[1:] != shape or p.shape != shape:
        raise InputError(f"estimates {e.shape} and path {p.shape} must match range {shape} "
                         "(estimates may add a leading realisation axis)")
    z = None if depth_m is None else np.asarray(depth_m, dtype=np.float64)
    if z is not None and z.shape != shape:
        raise InputError(f"depth_m has shape {z.shape}, range_m has {shape}")
    gf = None
    if groups is not None:
        g = np.asarray(groups)
        if g.shape == shape:
            gf = one_hot(g, mask)
        elif g.ndim == 3 and g.shape[:2] == shape:
            gf = np.asarray(g, dtype=np.float64)
        else:
            raise InputError(f"groups must be labels {shape} or fractions {shape} x G, not {g.shape}")
    k = e.shape[0]
    mode = ("realisations" if k >= 2 else "residual") if noise == "auto" else noise
    if mode == "realisations" and k < 2:
        raise InputError("noise = 'realisations' needs at least 2 realisations (K x H x W); "
                         "give more ISP seeds or use noise = 'residual'")
    m = np.ones(shape, bool) if mask is None else np.asarray(mask)
    if m.shape != shape or m.dtype != bool:
        raise InputError(f"mask must be a boolean array of shape {shape}")
    if not (0.0 < max_collinearity <= 1.0):
        raise InputError("max_collinearity must lie in (0, 1]")
    if int(min_pixels) < 4:
        raise InputError("min_pixels must be at least 4")
    truth_ok = np.isfinite(r) & np.isfinite(p) & (np.isfinite(z) if z is not None else True)
    if gf is not None:
        truth_ok &= np.all(np.isfinite(gf), axis=-1)
    use = m & truth_ok & np.all(np.isfinite(e), axis=0)
    if path_edges_m is None:
        if not use.any():
            raise InputError("no usable pixels: the mask, or non-finite estimates, remove them all")
        edges = np.array([p[use].min(), np.nextafter(p[use].max(), np.inf)])
    else:
        edges = np.asarray(path_edges_m, dtype=np.float64)
        if edges.ndim != 1 or len(edges) < 2 or np.any(~np.isfinite(edges)) or np.any(np.diff(edges) <= 0):
            raise InputError("path_edges_m must be at least two finite, strictly increasing values in m")

    n_bins = len(edges) - 1
    out = {key: np.full(n_bins, np.nan) for key in ("path", "sigma", "slope", "res")}
    counts = np.zeros(n_bins, dtype=int)
    fits: list[str] = []
    mean_map = e.mean(axis=0)
    for b in range(n_bins):
        sel = use & (p >= edges[b]) & (p < edges[b + 1])
        n = int(sel.sum())
        counts[b] = n
        if n:
            out["path"][b] = float(np.median(p[sel]))
        if n < int(min_pixels):
            fits.append("too-few-pixels")
            continue
        rr = r[sel]
        if np.ptp(rr) <= 1e-9 * max(1.0, float(np.abs(rr).max())):
            fits.append("no-range-spread")
            continue
        if gf is None:
            cols = [np.ones(n), rr]
        else:
            gsel = gf[sel]
            cols = [gsel[:, j] for j in range(gsel.shape[1]) if np.any(gsel[:, j] > 0)] + [rr]
        fit = "range"
        if z is not None:
            zz = z[sel]
            if np.ptp(zz) > 0:
                corr = np.corrcoef(rr, zz)[0, 1]
                if abs(corr) > max_collinearity:
                    fits.append("collinear")
                    continue
                cols.append(zz)
                fit = "range+depth"
        x = np.stack(cols, axis=1)
        if np.linalg.matrix_rank(x) < x.shape[1] or n <= x.shape[1]:
            fits.append("collinear")
            continue
        coef, *_ = np.linalg.lstsq(x, mean_map[sel], rcond=None)
        i_r = len(cols) - (2 if fit == "range+depth" else 1)
        slope = float(coef[i_r])
        if gf is not None:
            fit += "+groups"
        if mode == "realisations":
            sigma = float(np.sqrt(np.mean(e[:, sel].var(axis=0, ddof=1))))
        else:
            resid = e[0][sel] - x @ np.linalg.lstsq(x, e[0][sel], rcond=None)[0]
            dof = n - x.shape[1]
            sigma = float(np.sqrt(resid @ resid / dof))
        out["sigma"][b] = sigma
        out["slope"][b] = slope
        # A map that does not change at all carries no range signal: its fitted slope is round-off
        # (~1e-17) and its sigma 0, whose ratio 0 would read as perfect resolution.
        flat = np.ptp(mean_map[sel]) == 0
        out["res"][b] = sigma / abs(slope) if slope != 0 and not flat else np.inf
        fits.append(fit)
    return ResolutionCurve(noise=mode, n_realisations=k, path_edges_m=edges, path_m=out["path"],
                           n_pixels=counts, noise_sigma=out["sigma"], slope_per_m=out["slope"],
                           resolution_m=out["res"], fit=tuple(fits))


def block_mean(maps, mask, *, block_px: int, min_fraction: float = 0.75):
    """Average ``maps`` (... x H x W) over b x b blocks of the pixels ``mask`` admits.

    Returns ``(block_maps, block_mask)`` of shape (... x H//b x W//b); a block is valid when at
    least ``min_fraction`` of its pixels are (trailing rows and columns that do not fill a block
    are dropped). Used for the range resolution of objects of b x b pixels.
    """
    b = int(block_px)
    if b < 1:
        raise InputError(f"block_px must be a whole number >= 1, not {block_px!r}")
    if not 0.0 < min_fraction <= 1.0:
        raise InputError("min_fraction must lie in (0, 1]")
    x = np.asarray(maps, dtype=np.float64)
    m = np.asarray(mask, dtype=bool)
    h, w = m.shape
    if x.shape[-2:] != (h, w):
        raise InputError(f"maps end in shape {x.shape[-2:]}, mask is {(h, w)}")
    hb, wb = h // b, w // b
    if hb == 0 or wb == 0:
        raise InputError(f"blocks of {b} px do not fit an image of {w} x {h} px")
    lead = x.shape[:-2]
    xs = np.where(m, x, 0.0)[..., :hb * b, :wb * b].reshape(lead + (hb, b, wb, b))
    ms = m[:hb * b, :wb * b].reshape(hb, b, wb, b)
    count = ms.sum(axis=(1, 3))
    with np.errstate(invalid="ignore", divide="ignore"):
        out = xs.sum(axis=(-3, -1)) / count
    ok = count >= min_fraction * b * b
    return np.where(ok, out, np.nan), ok
