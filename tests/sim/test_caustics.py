"""Sunlight caustics ([caustics], colorshift.sim.light.caustics): off by default, seeded, mean 1,
fading with depth, the same in the analytic model and the beer-lambert integrator, refused elsewhere."""

import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.sim.light import caustics
from colorshift.sim.scene.resolve import resolve
from colorshift.sim.scene.spec import check_scene_dict

ON = {"enabled": True, "seed": 5, "wavelength_m": 1.0, "slope_rms": 0.08, "tile_m": 4.0, "resolution": 64}
TRAVEL = np.array([0.3, 0.2, -0.93]) / np.linalg.norm([0.3, 0.2, -0.93])


def _pattern(**kw):
    return caustics.pattern({**ON, **kw}, refractive_index=1.34, sun_travel_direction=TRAVEL)


def _floor(integrator="analytic", **cau):
    raw = {"camera": {"depth_m": 3.0, "range_m": 1.5, "pitch_deg": -60.0, "width": 24, "height": 16,
                      "filters": ["flip4-dive"]},
           "water": {"scattering": False}, "sky": {"enabled": False}, "isp": {"noise": False},
           "render": {"integrator": integrator, "spp": 4},
           "objects": [{"kind": "plane", "center_m": [0.0, 1.0, 4.0], "size_m": [6.0, 6.0], "tilt_deg": 89.0,
                        "material": 0.5}]}
    if cau:
        raw["caustics"] = cau
    return check_scene_dict(raw)


def test_off_by_default_and_in_every_shipped_scene():
    from pathlib import Path

    from colorshift.sim.scene.spec import load_scene

    assert caustics.KEYS["enabled"].default is False
    root = Path(__file__).resolve().parents[2] / "scenes"
    for path in [*root.glob("*.toml"), *root.glob("thesis/*.toml"), *root.glob("families/*.toml")]:
        assert load_scene(path)["caustics"]["enabled"] is False, path
    assert resolve(_floor()).caustics is None


def test_pattern_has_mean_one_is_seeded_and_fades_with_depth():
    a, b, c = _pattern(), _pattern(), _pattern(seed=6)
    assert np.array_equal(a.pattern, b.pattern) and not np.array_equal(a.pattern, c.pattern)
    assert np.allclose(a.pattern.mean(axis=(1, 2)), 1.0, atol=1e-9)
    contrast = a.pattern.std(axis=(1, 2))
    assert contrast[0] < 1e-9                                  # at the surface nothing has focused yet
    at = {d: contrast[list(caustics.DEPTHS_M).index(d)] for d in (1.0, 8.0, 60.0)}
    # Focusing grows with depth to the focal depth of the waves, then the sun's disc blurs it.
    assert at[1.0] < at[8.0] and at[8.0] > 0.3 and at[60.0] < 0.5 * at[8.0]
    assert np.allclose(_pattern(slope_rms=0.0).pattern, 1.0, atol=1e-6)    # a flat sea focuses nothing


def test_pattern_lookup_is_periodic_and_follows_the_refracted_sun():
    pat = _pattern()
    rng = np.random.default_rng(0)
    p = np.c_[rng.uniform(-3, 3, (200, 2)), -rng.uniform(0.5, 30, 200)]
    assert np.allclose(pat.factor(p), pat.factor(p + [pat.tile_m, -2 * pat.tile_m, 0.0]))
    assert np.allclose(pat.offset_per_m, TRAVEL[:2] / -TRAVEL[2])


def test_analytic_image_is_the_plain_image_times_the_pattern():
    from colorshift.sim.render.render import render

    plain = render(resolve(_floor()), progress=False)
    res = resolve(_floor(**ON))
    wavy = render(res, progress=False)
    gt = plain.ground_truth
    valid = gt["valid"] == 1
    p = res.pose.origin + gt["range"][..., None].astype(float) * res.pose.ray_directions()
    m = res.caustics.factor(p.reshape(-1, 3)).reshape(valid.shape)
    a, b = plain.linear["none"][valid].astype(float), wavy.linear["none"][valid].astype(float)
    assert np.allclose(b, a * m[valid][:, None], rtol=1e-5, atol=1e-9)
    assert np.std(m[valid]) > 0.1                               # the pattern is there to be seen


def test_drjit_lookup_equals_the_numpy_one():
    import mitsuba as mi

    from colorshift.sim.render.variants import use_variant

    use_variant("auto")
    from colorshift.sim.render.caustics import DrJitCaustics

    pat = _pattern()
    rng = np.random.default_rng(1)
    p = np.c_[rng.uniform(-9, 9, (500, 2)), -rng.uniform(0.0, 70, 500)].astype(np.float32)
    got = np.array(DrJitCaustics(pat).factor(mi.Point3f(p[:, 0], p[:, 1], p[:, 2]), mi.Bool(True)))
    assert np.allclose(got, pat.factor(p.astype(float)), rtol=1e-4, atol=1e-4)


def test_beer_lambert_applies_the_pattern_and_volpath_refuses_it():
    from colorshift.sim.render.render import render

    plain = render(resolve(_floor("beer-lambert")), progress=False)
    res = resolve(_floor("beer-lambert", **ON))
    wavy = render(res, progress=False)
    assert np.all(np.isfinite(wavy.linear["none"]))
    valid = plain.ground_truth["valid"] == 1
    a, b = plain.linear["none"][valid][:, 1].astype(float), wavy.linear["none"][valid][:, 1].astype(float)
    ratio = b / a
    # Pixelwise it follows the pattern at the pixel (within the pixel's footprint): correlated
    # with the analytic ratio; a shuffled pattern (negative control) is not.
    gt = plain.ground_truth
    p = res.pose.origin + gt["range"][..., None].astype(float) * res.pose.ray_directions()
    m = res.caustics.factor(p.reshape(-1, 3)).reshape(valid.shape)[valid]
    assert np.corrcoef(ratio, m)[0, 1] > 0.8
    assert abs(np.corrcoef(ratio, np.random.default_rng(0).permutation(m))[0, 1]) < 0.5
    with pytest.raises(InputError, match="caustics.enabled = true needs render.integrator"):
        resolve(_floor("volpath", **ON))
