"""Shared analytic pairs (module-cached: the analytic model and the spectral tables take a
fraction of a second each)."""

import functools

import numpy as np
import pytest


@functools.lru_cache(maxsize=None)
def _pair(**kwargs):
    from colorshift.validation.cases.synthetic import plane_pair

    return plane_pair(**kwargs)


def pair(isp=None, **kwargs):
    """plane_pair(**kwargs) cached; ``isp`` given as a tuple of ISPSettings items."""
    from colorshift.sim.camera.isp import ISPSettings

    if isp is not None:
        kwargs["isp"] = ISPSettings(**dict(isp))
    return _pair(**kwargs)


@functools.lru_cache(maxsize=None)
def thesis_water_prior():
    """The exact prior of a small analytic pair, with pure sea water at the thesis's 27.55 C and
    34.60 PSU: what thesis coefficients 'corrected' read their absorption from."""
    from colorshift.validation.priors import prior_from_meta

    return prior_from_meta(_pair(width=4, height=3).meta, water_type="pure", temperature_c=27.55,
                           salinity_psu=34.6)


@pytest.fixture
def rng():
    return np.random.default_rng(20170601)
