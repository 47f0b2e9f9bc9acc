"""Sun and sky above the water.

Both are CIE daylight spectra (CIE 015:2018 'Colorimetry', 4th ed., DOI 10.25039/TR.015.2018,
the D-series of Judd, MacAdam & Wyszecki 1964, DOI 10.1364/JOSA.54.001031), computed by
colour-science over 300-830 nm:

* Sun: direct-beam spectral irradiance on a plane normal to the beam, W m^-2 nm^-1,
  E_sun(l) = E_560 * S_D(l; CCT) / S_D(560; CCT), CCT 5500 K (D55) by default and E_560 =
  1.4 W m^-2 nm^-1, the order of the ASTM G-173 direct-normal reference spectrum near 560 nm.
* Sky: uniform radiance over the upper hemisphere, W m^-2 sr^-1 nm^-1,
  L_sky(l) = L_560 * S_D65(l) / S_D65(560), L_560 = 0.06 by default (clear-sky diffuse
  irradiance pi L of about 0.19 W m^-2 nm^-1). D65 because Mitsuba's environment emitter in
  spectral variants turns RGB into D65-shaped spectra: a grey environment map is exactly D65.

Neither is an atmospheric radiative-transfer model: real sun and sky spectra change with solar
elevation, aerosols and water vapour. They set realistic spectral shapes and magnitudes, and both
can be scaled from the scene file.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from colorshift.errors import check_range
from colorshift.sim.spectral import GRID_NM

DEFAULT_SUN_CCT_K = 5500.0
DEFAULT_SUN_IRRADIANCE_560_W_M2_NM = 1.4
DEFAULT_SKY_RADIANCE_560_W_M2_SR_NM = 0.06


@lru_cache(maxsize=32)
def _d_series(cct_k: float | None) -> tuple[np.ndarray, np.ndarray]:
    import colour

    if cct_k is None:  # D65 from its standard chromaticity
        xy = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]
    else:
        # Nominal D-series CCTs (D55 = 5500) use the old c2 = 1.4380e-2 m K.
        xy = colour.temperature.CCT_to_xy_CIE_D(cct_k * 1.4388 / 1.4380)
    sd = colour.sd_CIE_illuminant_D_series(xy)
    return np.asarray(sd.wavelengths, dtype=float), np.asarray(sd.values, dtype=float)


def _relative(wavelength_nm, cct_k):
    wl, values = _d_series(cct_k)
    return np.interp(np.asarray(wavelength_nm, dtype=float), wl, values) / np.interp(560.0, wl, values)


def cie_daylight_relative(wavelength_nm, cct_k: float) -> np.ndarray:
    """CIE D-series relative spectral power at nominal CCT ``cct_k`` (4000-25000 K), 1 at 560 nm."""
    cct = check_range(cct_k, 4000.0, 25000.0, name="daylight CCT", unit="K")
    return _relative(wavelength_nm, round(cct, 3))


def cie_d65_relative(wavelength_nm) -> np.ndarray:
    """CIE D65 relative spectral power, 1 at 560 nm."""
    return _relative(wavelength_nm, None)


def sun_irradiance_w_m2_nm(wavelength_nm=GRID_NM, *, cct_k: float = DEFAULT_SUN_CCT_K,
                           irradiance_560_w_m2_nm: float = DEFAULT_SUN_IRRADIANCE_560_W_M2_NM):
    e560 = check_range(irradiance_560_w_m2_nm, 0.0, 10.0, name="sun irradiance at 560 nm",
                       unit="W/m2/nm")
    return e560 * cie_daylight_relative(wavelength_nm, cct_k)


def sky_radiance_w_m2_sr_nm(wavelength_nm=GRID_NM, *,
                            radiance_560_w_m2_sr_nm: float = DEFAULT_SKY_RADIANCE_560_W_M2_SR_NM):
    l560 = check_range(radiance_560_w_m2_sr_nm, 0.0, 10.0, name="sky radiance at 560 nm",
                       unit="W/m2/sr/nm")
    return l560 * cie_d65_relative(wavelength_nm)
