"""One phase function everywhere: the node tables, Mitsuba's phase plugin and beer-lambert's
sampler all give the water model's mean cosine and b_b/b (within 1 %) at each wavelength.

Sampled moments are Monte-Carlo estimates: each comparison states its standard error (from the
sample's own variance) and passes when the difference is within 1 % + 4 sigma; the negative
control (the old 550 nm-only mixture at 400 nm, or the bin-average table read as point samples)
must fail the same check.
"""

import numpy as np
import pytest

from colorshift.sim.render.phase_tables import (PHASE_NODES, model_moments, node_cosines, sample_linear,
                                                 water_phase)
from colorshift.sim.water import water_body

TYPES = ("I", "III", "3C", "9C")
N_SAMPLES = 400_000


def _close(est, sigma, target, rel=0.01):
    return abs(est - target) <= rel * abs(target) + 4 * sigma


@pytest.mark.parametrize("wtype", TYPES)
@pytest.mark.parametrize("wl", [400.0, 550.0, 700.0])
def test_node_tables_keep_the_models_moments(wtype, wl):
    w = water_body(wtype)
    ph = water_phase(w)
    g, bb = model_moments(w, wl)
    assert ph.mean_cosine(wl) == pytest.approx(g, rel=0.01, abs=1e-4)
    assert ph.backscatter_fraction(wl) == pytest.approx(bb, rel=0.01)
    x = ph.mu_nodes
    for row in ph.nodes_per_sr:
        assert 2 * np.pi * np.trapezoid(row, x) == pytest.approx(1.0, abs=1e-9)


def test_point_samples_of_the_peak_would_lose_it():
    """Negative control for the construction: point values of p at the nodes (what the old bin
    averages became when tabphase read them as points) do not keep b_b/b."""
    from colorshift.sim.render.phase_tables import interpolant_backscatter_fraction

    w = water_body("III")
    x = node_cosines(513)
    p = w.phase_function(x, 550.0)
    _, bb = model_moments(w, 550.0)
    assert abs(interpolant_backscatter_fraction(x, p) / bb - 1) > 0.05


def _moments_from_cosines(mu, weight=None):
    weight = np.ones_like(mu) if weight is None else weight
    n = len(mu)
    g = np.mean(weight * mu)
    sg = np.std(weight * mu) / np.sqrt(n)
    back = weight * (mu < 0)
    return g, sg, np.mean(back), np.std(back) / np.sqrt(n)


def test_numpy_sampler_of_a_linear_table_is_exact():
    rng = np.random.default_rng(3)
    x = np.linspace(-1, 1, 5)
    v = np.array([1.0, 0.5, 2.0, 0.0, 3.0])
    mu = sample_linear(x, v, rng.random(N_SAMPLES))
    hist, edges = np.histogram(mu, bins=40, range=(-1, 1))
    mids = 0.5 * (edges[1:] + edges[:-1])
    expected = np.interp(mids, x, v) / np.trapezoid(v, x) * (edges[1] - edges[0]) * N_SAMPLES
    z = (hist - expected) / np.sqrt(expected + 1)
    assert np.max(np.abs(z)) < 5


def _mitsuba_phase_samples(wtype, wl):
    import drjit as dr
    import mitsuba as mi

    from colorshift.sim.render.variants import use_variant
    from colorshift.sim.render.phase_tables import mitsuba_phase_dict

    use_variant("llvm_ad_spectral")
    w = water_body(wtype)
    ph = water_phase(w)
    flat = ((w.wavelength_nm >= 400) & (w.wavelength_nm <= 700)).astype(float)
    plugin = mi.load_dict(mitsuba_phase_dict(ph, flat))
    sampler = mi.load_dict({"type": "independent", "seed": 7})
    sampler.seed(7, N_SAMPLES)
    mei = dr.zeros(mi.MediumInteraction3f, N_SAMPLES)
    mei.wi = mi.Vector3f(0, 0, -1)          # light travels along +z
    mei.sh_frame = mi.Frame3f(-mei.wi)
    mei.wavelengths = mi.Spectrum(wl)
    ctx = mi.PhaseFunctionContext(sampler)
    wo, weight, pdf = plugin.sample(ctx, mei, sampler.next_1d(), sampler.next_2d())
    val, pdf2 = plugin.eval_pdf(ctx, mei, wo)
    mu = np.array(wo.z, dtype=float)
    wgt = np.array(weight, dtype=float)[0]
    return w, mu, wgt, np.array(pdf), np.array(pdf2), np.array(val, dtype=float)[0]


@pytest.mark.parametrize("wtype", ["III", "3C"])
@pytest.mark.parametrize("wl", [400.0, 700.0])
def test_mitsuba_phase_plugin_samples_the_water_model(wtype, wl):
    w, mu, wgt, pdf, pdf2, val = _mitsuba_phase_samples(wtype, wl)
    assert np.allclose(pdf, pdf2, rtol=1e-4)                     # sample and eval agree
    assert np.allclose(wgt, val / pdf, rtol=1e-4)
    g0, bb0 = model_moments(w, wl)
    g, sg, bb, sbb = _moments_from_cosines(mu, wgt)
    assert _close(g, sg, g0) and _close(bb, sbb, bb0), (g, sg, g0, bb, sbb, bb0)
    # negative control: the same samples read as the 550 nm mixture (the old single table) are
    # not the 400 nm water (b_b/b differs by more than 1 % + 4 sigma in III and 3C)
    if wl == 400.0:
        _, bb550 = model_moments(w, 550.0)
        assert not _close(bb, sbb, bb550)


def test_beer_lambert_phase_sampler_matches_the_water_model():
    """The integrator's DrJitPhase, driven as beer-lambert drives it (sampling mixture, weight
    p_k/pdf per component table), combined at 400 and 700 nm with b_k(l)/b(l)."""
    import drjit as dr
    import mitsuba as mi

    from colorshift.sim.render.variants import use_variant
    from colorshift.sim.render.water_phase import DrJitPhase

    use_variant("llvm_ad_spectral")
    w = water_body("III")
    ph = water_phase(w)
    phase = DrJitPhase(ph.nodes_per_sr, ph.sampling_weights())
    rng = np.random.default_rng(11)
    u = [mi.Float(rng.random(N_SAMPLES).astype(np.float32)) for _ in range(3)]
    wdir, mu = phase.sample_direction(mi.Vector3f(0, 0, 1), u[0], u[1], u[2])
    vals = phase.component_values(mu)
    pdf = phase.pdf(vals)
    parts = np.array([np.array(v / pdf, dtype=float) for v in vals])
    mu_np = np.array(wdir.z, dtype=float)
    assert np.allclose(mu_np, np.array(mu, dtype=float), atol=1e-5)
    for wl in (400.0, 700.0):
        f = ph.fractions([wl])[:, 0]
        weight = f @ parts
        g, sg, bb, sbb = _moments_from_cosines(mu_np, weight)
        g0, bb0 = model_moments(w, wl)
        assert _close(g, sg, g0) and _close(bb, sbb, bb0), (wl, g, sg, g0, bb, sbb, bb0)
    assert dr.width(pdf) == N_SAMPLES and PHASE_NODES % 2 == 1
