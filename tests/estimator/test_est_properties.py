"""Property tests (hypothesis, derandomised): no NaN or infinity leaves beer-lambert or absolute
unmasked, masks add up, and no estimator writes to its inputs."""

import numpy as np
from conftest import pair
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import colorshift.estimator
from colorshift.validation.priors import prior_from_meta

SETTINGS = dict(derandomize=True, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _prior(shape, isp=True):
    p = pair(width=8, height=6, isp=(("exposure", "locked"), ("noise", True)) if isp else None)
    meta = {k: (dict(v) if isinstance(v, dict) else v) for k, v in p.meta.items()}
    meta["camera"].update(width=shape[1], height=shape[0])
    return prior_from_meta(meta)


shapes = st.tuples(st.integers(1, 7), st.integers(1, 9))


@st.composite
def uint8_pairs(draw):
    h, w = draw(shapes)
    elems = st.one_of(st.just(0), st.just(255), st.integers(0, 255))
    u = draw(arrays(np.uint8, (h, w, 3), elements=elems))
    f = draw(arrays(np.uint8, (h, w, 3), elements=elems))
    return u, f


@st.composite
def float_pairs(draw):
    h, w = draw(shapes)
    elems = st.one_of(st.just(0.0), st.floats(1e-6, 50.0))
    u = draw(arrays(np.float64, (h, w, 3), elements=elems))
    f = draw(arrays(np.float64, (h, w, 3), elements=elems))
    return u, f


def _frozen(a):
    a = a.copy()
    a.setflags(write=False)        # any write attempt raises
    return a


def _check(result, shape):
    prim = result.primary_map
    assert prim.shape == shape and result.valid.shape == shape and result.valid.dtype == bool
    assert np.isfinite(prim[result.valid]).all()
    assert np.isnan(prim[~result.valid]).all()
    for name, m in result.maps.items():
        assert m.shape == shape and m.dtype == np.float64, name
        assert not np.isinf(m).any(), name            # masked means NaN, never +-inf
    assert all(isinstance(v, int) and v >= 0 for v in result.masked.values())


@settings(max_examples=40, **SETTINGS)
@given(uint8_pairs())
def test_beer_lambert_uint8(pair_):
    u, f = pair_
    u0, f0 = u.copy(), f.copy()
    r = colorshift.estimator.estimate("beer-lambert", _frozen(u), _frozen(f), prior=_prior(u.shape))
    _check(r, u.shape[:2])
    assert r.masked["no_usable_channel"] + int(r.valid.sum()) == u.shape[0] * u.shape[1]
    assert np.array_equal(u, u0) and np.array_equal(f, f0)


@settings(max_examples=25, **SETTINGS)
@given(float_pairs())
def test_beer_lambert_float_radiance(pair_):
    u, f = pair_
    r = colorshift.estimator.estimate("beer-lambert", _frozen(u), _frozen(f), prior=_prior(u.shape, isp=False))
    _check(r, u.shape[:2])
    zero = (u == 0) | (f == 0)
    assert r.masked["red.zero"] == int(np.count_nonzero(zero[..., 0]))


@settings(max_examples=12, **SETTINGS)
@given(uint8_pairs())
def test_absolute_uint8(pair_):
    u, f = pair_
    r = colorshift.estimator.estimate("absolute", _frozen(u), _frozen(f), prior=_prior(u.shape))
    _check(r, u.shape[:2])
    assert np.all(r.maps["range_m"][r.valid] > 0)
    assert np.isfinite(r.maps["range_sigma_m"][r.valid]).all()


@settings(max_examples=25, **SETTINGS)
@given(uint8_pairs())
def test_thesis_never_writes_to_inputs(pair_):
    u, f = pair_
    if not ((u > 0) & (f > 0)).any() and ((u == 0) != (f == 0)).any():
        return      # MATLAB's own failure case, tested elsewhere
    r = colorshift.estimator.estimate("thesis", _frozen(u), _frozen(f))
    assert not np.isinf(r.maps["red"]).any()        # the appendix replaces every infinity
