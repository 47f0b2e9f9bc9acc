"""Open water and sand from the blue channel, for :mod:`colorshift.estimator.beer_lambert`'s ``segment``
option: the pixels where colour-shift ranging has no surface to range (open water) or a bright,
flat bed whose ratio is not the scene's (sand).
"""

from __future__ import annotations

import numpy as np

from colorshift.estimator import attenuation as att
from colorshift.estimator.inputs import BELOW_NOISE_FLOOR, OK, ZERO, combine_status


SEGMENT_LABELS = {0: "scene", 1: "open_water", 2: "sand"}


def otsu_threshold(values, *, bins: int = 256) -> tuple[float, float]:
    """Otsu's threshold of ``values`` and its separability eta = between-class / total variance
    (N. Otsu, 'A threshold selection method from gray-level histograms', IEEE Trans. SMC 9(1),
    62-66 (1979), DOI 10.1109/TSMC.1979.4310076)."""
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v)]
    if v.size < 2 or v.min() == v.max():
        return (float(v[0]) if v.size else np.nan), 0.0
    hist, edges = np.histogram(v, bins=bins)
    p = hist / hist.sum()
    centres = (edges[:-1] + edges[1:]) / 2
    w0 = np.cumsum(p)
    mu = np.cumsum(p * centres)
    mu_t = mu[-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        sb = (mu_t * w0 - mu) ** 2 / (w0 * (1 - w0))
    sb = np.nan_to_num(sb[:-1], nan=0.0, posinf=0.0)
    i = int(np.argmax(sb))
    var_t = float(np.sum(p * (centres - mu_t) ** 2))
    return float(edges[i + 1]), float(sb[i] / var_t) if var_t > 0 else 0.0


def segment_blue(unfiltered, filtered, *, calibration, model: att.PathModel | None = None,
                 min_snr: float = 3.0, far_path_m: float = 25.0,
                 min_separability: float = 0.75, min_contrast: float = 2.0) -> np.ndarray:
    """Label pixels 0 (scene), 1 (open water) or 2 (sand / bright bottom), from the blue channel.

    The thesis (chapter V) recommends using the blue channel to find where the red channel's
    ranging should be ignored: open ocean and sand (whose upward reflectance gave 'false
    returns'). A heuristic, stated plainly:

    * open water: usable blue signal, and either no red signal at all, or a blue-to-red ratio
      of the unfiltered image bluer than a grey surface at ``far_path_m`` of path would give
      (from the spectral ``model``; blue light travels far, red does not): water, or a
      background beyond any range of interest. A blue object is taken for water too.
    * sand: the pixels whose unfiltered blue brightness is the upper class of a two-class Otsu
      split of log brightness, when the split is clear (separability >= ``min_separability``)
      and the bright class is at least ``min_contrast`` times brighter: horizontal, sunlit,
      high-reflectance bottom. A scene without such a class gets no sand labels.
    """
    cal_u, cal_f = calibration
    u = np.asarray(unfiltered)
    f = np.asarray(filtered)
    labels = np.zeros(u.shape[:2], dtype=np.uint8)
    blue_ok = combine_status(cal_u.status(u[..., 2], min_snr=min_snr, channel=2),
                             cal_f.status(f[..., 2], min_snr=min_snr, channel=2)) == OK
    red_st = cal_u.status(u[..., 0], min_snr=min_snr, channel=0)
    water = blue_ok & ((red_st == BELOW_NOISE_FLOOR) | (red_st == ZERO))
    if model is not None:
        colour_far = float(np.interp(far_path_m, model.path_m,
                                     np.log(model.unfiltered[2] / model.unfiltered[0])))
        with np.errstate(divide="ignore", invalid="ignore"):
            colour = np.log(cal_u.linear(u[..., 2], 2) / cal_u.linear(u[..., 0], 0))
        water |= blue_ok & (red_st == OK) & (colour >= colour_far)
    labels[water] = 1
    rest = blue_ok & (labels == 0)
    if np.count_nonzero(rest) >= 2:
        with np.errstate(divide="ignore"):
            lb = np.log(cal_u.linear(u[..., 2], 2))
        t, eta = otsu_threshold(lb[rest])
        bright = rest & (lb > t)
        if eta >= min_separability and bright.any() and (rest & ~bright).any():
            contrast = np.exp(np.median(lb[bright]) - np.median(lb[rest & ~bright]))
            if contrast >= min_contrast:
                labels[bright] = 2
    return labels
