"""colorshift.estimator: distance maps from filtered/unfiltered image pairs.

Pure functions on arrays; inputs are never modified. This package never imports the simulator
(:mod:`colorshift.sim`), Mitsuba or Dr.Jit: what a method assumes about the water, the filter,
the camera, the daylight and the exposures is data, an :class:`~colorshift.estimator.prior.OpticsPrior`,
built by the caller (exactly like the optics that made the image, or deliberately not:
:mod:`colorshift.validation.priors`) or loaded from a file (:func:`colorshift.estimator.prior.load`).
It imports matplotlib only to draw figures (:mod:`colorshift.estimator.figures`), Pillow only to
read and write images (:mod:`colorshift.estimator.io`, through :mod:`colorshift.imageio`) and to
save figure images, OpenEXR only in :mod:`colorshift.estimator.io`, numba only for its compiled
kernels (:mod:`colorshift.estimator._kernels`).

The uniform entry point::

    result = colorshift.estimator.estimate("beer-lambert", unfiltered, filtered, prior=prior)
    result.maps["path_m"], result.valid, result.masked, result.sense, result.quantity

Methods (:data:`METHODS`):

``thesis``        the published method exactly as its MATLAB appendix computes it
                  (:mod:`colorshift.estimator.thesis`); relative maps "red", "green", "blue", "rgb".
                  Needs no prior (the thesis's printed coefficients), except for
                  ``coefficients="corrected"`` (the prior's absorption).
``beer-lambert``  the same idea with linear signal, exposure, per-channel effective attenuation
                  from the spectral model and masks (:mod:`colorshift.estimator.beer_lambert`); "path_m".
                  Needs a prior.
``absolute``      absolute range from the camera depth and the optics, or from one known range
                  (:mod:`colorshift.estimator.absolute`); "range_m", "range_sigma_m". Needs a prior.

Baselines (:data:`BASELINES`, :mod:`colorshift.estimator.baselines`), single-image relative maps
behind the same interface: ``constant`` (no information), ``red-channel`` (Carlevaris-Bianco et al.
2010), ``udcp`` (underwater dark channel prior, Drews et al. 2013).
"""

from __future__ import annotations

from colorshift.errors import InputError, suggest

from colorshift.estimator.prior import OpticsPrior
from colorshift.estimator.result import EstimateResult

from .options import BASELINES, METHODS

__all__ = ["BASELINES", "METHODS", "EstimateResult", "InputError", "OpticsPrior", "estimate", "get_method"]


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
    if name in BASELINES:
        from colorshift.estimator import baselines
        return {"constant": baselines.constant, "red-channel": baselines.red_channel,
                "udcp": baselines.udcp}[name]
    raise InputError(f"unknown estimator method {name!r}{suggest(name, METHODS + BASELINES)}; choose one "
                     "of: " + ", ".join(METHODS + BASELINES))


def estimate(method: str, unfiltered, filtered, *, prior: OpticsPrior | None = None,
             **options) -> EstimateResult:
    """Run estimator ``method`` (one of :data:`METHODS`) on an image pair.

    ``unfiltered``, ``filtered``: H x W x 3 arrays (uint8, uint16 or float); ``prior``: what the
    method assumes about the optics (:class:`~colorshift.estimator.prior.OpticsPrior`; required by
    ``beer-lambert`` and ``absolute``, refused in one line when missing). ``options`` go to the
    method (see each module). Returns an :class:`EstimateResult`.
    """
    if "meta" in options:
        raise InputError("estimate() takes prior=, not meta=: build the prior with "
                         "colorshift.validation.priors.prior_from_meta(meta), or call "
                         "colorshift.validation.priors.estimate_pair(method, U, F, meta)")
    if prior is not None and not isinstance(prior, OpticsPrior):
        raise InputError(f"prior must be an OpticsPrior (colorshift.estimator.prior), not "
                         f"{type(prior).__name__}")
    fn = get_method(method)
    return fn(unfiltered, filtered, prior=prior, **options)
