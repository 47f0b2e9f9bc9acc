"""colorshift.estimator: distance maps from filtered/unfiltered image pairs.

Pure functions on arrays; inputs are never modified. This package never imports Mitsuba or
Dr.Jit; it imports matplotlib itself only to draw figures and OpenEXR / Pillow only in
:mod:`colorshift.estimator.io`.

The uniform entry point::

    result = colorshift.estimator.estimate("beer-lambert", unfiltered, filtered, meta=meta)
    result.maps["path_m"], result.valid, result.masked, result.sense, result.quantity

Methods (:data:`METHODS`):

``thesis``        the published method exactly as its MATLAB appendix computes it
                  (:mod:`colorshift.estimator.thesis`); relative maps "red", "green", "blue", "rgb".
``beer-lambert``  the same idea with linear signal, exposure, per-channel effective attenuation
                  from the spectral model and masks (:mod:`colorshift.estimator.beer_lambert`); "path_m".
``absolute``      absolute range from the camera depth and the optics, or from one known range
                  (:mod:`colorshift.estimator.absolute`); "range_m", "range_sigma_m".
"""

from __future__ import annotations

from colorshift.errors import InputError

from colorshift.estimator.result import EstimateResult

METHODS = ("thesis", "beer-lambert", "absolute")

__all__ = ["METHODS", "EstimateResult", "InputError", "estimate", "get_method"]


def get_method(name: str):
    """The function behind a method name; unknown names are refused with the valid list."""
    if name == "thesis":
        from colorshift.estimator.thesis import run
        return run
    if name == "beer-lambert":
        from colorshift.estimator.beer_lambert import estimate as f
        return f
    if name == "absolute":
        from colorshift.estimator.absolute import estimate as f
        return f
    import difflib
    close = difflib.get_close_matches(str(name), METHODS, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise InputError(f"unknown estimator method {name!r}{hint}; choose one of: "
                     + ", ".join(METHODS))


def estimate(method: str, unfiltered, filtered, *, meta: dict | None = None,
             **options) -> EstimateResult:
    """Run estimator ``method`` (one of :data:`METHODS`) on an image pair.

    ``unfiltered``, ``filtered``: H x W x 3 arrays (uint8, uint16 or float); ``meta``: the render
    metadata dict (``meta.json``), read only for what the method needs. ``options`` go to the
    method (see each module). Returns an :class:`EstimateResult`.
    """
    if meta is not None and not isinstance(meta, dict):
        raise InputError(f"meta must be a dict (the contents of meta.json), not "
                         f"{type(meta).__name__}")
    return get_method(method)(unfiltered, filtered, meta=meta, **options)
