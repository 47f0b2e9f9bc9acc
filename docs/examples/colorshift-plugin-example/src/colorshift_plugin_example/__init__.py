"""An example colorshift estimator plug-in (docs/evaluate.md, "Write a plug-in").

A plug-in is one function with the signature of the built-in methods::

    f(unfiltered, filtered, *, prior=None, **options) -> colorshift.estimator.EstimateResult

Images are H x W x 3 (uint8, uint16 or float). The result declares what its primary map is:
``quantity`` ("relative", "path" or "range") and ``sense`` (+1: larger = farther).
"""

from __future__ import annotations

import numpy as np

from colorshift.estimator import EstimateResult


def green_red(unfiltered, filtered=None, *, prior=None, eps: float = 1e-3) -> EstimateResult:
    """ln((G + eps) / (R + eps)) of the unfiltered image: red fades fastest with water path, so a
    larger value means farther (a relative map, sense +1). ``eps`` is in the image's units scaled
    to 0-1. Uses neither the filtered image nor the prior."""
    u = np.asarray(unfiltered, dtype=np.float64)
    if np.asarray(unfiltered).dtype == np.uint8:
        u = u / 255.0
    elif np.asarray(unfiltered).dtype == np.uint16:
        u = u / 65535.0
    d = np.log((u[..., 1] + eps) / (u[..., 0] + eps))
    valid = np.isfinite(d)
    return EstimateResult(method="green-red", maps={"green_red": d}, primary="green_red", sense=1,
                          valid=valid, masked={"not_finite": int((~valid).sum())}, quantity="relative",
                          notes=("example plug-in: green/red log ratio of the unfiltered image",))
