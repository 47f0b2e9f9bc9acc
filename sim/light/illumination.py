"""Sun and sky as seen from below a flat surface: what the analytic model and renderer share.

The sun is a collimated beam refracted at the surface (:func:`colorshift.sim.light.surface.refracted_sun`);
below the water its irradiance on a plane normal to the beam is
E_w(l) = T(theta_s) cos(theta_s) / cos(theta_w) * E_sun(l). The sky is uniform radiance above
the water; below it, within Snell's window, radiance is T(theta_air) n^2 L_sky(l) and zero
outside (light reflected back down from below the surface is not modelled).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from colorshift.errors import check_range
from colorshift.sim.spectral import GRID_NM
from colorshift.sim.light import daylight
from colorshift.sim.light import surface


@dataclass(frozen=True, eq=False)
class Illumination:
    sun_zenith_deg: float
    sun_azimuth_deg: float
    sun_irradiance_w_m2_nm: np.ndarray      # above water, normal to the beam, on GRID_NM
    sky_radiance_w_m2_sr_nm: np.ndarray     # above water, uniform, on GRID_NM
    refractive_index: float = surface.WATER_REFRACTIVE_INDEX
    parameters: dict | None = None

    @cached_property
    def _refracted(self):
        return surface.refracted_sun(self.sun_zenith_deg, self.sun_azimuth_deg, self.refractive_index)

    @property
    def sun_travel_direction(self) -> np.ndarray:
        """Unit vector along which sunlight travels below the surface (z up; points down)."""
        return self._refracted[0]

    @property
    def sun_water_angle_rad(self) -> float:
        return self._refracted[1]

    @property
    def sun_fresnel_transmittance(self) -> float:
        return self._refracted[2]

    @cached_property
    def sun_underwater_irradiance_w_m2_nm(self) -> np.ndarray:
        """Irradiance just below the surface on a plane normal to the refracted beam."""
        return self._refracted[3] * np.asarray(self.sun_irradiance_w_m2_nm)

    @property
    def snell_window_half_angle_rad(self) -> float:
        return float(np.arcsin(1.0 / self.refractive_index))

    def sky_factor(self, theta_water_rad):
        """L_water / L_sky for a ray from ``theta_water_rad`` off the zenith (T n^2, or 0)."""
        return surface.underwater_sky_radiance_factor(theta_water_rad, self.refractive_index)

    @property
    def has_sun(self) -> bool:
        return bool(np.any(np.asarray(self.sun_irradiance_w_m2_nm) > 0))

    @property
    def has_sky(self) -> bool:
        return bool(np.any(np.asarray(self.sky_radiance_w_m2_sr_nm) > 0))

    def describe(self) -> dict:
        return {"sun_zenith_deg": self.sun_zenith_deg, "sun_azimuth_deg": self.sun_azimuth_deg,
                "refractive_index": self.refractive_index,
                "sun_water_angle_deg": float(np.degrees(self.sun_water_angle_rad)),
                "sun_fresnel_transmittance": self.sun_fresnel_transmittance,
                "snell_window_half_angle_deg": float(np.degrees(self.snell_window_half_angle_rad)),
                **(self.parameters or {})}


def illumination(*, sun_zenith_deg: float = 30.0, sun_azimuth_deg: float = 0.0,
                 sun_enabled: bool = True, sun_cct_k: float = daylight.DEFAULT_SUN_CCT_K,
                 sun_irradiance_560_w_m2_nm: float = daylight.DEFAULT_SUN_IRRADIANCE_560_W_M2_NM,
                 sky_enabled: bool = True,
                 sky_radiance_560_w_m2_sr_nm: float = daylight.DEFAULT_SKY_RADIANCE_560_W_M2_SR_NM,
                 refractive_index: float = surface.WATER_REFRACTIVE_INDEX) -> Illumination:
    """Daylight (:mod:`colorshift.sim.light.daylight`) above a flat surface with the sun at the given angles."""
    check_range(sun_zenith_deg, 0.0, 89.9, name="sun zenith", unit="deg")
    check_range(sun_azimuth_deg, -360.0, 360.0, name="sun azimuth", unit="deg")
    surface.check_refractive_index(refractive_index)
    sun = (daylight.sun_irradiance_w_m2_nm(GRID_NM, cct_k=sun_cct_k,
                                           irradiance_560_w_m2_nm=sun_irradiance_560_w_m2_nm)
           if sun_enabled else np.zeros_like(GRID_NM))
    sky = (daylight.sky_radiance_w_m2_sr_nm(GRID_NM, radiance_560_w_m2_sr_nm=sky_radiance_560_w_m2_sr_nm)
           if sky_enabled else np.zeros_like(GRID_NM))
    params = {"sun_enabled": bool(sun_enabled), "sun_cct_k": sun_cct_k,
              "sun_irradiance_560_w_m2_nm": sun_irradiance_560_w_m2_nm, "sky_enabled": bool(sky_enabled),
              "sky_radiance_560_w_m2_sr_nm": sky_radiance_560_w_m2_sr_nm}
    return Illumination(float(sun_zenith_deg), float(sun_azimuth_deg), sun, sky,
                        float(refractive_index), params)
