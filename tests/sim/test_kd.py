"""Kd: the water types reproduce Jerlov (1976), Kd computed by radiative transfer, and Kd
measured by rendering agrees with an independent Monte Carlo written here.

Every Monte-Carlo comparison is a Z-test with the stated sigma (batch spread / sqrt(batches)),
|Z| < Z_MAX to pass, and has a negative control that must fail.
"""

import os

import numpy as np
import pytest

from colorshift.sim.water import water_body
from colorshift.sim.water.jerlov_kd import jerlov_kd
from colorshift.sim.water.jerlov_types import JERLOV_TYPES
from colorshift.sim.water.kd_monte_carlo import kd_monte_carlo

Z_MAX = 4.0
TARGET_NM = np.arange(400.0, 701.0, 25.0)
VERIFY_SEED = 77   # not the fit's seed: the check uses independent random numbers


def _tolerance(wl):
    return 0.10 if wl in (400.0, 700.0) else 0.05


# -- an independent plane-parallel Monte Carlo (continuous phase functions, its own sampling) ----

def _phase_icdf(water):
    """Inverse CDFs of the two components' cos(theta), from the continuous functions."""
    from colorshift.sim.water import seawater_scattering

    mu_w = np.linspace(-1, 1, 20001)
    comps = [(mu_w, seawater_scattering.phase_function_per_sr(mu_w))]
    if water.particle_phase is not None:
        comps.append(water.particle_phase._fine_grid())
    out = []
    for mu, p in comps:
        cdf = np.concatenate([[0], np.cumsum(np.diff(mu) * (p[1:] + p[:-1]) / 2)])
        out.append((cdf / cdf[-1], mu))
    return out


def _independent_ed_ratio(water, lam_weights, mu0_sampler, depths, photons, rng):
    """E_d(depths[1]) / E_d(depths[0]) for light whose wavelength is drawn with lam_weights
    (on water.wavelength_nm) and whose initial direction cosine comes from mu0_sampler."""
    wl = water.wavelength_nm
    p = lam_weights / lam_weights.sum()
    idx = rng.choice(len(wl), size=photons, p=p)
    a = water.absorption_per_m[idx]
    bw = water.water_scattering_per_m[idx]
    bp = water.particle_scattering_per_m[idx]
    c = a + bw + bp
    alb = (bw + bp) / c
    fp = bp / (bw + bp)
    icdf = _phase_icdf(water)
    z = np.zeros(photons)
    mu = mu0_sampler(rng, photons)
    w = np.ones(photons)
    hits = np.zeros(2)
    alive = np.arange(photons)
    zmax = 3 * depths[1]
    while len(alive):
        s = rng.exponential(1.0, len(alive)) / c[alive]
        znew = z + s * mu
        for j, d in enumerate(depths):
            cross = (mu > 0) & (z < d) & (znew >= d)
            hits[j] += w[cross].sum()
        keep = (znew > 0) & (znew < zmax)
        alive, z, mu, w = alive[keep], znew[keep], mu[keep], w[keep] * alb[alive[keep]]
        drop = w < 1e-4
        alive, z, mu, w = alive[~drop], z[~drop], mu[~drop], w[~drop]
        part = rng.random(len(alive)) < fp[alive] if len(icdf) == 2 else np.zeros(len(alive), bool)
        ct = np.empty(len(alive))
        for k, sel in enumerate((~part, part)):
            if sel.any():
                cdf, grid = icdf[k]
                ct[sel] = np.interp(rng.random(sel.sum()), cdf, grid)
        phi = 2 * np.pi * rng.random(len(alive))
        mu = np.clip(mu * ct + np.sqrt(np.maximum(1 - mu**2, 0)) * np.sqrt(np.maximum(1 - ct**2, 0)) * np.cos(phi),
                     -1, 1)
    return hits[1] / hits[0]


def _sun_sampler(mu0):
    return lambda rng, n: np.full(n, mu0)


# -- Jerlov's table and the closure ---------------------------------------------------------

def test_jerlov_table_is_the_jerlov_packages():
    import jerlov

    for t in JERLOV_TYPES:
        nodes, kd = jerlov_kd(t)
        ref = np.asarray(jerlov.water(t, "jerlov1976").kd(nodes), float)
        assert np.allclose(kd, ref, rtol=1e-9), t


def test_kd_monte_carlo_is_seeded_and_agrees_with_the_independent_one():
    w = water_body("III")
    a = kd_monte_carlo(w, [500.0], photons=4000, batches=4, seed=5)[0]
    b = kd_monte_carlo(w, [500.0], photons=4000, batches=4, seed=5)[0]
    assert a == b
    # E_d ratio over the module's first attenuation depth, by the independent code: ln ratio = -1
    mu0 = np.sqrt(1 - (np.sin(np.radians(30.0)) / 1.34) ** 2)
    lam = (np.abs(w.wavelength_nm - 500.0) < 0.5).astype(float)
    rng = np.random.default_rng(9)
    ratios = [_independent_ed_ratio(w, lam, _sun_sampler(mu0), (0.0 + 1e-9, a.layer_m), 4000, rng) for _ in range(4)]
    k_ind = -np.log(ratios) / a.layer_m
    z = (k_ind.mean() - a.kd_per_m) / np.hypot(k_ind.std(ddof=1) / 2, a.sigma_per_m)
    assert abs(z) < Z_MAX, (k_ind, a)
    # negative control: the same water with 10 % more absorption is told apart
    w2 = water_body("III")
    c = kd_monte_carlo(w2, [500.0], photons=4000, batches=4, seed=5, absorption_per_m=1.1 * w2.absorption_per_m)[0]
    assert abs((c.kd_per_m - k_ind.mean()) / np.hypot(k_ind.std(ddof=1) / 2, c.sigma_per_m)) > Z_MAX


def _check_type(wtype, wavelengths, photons, batches, calibration="jerlov1976"):
    w = water_body(wtype, kd_calibration=calibration)
    nodes, kd_j = jerlov_kd(wtype)
    est = kd_monte_carlo(w, wavelengths, photons=photons, batches=batches, seed=VERIFY_SEED)
    bad = []
    for e in est:
        j = float(np.interp(e.wavelength_nm, nodes, kd_j))
        if abs(e.kd_per_m / j - 1) > _tolerance(e.wavelength_nm):
            bad.append((e.wavelength_nm, round(e.kd_per_m / j, 3)))
    return bad


@pytest.mark.parametrize("wtype", ["IB", "3C"])
def test_calibrated_types_reproduce_jerlov_fast(wtype):
    assert _check_type(wtype, [425.0, 550.0, 650.0], 3000, 2) == []


def test_uncalibrated_data_stay_selectable_and_miss_jerlov():
    """Negative control of the Kd test: without the calibration 3C's blue Kd is far off."""
    w = water_body("3C", kd_calibration="none")
    assert w.parameters["kd_calibration"] == "none"
    cal = water_body("3C")
    assert cal.parameters["kd_calibration"] == "jerlov1976"
    assert any("kd_calibration" in n for n in cal.notes)
    assert not np.allclose(w.absorption_per_m, cal.absorption_per_m)
    assert np.allclose(w.scattering_per_m, cal.scattering_per_m)
    assert _check_type("3C", [425.0, 450.0], 3000, 2, calibration="none") != []


def test_calibration_is_not_applied_to_an_explicit_source():
    w = water_body("III", source="solonenko2015")
    assert w.parameters["kd_calibration"] == "none"
    assert any("not applied" in n for n in w.notes)


@pytest.mark.slow
@pytest.mark.parametrize("wtype", JERLOV_TYPES)
def test_every_type_reproduces_jerlov_kd(wtype):
    """Kd within 5 % at 425-675 nm and 10 % at 400 and 700 nm (the issue's targets)."""
    assert _check_type(wtype, TARGET_NM, 10000, 4) == []


# -- Kd by rendering ------------------------------------------------------------------------

BANDS_NM = (650.0, 550.0, 450.0)


def _probe_base(tmp_path, water):
    from colorshift.sim.render.kd_probe import write_narrowband_sensitivity

    csv = os.path.join(tmp_path, "narrow.csv")
    write_narrowband_sensitivity(csv, BANDS_NM)
    return {"water": water, "sun": {"enabled": False}, "camera": {"sensitivity": csv},
            "render": {"max_depth": 64}}


def _sky_sampler(resolved):
    """Initial direction cosines of sky light below the surface, weighted for planar irradiance."""
    illum = resolved.illumination
    theta = np.linspace(0, illum.snell_window_half_angle_rad, 4001)
    dens = illum.sky_factor(theta) * np.cos(theta) * np.sin(theta)
    cdf = np.concatenate([[0], np.cumsum(np.diff(theta) * (dens[1:] + dens[:-1]) / 2)])
    cdf /= cdf[-1]
    return lambda rng, n: np.cos(np.interp(rng.random(n), cdf, theta))


def _independent_kd(base, depths, photons=20000, batches=4, seed=3):
    from colorshift.sim.render.kd_probe import PROBE_RANGE_M, probe_spec
    from colorshift.sim.scene.resolve import resolve
    from colorshift.sim.scene.spec import check_scene_dict

    r = resolve(check_scene_dict(probe_spec(base, depths[0])))
    w = r.water
    W = r.responses.weights[0]                         # unfiltered image (3, n_l)
    lsky = r.illumination.sky_radiance_w_m2_sr_nm
    sampler = _sky_sampler(r)
    rng = np.random.default_rng(seed)
    out = np.zeros((batches, 3))
    for k in range(3):
        lam = W[k] * lsky * np.exp(-w.attenuation_per_m * PROBE_RANGE_M)
        for i in range(batches):
            out[i, k] = -np.log(_independent_ed_ratio(w, lam, sampler, depths, photons, rng)) / (depths[1] - depths[0])
    return out.mean(axis=0), out.std(axis=0, ddof=1) / np.sqrt(batches)


def test_probe_with_the_analytic_integrator_gives_the_clear_water_kd(tmp_path):
    """Fast: the probe pipeline end to end, on the closed-form integrator in water without
    scattering, where E_d(z) = int g(theta) L_sky exp(-a z / cos theta) cos theta dw exactly."""
    from colorshift.sim.render.kd_probe import PROBE_RANGE_M, kd_by_rendering, probe_spec
    from colorshift.sim.scene.resolve import resolve
    from colorshift.sim.scene.spec import check_scene_dict

    base = _probe_base(tmp_path, {"type": "III", "scattering": False})
    depths = (1.0, 4.0)
    got = kd_by_rendering(base, integrator="analytic", depths_m=depths, spp=1, seeds=2)
    r = resolve(check_scene_dict(probe_spec(base, depths[0])))
    illum, w = r.illumination, r.water
    theta = np.linspace(0, illum.snell_window_half_angle_rad, 2001)
    g = illum.sky_factor(theta) * np.cos(theta) * np.sin(theta)
    W = r.responses.weights[0]
    lam = W * (illum.sky_radiance_w_m2_sr_nm * np.exp(-w.attenuation_per_m * PROBE_RANGE_M))[None, :]
    ed = [lam @ np.trapezoid(g[:, None] * np.exp(-np.outer(z / np.cos(theta), w.attenuation_per_m)), theta, axis=0)
          for z in depths]
    expected = np.log(ed[0] / ed[1]) / (depths[1] - depths[0])
    assert np.allclose(got.kd_per_m, expected, rtol=2e-3), (got.kd_per_m, expected)


@pytest.mark.slow
def test_kd_by_rendering_volpathmis_matches_the_independent_monte_carlo(tmp_path):
    """3C (turbid: Kd is far below c), sky light, narrow bands at 650/550/450 nm, 1 m and 4 m.
    volpathmis (and full-transport, where that integrator exists) must agree with the independent
    Monte Carlo; beer-lambert (single scattering, light attenuated by about c) must not - the
    negative control."""
    from colorshift.sim.render.kd_probe import kd_by_rendering

    base = _probe_base(tmp_path, {"type": "3C"})
    depths = (1.0, 4.0)
    ref, ref_sigma = _independent_kd(base, depths)
    vp = kd_by_rendering(base, integrator="volpathmis", depths_m=depths, spp=256, seeds=4)
    z = (vp.kd_per_m - ref) / np.hypot(vp.sigma_per_m, ref_sigma)
    assert np.all(np.abs(z) < Z_MAX), (vp.kd_per_m, vp.sigma_per_m, ref, ref_sigma)
    from colorshift.sim.scene.spec import INTEGRATORS

    if "full-transport" in INTEGRATORS:   # the transport branch's integrator, once merged
        ft = kd_by_rendering(base, integrator="full-transport", depths_m=depths, spp=64, seeds=4)
        z_ft = (ft.kd_per_m - ref) / np.hypot(ft.sigma_per_m, ref_sigma)
        assert np.all(np.abs(z_ft) < Z_MAX), (ft.kd_per_m, ft.sigma_per_m, ref, ref_sigma)
    bl = kd_by_rendering(base, integrator="beer-lambert", depths_m=depths, spp=64, seeds=4)
    z_bl = (bl.kd_per_m - ref) / np.hypot(bl.sigma_per_m, ref_sigma)
    assert np.all(np.abs(z_bl) > Z_MAX), (bl.kd_per_m, ref)
