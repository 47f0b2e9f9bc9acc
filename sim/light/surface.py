"""The flat air-water surface: Snell refraction, Fresnel transmittance, Snell's window, n^2 law.

Angles are from the vertical (zenith) in radians unless the name ends in ``_deg``.

* Snell: sin(theta_air) = n sin(theta_water).
* Fresnel transmittance of unpolarised light, T = 1 - (R_s + R_p) / 2 (Born & Wolf,
  'Principles of Optics', 7th ed., Cambridge 1999, section 1.5.2, DOI 10.1017/CBO9781139644181);
  at normal incidence R = ((n - 1) / (n + 1))^2 = 0.020 for n = 1.333.
* Snell's window: sky light reaches the water only within theta_c = asin(1/n) of the zenith,
  48.6 deg for n = 1.333.
* n^2 law of radiance: L_water = T n^2 L_air (Mobley, 'Light and Water', Academic Press 1994,
  section 4.3).

The refractive index of water defaults to 1.34 (sea water near 550 nm: Quan & Fry 1995 give
1.339 at 20 C, 35 PSU); it is a scalar here because the renderer's geometry is not dispersive.
"""

from __future__ import annotations

import numpy as np

from colorshift.errors import check_range

WATER_REFRACTIVE_INDEX = 1.34


def check_refractive_index(n: float) -> float:
    return check_range(n, 1.0, 2.0, name="refractive index of water")


def refracted_angle_rad(theta_air_rad, n: float = WATER_REFRACTIVE_INDEX):
    """Angle below the surface of a ray that arrives from the air at ``theta_air_rad``."""
    return np.arcsin(np.sin(np.asarray(theta_air_rad, dtype=float)) / n)


def air_angle_rad(theta_water_rad, n: float = WATER_REFRACTIVE_INDEX):
    """Angle in the air of the ray seen underwater at ``theta_water_rad`` (NaN outside the window)."""
    s = n * np.sin(np.asarray(theta_water_rad, dtype=float))
    with np.errstate(invalid="ignore"):
        return np.where(s <= 1.0, np.arcsin(np.clip(s, -1, 1)), np.nan)


def fresnel_reflectance(theta_incident_rad, n1: float = 1.0, n2: float = WATER_REFRACTIVE_INDEX):
    """Unpolarised Fresnel reflectance at a flat interface from medium n1 into n2 (1 if TIR)."""
    ti = np.asarray(theta_incident_rad, dtype=float)
    sin_t = n1 / n2 * np.sin(ti)
    tir = sin_t >= 1.0
    cos_i = np.cos(ti)
    cos_t = np.sqrt(np.clip(1.0 - sin_t**2, 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        rs = ((n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t)) ** 2
        rp = ((n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i)) ** 2
    r = 0.5 * (rs + rp)
    return np.where(tir, 1.0, np.nan_to_num(r, nan=1.0))


def fresnel_transmittance(theta_incident_rad, n1: float = 1.0, n2: float = WATER_REFRACTIVE_INDEX):
    """Unpolarised Fresnel transmittance 1 - R."""
    return 1.0 - fresnel_reflectance(theta_incident_rad, n1, n2)


def snell_window_half_angle_deg(n: float = WATER_REFRACTIVE_INDEX) -> float:
    """Half-angle of Snell's window, degrees from the zenith."""
    return float(np.degrees(np.arcsin(1.0 / check_refractive_index(n))))


def underwater_sky_radiance_factor(theta_water_rad, n: float = WATER_REFRACTIVE_INDEX):
    """L_water / L_air for a ray seen underwater at ``theta_water_rad`` from the zenith:
    T(theta_air) n^2 inside Snell's window, 0 outside."""
    theta_air = air_angle_rad(theta_water_rad, n)
    inside = np.isfinite(theta_air)
    factor = fresnel_transmittance(np.where(inside, theta_air, 0.0), 1.0, n) * n * n
    return np.where(inside, factor, 0.0)


def sun_direction_above(zenith_deg: float, azimuth_deg: float) -> np.ndarray:
    """Unit vector towards the sun (z up, azimuth clockwise from +y towards +x)."""
    z = np.radians(check_range(zenith_deg, 0.0, 89.9, name="sun zenith", unit="deg"))
    a = np.radians(check_range(azimuth_deg, -360.0, 360.0, name="sun azimuth", unit="deg"))
    return np.array([np.sin(z) * np.sin(a), np.sin(z) * np.cos(a), np.cos(z)])


def refracted_sun(zenith_deg: float, azimuth_deg: float, n: float = WATER_REFRACTIVE_INDEX):
    """The sun's beam below a flat surface.

    Returns ``(travel_direction, theta_water_rad, transmittance, normal_irradiance_factor)``:
    the unit vector the light travels along underwater (pointing down), its angle from the
    vertical, the Fresnel transmittance, and E_water_normal / E_air_normal = T cos(theta_s) /
    cos(theta_w), the irradiance on a plane normal to the refracted beam per unit irradiance on
    a plane normal to the beam above the water (the beam's footprint widens on refraction).
    """
    n = check_refractive_index(n)
    to_sun = sun_direction_above(zenith_deg, azimuth_deg)
    theta_s = np.radians(zenith_deg)
    theta_w = float(refracted_angle_rad(theta_s, n))
    t = float(fresnel_transmittance(theta_s, 1.0, n))
    horiz = to_sun[:2]
    norm = np.linalg.norm(horiz)
    horiz = horiz / norm if norm > 0 else np.zeros(2)
    travel = np.array([-np.sin(theta_w) * horiz[0], -np.sin(theta_w) * horiz[1], -np.cos(theta_w)])
    factor = t * np.cos(theta_s) / np.cos(theta_w)
    return travel, theta_w, t, factor
