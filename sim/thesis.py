"""The thesis's absorption coefficients, exactly as printed, and the corrected ones.

J. A. Jones, 'A new technique for robot vision in autonomous underwater vehicles using the colour
shift in underwater imaging', M.S. thesis, Naval Postgraduate School, Monterey (2017), eq. 2.2-2.3,
Table 3 and the MATLAB appendix. Water: 27.55 C, 34.60 PSU (thesis Table 2, averages).

What the printed numbers are, and what is wrong with them (docs/design.md section 1):

* Table 3's alpha column is Pope & Fry (1997) read from a table in **1/cm** and printed as 1/m
  for 620 nm (2.755e-3; the true value is 0.2755 1/m, so red's 1/e length is 3.6 m, not 360 m).
  At 440 nm (6.35e-3) the unit is right; at 510 nm the printed 3.25e-3 is again the 1/cm value,
  but the phi printed beside it (3.31e-2) was computed from 3.25e-2, the right one.
* Eq. 2.2 has no reference temperature: phi = alpha + Psi_T (t - 273.15) + Psi_S C_s with t in
  kelvin, i.e. Psi_T times the temperature in C. Evaluated as printed at 27.55 C that gives
  0.0177 1/m at 620 nm. The printed phi values are reproduced only with (T - 20 C), the
  temperature the thesis believed the table was for; Pope & Fry measured at 22 C.
* C_s = 0.7705 g/L is the salinity times the density anomaly sigma_t (34.60 x 22.27 / 1000),
  not the sea-salt concentration, which is about 35.5 g/L.
* Psi_S(440) = 2.22e-5 is not Roettgers et al.'s value (about -1.6e-6 per g/L at 440 nm).
* Eq. 4.1 prints 0.14517 'with d in mm'; 1/phi_620 is 145.14 m.
* The appendix uses phi_620 = 0.00689 for red, the same 0.00689 for green (Table 3: 0.0331) and
  0.00331 for blue (Table 3: 0.00639), and computes log(F/U)/(-phi), the opposite sign of eq. 3.2.

:func:`table3` returns the printed values; :func:`eq_2_3_as_printed` evaluates eq. 2.3 literally;
:func:`corrected` gives the absorption of this water from :mod:`colorshift.sim.water.pure_water`.
"""

from __future__ import annotations

from colorshift.errors import check_choice
from colorshift.sim.water import pure_water
from colorshift.sim.water.seawater_density import sea_salt_g_per_l

# The printed numbers themselves live in colorshift.jones2017 (the estimator needs them too).
from colorshift.jones2017 import (APPENDIX_PHI_PER_M, PRINTED_MULTIPLIERS, TABLE3,  # noqa: F401
                                  THESIS_CS_G_PER_L, THESIS_SALINITY_PSU, THESIS_SIGMA_T_KG_M3,
                                  THESIS_TEMPERATURE_C, THESIS_WAVELENGTHS_NM, ThesisCoefficients)


def table3(wavelength_nm: int) -> ThesisCoefficients:
    check_choice(int(wavelength_nm), list(TABLE3), name="thesis wavelength (nm)")
    return TABLE3[int(wavelength_nm)]


def eq_2_3_as_printed(temperature_c: float = THESIS_TEMPERATURE_C,
                      cs_g_per_l: float = THESIS_CS_G_PER_L) -> float:
    """Eq. 2.3 literally: 0.002755 + 0.000539 (t - 273.15) + 0.0000838 C_s, t in K."""
    t_kelvin = temperature_c + 273.15
    return 0.002755 + 0.000539 * (t_kelvin - 273.15) + 0.0000838 * cs_g_per_l


def phi_reproduced(wavelength_nm: int, *, alpha_per_m: float | None = None,
                   reference_temperature_c: float = 20.0) -> float:
    """Table 3's phi recomputed the way the thesis evidently did: (T - 20 C), C_s = 0.7705 g/L.

    ``alpha_per_m`` overrides the printed alpha (510 nm needs 3.25e-2 to reproduce 3.31e-2).
    """
    row = table3(wavelength_nm)
    alpha = row.alpha_per_m if alpha_per_m is None else alpha_per_m
    return (alpha + row.psi_t_per_m_per_k * (THESIS_TEMPERATURE_C - reference_temperature_c)
            + row.psi_s_per_m_per_g_l * THESIS_CS_G_PER_L)


def corrected(wavelength_nm, *, temperature_c: float = THESIS_TEMPERATURE_C,
              salinity_psu: float = THESIS_SALINITY_PSU):
    """Absorption of pure sea water at the thesis's conditions, 1/m (Pope & Fry at 22 C,
    Roettgers Psi_T and Psi_S, sea salt in g/L from the density)."""
    return pure_water.absorption_per_m(wavelength_nm, temperature_c=temperature_c,
                                       salinity_psu=salinity_psu)


def corrected_sea_salt_g_per_l() -> float:
    return sea_salt_g_per_l(THESIS_TEMPERATURE_C, THESIS_SALINITY_PSU)
