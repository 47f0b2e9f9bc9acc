import warnings

import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.sim.spectral import GRID_NM
from colorshift.sim.water import WATER_TYPES, water_body
from colorshift.sim.water import jerlov_types, pure_water


def test_every_type_covers_360_to_830nm_with_positive_extinction():
    for wt in WATER_TYPES:
        kwargs = {"chlorophyll_mg_m3": 0.5} if wt == "custom" else {}
        w = water_body(wt, temperature_c=27.55, salinity_psu=34.6, **kwargs)
        assert w.wavelength_nm[0] == 360 and w.wavelength_nm[-1] == 830
        c = w.attenuation_per_m
        assert np.all(np.isfinite(c)) and np.all(c > 0), wt
        assert np.all(w.absorption_per_m > 0) and np.all(w.scattering_per_m > 0)


def test_pure_water_is_pure_water():
    w = water_body("pure", temperature_c=22.0, salinity_psu=0.0)
    assert np.allclose(w.absorption_per_m, pure_water.absorption_22c_per_m(GRID_NM))
    assert w.source == "pure water"
    assert water_body("pure", salinity_psu=35).source == "pure sea water"


def test_williamson_constituents_are_the_published_decomposition():
    # Williamson & Hollins (2022) publish a and their own a_w; the constituent part we add to our
    # water is exactly their difference at every published wavelength.
    import jerlov

    wl = np.arange(400.0, 701.0, 25.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        published = jerlov.water("IB").a(wl) - jerlov.pure_water_absorption(wl)
    jc = jerlov_types.jerlov_constituents("IB", wl, source="williamson2022")
    assert np.allclose(jc.absorption_per_m, np.clip(published, 0, None), atol=1e-9)


@pytest.mark.parametrize("wt", ["IB", "II", "III", "3C"])
def test_jerlov_totals_close_to_published(wt):
    # Our pure water is Pope & Fry, theirs Buiteveld-based, so totals agree to a few percent;
    # b differs only by Zhang vs Haltrin pure-water scattering.
    import jerlov

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = jerlov.water(wt)
        wl = np.array([450.0, 500.0, 550.0, 600.0, 650.0])
        ours = water_body(wt, temperature_c=22.0, salinity_psu=0.0, source="williamson2022",
                          kd_calibration="none")
        assert np.allclose(ours.a(wl), ref.a(wl), rtol=0.12, atol=0.004)
        assert np.allclose(ours.b(wl), ref.b(wl), rtol=0.02)


def test_solonenko_types_match_published_where_constituents_are_positive():
    import jerlov

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = jerlov.water("9C", "solonenko2015")
    w = water_body("9C", temperature_c=22.0, salinity_psu=0.0, kd_calibration="none")
    for wl in (400.0, 450.0, 500.0, 550.0, 600.0):
        assert w.a(wl) == pytest.approx(ref.a(wl), rel=1e-6)


def test_turbidity_orders_the_types():
    c550 = [water_body(t).c(550.0) for t in ("pure", "I", "IB", "II", "III", "1C", "3C", "5C", "7C", "9C")]
    assert c550 == sorted(c550)


def test_modelled_ranges_are_reported_not_silent():
    w = water_body("I")
    assert any("above 700 nm constituents are modelled" in n for n in w.notes)


def test_without_scattering():
    w = water_body("IB").without_scattering()
    assert not w.scatters and np.allclose(w.attenuation_per_m, w.absorption_per_m)


def test_phase_function_mixture_normalised():
    w = water_body("II")
    mu = np.cos(np.concatenate([np.geomspace(1e-6, np.pi / 2, 4000), np.linspace(np.pi / 2, np.pi, 2001)[1:]]))[::-1]
    assert 2 * np.pi * np.trapezoid(w.phase_function(mu), mu) == pytest.approx(1.0, abs=3e-3)


def test_custom_constituents():
    clear = water_body("custom")
    green = water_body("custom", chlorophyll_mg_m3=2.0, cdom_a440_per_m=0.1)
    assert green.a(440.0) > clear.a(440.0) + 0.1
    assert green.b(550.0) == pytest.approx(clear.b(550.0) + 0.30 * 2.0**0.62, rel=1e-6)


@pytest.mark.parametrize("call, match", [
    (lambda: water_body("IV"), "unknown water type 'IV'"),
    (lambda: water_body("I", chlorophyll_mg_m3=1), "only for water type 'custom'"),
    (lambda: water_body("custom", chlorophyl_mg_m3=1), "unknown custom water key"),
    (lambda: water_body("IB", source="nasa"), "unknown Jerlov source"),
    (lambda: water_body("I", source="williamson2022"), "does not cover Jerlov I"),
    (lambda: water_body("5C", source="solonenko2015"), "publishes no a or b"),
    (lambda: water_body("I").a(900.0), "outside the data"),
])
def test_bad_water_input(call, match):
    with pytest.raises(InputError, match=match):
        call()
