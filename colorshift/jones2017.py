"""The thesis's coefficients exactly as printed: data shared by the simulator's account of them
(:mod:`colorshift.sim.thesis`) and the estimator that runs the published method
(:mod:`colorshift.estimator.thesis`).

J. A. Jones, 'A new technique for robot vision in autonomous underwater vehicles using the colour
shift in underwater imaging', M.S. thesis, Naval Postgraduate School, Monterey (2017): Table 2
(water), Table 3 (coefficients), eq. 4.1-4.3 and the MATLAB appendix. What is wrong with these
numbers is explained in :mod:`colorshift.sim.thesis`; here they are only transcribed.
"""

from __future__ import annotations

from dataclasses import dataclass

THESIS_TEMPERATURE_C = 27.55
THESIS_SALINITY_PSU = 34.60
THESIS_SIGMA_T_KG_M3 = 22.27
THESIS_CS_G_PER_L = 0.7705  # Table 2 average, 0.770519, used as 0.77 in the text
THESIS_WAVELENGTHS_NM = (440, 510, 620)

#: The wavelength (nm) that stands for each colour channel in Table 3.
CHANNEL_WAVELENGTH_NM = {"red": 620, "green": 510, "blue": 440}


@dataclass(frozen=True)
class ThesisCoefficients:
    wavelength_nm: int
    alpha_per_m: float        # as printed in Table 3
    psi_s_per_m_per_g_l: float
    psi_t_per_m_per_k: float
    phi_per_m: float          # as printed in Table 3


#: Table 3, transcribed.
TABLE3 = {
    440: ThesisCoefficients(440, 6.35e-3, 2.22e-5, 2.96e-6, 6.39e-3),
    510: ThesisCoefficients(510, 3.25e-3, 1.75e-6, 7.71e-5, 3.31e-2),
    620: ThesisCoefficients(620, 2.76e-3, 8.38e-5, 5.39e-4, 6.89e-3),
}

#: The phi values (1/m) the MATLAB appendix actually uses, per colour channel.
APPENDIX_PHI_PER_M = {"red": 0.00689, "green": 0.00689, "blue": 0.00331}

#: Eq. 4.1-4.3 multipliers as printed (d = -k ln(U/F)).
PRINTED_MULTIPLIERS = {"red": 0.14517, "green": 30.23, "blue": 156.51}
