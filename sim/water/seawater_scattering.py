"""Scattering by pure sea water: Zhang, Hu & He (2009), with its phase function.

X. Zhang, L. Hu and M.-X. He, 'Scattering by pure seawater: effect of salinity', Opt. Express
17(7), 5698-5710 (2009), DOI 10.1364/OE.17.005698. Density fluctuations (Zhang & Hu 2009,
Opt. Express 17, 1671, DOI 10.1364/OE.17.001671, with the Proutiere-Megnassan-Hucteau density
derivative of the refractive index) plus concentration fluctuations of sea salt::

    beta(90)  = beta_df + beta_cf                                   [1/(m sr)]
    beta(psi) = beta(90) * (1 + cos^2 psi * (1 - delta) / (1 + delta))
    b         = 8 pi / 3 * beta(90) * (2 + delta) / (1 + delta)     [1/m]

with depolarisation ratio delta = 0.039 (Farinato & Rowell 1976). Ingredients: refractive index
(:mod:`colorshift.sim.water.refractive_index`), isothermal compressibility (Lepple & Millero 1971, DOI
10.1016/0011-7471(71)90039-1), density (EOS-80) and the salinity derivative of the logarithm of
water activity (Millero & Leung 1976, DOI 10.2475/ajs.276.9.1035), all as in Zhang et al.

Checked against Zhang & Hu (2009) Table 1: beta(90) of pure water at 20 C is 4.500e-4 at 366 nm
and 0.650e-4 at 578 nm (1/(m sr)).
"""

from __future__ import annotations

import numpy as np

from colorshift.sim.water.refractive_index import seawater_absolute
from colorshift.sim.water.seawater_density import density_unesco_1981_kg_m3

DEPOLARISATION_RATIO = 0.039
_AVOGADRO = 6.0221417930e23
_BOLTZMANN = 1.3806503e-23
_WATER_MOLAR_MASS_KG = 18e-3

CITATION = ("Zhang, Hu & He (2009) Opt. Express 17, 5698, DOI 10.1364/OE.17.005698")


def _isothermal_compressibility_per_pa(t, s):
    """Lepple & Millero (1971) secant bulk modulus at one atmosphere, as 1/Pa."""
    kw = 19652.21 + 148.4206 * t - 2.327105 * t**2 + 1.360477e-2 * t**3 - 5.155288e-5 * t**4
    a0 = 54.6746 - 0.603459 * t + 1.09987e-2 * t**2 - 6.167e-5 * t**3
    b0 = 7.944e-2 + 1.6483e-2 * t - 5.3009e-4 * t**2
    ks = kw + a0 * s + b0 * s**1.5  # bar
    return 1.0 / ks * 1e-5


def _dln_water_activity_ds(t, s):
    """d ln(a_w) / d S, Millero & Leung (1976), per PSU."""
    return ((-5.58651e-4 + 2.40452e-7 * t - 3.12165e-9 * t**2 + 2.40808e-11 * t**3)
            + 1.5 * (1.79613e-5 - 9.9422e-8 * t + 2.08919e-9 * t**2 - 1.39872e-11 * t**3) * s**0.5
            + 2.0 * (-2.31065e-6 - 1.37674e-9 * t - 1.93316e-11 * t**2) * s)


def _pmh(n):
    """Density derivative of the refractive index, rho dn/drho (Proutiere et al. 1992 form)."""
    n2 = n * n
    return (n2 - 1.0) * (1.0 + 2.0 / 3.0 * (n2 + 2.0) * (n / 3.0 - 1.0 / 3.0 / n) ** 2)


def volume_scattering_90_per_m_sr(wavelength_nm, temperature_c: float, salinity_psu: float,
                                  *, delta: float = DEPOLARISATION_RATIO):
    """beta(90 deg) of pure sea water, 1/(m sr)."""
    wl_m = np.asarray(wavelength_nm, dtype=float) * 1e-9
    t = float(temperature_c)
    s = float(salinity_psu)
    n, dn_ds = seawater_absolute(np.asarray(wavelength_nm, dtype=float), t, s)
    compress = _isothermal_compressibility_per_pa(t, s)
    rho = float(density_unesco_1981_kg_m3(t, s))
    cabannes = (6 + 6 * delta) / (6 - 7 * delta)
    beta_df = (np.pi**2 / 2) * wl_m**-4 * _BOLTZMANN * (t + 273.15) * compress * _pmh(n) ** 2 * cabannes
    fluctuation = s * _WATER_MOLAR_MASS_KG * dn_ds**2 / rho / (-_dln_water_activity_ds(t, s)) / _AVOGADRO
    beta_cf = 2 * np.pi**2 * wl_m**-4 * n**2 * fluctuation * cabannes
    return beta_df + beta_cf


def scattering_per_m(wavelength_nm, temperature_c: float, salinity_psu: float,
                     *, delta: float = DEPOLARISATION_RATIO):
    """Total scattering coefficient b_sw of pure sea water, 1/m."""
    beta90 = volume_scattering_90_per_m_sr(wavelength_nm, temperature_c, salinity_psu, delta=delta)
    return 8 * np.pi / 3 * beta90 * (2 + delta) / (1 + delta)


def phase_function_per_sr(cos_theta, *, delta: float = DEPOLARISATION_RATIO):
    """Normalised phase function of pure sea water, 1/sr (integrates to 1 over the sphere)."""
    mu = np.asarray(cos_theta, dtype=float)
    r = (1 - delta) / (1 + delta)
    return (1 + r * mu**2) / (4 * np.pi * (1 + r / 3))
