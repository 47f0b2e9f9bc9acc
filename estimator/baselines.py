"""The field's baselines: what a colour-shift estimator has to beat.

All three read **one** image (the unfiltered one; the filtered image and the prior are accepted and
ignored, so that they sit behind the same interface as the colour-shift methods) and return a
*relative* map (arbitrary offset and scale), judged after the same signed scale-and-shift alignment.

``constant``      the no-information predictor: 1 everywhere. After alignment it predicts the mean
                  true distance; its Spearman is NaN (no ranking at all). A method whose AbsRel is not
                  below this one's carries no distance information.
``red-channel``   the maximum-intensity (red-channel) prior of N. Carlevaris-Bianco, A. Mohan and
                  R. M. Eustice, "Initial results in underwater single image dehazing", OCEANS 2010
                  MTS/IEEE Seattle, DOI 10.1109/OCEANS.2010.5664428, eq. 6: over a patch Ω,
                  D = max_Ω R − max_Ω max(G, B); red fades fastest with distance, so a **larger D
                  means nearer** (sense = −1).
``udcp``          the underwater dark channel prior of P. Drews Jr, E. do Nascimento, F. Moraes,
                  S. Botelho and M. Campos, "Transmission estimation in underwater single images",
                  ICCV Workshops 2013, DOI 10.1109/ICCVW.2013.113: the dark channel of the green and
                  blue channels only, J = min_Ω min_{c∈{G,B}} I_c / A_c, transmission t = 1 − J with
                  the background light A_c the mean of the 0.1 % pixels of largest J (the paper's
                  choice), and distance ∝ −ln t (sense = +1, larger = farther).

Both priors are single-image *depth proxies* built for hazy (backscatter-dominated) water; in an
image without backscatter they may carry little or inverted information, which is what the harness
measures. ``patch_px`` (odd, pixels) is the patch Ω; the papers use 15 px on 640-pixel-wide images.
"""

from __future__ import annotations

import numpy as np

from colorshift.errors import InputError

from colorshift.estimator.inputs import check_image
# The baseline names: one list, in options (get_method knows them; they are not in METHODS, so the
# committed sweep references, which run METHODS by default, are unchanged).
from colorshift.estimator.options import BASELINES  # noqa: F401
from colorshift.estimator.result import EstimateResult


def _as_float(image) -> np.ndarray:
    arr = check_image(image, name="unfiltered")
    if arr.dtype == np.uint8:
        return arr.astype(np.float64) / 255.0
    if arr.dtype == np.uint16:
        return arr.astype(np.float64) / 65535.0
    return arr.astype(np.float64)


def _patch(patch_px) -> int:
    if isinstance(patch_px, bool) or not isinstance(patch_px, int) or patch_px < 1 or patch_px % 2 == 0:
        raise InputError(f"patch_px must be an odd whole number >= 1 (pixels), not {patch_px!r}")
    return patch_px


def _result(method, name, m, sense, notes, info=None) -> EstimateResult:
    valid = np.isfinite(m)
    return EstimateResult(method=method, maps={name: m}, primary=name, sense=sense, valid=valid,
                          masked={"not_finite": int(np.count_nonzero(~valid))}, quantity="relative",
                          notes=tuple(notes), info=info or {})


def constant(unfiltered, filtered=None, *, prior=None) -> EstimateResult:
    """The no-information predictor: 1 everywhere (relative, sense +1)."""
    u = _as_float(unfiltered)
    return _result("constant", "constant", np.ones(u.shape[:2]), 1,
                   ["no information: the same value everywhere; aligned, it predicts the mean distance"])


def red_channel(unfiltered, filtered=None, *, prior=None, patch_px: int = 15) -> EstimateResult:
    """Carlevaris-Bianco et al. 2010 (DOI 10.1109/OCEANS.2010.5664428): D = max_Ω R − max_Ω max(G, B),
    a relative map where larger means nearer (sense −1)."""
    from scipy.ndimage import maximum_filter

    u = _as_float(unfiltered)
    k = _patch(patch_px)
    d = (maximum_filter(u[..., 0], size=k, mode="nearest")
         - maximum_filter(np.maximum(u[..., 1], u[..., 2]), size=k, mode="nearest"))
    return _result("red-channel", "red_prior", d, -1,
                   ["single-image depth proxy from the unfiltered image only; larger = nearer"],
                   {"patch_px": k, "doi": "10.1109/OCEANS.2010.5664428"})


def udcp(unfiltered, filtered=None, *, prior=None, patch_px: int = 15,
         top_fraction: float = 0.001) -> EstimateResult:
    """Drews et al. 2013 (DOI 10.1109/ICCVW.2013.113): −ln(1 − dark channel of G, B over the
    background light), a relative map where larger means farther (sense +1)."""
    from scipy.ndimage import minimum_filter

    u = _as_float(unfiltered)
    k = _patch(patch_px)
    gb = u[..., 1:3]
    dark = minimum_filter(gb.min(axis=2), size=k, mode="nearest")
    n_top = max(1, int(round(top_fraction * dark.size)))
    top = np.argsort(dark, axis=None)[-n_top:]
    a = gb.reshape(-1, 2)[top].mean(axis=0)
    a = np.where(a > 0, a, 1.0)                        # a black image: no haze to divide by
    j = minimum_filter((gb / a).min(axis=2), size=k, mode="nearest")
    t = np.clip(1.0 - j, 1e-3, 1.0)                    # transmission; 1e-3 keeps -ln t finite
    return _result("udcp", "udcp_distance", -np.log(t), 1,
                   ["single-image depth proxy from the unfiltered image only (green and blue dark "
                    "channel); larger = farther"],
                   {"patch_px": k, "background_light_gb": [float(x) for x in a],
                    "doi": "10.1109/ICCVW.2013.113"})
