"""colorshift.validation.cases and colorshift.validation.sweeps: geometry, determinism, spec checks, resume.

The estimators here are TEST DOUBLES, not estimators: they read the ground truth back from the
case's meta data (by re-tracing the fast scene) and return it with seeded noise, reversed, or
not at all. They exercise the sweep machinery with answers known in advance. The real
``colorshift.estimator.estimate`` is exercised by ``test_end_to_end_with_the_real_estimator``, which is
skipped until the estimator branch is merged.
"""

from __future__ import annotations

import csv
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.sim.light.surface import refracted_sun
from colorshift import seeds
from colorshift.validation import sweeps as sw
from colorshift.validation.cases import dive_wall
from colorshift.files import read_csv

ROOT = Path(__file__).resolve().parents[2]
SMOKE = ROOT / "scenes" / "sweeps" / "smoke-fast.toml"
DMAX_SPEC = ROOT / "scenes" / "sweeps" / "dmax-fast.toml"
TINY = dict(width=32, height=18)


def _angle(zenith=30.0, azimuth=180.0):
    return refracted_sun(zenith, azimuth)[1]


# --- cases are scenes: geometry ------------------------------------------------------------

def _case(fast=True, seed=3, **case):
    """The one case of a sweep with [case] = ``case`` (TINY unless given)."""
    spec = sw.parse_spec({"fast": fast, "seed": seed, "case": {**TINY, **case}})
    return sw.expand(spec)[0]


def _truth(case) -> dict:
    """The analytic integrator's ground truth of a case's scene (H x W, NaN/0 where invalid)."""
    from colorshift.sim.render.integrators.analytic import trace
    from colorshift.sim.scene.resolve import resolve

    gt = trace(resolve(case.scene))
    v = gt["valid"] == 1.0
    out = {k: np.where(v, gt[k], np.nan) for k in ("range", "z", "depth", "sun_path", "path")}
    out["normal"] = np.stack([gt["normal.X"], gt["normal.Y"], gt["normal.Z"]], -1)
    out["object_id"], out["material"], out["valid"] = gt["object_id"].astype(int), gt["material"].astype(int), v
    return out


def _rays(case):
    from colorshift.sim.scene.resolve import camera_pose

    return camera_pose(case.scene["camera"]).ray_directions()


def test_flat_wall_ranges_are_exact():
    c = _case(depth_m=6.0, range_m=3.0, wall_yaw_deg=0.0, relief=False, bottom=False)
    t = _truth(c)
    d = _rays(c)
    assert t["valid"].all() and np.all(t["object_id"] == 1)
    assert np.allclose(t["range"], 3.0 / d[..., 1], atol=1e-5)      # plane y = 3 m
    assert np.allclose(t["z"], 3.0, atol=1e-5)                      # camera-space depth
    assert np.allclose(t["depth"], 6.0 - t["range"] * d[..., 2], atol=1e-5)
    assert np.allclose(t["sun_path"], t["depth"] / math.cos(_angle()))
    assert np.allclose(t["path"], t["sun_path"] + t["range"])
    assert np.allclose(t["normal"], [0.0, -1.0, 0.0], atol=1e-6)


def test_wall_yaw_brings_the_right_side_nearer():
    r = _truth(_case(wall_yaw_deg=30.0, relief=False, bottom=False))["range"]
    assert np.nanmean(r[:, 16:]) < np.nanmean(r[:, :16])
    flipped = _truth(_case(wall_yaw_deg=-30.0, relief=False, bottom=False))["range"]
    assert np.allclose(flipped, r[:, ::-1], atol=1e-4)


def test_bottom_and_relief():
    kw = dict(width=64, height=36, depth_m=5.0, range_m=4.0, camera_height_m=1.0, pitch_deg=-10.0,
              texture_seed=3)
    c = _case(**kw)
    t = _truth(c)
    bottom = t["object_id"] == 2
    relief = t["object_id"] == 3
    assert bottom.any() and relief.any()
    assert np.allclose(t["depth"][bottom], 6.0, atol=1e-4) and np.allclose(t["normal"][bottom], [0, 0, 1])
    from colorshift.sim.scene.resolve import resolve
    names = resolve(c.scene).material_names
    assert {names[m] for m in np.unique(t["material"][bottom])} == {"bright-sand"}
    # relief protrudes towards the camera: nearer than the wall plane along the same ray
    plain = _truth(_case(**kw, relief=False))
    on_wall = relief & (plain["object_id"] == 1)
    assert np.all(t["range"][on_wall] < plain["range"][on_wall])
    assert np.allclose(np.linalg.norm(t["normal"][relief], axis=1), 1.0)
    # a different texture seed moves the relief; the same one reproduces it
    assert not np.array_equal(_truth(_case(**{**kw, "texture_seed": 4}))["object_id"], t["object_id"])
    assert np.array_equal(_truth(_case(**kw))["object_id"], t["object_id"])


def test_rays_that_reach_the_surface_are_invalid():
    t = _truth(_case(depth_m=1.0, range_m=6.0, pitch_deg=5.0, fov_deg=120.0, bottom=False))
    assert (~t["valid"]).any() and t["valid"].any()
    assert np.all(np.isnan(t["range"][~t["valid"]])) and np.all(t["object_id"][~t["valid"]] == 0)
    assert np.all(t["depth"][t["valid"]] >= 0)


def test_the_dive_wall_is_scene_objects_of_known_materials():
    from colorshift.sim.scene.materials import reflectance

    c = _case()
    kinds = {o["kind"] for o in c.scene["objects"]}
    assert kinds == {"plane", "sphere", "sand"}
    assert {o["material"] for o in c.scene["objects"]} <= set(dive_wall.WALL_MATERIALS + dive_wall.RELIEF_MATERIALS
                                                              + (dive_wall.SAND,))
    wl = np.arange(360, 831)
    coral = reflectance("red-coral")
    assert coral[wl == 650][0] > 4 * coral[wl == 480][0]          # reddish


# --- cases are scenes: images --------------------------------------------------------------------

def test_fast_case_is_deterministic_and_realisations_differ():
    runner = sw.FastRunner()
    c = _case(seed=11)
    a = runner.run(c, realisations=3)
    b = runner.run(_case(seed=11), realisations=3)
    other = runner.run(_case(seed=12), realisations=1)
    for i in range(3):
        assert np.array_equal(a.realisations[i].unfiltered.pixels, b.realisations[i].unfiltered.pixels)
        assert np.array_equal(a.realisations[i].filtered.pixels, b.realisations[i].filtered.pixels)
    assert not np.array_equal(a.realisations[0].unfiltered.pixels, a.realisations[1].unfiltered.pixels)
    # seed 12 draws other noise; the dive wall's layout follows texture_seed (= seed by default)
    assert not np.array_equal(a.realisations[0].unfiltered.pixels, other.realisations[0].unfiltered.pixels)
    same_wall = runner.run(_case(seed=12, texture_seed=11), realisations=1)
    assert np.array_equal(a.linear_unfiltered, same_wall.linear_unfiltered)   # noise lives in the ISP only
    ident = sw.grid.scene_identity(c.scene)
    del ident["render"]
    assert c.seed == seeds.derive(11, "case", seeds.content_label(sw.grid._canonical(ident)))


def test_fast_case_images_are_plausible():
    data = sw.FastRunner().run(_case(depth_m=8.3, range_m=2.0, water="IB"), realisations=1)
    u, f = data.linear_unfiltered, data.linear_filtered
    v = data.truth["valid"]
    assert np.all(u[~v] == 0)
    lit = v & (u[..., 1] > 0)
    assert lit.mean() > 0.9
    assert np.all(f[lit] <= u[lit])                                # a filter only removes light
    # red falls off faster with path than green: the colour shift the method rests on
    ratio = u[..., 0] / np.where(lit, u[..., 1], 1)
    near = lit & (data.truth["path"] < np.nanpercentile(data.truth["path"], 25))
    far = lit & (data.truth["path"] > np.nanpercentile(data.truth["path"], 75))
    grey = data.truth["object_id"] == 1
    assert ratio[near & grey].mean() > ratio[far & grey].mean()
    assert data.realisations[0].unfiltered.pixels.dtype == np.uint8


def test_meta_has_the_renderer_keys():
    spec = sw.parse_spec({"fast": True, "case": {**TINY, "isp": "raw"},
                          "isp": {"raw": {"bit_depth": 16, "encoding": "linear"}}})
    m = sw.FastRunner().run(sw.expand(spec)[0], realisations=1).meta
    assert set(m["camera"]) >= {"depth_m", "range_m", "fov_deg", "width", "height", "pitch_deg",
                                "sensitivity"}
    assert m["filters"] == ["flip4-dive"]
    assert set(m["water"]) >= {"type", "temperature_c", "salinity_psu", "source", "parameters"}
    assert set(m["sun"]) >= {"zenith_deg", "azimuth_deg", "enabled"}
    assert set(m["sky"]) == {"enabled", "radiance_560_w_m2_sr_nm"}
    assert m["isp"]["bit_depth"] == 16
    for im in ("unfiltered", "filtered"):
        assert set(m["images"][im]) >= {"exposure_scale", "white_balance_gains", "bit_depth", "encoding"}
    assert m["images"]["filtered"]["encoding"] == "linear"
    assert m["render"]["integrator"] == "analytic" and m["scene"]["render"]["integrator"] == "analytic"
    import json
    json.dumps(m)                                                   # JSON-ready


@pytest.mark.parametrize("case, match", [
    (dict(range_m=-1.0), "range_m"), (dict(filter="none"), "none"),
    (dict(relief="yes"), "relief"), (dict(sun_enabled=False, sky_enabled=False), "black"),
    (dict(pitch_deg=95.0), "pitch"), (dict(wall_yaw_deg=80.0), "wall_yaw_deg"),
])
def test_bad_case_values(case, match):
    with pytest.raises(InputError, match=match) as info:
        c = _case(**case)
        sw.FastRunner().run(c, realisations=1)      # some (black scene) are found when resolving
    assert "\n" not in str(info.value)


def test_wall_above_the_surface_is_refused():
    with pytest.raises(InputError, match="above the surface"):
        _case(depth_m=0.5, range_m=5.0, pitch_deg=30.0)


def test_scene_key_paths_reach_the_scene_and_results():
    spec = sw.parse_spec({"fast": True, "case": {**TINY, "camera": {"yaw_deg": 20.0}, "sun.cct_k": 6500.0},
                          "grid": {"objects.0.material": ["grey50", "grey25"]}})
    cases = sw.expand(spec)
    assert [c.scene["objects"][0]["material"] for c in cases] == ["grey50", "grey25"]
    assert all(c.scene["camera"]["yaw_deg"] == 20.0 and c.scene["sun"]["cct_k"] == 6500.0 for c in cases)
    assert cases[0].values["camera.yaw_deg"] == 20.0 and cases[0].values["camera"] == "Nikon 5100 (NPL)"
    assert spec.dmax_setting == ("objects.0.material", "method")
    with pytest.raises(InputError, match="did you mean 'yaw_deg'"):
        sw.parse_spec({"fast": True, "case": {"camera.yaw_dge": 1.0}})


def test_fast_and_rendered_cases_are_one_scene():
    """fast = true and fast = false build the same checked scene but for [render], resolve it into
    the same meshes, and see the same objects through the same pixel centres."""
    from colorshift.sim.render.integrators.analytic import trace
    from colorshift.sim.scene.resolve import resolve

    fast, rendered = _case(fast=True, seed=5), _case(fast=False, seed=5)
    strip = lambda s: {k: v for k, v in s.items() if k != "render"}
    assert strip(fast.scene) == strip(rendered.scene)
    assert fast.seed == rendered.seed and fast.values == rendered.values
    assert rendered.scene["render"]["integrator"] == "full-transport"
    a, b = resolve(fast.scene), resolve(rendered.scene)
    assert len(a.meshes) == len(b.meshes)
    for ma, mb in zip(a.meshes, b.meshes):
        assert np.array_equal(ma.part.mesh.vertices, mb.part.mesh.vertices)
        assert (ma.material_index, ma.object_id) == (mb.material_index, mb.object_id)
    ta, tb = trace(a), trace(b)
    for k in ta:
        assert np.array_equal(ta[k], tb[k]), k
    data = sw.FastRunner().run(fast, realisations=1)
    assert np.array_equal(np.nan_to_num(data.truth["range"]), ta["range"].astype(np.float32))


# --- test doubles ------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class DoubleResult:
    """Shaped like colorshift.estimator.EstimateResult."""

    maps: dict
    primary: str
    sense: int
    valid: np.ndarray
    quantity: str
    masked: dict = field(default_factory=dict)
    notes: tuple = ()


_TRUTHS: dict = {}


def truth_from_meta(meta) -> dict:
    """Ground truth re-traced from a case's meta (its checked scene; test doubles only)."""
    import json

    from colorshift.sim.render.integrators.analytic import trace
    from colorshift.sim.scene.resolve import resolve

    key = json.dumps(meta["scene"], sort_keys=True)
    if key not in _TRUTHS:
        gt = trace(resolve(meta["scene"]))
        v = gt["valid"] == 1.0
        out = {k: np.where(v, gt[k], np.nan) for k in ("range", "path")}
        out["material"], out["valid"] = gt["material"].astype(int), v
        _TRUTHS[key] = out
    return _TRUTHS[key]


CALLS: list = []


def double_estimate(method, unfiltered, filtered, *, meta=None, noise=0.05, fail_below_depth_m=5.0):
    CALLS.append(method)
    t = truth_from_meta(meta)
    rng = np.random.default_rng(meta["isp"]["seed"] % 2**32)
    valid = t["valid"].copy()
    r = np.where(valid, t["range"], np.nan)
    p = np.where(valid, t["path"], np.nan)
    if method == "truth-range":
        est = r * (1 + rng.normal(0, noise, r.shape))
        return DoubleResult({"range_m": est, "range_sigma_m": noise * r}, "range_m", 1, valid, "range")
    if method == "reversed":
        return DoubleResult({"rel": -r + rng.normal(0, 0.01, r.shape)}, "rel", 1, valid, "relative")
    if method == "path":
        est = p + rng.normal(0, 0.05, p.shape)
        return DoubleResult({"path_m": est, "red": est, "green": 2 * est, "blue": -est}, "path_m", 1,
                            valid, "path")
    if method == "fails-deep":
        if meta["camera"]["depth_m"] > fail_below_depth_m:
            raise InputError("filtered image is black in the red channel")
        return DoubleResult({"rel": -r}, "rel", -1, valid, "relative")
    raise AssertionError(method)


def colour_double(method, unfiltered, filtered, *, meta=None):
    """Range plus a large offset per material: ranks colour first, distance within a colour."""
    t = truth_from_meta(meta)
    est = np.where(t["valid"], t["range"] + 10.0 * t["material"], np.nan)
    return DoubleResult({"rel": est}, "rel", 1, t["valid"].copy(), "relative")


APPENDIX_PHI_PER_M = {"red": 0.00689, "green": 0.00689, "blue": 0.00331}


def thesis_standin(method, unfiltered, filtered, *, meta=None):
    """TEST DOUBLE of the thesis's eq. 3.2 as its appendix computes it per channel,
    d = -(1/phi) ln(U / F) on the 8-bit (or n-bit) values, phi as in the appendix; valid where
    both red values are > 0; rgb = red + green + blue; larger = nearer. Not the estimator
    package: it stands in for it until that is merged (used for the D_max numbers reported
    with this branch: run_sweep(..., estimate=THESIS_STANDIN))."""
    top = 2 ** meta["images"]["unfiltered"]["bit_depth"] - 1
    u = np.asarray(unfiltered, float) / top
    f = np.asarray(filtered, float) / top
    maps = {}
    for k, ch in enumerate(("red", "green", "blue")):
        ok = (u[..., k] > 0) & (f[..., k] > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            maps[ch] = np.where(ok, -np.log(u[..., k] / f[..., k]) / APPENDIX_PHI_PER_M[ch], np.nan)
    maps["rgb"] = maps["red"] + maps["green"] + maps["blue"]
    valid = (u[..., 0] > 0) & (f[..., 0] > 0)
    return DoubleResult(maps, "red", -1, valid, "relative")


THESIS_STANDIN = sw.EstimatorBackend(thesis_standin, ("thesis",), "thesis eq. 3.2 stand-in (test double)")

DOUBLES = sw.EstimatorBackend(double_estimate, ("truth-range", "reversed", "path", "fails-deep"),
                              "test doubles")


class Interrupt(BaseException):
    """Stands for a Ctrl-C or kill in the middle of a case."""


def interrupting(after_calls: int):
    count = {"n": 0}

    def estimate(method, u, f, *, meta=None, **opts):
        count["n"] += 1
        if count["n"] > after_calls:
            raise Interrupt()
        return double_estimate(method, u, f, meta=meta, **opts)

    return sw.EstimatorBackend(estimate, DOUBLES.methods, "test doubles")


SPEC_TEXT = """
name = "doubles"
fast = true
seed = 3
noise_realisations = 2
resolution_block_px = 4
methods = ["truth-range", "reversed", "path", "fails-deep"]
[grid]
depth_m = [3.0, 8.0]
range_m = [2.0, 4.0]
[case]
width = 32
height = 18
water = "IB"
isp = "raw"
[isp.raw]
bit_depth = 16
encoding = "linear"
exposure = "locked"
[report]
enabled = false
"""


def _spec(tmp_path, text=SPEC_TEXT, name="spec.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


# --- the spec ------------------------------------------------------------------------------------

@pytest.mark.parametrize("edit, match", [
    (("fast = true", "fsat = true"), "unknown key 'fsat' in the sweep spec .did you mean 'fast'"),
    (("depth_m = [3.0, 8.0]", "depht_m = [3.0, 8.0]"), r"\[grid\] \(did you mean 'depth_m'"),
    (("bit_depth = 16", "bitdepth = 16"), r"\[isp.raw\]: unknown key isp.bitdepth .did you mean 'bit_depth'"),
    (("width = 32", "widht = 32"), r"\[case\] \(did you mean 'width'"),
    (("depth_m = [3.0, 8.0]", "depth_m = []"), "non-empty list"),
    (("depth_m = [3.0, 8.0]", "depth_m = [3.0, 3.0]"), "twice"),
    (("depth_m = [3.0, 8.0]", "depth_m = [3.0, -8.0]"), r"case 2 \(depth_m = -8.0, range_m = 2.0\): camera.depth_m"),
    (('water = "IB"', 'water = "IC"'), "unknown water"),
    (('isp = "raw"', 'isp = "rwa"'), "did you mean 'raw'"),
    (("noise_realisations = 2", "noise_realisations = 0"), "noise_realisations"),
    (("[report]", "[dmax]\ncriteria = [{name = 'spearmann'}]\n[report]"), "did you mean 'spearman'"),
    (("[report]", "[dmax]\ncriteria = [{name = 'spearman', treshold = 0.5}]\n[report]"),
     "did you mean 'threshold'"),
    (("width = 32", "width = 32\ndepth_m = 4.0"), "both"),
    (("fast = true", "fast = 1"), "fast must be true or false"),
])
def test_spec_errors_name_the_key_and_the_fix(tmp_path, edit, match):
    with pytest.raises(InputError, match=match) as info:
        sw.load_spec(_spec(tmp_path, SPEC_TEXT.replace(*edit)))
    assert "\n" not in str(info.value)


def test_bad_toml_and_missing_file_are_clear(tmp_path):
    with pytest.raises(InputError, match="not valid TOML"):
        sw.load_spec(_spec(tmp_path, "fast = \n"))
    with pytest.raises(InputError, match="cannot read"):
        sw.load_spec(tmp_path / "nope.toml")


def test_grid_expansion_order_ids_and_seeds(tmp_path):
    spec = sw.load_spec(_spec(tmp_path))
    cases = sw.expand(spec)
    assert [(c.values["depth_m"], c.values["range_m"]) for c in cases] == \
        [(3.0, 2.0), (3.0, 4.0), (8.0, 2.0), (8.0, 4.0)]
    assert len({c.case_id for c in cases}) == 4 and len({c.seed for c in cases}) == 4
    again = sw.expand(sw.load_spec(_spec(tmp_path)))
    assert [(c.case_id, c.seed) for c in again] == [(c.case_id, c.seed) for c in cases]
    # a change of seed changes every id and seed; extending the grid keeps the old ids
    other = sw.expand(sw.load_spec(_spec(tmp_path, SPEC_TEXT.replace("seed = 3", "seed = 4"))))
    assert not {c.case_id for c in other} & {c.case_id for c in cases}
    more = sw.expand(sw.load_spec(_spec(tmp_path, SPEC_TEXT.replace("[3.0, 8.0]", "[3.0, 8.0, 12.0]"))))
    assert {c.case_id for c in cases} <= {c.case_id for c in more}
    assert spec.dmax_setting == ("method",)


def test_named_waters_and_isp_resolve(tmp_path):
    text = SPEC_TEXT.replace('water = "IB"', 'water = "murky"') + """
[waters.murky]
type = "custom"
chlorophyll_mg_m3 = 2.0
cdom_a440_per_m = 0.3
"""
    spec = sw.load_spec(_spec(tmp_path, text))
    c = sw.expand(spec)[0]
    assert c.scene["water"]["type"] == "custom" and c.values["water"] == "murky"
    assert c.scene["water"]["chlorophyll_mg_m3"] == 2.0 and c.scene["water"]["cdom_a440_per_m"] == 0.3
    assert c.scene["isp"]["bit_depth"] == 16 and c.scene["isp"]["encoding"] == "linear"


def test_the_render_runner_draws_the_fast_scene(tmp_path):
    # The same case, fast and rendered: one scene, so object ids agree wherever both see one
    # object (but for the odd pixel on an edge whose centre and random samples fall on different
    # sides), and ranges agree to within the rendered pixels' sample averaging.
    spec = sw.parse_spec({"fast": False, "seed": 5, "render": {"spp": 4},
                          "case": {"width": 32, "height": 18, "depth_m": 4.0, "range_m": 3.0}})
    case = sw.expand(spec)[0]
    rendered = sw.runner_for(spec).run(case, realisations=1)
    fast = sw.FastRunner().run(sw.expand(sw.parse_spec({**spec.raw, "fast": True, "render": {}}))[0],
                               realisations=1)
    both = rendered.truth["valid"] & np.asarray(fast.truth["valid"], bool)
    assert both.mean() > 0.8
    assert np.mean(rendered.truth["object_id"][both] == fast.truth["object_id"][both]) > 0.99
    # 4 random samples per pixel of a range that changes by about 0.1 m across a pixel here.
    assert np.median(np.abs(rendered.truth["range"][both] - fast.truth["range"][both])) < 0.02
    assert rendered.meta["camera"]["depth_m"] == 4.0 and rendered.meta["filters"] == ["flip4-dive"]
    assert rendered.realisations[0].filtered.pixels.shape == (18, 32, 3)


def test_unknown_method_is_refused_with_the_valid_ones(tmp_path):
    path = _spec(tmp_path, SPEC_TEXT.replace('"fails-deep"]', '"fails-dep"]'))
    with pytest.raises(InputError, match="did you mean 'fails-deep'"):
        sw.run_sweep(path, tmp_path / "out", quiet=True, estimate=DOUBLES)


# --- running with the doubles --------------------------------------------------------------------

@pytest.fixture(scope="module")
def doubles_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("doubles")
    path = _spec(tmp)
    return path, sw.run_sweep(path, tmp / "full", quiet=True, estimate=DOUBLES)


def _rows(result, method):
    return [r for r in result.rows if r["method"] == method]


def test_sweep_writes_one_row_per_case_and_method(doubles_run):
    _, res = doubles_run
    assert res.n_cases == 4 and res.n_computed == 4 and res.n_resumed == 0
    rows = read_csv(res.results_csv)
    assert len(rows) == 16
    assert {(r["case_id"], r["method"]) for r in rows} == {(r["case_id"], r["method"]) for r in res.rows}
    cols = list(rows[0])
    for c in ("depth_m", "range_m", "water", "isp", "filter", "depth_plus_range_m", "abs_rel", "sq_rel", "rmse",
              "rmse_log", "delta1", "delta2", "delta3", "spearman", "pearson", "valid_fraction",
              "resolution_m", "scale", "shift", "n_valid", "status"):
        assert c in cols, c
    assert {r["depth_plus_range_m"] for r in rows} == {"5.0", "7.0", "10.0", "12.0"}


def test_metrics_match_what_the_doubles_were_built_to_give(doubles_run):
    _, res = doubles_run
    for r in _rows(res, "truth-range"):
        assert r["truth"] == "range" and r["align"] == "none" and r["status"] == "ok"
        assert r["abs_rel"] == pytest.approx(0.05 * math.sqrt(2 / math.pi), rel=0.15)  # E|N(0, 5%)|
        assert r["spearman"] > 0.9 and r["delta1"] > 0.99
        # noise-only resolution: sigma = 5 % of range at unit slope
        assert r["resolution_noise"] == "realisations"
        assert 0.03 * r["true_range_min_m"] < r["resolution_m"] < 0.07 * r["true_range_max_m"]
        # a 4 x 4 pixel object averages the independent noise down by about 4
        assert r["resolution_block_px"] == 4
        assert r["resolution_block_m"] == pytest.approx(r["resolution_m"] / 4, rel=0.35)
    for r in _rows(res, "path"):
        assert r["truth"] == "path" and r["rmse"] == pytest.approx(0.05, rel=0.15)
        assert r["spearman_map_red"] > 0.99 and r["spearman_map_green"] > 0.99
        assert r["spearman_map_blue"] < -0.99                     # a backwards channel shows


def test_a_backwards_estimator_is_not_hidden(doubles_run):
    _, res = doubles_run
    for r in _rows(res, "reversed"):
        assert r["spearman"] < -0.95 and r["scale"] < 0
        assert r["abs_rel"] < 0.05          # alignment with a signed scale fits it well ...
    dm = [d for d in res.dmax_rows if d["method"] == "reversed" and d["criterion"] == "spearman"]
    assert dm[0]["outcome"] == "fails-everywhere"  # ... but D_max by rank says: no information


def test_estimator_errors_are_recorded_and_fail_d_max(doubles_run):
    _, res = doubles_run
    rows = _rows(res, "fails-deep")
    deep = [r for r in rows if r["depth_m"] > 5]
    assert deep and all(r["status"].startswith("estimator error: filtered image is black") for r in deep)
    assert all(math.isnan(r["spearman"]) for r in deep)
    shallow = [r for r in rows if r["depth_m"] <= 5]
    assert all(r["status"] == "ok" for r in shallow)
    d = [d for d in res.dmax_rows if d["method"] == "fails-deep" and d["criterion"] == "spearman"][0]
    assert d["outcome"] == "crossed-not-interpolable" and d["path_pass_m"] == 7.0 and d["path_fail_m"] == 10.0
    assert res.n_errors == len(deep)


def test_dmax_csv_has_a_row_per_setting_and_criterion(doubles_run):
    _, res = doubles_run
    rows = read_csv(res.dmax_csv)
    assert {(r["method"], r["criterion"]) for r in rows} == {(m, c) for m in DOUBLES.methods
                                                             for c in ("spearman", "resolution")}
    truth = [r for r in rows if r["method"] == "truth-range" and r["criterion"] == "spearman"][0]
    assert truth["outcome"] == "not-reached" and truth["threshold"] == "0.5"


def test_same_spec_same_results(doubles_run, tmp_path):
    path, res = doubles_run
    again = sw.run_sweep(path, tmp_path / "again", quiet=True, estimate=DOUBLES)
    assert again.results_csv.read_text() == res.results_csv.read_text()
    assert again.dmax_csv.read_text() == res.dmax_csv.read_text()


def test_interrupted_sweep_resumes_without_loss_or_duplicates(doubles_run, tmp_path):
    path, full = doubles_run
    out = tmp_path / "interrupted"
    # 4 methods x 2 realisations = 8 estimate calls per case: die inside the third case
    with pytest.raises(Interrupt):
        sw.run_sweep(path, out, quiet=True, estimate=interrupting(2 * 8 + 3))
    assert len(list((out / "cases").glob("*.json"))) == 2
    assert len(read_csv(out / "results.csv")) == 8            # what was finished is on disk
    CALLS.clear()
    res = sw.run_sweep(path, out, quiet=True, estimate=DOUBLES)
    assert res.n_resumed == 2 and res.n_computed == 2
    # only the two missing (8 m deep) cases ran: 3 methods x 2 realisations, and 'fails-deep'
    # once (it raises on the first realisation)
    assert len(CALLS) == 2 * 7
    assert res.results_csv.read_text() == full.results_csv.read_text()
    assert res.dmax_csv.read_text() == full.dmax_csv.read_text()
    # a deleted case and a stray temporary file: the case is recomputed, the file ignored
    victim = sorted((out / "cases").glob("*.json"))[1]
    victim.unlink()
    (out / "cases" / ".junk.json.123.tmp").write_text("{partial")
    res = sw.run_sweep(path, out, quiet=True, estimate=DOUBLES)
    assert res.n_resumed == 3 and res.n_computed == 1
    assert res.results_csv.read_text() == full.results_csv.read_text()
    # max_cases stops early and leaves a consistent, resumable directory
    part = tmp_path / "part"
    first = sw.run_sweep(path, part, quiet=True, estimate=DOUBLES, max_cases=1)
    assert first.n_computed == 1 and len(read_csv(first.results_csv)) == 4
    rest = sw.run_sweep(path, part, quiet=True, estimate=DOUBLES)
    assert rest.n_resumed == 1 and rest.results_csv.read_text() == full.results_csv.read_text()


def test_resume_false_recomputes(doubles_run, tmp_path):
    path, full = doubles_run
    out = tmp_path / "re"
    shutil.copytree(full.out_dir, out)
    res = sw.run_sweep(path, out, quiet=True, estimate=DOUBLES, resume=False)
    assert res.n_resumed == 0 and res.n_computed == 4
    assert res.results_csv.read_text() == full.results_csv.read_text()


def test_progress_bar_unless_quiet(tmp_path, capsys):
    path = _spec(tmp_path, SPEC_TEXT.replace("[3.0, 8.0]", "[3.0]").replace("[2.0, 4.0]", "[2.0]"))
    sw.run_sweep(path, tmp_path / "loud", estimate=DOUBLES)
    err = capsys.readouterr().err
    assert "doubles" in err and "1/1" in err
    sw.run_sweep(path, tmp_path / "quiet", quiet=True, estimate=DOUBLES)
    assert capsys.readouterr().err == ""


def test_spearman_within_holds_colour_fixed(tmp_path):
    text = SPEC_TEXT.replace('methods = ["truth-range", "reversed", "path", "fails-deep"]',
                             'methods = ["colour"]')
    backend = sw.EstimatorBackend(colour_double, ("colour",), "test doubles")
    res = sw.run_sweep(_spec(tmp_path, text), tmp_path / "colour", quiet=True, estimate=backend)
    for r in res.rows:
        assert r["spearman_within"] == pytest.approx(1.0)
        assert r["spearman"] < 0.9            # across materials the offsets scramble the ranking


# --- the committed specs ---------------------------------------------------------------------

def test_committed_specs_parse_and_span_the_paths_asked_for():
    smoke = sw.load_spec(SMOKE)
    assert smoke.fast and len(sw.expand(smoke)) <= 16
    spec = sw.load_spec(DMAX_SPEC)
    cases = sw.expand(spec)
    assert spec.fast
    assert set(spec.grid["water"]) == {"I", "IB", "II", "III", "3C"}
    paths = {c.values["depth_m"] + c.values["range_m"] for c in cases}
    assert min(paths) <= 3.5 and max(paths) >= 19.5
    isps = [c.scene["isp"] for c in cases]
    assert any(i["bit_depth"] == 8 and i["encoding"] == "srgb" and not i["jpeg_quality"] for i in isps)
    assert any(i["bit_depth"] == 16 and i["encoding"] == "linear" for i in isps)
    assert any(i["jpeg_quality"] for i in isps)


def test_smoke_sweep_with_doubles_on_the_committed_spec(tmp_path):
    backend = sw.EstimatorBackend(double_estimate, ("truth-range", "reversed"), "test doubles")
    res = sw.run_sweep(SMOKE, tmp_path / "smoke", quiet=True, estimate=backend, report=False)
    assert res.n_cases == 8 and len(res.rows) == 16 and res.n_errors == 0
    assert len(list((tmp_path / "smoke" / "samples").glob("*.npz"))) == 1


def test_thesis_standin_on_the_smoke_spec(tmp_path):
    res = sw.run_sweep(SMOKE, tmp_path / "thesis", quiet=True, estimate=THESIS_STANDIN)
    assert res.n_errors == 0 and len(res.rows) == 8
    for r in res.rows:
        assert r["sense"] == -1 and r["truth"] == "range" and r["align"] == "scale_shift"
        assert {"spearman_map_red", "spearman_map_green", "spearman_map_blue",
                "spearman_map_rgb"} <= set(r)
        assert r["spearman_map_red"] == pytest.approx(r["spearman"])
        assert r["resolution_noise"] == "realisations" and r["resolution_m"] > 0
    page = res.report_html.read_text()
    assert page.count('alt="channels"') == 1                 # the one sample's Fig. 35 meshes
    assert 'alt="thesis per-channel Spearman vs path"' in page


def test_a_missing_estimator_is_one_clear_error(tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "colorshift.estimator", None)  # import -> ImportError
    with pytest.raises(InputError, match="colorshift.estimator.estimate is not available"):
        sw.run_sweep(_spec(tmp_path), tmp_path / "none", quiet=True)


@pytest.mark.parametrize("broken, match", [
    (dict(primary="nope"), "primary map 'nope' is not among"),
    (dict(quantity="depth"), "quantity 'depth'"),
    (dict(sense=0), "sense must be"),
    (dict(valid=np.ones((2, 2), bool)), "valid has shape"),
])
def test_a_result_that_breaks_the_interface_stops_the_sweep(tmp_path, broken, match):
    def estimate(method, u, f, *, meta=None):
        good = double_estimate("reversed", u, f, meta=meta)
        return replace(good, **broken)

    backend = sw.EstimatorBackend(estimate, ("reversed",), "test doubles")
    text = SPEC_TEXT.replace('methods = ["truth-range", "reversed", "path", "fails-deep"]',
                             'methods = ["reversed"]')
    with pytest.raises(InputError, match=match):
        sw.run_sweep(_spec(tmp_path, text), tmp_path / "broken", quiet=True, estimate=backend)


def test_end_to_end_with_the_real_estimator(tmp_path):
    import colorshift.estimator

    res = sw.run_sweep(SMOKE, tmp_path / "e2e", quiet=True)
    assert res.n_cases == 8 and len(res.rows) == 8 * len(colorshift.estimator.METHODS)
    assert {r["method"] for r in res.rows} == set(colorshift.estimator.METHODS)
    for r in res.rows:
        assert r["quantity"] in ("relative", "path", "range") or r["status"].startswith("estimator error")
        if r["status"] == "ok":
            assert -1.0 <= r["spearman"] <= 1.0 or math.isnan(r["spearman"])
    assert read_csv(res.dmax_csv)
    assert (tmp_path / "e2e" / "report.html").exists()


@pytest.mark.slow
def test_a_killed_process_resumes(tmp_path):
    """SIGKILL a real sweep process part-way, rerun, and compare with an uninterrupted run."""
    spec = _spec(tmp_path, SPEC_TEXT.replace("[3.0, 8.0]", "[3.0, 5.0, 8.0, 10.0]"))
    script = (f"import sys; sys.path.insert(0, {str(ROOT)!r}); sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
              "import time, test_sweep as t\n"
              "from colorshift.validation import sweeps as sw\n"
              "def slow(*a, **k):\n    time.sleep(0.05)\n    return t.double_estimate(*a, **k)\n"
              "b = sw.EstimatorBackend(slow, t.DOUBLES.methods, 'test doubles')\n"
              f"sw.run_sweep({str(spec)!r}, sys.argv[1], quiet=True, estimate=b)\n")
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-c", script, str(out)])
    deadline = time.time() + 120
    while time.time() < deadline and len(list((out / "cases").glob("*.json"))) < 3:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    n_before = len(list((out / "cases").glob("*.json")))
    assert 0 < n_before < 8
    res = sw.run_sweep(spec, out, quiet=True, estimate=DOUBLES)
    full = sw.run_sweep(spec, tmp_path / "clean", quiet=True, estimate=DOUBLES)
    assert res.n_resumed == n_before
    assert res.results_csv.read_text() == full.results_csv.read_text()
