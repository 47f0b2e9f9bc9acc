"""Optically active constituents for a custom water body.

CDOM absorption, exponential in wavelength: a_g(l) = a_g(440) exp(-S (l - 440)), with default
slope S = 0.014 1/nm (A. Bricaud, A. Morel and L. Prieur, 'Absorption by dissolved organic
matter of the sea (yellow substance) in the UV and visible domains', Limnol. Oceanogr. 26(1),
43-53 (1981), DOI 10.4319/lo.1981.26.1.0043). An analytic model, defined at every wavelength.

Phytoplankton absorption: a_ph(l) = A_ph(l) Chl**E_ph(l), Bricaud et al. (1998), J. Geophys. Res.
103, 31033, DOI 10.1029/98JC02712, tabulated 400-700 nm. Outside the table: below 400 nm the
400 nm value is held, above 700 nm it is 0 (chlorophyll a's last band ends near 700 nm). Both are
modelling choices, reported in the water body's notes, not measurements.

Particle scattering: b_p(l) = 0.30 Chl**0.62 (550 / l)**n, n = 1 by default (H. R. Gordon and
A. Morel, 'Remote assessment of ocean color for interpretation of satellite visible imagery',
Springer (1983), DOI 10.1029/LN004; as used by A. Morel, J. Geophys. Res. 93, 10749 (1988),
DOI 10.1029/JC093iC09p10749). Units: Chl in mg/m3, coefficients in 1/m, wavelengths in nm.
"""

from __future__ import annotations

import numpy as np

from colorshift.sim import tables
from colorshift.errors import check_range

CDOM_DEFAULT_SLOPE_PER_NM = 0.014
BRICAUD_1998_RANGE_NM = (400.0, 700.0)


def cdom_absorption_per_m(wavelength_nm, *, a440_per_m: float,
                          slope_per_nm: float = CDOM_DEFAULT_SLOPE_PER_NM) -> np.ndarray:
    a440 = check_range(a440_per_m, 0.0, 50.0, name="cdom_a440_per_m", unit="1/m")
    s = check_range(slope_per_nm, 0.005, 0.03, name="cdom_slope_per_nm", unit="1/nm")
    return a440 * np.exp(-s * (np.asarray(wavelength_nm, dtype=float) - 440.0))


def phytoplankton_absorption_bricaud_1998(wavelength_nm, *, chlorophyll_mg_m3: float) -> np.ndarray:
    chl = check_range(chlorophyll_mg_m3, 0.0, 100.0, name="chlorophyll_mg_m3", unit="mg/m3")
    wl = np.asarray(wavelength_nm, dtype=float)
    if chl == 0:
        return np.zeros_like(wl)
    table = tables.load("bricaud_1998_aph")
    lo, hi = BRICAUD_1998_RANGE_NM
    inside = np.clip(wl, lo, hi)
    a = np.interp(inside, table["wavelength_nm"], table["A_ph"])
    e = np.interp(inside, table["wavelength_nm"], table["E_ph"])
    out = a * chl**e
    return np.where(wl > hi, 0.0, out)


def particle_scattering_gordon_morel_1983(wavelength_nm, *, chlorophyll_mg_m3: float,
                                          exponent: float = 1.0) -> np.ndarray:
    chl = check_range(chlorophyll_mg_m3, 0.0, 100.0, name="chlorophyll_mg_m3", unit="mg/m3")
    n = check_range(exponent, 0.0, 3.0, name="particle_scattering_exponent")
    return 0.30 * chl**0.62 * (550.0 / np.asarray(wavelength_nm, dtype=float)) ** n


#: Keys a custom water body takes, with defaults.
CUSTOM_DEFAULTS = {
    "chlorophyll_mg_m3": 0.0,
    "cdom_a440_per_m": 0.0,
    "cdom_slope_per_nm": CDOM_DEFAULT_SLOPE_PER_NM,
    "particle_scattering_550_per_m": None,
    "particle_scattering_exponent": 1.0,
}
