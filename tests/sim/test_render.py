"""Renderer tests: agreement with the analytic model and between integrators (statistical),
ground truth against independent geometry, determinism, no NaN/inf.

Statistical tests compare means over a block of pixels. The Monte-Carlo standard error comes
from K independent renders (different seeds): SE = std(block means) / sqrt(K). A test passes
when |Z| < Z_MAX for every channel; each has a negative control that must fail, which shows the
test can see an error of the size it is meant to catch.
"""

import numpy as np
import pytest

from colorshift.sim.analytic import PixelGeometry, linear_images
from colorshift.sim.scene.resolve import resolve
from colorshift.sim.scene.spec import check_scene_dict

Z_MAX = 4.0


def _spec(**over):
    spec = {"camera": {"depth_m": 8.3, "range_m": 2.0, "width": 24, "height": 16, "fov_deg": 50.0,
                       "filters": ["flip4-dive"]},
            "water": {"type": "pure", "temperature_c": 27.55, "salinity_psu": 34.6, "scattering": False},
            "sun": {"azimuth_deg": 180.0},
            "objects": [{"kind": "plane", "material": "grey50", "size_m": [12.0, 8.0]}],
            "render": {"spp": 16, "seed": 0}}
    for key, value in over.items():
        section, _, name = key.partition("__")
        spec.setdefault(section, {})[name] = value
    return check_scene_dict(spec)


def _renders(resolved, integrator, k, spp):
    from colorshift.sim.render.render import render

    return [render(resolved, integrator=integrator, spp=spp, seed=100 + i, progress=False) for i in range(k)]


def _block_means(results):
    """(K, images, 3) block means over the central pixels."""
    out = []
    for res in results:
        h, w = res.linear["none"].shape[:2]
        sl = (slice(h // 4, 3 * h // 4), slice(w // 4, 3 * w // 4))
        out.append([res.linear[name][sl].mean(axis=(0, 1)) for name in res.resolved.responses.image_names])
    return np.array(out, dtype=np.float64)


def _analytic_block(res, water=None):
    r = res.resolved
    gt = res.ground_truth
    g = PixelGeometry(range_m=gt["range"], depth_m=gt["depth"],
                      normal=np.stack([gt["normal.X"], gt["normal.Y"], gt["normal.Z"]], -1),
                      material=np.zeros(gt["range"].shape, int), valid=gt["valid"] > 0.5)
    imgs = linear_images(g, r.reflectance, water or r.water, r.illumination, r.responses)
    h, w = gt["range"].shape
    sl = (slice(h // 4, 3 * h // 4), slice(w // 4, 3 * w // 4))
    return np.array([imgs[name][sl].mean(axis=(0, 1)) for name in r.responses.image_names])


def _z(samples, reference):
    mean = samples.mean(axis=0)
    se = samples.std(axis=0, ddof=1) / np.sqrt(len(samples))
    return (mean - reference) / np.maximum(se, 1e-12 * np.abs(reference) + 1e-30)


def _perturbed_water(water, factor):
    from dataclasses import replace

    return replace(water, absorption_per_m=water.absorption_per_m * factor)


@pytest.mark.parametrize("integrator, k, spp", [("beer-lambert", 6, 8),
                                                pytest.param("volpath", 8, 1024, marks=pytest.mark.slow),
                                                pytest.param("volpathmis", 8, 512, marks=pytest.mark.slow)])
def test_render_matches_analytic_model_in_pure_water(integrator, k, spp):
    resolved = resolve(_spec())
    results = _renders(resolved, integrator, k, spp)
    blocks = _block_means(results)
    assert np.all(np.isfinite(blocks))
    ref = _analytic_block(results[0])
    z = _z(blocks, ref)
    assert np.all(np.abs(z) < Z_MAX), f"Z = {z}"
    # Negative control: water that absorbs 4 % more must be told apart in at least one channel.
    wrong = _analytic_block(results[0], _perturbed_water(resolved.water, 1.04))
    assert np.any(np.abs(_z(blocks, wrong)) > Z_MAX)


def _scattering_scene(water: dict, *, floor: bool = False, **render):
    over = {f"water__{k}": v for k, v in water.items()}
    over.update({"water__scattering": True, "camera__depth_m": 3.0, "camera__range_m": 2.0})
    over.update({f"render__{k}": v for k, v in render.items()})
    spec = _spec(**over)
    spec["objects"][0]["size_m"] = [12.0, 4.0]
    if floor:  # bright sand 1 m below the camera: light bounces between floor and wall
        spec["objects"].append(check_scene_dict({"camera": {"depth_m": 3.0, "range_m": 2.0}, "objects": [
            {"kind": "sand", "material": "sand", "depth_m": 4.0, "size_m": [12.0, 8.0],
             "ripple_height_m": 0.0, "cell_m": 0.5}]})["objects"][0])
    return resolve(spec)


def _agree(a, b):
    diff = a.mean(axis=0) - b.mean(axis=0)
    se = np.sqrt(a.var(axis=0, ddof=1) / len(a) + b.var(axis=0, ddof=1) / len(b))
    return diff / se


CLEAR = {"type": "pure"}                                               # pure sea water, b/c up to 0.3
WEAK = {"type": "custom", "particle_scattering_550_per_m": 0.01}        # plus a little particle scattering


@pytest.mark.slow
@pytest.mark.parametrize("water, floor", [(CLEAR, False), (WEAK, False), (CLEAR, True)],
                         ids=["clear", "weak", "clear-with-floor"])
def test_beer_lambert_agrees_with_volpathmis_on_the_paths_it_estimates(water, floor):
    # beer-lambert estimates every path with three vertices (camera, two events, light) except
    # double scattering along the camera ray: volpathmis with max_depth = 3 has those too, and
    # the double scattering is below the noise in these waters.
    bl = _block_means(_renders(_scattering_scene(water, floor=floor), "beer-lambert", 6, 64))
    vp = _block_means(_renders(_scattering_scene(water, floor=floor, max_depth=3), "volpathmis", 6, 512))
    z = _agree(bl, vp)
    assert np.all(np.abs(z) < Z_MAX), f"Z = {z}"
    # Negative control: without the path it adds here ((c, d) in water, (e) with a floor)
    # beer-lambert is visibly too dark.
    cut = {"interreflection": False} if floor else {"object_scattering": 0.0}
    short = _block_means(_renders(_scattering_scene(water, floor=floor, **cut), "beer-lambert", 6, 64))
    assert np.any(np.abs(_agree(short, vp)) > Z_MAX)


@pytest.mark.slow
def test_beer_lambert_without_object_scattering_is_volpathmis_max_depth_2():
    water = {"type": "custom", "particle_scattering_550_per_m": 0.05}
    bl = _block_means(_renders(_scattering_scene(water, object_scattering=0.0, interreflection=False),
                               "beer-lambert", 6, 64))
    vp = _block_means(_renders(_scattering_scene(water, max_depth=2), "volpathmis", 6, 512))
    z = _agree(bl, vp)
    assert np.all(np.abs(z) < Z_MAX), f"Z = {z}"
    # Negative control: with its scattering along the camera ray switched off (same attenuation)
    # beer-lambert must be told apart from volpathmis.
    resolved = _scattering_scene(water, object_scattering=0.0, interreflection=False)
    scene_free = resolve({**resolved.spec, "sky": {**resolved.spec["sky"], "enabled": False}})
    no_sky = _block_means(_renders(scene_free, "beer-lambert", 6, 64))
    assert np.any(np.abs(_agree(no_sky, vp)) > Z_MAX)


@pytest.mark.slow
def test_multiple_scattering_left_out_of_beer_lambert_is_small_in_clear_water():
    # Stated model error, not a statistical identity: in pure sea water at 3 m depth, paths that
    # scatter more than once add at most 3 % (blue: about 2 %) to what beer-lambert estimates.
    bl = _block_means(_renders(_scattering_scene(CLEAR), "beer-lambert", 4, 64)).mean(axis=0)
    full = _block_means(_renders(_scattering_scene(CLEAR, max_depth=64), "volpathmis", 4, 1024)).mean(axis=0)
    rel = (full - bl) / full
    assert np.all(rel > -0.01) and np.all(rel < 0.03), rel


def test_same_seed_same_images_and_different_seed_differs():
    from colorshift.sim.render.render import render

    resolved = resolve(_spec(**{"water__type": "IB", "water__scattering": True}))
    a = render(resolved, progress=False)
    b = render(resolved, progress=False)
    c = render(resolved, seed=5, progress=False)
    for name in a.linear:
        assert np.array_equal(a.linear[name], b.linear[name])
        assert not np.array_equal(a.linear[name], c.linear[name])
    for name in a.ground_truth:
        assert np.array_equal(a.ground_truth[name], b.ground_truth[name])


@pytest.mark.parametrize("integrator", ["beer-lambert", "volpathmis"])
def test_no_nan_or_inf_in_a_full_scene(integrator):
    from colorshift.sim.render.render import render
    from colorshift.sim.scene.spec import load_scene

    spec = load_scene("scenes/smoke.toml", ["camera.width=32", "camera.height=18", "render.spp=4",
                                            "water.type=\"3C\""])
    res = render(resolve(spec), integrator=integrator, progress=False)
    for arr in list(res.linear.values()) + list(res.ground_truth.values()):
        assert np.all(np.isfinite(arr))
    assert all(np.all(v >= 0) for v in res.linear.values())


def test_distance_sampling_stays_finite_when_the_sampler_returns_exactly_one():
    """Mitsuba's multijitter sampler can return u = 1.0 (the sloping-reef family at 480 x 270,
    128 spp: 3 NaN pixels, from s = -log(1 - u) / rate on rays that leave the scene)."""
    from colorshift.sim.render.variants import use_variant

    use_variant("auto")
    import drjit as dr
    import mitsuba as mi

    from colorshift.sim.render.integrators.common import sample_distance

    rate, t_end = 0.0896, mi.Float([334.6, 1e5, 2.0, 2.0])
    u = mi.Float([1.0, 1.0, 1.0, 0.5])
    s, inv_pdf = sample_distance(rate, t_end, u)
    s, inv_pdf = np.asarray(s), np.asarray(inv_pdf)
    assert np.all(np.isfinite(s)) and np.all(np.isfinite(inv_pdf)) and np.all(inv_pdf > 0)
    assert np.all(s <= np.asarray(t_end) * (1 + 1e-6))
    # u = 0.5 is the median of the truncated exponential on [0, 2 m].
    assert s[3] == pytest.approx(-np.log(1 - 0.5 * (1 - np.exp(-rate * 2.0))) / rate, rel=1e-5)
    # Negative control: the same formula without the clamp is infinite at u = 1 on a long ray.
    norm = 1.0 - dr.exp(-rate * t_end)
    assert not np.isfinite(np.asarray(-dr.log(1.0 - u * norm) / rate)[1])


def test_ground_truth_of_a_slanted_plane_matches_ray_plane_intersection():
    from colorshift.sim.render.render import render

    yaw = 35.0
    spec = _spec(**{"camera__width": 40, "camera__height": 24, "render__spp": 64, "render__sampler": "independent"})
    spec["objects"] = [{**spec["objects"][0], "yaw_deg": yaw, "size_m": [30.0, 9.0]}]
    resolved = resolve(spec)
    res = render(resolved, progress=False)
    gt = res.ground_truth
    pose = resolved.pose
    # Reference: the ray-plane intersection over a 16 x 16 grid inside each pixel. The renderer's
    # ground truth is the mean over the pixel's random samples, so it is compared with the
    # sub-pixel mean using the sub-pixel variance / spp as its error: a Z-test per pixel. That
    # error holds for independent samples; the default stratified sampler (multijitter) must
    # come closer still (checked at the end).
    sub, spp = 16, 64
    fine = resolved.pose.__class__(pose.origin, pose.forward, pose.up, pose.fov_deg,
                                   pose.width * sub, pose.height * sub)
    d_fine = fine.ray_directions()
    normal = np.array([-np.sin(np.radians(yaw)), -np.cos(np.radians(yaw)), 0.0])
    p0 = np.array([0.0, 2.0, -8.3])
    t_fine = ((p0 - pose.origin) @ normal) / (d_fine @ normal)
    fields = {"range": t_fine, "depth": -(pose.origin[2] + t_fine * d_fine[..., 2]),
              "z": t_fine * (d_fine @ pose.forward)}
    valid = gt["valid"] == 1.0
    assert valid.mean() > 0.95

    def z_scores(values, name, mask):
        """Per-pixel (value - sub-pixel mean) / its error for independent samples, and that error."""
        blocks = fields[name].reshape(pose.height, sub, pose.width, sub)
        mean, var = blocks.mean(axis=(1, 3))[mask], blocks.var(axis=(1, 3))[mask]
        err = np.sqrt(var / spp + (1e-6 * np.abs(mean)) ** 2)
        return (values[mask] - mean) / err, err

    for name in fields:
        z, err = z_scores(gt[name], name, valid)
        assert abs(z.mean()) < 0.3 and 0.5 < np.mean(z * z) < 2.0 and np.abs(z).max() < 6.0, name
        # Negative control: a ground truth 1 mm too short would fail.
        assert name != "range" or abs((z - 1e-3 / err).mean()) > 0.3
    sec = 1 / np.cos(resolved.illumination.sun_water_angle_rad)
    assert np.allclose(gt["sun_path"][valid], gt["depth"][valid] * sec, atol=1e-3)
    assert np.allclose(gt["path"], gt["sun_path"] + gt["range"], atol=1e-4)
    n = np.stack([gt["normal.X"], gt["normal.Y"], gt["normal.Z"]], -1)[valid]
    assert np.allclose(n, normal, atol=1e-4)
    # The range gradient across the image is what the slant makes it (a real gradient, not flat).
    assert gt["range"][12, 4] - gt["range"][12, 35] > 0.5  # yaw > 0 turns the right side towards us
    # Stratified: the same mean, a smaller error than independent samples' (measured: mean z^2
    # 0.0002 on this plane, against about 1 for independent samples).
    spec["render"]["sampler"] = "multijitter"
    strat = render(resolve(spec), progress=False).ground_truth
    z, _ = z_scores(strat["range"], "range", valid & (strat["valid"] == 1.0))
    assert np.mean(z * z) < 0.1 and np.abs(z).max() < 6.0


def test_the_analytic_integrator_is_the_analytic_model_at_pixel_centres():
    """render.integrator = "analytic" through the renderer: exact ranges of a flat wall at the
    pixel centres, images equal to sim.analytic on that geometry, deterministic, and the renderer's
    ground truth and meta keys (the output path of every other integrator)."""
    from colorshift import pinhole
    from colorshift.sim.render.output import process, render_metadata
    from colorshift.sim.render.render import render

    resolved = resolve(_spec(render__integrator="analytic"))
    res = render(resolved, progress=False)
    gt = res.ground_truth
    assert res.integrator == "analytic" and np.all(gt["valid"] == 1.0)
    d = pinhole.ray_directions(width=24, height=16, fov_deg=50.0, forward=resolved.pose.forward,
                               up=resolved.pose.up)
    assert np.allclose(gt["range"], 2.0 / d[..., 1], rtol=1e-5)
    assert np.allclose(gt["depth"], 8.3 - gt["range"] * d[..., 2], atol=1e-5)
    geom = PixelGeometry(range_m=gt["range"].astype(float), depth_m=gt["depth"].astype(float),
                         normal=np.broadcast_to([0.0, -1.0, 0.0], (16, 24, 3)),
                         material=np.zeros((16, 24), int), valid=np.ones((16, 24), bool))
    ref = linear_images(geom, resolved.reflectance, resolved.water, resolved.illumination, resolved.responses)
    for name, img in res.linear.items():
        assert np.allclose(img, ref[name], rtol=1e-4)
    again = render(resolved, progress=False, seed=7)
    assert all(np.array_equal(again.linear[k], res.linear[k]) for k in res.linear)
    _, isp_meta, isp_seed = process(res)
    meta = render_metadata(res, isp_meta, isp_seed).to_json()   # the one writer accepts it
    assert meta["render"]["integrator"] == "analytic"
