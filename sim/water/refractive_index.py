"""Refractive index of sea water and of air.

Sea water relative to air: X. Quan and E. S. Fry, 'Empirical equation for the index of refraction
of seawater', Appl. Opt. 34(18), 3477-3480 (1995), DOI 10.1364/AO.34.003477; fitted for
400-700 nm, 0-30 C, 0-35 PSU. It is used over 360-830 nm and -2..40 C here, as Zhang et al.
(2009) use it over their whole range; :data:`QUAN_FRY_FIT_RANGE` lets callers say so.

Air: P. E. Ciddor, 'Refractive index of air: new equations for the visible and near infrared',
Appl. Opt. 35(9), 1566-1573 (1996), DOI 10.1364/AO.35.001566 (standard dry air), the form used by
Zhang et al. (2009) to make the index absolute.
"""

from __future__ import annotations

import numpy as np

QUAN_FRY_FIT_RANGE = {"wavelength_nm": (400.0, 700.0), "temperature_c": (0.0, 30.0),
                      "salinity_psu": (0.0, 35.0)}

_N = (1.31405, 1.779e-4, -1.05e-6, 1.6e-8, -2.02e-6, 15.868, 0.01155, -0.00423, -4382.0, 1.1455e6)


def air_ciddor_1996(wavelength_nm):
    """Refractive index of standard dry air (Ciddor 1996)."""
    sigma2 = 1.0 / (np.asarray(wavelength_nm, dtype=float) / 1e3) ** 2  # 1/um^2
    return 1.0 + (5792105.0 / (238.0185 - sigma2) + 167917.0 / (57.362 - sigma2)) / 1e8


def seawater_quan_fry_1995(wavelength_nm, temperature_c, salinity_psu):
    """Refractive index of sea water relative to air (Quan & Fry 1995)."""
    wl = np.asarray(wavelength_nm, dtype=float)
    t = float(temperature_c)
    s = float(salinity_psu)
    n0, n1, n2, n3, n4, n5, n6, n7, n8, n9 = _N
    return (n0 + (n1 + n2 * t + n3 * t**2) * s + n4 * t**2 + (n5 + n6 * s + n7 * t) / wl
            + n8 / wl**2 + n9 / wl**3)


def seawater_absolute(wavelength_nm, temperature_c, salinity_psu):
    """Absolute refractive index of sea water and its derivative d n / d S (per PSU)."""
    wl = np.asarray(wavelength_nm, dtype=float)
    n_air = air_ciddor_1996(wl)
    n_rel = seawater_quan_fry_1995(wl, temperature_c, salinity_psu)
    _, n1, n2, n3, _, _, n6, _, _, _ = _N
    t = float(temperature_c)
    dn_ds = (n1 + n2 * t + n3 * t**2 + n6 / wl) * n_air
    return n_rel * n_air, dn_ds


def in_fit_range(wavelength_nm, temperature_c, salinity_psu) -> bool:
    wl = np.asarray(wavelength_nm, dtype=float)
    r = QUAN_FRY_FIT_RANGE
    return bool(np.all((wl >= r["wavelength_nm"][0]) & (wl <= r["wavelength_nm"][1]))
                and r["temperature_c"][0] <= temperature_c <= r["temperature_c"][1]
                and r["salinity_psu"][0] <= salinity_psu <= r["salinity_psu"][1])
