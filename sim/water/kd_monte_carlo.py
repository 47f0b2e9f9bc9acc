"""Kd(l) of a water body by radiative transfer: a seeded plane-parallel Monte Carlo.

The diffuse attenuation of downward irradiance is not an IOP: it depends on a, b, the phase
function and the light field. This module computes it from the IOPs the way Jerlov's Kd was
measured - downward planar irradiance E_d(z) just below a flat surface in deep homogeneous water
under the sun - so that the water types can be checked against (and calibrated to) Jerlov's
Table XXVII (:mod:`colorshift.sim.water.jerlov_kd`).

Set-up (the ``KD_*`` constants): sun at ``KD_SUN_ZENITH_DEG`` in air, refracted by Snell's law
(n = 1.34) into the water, unit irradiance just below the surface; no sky, no Fresnel reflection
of upwelling light at the surface (the upwelling light leaves: for these waters E_u/E_d < 5 %,
and what the surface would send back changes E_d nearly uniformly, so its effect on the Kd ratio
is below 1 %). Photons take free paths ~ Exp(c), keep weight * (b/c) at each event (implicit
capture, Russian roulette below 1e-3), and scatter by the water's phase function at that
wavelength (:mod:`colorshift.sim.render.phase_tables`: the component is drawn with probability
b_k(l)/b(l), the cosine from its linearly interpolated node table). E_d(z) / E_d(0) is the weight
of downward crossings of the plane z per photon.

Kd is the mean over the first attenuation depth: Kd = 1 / z_1 where E_d(z_1) = E_d(0) / e (the
layer that sets the colour of a scene and that remote sensing sees; Gordon & McCluney 1975,
Appl. Opt. 14, 413, DOI 10.1364/AO.14.000413). Its standard error comes from ``KD_BATCHES``
independent batches (seeds from :func:`colorshift.seeds.derive`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from colorshift import seeds

KD_SUN_ZENITH_DEG = 30.0
KD_REFRACTIVE_INDEX = 1.34
KD_BATCHES = 8
KD_PHOTONS = 40_000
KD_ROOT_SEED = 1976
KD_DEPTH_PLANES = 241


@dataclass(frozen=True)
class KdEstimate:
    wavelength_nm: float
    kd_per_m: float
    sigma_per_m: float
    layer_m: float           # z_1, the first attenuation depth


def _refracted_cos(sun_zenith_deg: float, n: float) -> float:
    s = np.sin(np.radians(sun_zenith_deg)) / n
    return float(np.sqrt(1 - s * s))


def downwelling_profile(a_per_m: float, components_b_per_m, nodes_per_sr, mu_nodes, depths_m, *,
                        mu0: float, photons: int, rng: np.random.Generator) -> np.ndarray:
    """E_d(depths) / E_d(0) for one wavelength (arrays of the scattering components b_k and
    their node tables). Photons below the last plane by more than its depth are dropped."""
    from colorshift.sim.render.phase_tables import sample_linear

    bk = np.asarray(components_b_per_m, float)
    b = float(bk.sum())
    c = float(a_per_m) + b
    albedo = b / c
    comp_p = bk / b if b > 0 else np.ones_like(bk) / len(bk)
    z_planes = np.asarray(depths_m, float)
    z_stop = 2 * z_planes[-1]
    n_planes = len(z_planes)
    counts = np.zeros(n_planes + 1)
    z = np.zeros(photons)
    mu = np.full(photons, mu0)
    w = np.ones(photons)
    while len(z):
        s = -np.log(1.0 - rng.random(len(z))) / c
        z_new = z + s * mu
        down = mu > 0
        # planes with z_old < plane <= z_new are crossed downwards (the plane at 0 counts once,
        # at the start); upward moves cross none downwards
        i0 = np.searchsorted(z_planes, z[down], side="right")
        i1 = np.searchsorted(z_planes, z_new[down], side="right")
        np.add.at(counts, i0, w[down])
        np.add.at(counts, i1, -w[down])
        alive = (z_new > 0) & (z_new < z_stop)
        z, mu, w = z_new[alive], mu[alive], w[alive] * albedo
        if not len(z) or b == 0:
            break
        # Russian roulette
        low = w < 1e-3
        if low.any():
            keep = rng.random(int(low.sum())) < 0.1
            w[low] = np.where(keep, w[low] * 10.0, 0.0)
            live = w > 0
            z, mu, w = z[live], mu[live], w[live]
        # scatter
        k = rng.choice(len(bk), size=len(z), p=comp_p)
        cos_t = np.empty(len(z))
        for j in range(len(bk)):
            sel = k == j
            cos_t[sel] = sample_linear(mu_nodes, nodes_per_sr[j], rng.random(int(sel.sum())))
        phi = 2 * np.pi * rng.random(len(z))
        sin_t = np.sqrt(np.maximum(1 - cos_t**2, 0.0))
        mu = np.clip(mu * cos_t + np.sqrt(np.maximum(1 - mu**2, 0.0)) * sin_t * np.cos(phi), -1.0, 1.0)
    profile = np.cumsum(counts)[:n_planes]
    # the plane at z = 0: every photon crosses it once, downwards, at the start
    profile[0] = photons
    return profile / photons


def _first_attenuation_depth(depths, profile) -> float:
    lnp = np.log(np.maximum(profile, 1e-300))
    below = np.flatnonzero(lnp <= -1.0)
    if not len(below):
        return float("nan")
    j = below[0]
    z0, z1, l0, l1 = depths[j - 1], depths[j], lnp[j - 1], lnp[j]
    return float(z0 + (-1.0 - l0) * (z1 - z0) / (l1 - l0))


def kd_monte_carlo(water, wavelengths_nm, *, sun_zenith_deg: float = KD_SUN_ZENITH_DEG,
                   photons: int = KD_PHOTONS, batches: int = KD_BATCHES, seed: int = KD_ROOT_SEED,
                   absorption_per_m=None) -> list[KdEstimate]:
    """Kd at each wavelength of ``water`` (a WaterBody); ``absorption_per_m`` (on the body's
    grid) replaces its absorption, for fitting. Same seed, same numbers."""
    from colorshift.sim.render.phase_tables import interpolant_backscatter_fraction, water_phase

    ph = water_phase(water)
    a_grid = water.absorption_per_m if absorption_per_m is None else np.asarray(absorption_per_m, float)
    mu0 = _refracted_cos(sun_zenith_deg, KD_REFRACTIVE_INDEX)
    out = []
    for wl in np.atleast_1d(np.asarray(wavelengths_nm, float)):
        a = float(np.interp(wl, water.wavelength_nm, a_grid))
        bk = np.array([np.interp(wl, ph.wavelength_nm, row) for row in ph.scattering_per_m])
        # depth grid from a first guess of Kd (a + b_b) / mu0 (only sets the planes' spacing)
        bb = float(sum(bk[j] * interpolant_backscatter_fraction(ph.mu_nodes, ph.nodes_per_sr[j])
                       for j in range(len(bk))))
        guess = (a + bb) / mu0
        depths = np.linspace(0.0, 2.5 / guess, KD_DEPTH_PLANES)
        kds = []
        for batch in range(batches):
            rng = seeds.rng(seed, "kd", water.water_type, f"{wl:g}", batch)
            prof = downwelling_profile(a, bk, ph.nodes_per_sr, ph.mu_nodes, depths, mu0=mu0,
                                       photons=photons, rng=rng)
            kds.append(1.0 / _first_attenuation_depth(depths, prof))
        kds = np.array(kds)
        kd = float(np.mean(kds))
        out.append(KdEstimate(float(wl), kd, float(np.std(kds, ddof=1) / np.sqrt(batches)), 1.0 / kd))
    return out
