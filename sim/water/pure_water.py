"""Absorption of pure water and pure sea water, 360-830 nm, with temperature and salinity.

Base spectrum at 22 C (the temperature Pope & Fry and Kou et al. measured at):

==============  ===========================================================================
360-370 nm      Smith & Baker (1981), Table I, DOI 10.1364/AO.20.000177 (natural waters)
370-380 nm      linear bridge from Smith & Baker's 370 nm value to Pope & Fry's 380 nm value
380-727.5 nm    Pope & Fry (1997), DOI 10.1364/AO.36.008710 (tables circulate in 1/cm: our
                copy is converted to 1/m, so 620 nm is 0.2755 1/m, not 0.002755)
727.5-830 nm    Kou, Labrie & Chylek (1993), DOI 10.1364/AO.32.003531
==============  ===========================================================================

Why Smith & Baker below 380 nm: their values join Pope & Fry's at 380 nm within a factor of 2,
whereas the newer Mason, Cone & Fry (2016) UV values are 8x lower at 380 nm and would put a
step into the spectrum; camera sensitivities are zero there, so it matters only for Mitsuba's
wavelength sampling, which needs a real, positive extinction everywhere in 360-830 nm.

Temperature and salinity (Roettgers, McKee & Utschig 2014, DOI 10.1364/OE.22.025093)::

    a(lambda, T, S) = a_22C(lambda) + Psi_T(lambda) * (T - 22 C) + Psi_S(lambda) * C_S

with Psi_T in 1/(m K), Psi_S in 1/m per g/L of sea salt and C_S the sea-salt concentration in
g/L (:func:`colorshift.sim.water.seawater_density.sea_salt_g_per_l`). The reference temperature is that of
the base table, 22 C: the thesis's eq. 2.2 omitted it (docs/design.md section 1). Roettgers' Psi_S
starts at 400 nm; below it Psi_S = 0, as in WOPP v3 (R. Roettgers et al., 'The Water Optical
Properties Processor (WOPP)', ATBD, HZG 2016), which tabulates zero there.
"""

from __future__ import annotations

import numpy as np

from colorshift.sim import tables
from colorshift.sim.spectral import as_wavelengths_nm
from colorshift.sim.water.seawater_density import check_salinity_psu, check_temperature_c, sea_salt_g_per_l

REFERENCE_TEMPERATURE_C = 22.0
POPE_FRY_RANGE_NM = (380.0, 727.5)
SMITH_BAKER_BRIDGE_NM = (370.0, 380.0)

CITATIONS = (
    "Smith & Baker (1981) Appl. Opt. 20, 177, DOI 10.1364/AO.20.000177 (360-370 nm)",
    "Pope & Fry (1997) Appl. Opt. 36, 8710, DOI 10.1364/AO.36.008710 (380-727.5 nm)",
    "Kou, Labrie & Chylek (1993) Appl. Opt. 32, 3531, DOI 10.1364/AO.32.003531 (727.5-830 nm)",
    "Roettgers, McKee & Utschig (2014) Opt. Express 22, 25093, DOI 10.1364/OE.22.025093 "
    "(Psi_T, Psi_S)",
)


def pope_fry_1997(wavelength_nm) -> np.ndarray:
    """Pure-water absorption, 1/m, Pope & Fry (1997), 380-727.5 nm at 22 C."""
    return tables.interpolate(tables.load("pope_fry_1997_aw"), "a_per_m", wavelength_nm)


def kou_labrie_chylek_1993(wavelength_nm) -> np.ndarray:
    """Pure-water absorption, 1/m, Kou, Labrie & Chylek (1993), 700-900 nm at 22 C."""
    return tables.interpolate(tables.load("kou_labrie_chylek_1993_aw"), "a_per_m", wavelength_nm)


def smith_baker_1981(wavelength_nm) -> np.ndarray:
    """Clearest-natural-water absorption, 1/m, Smith & Baker (1981) Table I, 340-370 nm."""
    return tables.interpolate(tables.load("smith_baker_1981_aw"), "a_per_m", wavelength_nm)


def roettgers_2014_psi_t(wavelength_nm) -> np.ndarray:
    """Temperature coefficient Psi_T, 1/(m K), Roettgers et al. (2014)."""
    return tables.interpolate(tables.load("roettgers_2014_psi_t"), "psi_t_per_m_per_k", wavelength_nm)


def roettgers_2014_psi_s(wavelength_nm) -> np.ndarray:
    """Salinity coefficient Psi_S, 1/m per g/L, Roettgers et al. (2014); 0 below 400 nm (WOPP v3)."""
    wl = np.asarray(wavelength_nm, dtype=float)
    table = tables.load("roettgers_2014_psi_s")
    start = table["wavelength_nm"][0]
    out = np.zeros_like(wl)
    above = wl >= start
    out[above] = tables.interpolate(table, "psi_s_per_m_per_g_l", wl[above])
    return out


def absorption_22c_per_m(wavelength_nm) -> np.ndarray:
    """The spliced base spectrum of pure water at 22 C and zero salinity, 1/m."""
    wl = as_wavelengths_nm(wavelength_nm)
    flat = np.atleast_1d(wl).astype(float)
    out = np.empty_like(flat)
    lo, hi = SMITH_BAKER_BRIDGE_NM
    sb = flat < lo
    bridge = (flat >= lo) & (flat < hi)
    pf = (flat >= POPE_FRY_RANGE_NM[0]) & (flat <= POPE_FRY_RANGE_NM[1])
    kou = flat > POPE_FRY_RANGE_NM[1]
    out[sb] = smith_baker_1981(flat[sb])
    if bridge.any():
        a_lo = float(smith_baker_1981(lo))
        a_hi = float(pope_fry_1997(hi))
        out[bridge] = a_lo + (a_hi - a_lo) * (flat[bridge] - lo) / (hi - lo)
    out[pf] = pope_fry_1997(flat[pf])
    out[kou] = kou_labrie_chylek_1993(flat[kou])
    return out.reshape(np.shape(wl))


def absorption_per_m(wavelength_nm, *, temperature_c: float = REFERENCE_TEMPERATURE_C,
                     salinity_psu: float = 0.0) -> np.ndarray:
    """Absorption of pure water (salinity 0) or pure sea water, 1/m, at T (C) and S (PSU)."""
    t = check_temperature_c(temperature_c)
    s = check_salinity_psu(salinity_psu)
    wl = as_wavelengths_nm(wavelength_nm)
    a = absorption_22c_per_m(wl) + roettgers_2014_psi_t(wl) * (t - REFERENCE_TEMPERATURE_C)
    if s > 0:
        a = a + roettgers_2014_psi_s(wl) * sea_salt_g_per_l(t, s)
    return a
