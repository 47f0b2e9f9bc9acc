"""Shared analytic pairs (module-cached: the analytic model and the spectral tables take a
fraction of a second each)."""

import functools

import numpy as np
import pytest


@functools.lru_cache(maxsize=None)
def _pair(**kwargs):
    from colorshift.estimator.synthetic import plane_pair

    return plane_pair(**kwargs)


def pair(isp=None, **kwargs):
    """plane_pair(**kwargs) cached; ``isp`` given as a tuple of ISPSettings items."""
    from colorshift.sim.camera.isp import ISPSettings

    if isp is not None:
        kwargs["isp"] = ISPSettings(**dict(isp))
    return _pair(**kwargs)


@pytest.fixture
def rng():
    return np.random.default_rng(20170601)
