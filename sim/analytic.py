"""The analytic model: closed-form images of Lambertian surfaces in non-scattering water.

docs/design.md section 2 with b = 0. For a pixel that sees a Lambertian point of reflectance rho(l)
at range r (m) and depth z (m below the surface), with surface normal N::

    L(l)  = rho(l) / pi * [E_sun(l) + E_sky(l)] * exp(-c(l) r)
    E_sun = V * max(0, N . s) * E_w(l) * exp(-c(l) z / cos(theta_w))
    E_sky = integral over Snell's window of T n^2 L_sky(l) exp(-c(l) z / cos(theta)) max(0, N . w) dw
    value_ik = sum_l W_ik(l) L(l)                       (images i, channels k; colorshift.sim.camera.response)

s is the direction towards the refracted sun, V its visibility (1 unless a shadow mask is given),
E_w the refracted beam's normal irradiance (colorshift.sim.light.illumination). The sky integral is a
32-point Gauss-Legendre rule in theta over the window with the azimuth integral of the clamped
cosine done in closed form. Sky light blocked by the scene itself is not modelled.

With a scattering water body the same formulas give the directly transmitted light only (c = a + b
in both exponentials, no in-scattered light, no blur): exact for b = 0, the reference for the
renderer's clear-water tests, and a fast approximation for studies.

Where it holds (measured, not assumed): light at depth in scattering water follows the diffuse
attenuation Kd(l), not c(l)/cos(theta_w). :func:`beam_attenuation_depth_limit_m` gives the depth
to which exp(-c z / cos theta_w) stays within a tolerance (default 5 %) of E_d(z) from full
radiative transfer (:mod:`colorshift.sim.water.kd_monte_carlo`, which agrees with volpathmis
rendered through the irradiance probe, tests/sim/test_kd.py). With the Jerlov types as
calibrated (sun at 30 deg, 450 / 550 / 650 nm) that depth is 30 / 130 / inf m in pure sea
water, 29 / inf / 12 m in I, 11 / 16 / 9 m in IA, 0.8-1.1 m in IB, 0.26-0.31 m in II, 0.16-0.19
m in III, 7-8 cm in 3C and 1-2 cm in 9C (the README's table), so the analytic model is a
clear-water model: studies of II, III and the coastal types must be rendered with full transport
(``volpathmis`` or the default integrator), and the analytic model of those types is a
"beam-only" bound, not an image of that water. A diffuse-light term (Kd instead of c along the
sun path) was not added: a wall's irradiance in turbid water comes from the whole diffuse light
field, not a beam attenuated by Kd, and no single exponent reproduces it for every orientation.

Two evaluation methods give the same numbers: ``"table"`` (default) looks the spectral integrals
up as functions of path length (:mod:`colorshift.sim.path_tables`); ``"direct"`` integrates over the 1 nm
grid per pixel, and is kept to check the first.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from colorshift.sim import path_tables
from colorshift.sim.camera.response import ImageResponses
from colorshift.errors import InputError, check_choice
from colorshift.radiometry import azimuthal_cosine_integral  # noqa: F401 (shared with the estimators)
from colorshift.sim.light.illumination import Illumination
from colorshift.sim.spectral import GRID_NM
from colorshift.sim.water.body import WaterBody

SKY_QUADRATURE_NODES = 32


@dataclass(frozen=True, eq=False)
class PixelGeometry:
    """What each pixel sees: ranges in m along the ray, depths in m below the surface,
    unit normals (z up), material indices into a reflectance table, and validity."""

    range_m: np.ndarray
    depth_m: np.ndarray
    normal: np.ndarray
    material: np.ndarray
    valid: np.ndarray
    sun_visible: np.ndarray | None = None

    def __post_init__(self):
        shape = np.shape(self.range_m)
        for name in ("depth_m", "material", "valid"):
            if np.shape(getattr(self, name)) != shape:
                raise InputError(f"{name} has shape {np.shape(getattr(self, name))}, "
                                 f"range_m has {shape}")
        if np.shape(self.normal) != shape + (3,):
            raise InputError(f"normal must have shape {shape + (3,)}, not {np.shape(self.normal)}")
        valid = np.asarray(self.valid, dtype=bool)
        r = np.asarray(self.range_m, dtype=float)[valid]
        z = np.asarray(self.depth_m, dtype=float)[valid]
        if np.any(~np.isfinite(r)) or np.any(r < 0):
            raise InputError("range_m must be finite and >= 0 m at valid pixels")
        if np.any(~np.isfinite(z)) or np.any(z < 0):
            raise InputError("depth_m must be finite and >= 0 m (below the surface) at valid pixels")


def _lookup_rows(table: np.ndarray, material: np.ndarray, paths: np.ndarray) -> np.ndarray:
    """table (i, k, m, P) at each pixel's material and paths (n,) or (n, q): (n, i, k[, q])."""
    i, f = path_tables.path_to_index(paths)
    m = material.reshape((-1,) + (1,) * (paths.ndim - 1))
    v = table[:, :, m, i] * (1 - f) + table[:, :, m, i + 1] * f            # (i, k, n[, q])
    return np.moveaxis(v, 2, 0)


def sky_quadrature(illum: Illumination, n: int = SKY_QUADRATURE_NODES):
    """Gauss-Legendre nodes theta_q over Snell's window and weights w_q sin(theta_q) g(theta_q)."""
    x, w = np.polynomial.legendre.leggauss(n)
    half = illum.snell_window_half_angle_rad
    theta = (x + 1) * half / 2
    weights = w * half / 2 * np.sin(theta) * illum.sky_factor(theta)
    return theta, weights


def linear_images(geometry: PixelGeometry, reflectance: np.ndarray, water: WaterBody,
                  illum: Illumination, responses: ImageResponses, *,
                  method: str = "table", chunk: int = 16384) -> dict[str, np.ndarray]:
    """Linear camera-RGB images, one per entry of ``responses.image_names`` (H x W x 3).

    ``reflectance``: (n_materials, len(GRID_NM)) Lambertian reflectance in [0, 1].
    """
    check_choice(method, ("table", "direct"), name="analytic method")
    rho = np.atleast_2d(np.asarray(reflectance, dtype=float))
    if rho.shape[1] != len(GRID_NM):
        raise InputError(f"reflectance needs {len(GRID_NM)} values per material (360-830 nm, 1 nm)")
    if np.any(~np.isfinite(rho)) or np.any(rho < 0) or np.any(rho > 1):
        raise InputError("reflectance must lie in [0, 1]")
    shape = np.shape(geometry.range_m)
    valid = np.asarray(geometry.valid, dtype=bool).ravel()
    mat = np.asarray(geometry.material).ravel()
    if valid.any() and (mat[valid].min() < 0 or mat[valid].max() >= len(rho)):
        raise InputError(f"material index outside 0..{len(rho) - 1}")
    r = np.asarray(geometry.range_m, dtype=float).ravel()
    z = np.asarray(geometry.depth_m, dtype=float).ravel()
    normal = np.asarray(geometry.normal, dtype=float).reshape(-1, 3)
    vis = (np.ones_like(r) if geometry.sun_visible is None
           else np.asarray(geometry.sun_visible, dtype=float).ravel())

    c = water.attenuation_per_m
    to_sun = -illum.sun_travel_direction
    sec_w = 1.0 / np.cos(illum.sun_water_angle_rad)
    theta_q, w_q = sky_quadrature(illum)
    sec_q = 1.0 / np.cos(theta_q)
    tilt = np.arccos(np.clip(normal[:, 2], -1.0, 1.0))
    cos_sun = np.clip(normal @ to_sun, 0.0, None) * vis

    n_img = len(responses.image_names)
    out = np.zeros((len(r), n_img, 3))
    idx = np.flatnonzero(valid)
    W = responses.weights
    if method == "table":
        e_w = illum.sun_underwater_irradiance_w_m2_nm
        f_sun = path_tables.path_integrals(W, c, rho * e_w / np.pi)               # (i, k, m, P)
        f_sky = path_tables.path_integrals(W, c, rho * illum.sky_radiance_w_m2_sr_nm / np.pi)
        for start in range(0, len(idx), chunk):
            p = idx[start:start + chunk]
            m = mat[p]
            val = cos_sun[p, None, None] * _lookup_rows(f_sun, m, z[p] * sec_w + r[p])
            if illum.has_sky:
                a_q = azimuthal_cosine_integral(tilt[p], theta_q) * w_q           # (n, q)
                paths = z[p, None] * sec_q[None, :] + r[p, None]                   # (n, q)
                sky = (_lookup_rows(f_sky, m, paths) * a_q[:, None, None, :]).sum(axis=-1)
                val = val + sky
            out[p] = val
    else:
        e_w = illum.sun_underwater_irradiance_w_m2_nm
        lsky = illum.sky_radiance_w_m2_sr_nm
        for start in range(0, len(idx), 512):
            p = idx[start:start + 512]
            e = cos_sun[p, None] * e_w[None, :] * np.exp(-np.outer(z[p] * sec_w, c))
            if illum.has_sky:
                a_q = azimuthal_cosine_integral(tilt[p], theta_q) * w_q
                decay = np.exp(-(z[p, None, None] * sec_q[None, :, None]) * c[None, None, :])
                e = e + lsky[None, :] * np.einsum("nq,nql->nl", a_q, decay)
            radiance = rho[mat[p]] / np.pi * e * np.exp(-np.outer(r[p], c))
            out[p] = np.einsum("ikl,nl->nik", W, radiance)
    return {name: out[:, i, :].reshape(shape + (3,)) for i, name in enumerate(responses.image_names)}


def beam_attenuation_depth_limit_m(water: WaterBody, *, wavelengths_nm=(450.0, 550.0, 650.0),
                                   tolerance: float = 0.05, sun_zenith_deg: float = 30.0,
                                   photons: int = 10000) -> dict[float, float]:
    """Depth (m) to which the model's sun-path attenuation exp(-c z / mu_w) is within ``tolerance``
    of E_d(z) by full transport, exp(-Kd z): z = -ln(1 - tolerance) / (c / mu_w - Kd), per
    wavelength (inf where c / mu_w <= Kd). Kd from the seeded plane-parallel Monte Carlo."""
    from colorshift.sim.water.kd_monte_carlo import KD_REFRACTIVE_INDEX, kd_monte_carlo

    mu_w = float(np.sqrt(1 - (np.sin(np.radians(sun_zenith_deg)) / KD_REFRACTIVE_INDEX) ** 2))
    out = {}
    for est in kd_monte_carlo(water, wavelengths_nm, sun_zenith_deg=sun_zenith_deg, photons=photons, batches=4):
        excess = float(water.c(est.wavelength_nm)) / mu_w - est.kd_per_m
        out[float(est.wavelength_nm)] = float("inf") if excess <= 0 else float(-np.log(1 - tolerance) / excess)
    return out
