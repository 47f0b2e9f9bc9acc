"""Pure-water absorption against published numbers, and its temperature/salinity correction."""

import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.sim.water import pure_water
from colorshift.sim.water.seawater_density import density_unesco_1981_kg_m3, sea_salt_g_per_l


@pytest.mark.parametrize("wl, expected", [
    # Pope & Fry (1997) Table 3, converted from 1/cm: 380 nm 0.01137, 440 nm 0.00635,
    # 510 nm 0.0325, 620 nm 0.2755, 700 nm 0.624 1/m.
    (380.0, 0.01137), (440.0, 0.00635), (510.0, 0.0325), (620.0, 0.2755), (700.0, 0.624),
])
def test_pope_fry_1997_published_values_in_per_metre(wl, expected):
    assert pure_water.pope_fry_1997(wl) == pytest.approx(expected, rel=1e-4)
    assert pure_water.absorption_22c_per_m(wl) == pytest.approx(expected, rel=1e-4)


def test_unit_trap_620nm_is_not_the_thesis_value():
    # The thesis used 0.002755 (the 1/cm value) as 1/m: 100x too small.
    a = pure_water.absorption_22c_per_m(620.0)
    assert a / 0.002755 == pytest.approx(100.0, rel=1e-3)
    assert 1 / a == pytest.approx(3.63, abs=0.01)  # red's 1/e length in metres


def test_kou_1993_and_smith_baker_1981_splices():
    # Above 727.5 nm the base spectrum is Kou et al. (1993); Smith & Baker (1981) give 0.0379 at 360 nm.
    assert pure_water.kou_labrie_chylek_1993(800.0) == pytest.approx(pure_water.absorption_22c_per_m(800.0))
    assert pure_water.absorption_22c_per_m(360.0) == pytest.approx(0.0379, rel=1e-6)
    wl = np.arange(360.0, 831.0)
    a = pure_water.absorption_22c_per_m(wl)
    assert np.all(a > 0) and np.all(np.isfinite(a))
    # Outside the 370-380 nm bridge (a linear join of two data sets) the spectrum has no step
    # larger than water's own steepest rise (about 7 %/nm near 730 nm).
    outside = wl[:-1] >= 380
    assert np.max(np.abs(np.diff(np.log(a)))[outside]) < 0.08
    bridge = (wl >= 370) & (wl <= 380)
    assert np.all(np.diff(a[bridge]) < 0)


@pytest.mark.parametrize("wl, psi_t, psi_s", [
    # Roettgers et al. (2014) values as quoted in the thesis's Table 3 (psi_T and the 510/620 nm
    # psi_S agree with the paper's data; 440 nm psi_S is the thesis's error, see colorshift.sim.thesis).
    (440.0, 2.96e-6, None), (510.0, 7.71e-5, 1.75e-6), (620.0, 5.39e-4, 8.38e-5),
])
def test_roettgers_2014_points(wl, psi_t, psi_s):
    assert pure_water.roettgers_2014_psi_t(wl) == pytest.approx(psi_t, rel=1e-3)
    if psi_s is not None:
        assert pure_water.roettgers_2014_psi_s(wl) == pytest.approx(psi_s, rel=1e-3)


def test_temperature_correction_direction_near_600nm():
    # Roettgers et al. (2014) Fig. 5: Psi_T peaks near 604 nm, positive: warmer water absorbs more.
    for wl in (595.0, 600.0, 605.0, 610.0):
        cold = pure_water.absorption_per_m(wl, temperature_c=10.0, salinity_psu=0.0)
        ref = pure_water.absorption_per_m(wl, temperature_c=22.0, salinity_psu=0.0)
        warm = pure_water.absorption_per_m(wl, temperature_c=30.0, salinity_psu=0.0)
        assert cold < ref < warm
    assert pure_water.roettgers_2014_psi_t(604.0) == pytest.approx(0.000999, rel=1e-3)


def test_reference_temperature_is_the_base_tables():
    wl = np.array([440.0, 510.0, 620.0])
    assert np.allclose(pure_water.absorption_per_m(wl, temperature_c=22.0, salinity_psu=0.0),
                       pure_water.absorption_22c_per_m(wl))


def test_salinity_below_400nm_is_zero_like_wopp():
    assert pure_water.roettgers_2014_psi_s(380.0) == 0.0


def test_eos80_check_values():
    # UNESCO (1981) check value: rho(S=35, T68=25 C, p=0) = 1023.343 kg/m3; pure water at 4 C ~ 999.975.
    assert density_unesco_1981_kg_m3(25.0 / 1.00024, 35.0) == pytest.approx(1023.343, abs=2e-3)
    assert density_unesco_1981_kg_m3(4.0, 0.0) == pytest.approx(999.975, abs=2e-3)


def test_thesis_density_and_sea_salt():
    # Thesis Table 2 averages: 27.55 C, 34.60 PSU, density anomaly 22.27 kg/m3.
    assert density_unesco_1981_kg_m3(27.54915, 34.60401) - 1000 == pytest.approx(22.27, abs=0.05)
    assert sea_salt_g_per_l(27.55, 34.60) == pytest.approx(35.54, abs=0.05)


@pytest.mark.parametrize("kwargs", [dict(temperature_c=41.0), dict(temperature_c=-2.5),
                                    dict(salinity_psu=42.5), dict(salinity_psu=-1),
                                    dict(temperature_c=float("nan"))])
def test_out_of_range_conditions_are_refused(kwargs):
    with pytest.raises(InputError, match="outside the allowed range|must be a number"):
        pure_water.absorption_per_m(500.0, **kwargs)


@pytest.mark.parametrize("wl", [359.0, 831.0, float("nan")])
def test_wavelengths_outside_the_data_are_refused(wl):
    with pytest.raises(InputError, match="360-830 nm"):
        pure_water.absorption_per_m(wl)
