import numpy as np
import pytest

from colorshift.sim.water import seawater_scattering as zhang
from colorshift.sim.water.refractive_index import seawater_absolute, seawater_quan_fry_1995


def test_zhang_hu_2009_table1_pure_water_beta90():
    # Zhang & Hu (2009), Opt. Express 17, 1671, Table 1: PMH model, 20 C, S = 0.
    beta = zhang.volume_scattering_90_per_m_sr([366.0, 578.0], 20.0, 0.0)
    assert beta[0] == pytest.approx(4.500e-4, rel=2e-3)
    assert beta[1] == pytest.approx(0.650e-4, rel=2e-3)


def test_salt_raises_scattering_by_about_thirty_percent():
    # Morel (1974): sea water (S 35-38) scatters about 1.30x pure water; Zhang et al. (2009) agree.
    ratio = zhang.scattering_per_m(500.0, 20.0, 35.0) / zhang.scattering_per_m(500.0, 20.0, 0.0)
    assert 1.25 < ratio < 1.35


def test_close_to_morel_within_his_quoted_uncertainty():
    import jerlov

    for wl in (400.0, 500.0, 600.0):
        ours = zhang.scattering_per_m(wl, 20.0, 37.0)
        morel = jerlov.pure_water_scattering(wl, 37.0)
        assert ours == pytest.approx(morel, rel=0.15)


def test_phase_function_normalised_and_symmetric():
    mu = np.linspace(-1, 1, 20001)
    p = zhang.phase_function_per_sr(mu)
    assert 2 * np.pi * np.trapezoid(p, mu) == pytest.approx(1.0, rel=1e-6)
    assert np.allclose(p, p[::-1])


def test_quan_fry_sodium_d_line():
    # Pure water at 20 C, 589.3 nm relative to air: 1.3330 (CRC Handbook).
    assert seawater_quan_fry_1995(589.3, 20.0, 0.0) == pytest.approx(1.3330, abs=2e-4)
    n, dnds = seawater_absolute(589.3, 20.0, 35.0)
    assert n > 1.339 and dnds > 0
