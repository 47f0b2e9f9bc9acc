"""full-transport's exponential (sim/render/integrators/fast_exp.py) against numpy's, in float64."""

import numpy as np


def _exp_neg(x):
    from colorshift.sim.render.variants import use_variant

    use_variant("auto")
    import drjit as dr
    import mitsuba as mi

    from colorshift.sim.render.integrators.fast_exp import exp_neg

    out = exp_neg(mi.Float(np.asarray(x, dtype=np.float32)))
    dr.eval(out)
    return np.array(out, dtype=np.float64)


def test_exp_neg_is_within_4e_6_of_exp_on_the_transmittances_range():
    """Every float32 x in a dense grid of [-87, 0] (and near 0, where 2^f's polynomial meets its
    ends): relative error <= 4e-6 against numpy's float64 exp of the same float32 x. Negative
    control: the degree-3 polynomial the same fit gives is off by more than 1e-5, so the test
    can see a worse polynomial."""
    from colorshift.sim.render.integrators import fast_exp

    x = -np.concatenate([np.linspace(0.0, 1.0, 20001), np.linspace(0.0, 87.0, 200001),
                         np.arange(0, 126) / fast_exp.LOG2_E]).astype(np.float32)
    exact = np.exp(x.astype(np.float64))
    rel = np.abs(_exp_neg(x) / exact - 1.0)
    assert rel.max() <= 4e-6, rel.max()
    f = np.linspace(0.0, 1.0, 1001)
    cubic = np.polynomial.polynomial.polyval(f, fast_exp._fit_exp2(3))
    assert np.abs(cubic / 2.0 ** f - 1.0).max() > 1e-5


def test_exp_neg_of_a_very_negative_argument_is_no_light_not_nan():
    """Below -87.3 the exponent is clamped (2^-126 times p(0), about 1.2e-38): finite, positive
    and negligible, never NaN, inf or a negative number; exp(0) is 1 to float32."""
    out = _exp_neg([-88.0, -200.0, -1e6, -3e38, 0.0])
    assert np.all(np.isfinite(out)) and np.all(out > 0)
    assert np.all(out[:4] < 1.3e-38)
    assert abs(out[4] - 1.0) < 1e-6
