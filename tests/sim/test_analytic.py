"""Identities of the analytic model (docs/design.md section 2, b = 0)."""

from dataclasses import replace

import numpy as np
import pytest

from colorshift.sim.analytic import PixelGeometry, linear_images
from colorshift.sim.camera.response import ImageResponses, image_responses
from colorshift.sim.camera.sensitivities import camera
from colorshift.errors import InputError
from colorshift.sim.light.illumination import illumination
from colorshift.sim.spectral import GRID_NM
from colorshift.sim.water import water_body


def _geometry(shape=(6, 8), *, range_m=2.0, depth_m=8.3, normal=(0.0, -1.0, 0.0), seed=0):
    return PixelGeometry(range_m=np.full(shape, range_m), depth_m=np.full(shape, depth_m),
                         normal=np.broadcast_to(np.asarray(normal, float), shape + (3,)).copy(),
                         material=np.zeros(shape, int), valid=np.ones(shape, bool))


def _no_water():
    w = water_body("pure")
    zero = np.zeros_like(w.absorption_per_m)
    return replace(w, absorption_per_m=zero, water_scattering_per_m=zero, particle_scattering_per_m=zero)


def _delta_response(wl_nm):
    w = np.zeros((1, 3, len(GRID_NM)))
    w[0, :, np.searchsorted(GRID_NM, wl_nm)] = 1.0
    return ImageResponses(("none",), w)


def test_no_water_gives_lambert_cosine_law():
    il = illumination(sun_zenith_deg=30.0, sky_enabled=False)
    resp = image_responses(camera(), [])
    rho = np.full((1, len(GRID_NM)), 0.4)
    normal = np.array([0.0, -0.6, 0.8])
    img = linear_images(_geometry(normal=normal), rho, _no_water(), il, resp)["none"]
    cos_i = float(normal @ -il.sun_travel_direction)
    expected = resp.weights[0] @ (il.sun_underwater_irradiance_w_m2_nm * cos_i * 0.4 / np.pi)
    assert np.allclose(img, expected, rtol=1e-6)


def test_doubling_range_squares_monochromatic_transmittance():
    water = water_body("IB", temperature_c=27.55, salinity_psu=34.6)
    il = illumination(sun_zenith_deg=20.0)
    resp = _delta_response(600.0)
    rho = np.full((1, len(GRID_NM)), 0.3)
    v0 = linear_images(_geometry(range_m=0.0), rho, water, il, resp)["none"][0, 0, 0]
    v1 = linear_images(_geometry(range_m=2.5), rho, water, il, resp)["none"][0, 0, 0]
    v2 = linear_images(_geometry(range_m=5.0), rho, water, il, resp)["none"][0, 0, 0]
    t1, t2 = v1 / v0, v2 / v0
    assert t2 == pytest.approx(t1**2, rel=1e-4)
    assert t1 == pytest.approx(np.exp(-water.c(600.0) * 2.5), rel=1e-4)


def test_table_and_direct_quadrature_agree():
    rng = np.random.default_rng(4)
    shape = (5, 7)
    n = rng.normal(size=shape + (3,))
    n /= np.linalg.norm(n, axis=2, keepdims=True)
    g = PixelGeometry(range_m=rng.uniform(0.5, 9, shape), depth_m=rng.uniform(1, 12, shape), normal=n,
                      material=rng.integers(0, 2, shape), valid=np.ones(shape, bool))
    rho = np.stack([np.full(len(GRID_NM), 0.3), np.linspace(0.02, 0.8, len(GRID_NM))])
    water = water_body("II")
    il = illumination(sun_zenith_deg=35.0, sun_azimuth_deg=120.0)
    resp = image_responses(camera(), ["flip4-dive", "flip4-deep"])
    a = linear_images(g, rho, water, il, resp, method="table")
    b = linear_images(g, rho, water, il, resp, method="direct")
    for k in a:
        lit = b[k] > 1e-12
        assert np.max(np.abs(a[k][lit] / b[k][lit] - 1)) < 1e-5


def test_sky_on_horizontal_surface_at_zero_depth():
    # A horizontal Lambertian surface just below the surface in water with no attenuation sees
    # pi L (1 - R_diffuse) from the sky; its radiance is rho/pi of that.
    il = illumination(sun_enabled=False)
    resp = _delta_response(560.0)
    rho = np.full((1, len(GRID_NM)), 1.0)
    v = linear_images(_geometry(depth_m=0.0, range_m=0.0, normal=(0, 0, 1)), rho, _no_water(), il, resp)
    from colorshift.sim.light import surface
    ta = np.linspace(0, np.pi / 2, 100001)
    t_mean = 2 * np.trapezoid(surface.fresnel_transmittance(ta, 1.0, il.refractive_index) * np.cos(ta) * np.sin(ta), ta)
    lsky = il.sky_radiance_w_m2_sr_nm[np.searchsorted(GRID_NM, 560.0)]
    assert v["none"][0, 0, 0] == pytest.approx(lsky * t_mean, rel=1e-4)


def test_filtered_is_darker_and_redder():
    water = water_body("I", temperature_c=27.55, salinity_psu=34.6)
    il = illumination()
    resp = image_responses(camera(), ["flip4-dive"])
    rho = np.full((1, len(GRID_NM)), 0.5)
    out = linear_images(_geometry(), rho, water, il, resp)
    u, f = out["none"][0, 0], out["flip4-dive"][0, 0]
    assert np.all(f < u)
    assert f[0] / f[1] > u[0] / u[1]


def test_invalid_pixels_are_black_and_inputs_not_mutated():
    g = _geometry()
    valid = g.valid.copy()
    valid[0, 0] = False
    g = replace(g, valid=valid)
    before = g.range_m.copy()
    out = linear_images(g, np.full((1, len(GRID_NM)), 0.3), water_body("I"), illumination(),
                        image_responses(camera(), []))
    assert np.all(out["none"][0, 0] == 0) and np.all(out["none"][1, 1] > 0)
    assert np.array_equal(before, g.range_m)


@pytest.mark.parametrize("field, value, match", [
    ("range_m", -1.0, "range_m"), ("depth_m", -0.5, "depth_m"), ("range_m", np.nan, "range_m")])
def test_negative_or_nan_distances_are_refused(field, value, match):
    kwargs = dict(range_m=np.full((2, 2), 1.0), depth_m=np.full((2, 2), 1.0),
                  normal=np.broadcast_to([0, 0, 1.0], (2, 2, 3)), material=np.zeros((2, 2), int),
                  valid=np.ones((2, 2), bool))
    kwargs[field] = np.full((2, 2), value)
    with pytest.raises(InputError, match=match):
        PixelGeometry(**kwargs)


def test_bad_reflectance_is_refused():
    with pytest.raises(InputError, match="reflectance"):
        linear_images(_geometry(), np.full((1, len(GRID_NM)), 1.5), water_body("I"), illumination(),
                      image_responses(camera(), []))
