"""Density of sea water at atmospheric pressure, and sea-salt concentration in g/L.

Density: the one-atmosphere International Equation of State of Seawater (EOS-80),
F. J. Millero and A. Poisson, 'International one-atmosphere equation of state of seawater',
Deep-Sea Res. 28A(6), 625-629 (1981), DOI 10.1016/0198-0149(81)90122-9, as adopted in UNESCO
Technical Paper in Marine Science 36 (1981). Valid 0-40 C, 0.5-43 practical salinity.
Temperatures here are ITS-90 and converted to IPTS-68 (T68 = 1.00024 T90) before use.

Sea-salt concentration: Roettgers et al. (2014) give Psi_S per g/L of sea salt, and practical
salinity (PSU) is not a mass. We take the reference-composition salinity
S_R = (35.16504 / 35) * S_P g/kg (F. J. Millero, R. Feistel, D. G. Wright and T. J. McDougall,
'The composition of Standard Seawater and the definition of the Reference-Composition Salinity
Scale', Deep-Sea Res. I 55, 50-72 (2008), DOI 10.1016/j.dsr.2007.10.001) and multiply by the
density: C_S [g/L] = S_R [g/kg] * rho [kg/m3] / 1000. For the thesis's water (27.55 C,
34.60 PSU) that is 35.5 g/L, not the 0.77 g/L the thesis used (it multiplied the salinity by the
density anomaly sigma_t = 22.27 kg/m3 instead of the density).
"""

from __future__ import annotations

import numpy as np

from colorshift.errors import check_range

TEMPERATURE_RANGE_C = (-2.0, 40.0)
SALINITY_RANGE_PSU = (0.0, 42.0)

#: Reference-composition salinity per unit practical salinity, g/kg (Millero et al. 2008).
REFERENCE_SALINITY_G_PER_KG_PER_PSU = 35.16504 / 35.0


def check_temperature_c(temperature_c) -> float:
    return check_range(temperature_c, *TEMPERATURE_RANGE_C, name="temperature", unit="C")


def check_salinity_psu(salinity_psu) -> float:
    return check_range(salinity_psu, *SALINITY_RANGE_PSU, name="salinity", unit="PSU")


def density_unesco_1981_kg_m3(temperature_c, salinity_psu):
    """Density of sea water at one atmosphere, kg/m3 (EOS-80, Millero & Poisson 1981)."""
    t = 1.00024 * np.asarray(temperature_c, dtype=float)  # ITS-90 -> IPTS-68
    s = np.asarray(salinity_psu, dtype=float)
    rho_w = (999.842594 + 6.793952e-2 * t - 9.095290e-3 * t**2 + 1.001685e-4 * t**3
             - 1.120083e-6 * t**4 + 6.536332e-9 * t**5)
    a = 8.24493e-1 - 4.0899e-3 * t + 7.6438e-5 * t**2 - 8.2467e-7 * t**3 + 5.3875e-9 * t**4
    b = -5.72466e-3 + 1.0227e-4 * t - 1.6546e-6 * t**2
    c = 4.8314e-4
    return rho_w + a * s + b * s**1.5 + c * s**2


def sea_salt_g_per_l(temperature_c, salinity_psu) -> float:
    """Sea-salt concentration C_S in g/L for practical salinity ``salinity_psu``."""
    t = check_temperature_c(temperature_c)
    s = check_salinity_psu(salinity_psu)
    rho = float(density_unesco_1981_kg_m3(t, s))
    return REFERENCE_SALINITY_G_PER_KG_PER_PSU * s * rho / 1000.0
