"""The estimator behind a sweep: ``estimate(method, unfiltered, filtered, *, meta=None, **options)``
and the methods it knows, and the check that its results keep the ``EstimateResult`` interface."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from colorshift.errors import InputError

from colorshift.validation.sweeps.spec import QUANTITIES


@dataclass(frozen=True)
class EstimatorBackend:
    """``estimate(method, unfiltered, filtered, *, meta=None, **options) -> EstimateResult`` and
    the methods it knows."""

    estimate: Callable
    methods: tuple
    name: str = "estimator"


def default_backend() -> EstimatorBackend:
    """The project's ``estimator`` package, imported only now."""
    try:
        import colorshift.estimator
        from colorshift.validation.priors import estimate_pair as fn   # meta -> the exact prior
        methods = tuple(colorshift.estimator.METHODS)
    except (ImportError, AttributeError) as exc:
        raise InputError(f"colorshift.estimator.estimate is not available ({exc}); the estimator branch is "
                         "not merged, or pass estimate=EstimatorBackend(...)") from None
    return EstimatorBackend(fn, methods, "estimator")


def _check_result(res, method: str, shape) -> None:
    for attr in ("maps", "primary", "sense", "valid", "quantity"):
        if not hasattr(res, attr):
            raise InputError(f"estimator method {method!r} returned a result without {attr!r}")
    if res.primary not in res.maps:
        raise InputError(f"estimator method {method!r}: primary map {res.primary!r} is not among "
                         f"its maps ({', '.join(res.maps)})")
    if res.quantity not in QUANTITIES:
        raise InputError(f"estimator method {method!r}: quantity {res.quantity!r} is not one of "
                         + ", ".join(QUANTITIES))
    if res.sense not in (1, -1):
        raise InputError(f"estimator method {method!r}: sense must be +1 or -1, not {res.sense!r}")
    for name, m in res.maps.items():
        if np.shape(m) != shape:
            raise InputError(f"estimator method {method!r}: map {name!r} has shape {np.shape(m)}, "
                             f"the image is {shape}")
    if np.shape(res.valid) != shape:
        raise InputError(f"estimator method {method!r}: valid has shape {np.shape(res.valid)}")
