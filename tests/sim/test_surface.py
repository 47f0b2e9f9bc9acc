import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.sim.light import surface
from colorshift.sim.light.illumination import illumination


def test_fresnel_normal_incidence_is_two_percent():
    assert surface.fresnel_reflectance(0.0, 1.0, 1.333) == pytest.approx(0.0204, abs=2e-4)
    assert surface.fresnel_transmittance(0.0, 1.0, 1.333) == pytest.approx(0.98, abs=1e-3)


def test_snell_window_is_48_6_degrees():
    assert surface.snell_window_half_angle_deg(1.333) == pytest.approx(48.6, abs=0.05)


def test_total_internal_reflection_outside_the_window():
    assert surface.fresnel_reflectance(np.radians(60), 1.333, 1.0) == 1.0
    assert surface.underwater_sky_radiance_factor(np.radians(50), 1.333) == 0.0


def test_n_squared_law_conserves_sky_irradiance():
    # Below the surface, the sky's irradiance on a horizontal plane is pi L (1 - R_diffuse):
    # the n^2 gain in radiance exactly offsets the window's compression of solid angle.
    n = 1.34
    th = np.linspace(0, np.arcsin(1 / n) - 1e-9, 200001)
    below = 2 * np.pi * np.trapezoid(surface.underwater_sky_radiance_factor(th, n) * np.cos(th) * np.sin(th), th)
    ta = np.linspace(0, np.pi / 2, 200001)
    above = 2 * np.pi * np.trapezoid(surface.fresnel_transmittance(ta, 1.0, n) * np.cos(ta) * np.sin(ta), ta)
    assert below == pytest.approx(above, rel=1e-4)
    assert 0.92 < above / np.pi < 0.95  # diffuse sky reflectance of a flat sea, ~6.6 %


def test_refracted_sun():
    travel, theta_w, t, factor = surface.refracted_sun(40.0, 90.0, 1.34)
    assert np.sin(np.radians(40)) == pytest.approx(1.34 * np.sin(theta_w))
    assert travel[2] < 0 and travel[0] < 0 and abs(travel[1]) < 1e-12  # sun in the east, light goes west
    assert np.linalg.norm(travel) == pytest.approx(1.0)
    assert factor == pytest.approx(t * np.cos(np.radians(40)) / np.cos(theta_w))


@pytest.mark.parametrize("kwargs", [dict(sun_zenith_deg=95), dict(sun_zenith_deg=-1),
                                    dict(refractive_index=0.9)])
def test_bad_illumination(kwargs):
    with pytest.raises(InputError):
        illumination(**kwargs)
