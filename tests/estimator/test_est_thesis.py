"""colorshift.estimator.thesis against an independent transliteration of the MATLAB appendix."""

import numpy as np
import pytest
from appendix_reference import MatlabError, appendix
from conftest import pair, thesis_water_prior

import colorshift.estimator
from colorshift.estimator import thesis
from colorshift.errors import InputError
from colorshift.sim import thesis as sim_thesis


def _awkward_pair(rng, shape=(23, 31), dtype=np.uint8):
    """Random codes with zeros in either image, 0/0, saturation and equal values."""
    top = 255 if dtype == np.uint8 else 65535
    u = rng.integers(0, top + 1, shape + (3,)).astype(dtype)
    f = rng.integers(0, top + 1, shape + (3,)).astype(dtype)
    u[0, :5] = 0                       # U = 0 < F: -inf with the appendix sign
    f[1, :5] = 0                       # F = 0 < U: +inf
    u[2, :3] = 0
    f[2, :3] = 0                       # 0/0: NaN
    u[3, :4] = top
    f[3, :4] = top                     # saturated in both: ratio 1
    f[4, :2] = top
    u[4, :2] = 1                       # the extreme ratio
    return u, f


def _assert_same(ours, ref):
    for key in ("red", "green", "blue", "rgb"):
        np.testing.assert_array_equal(ours[key], ref[key], err_msg=key)


@pytest.mark.parametrize("coefficients", ["appendix", "table3", "corrected"])
def test_uint8_matches_the_appendix_exactly(rng, coefficients):
    u, f = _awkward_pair(rng)
    phi = thesis.phi_per_m(coefficients, prior=thesis_water_prior())
    ours = thesis.estimate(u, f, coefficients=coefficients, prior=thesis_water_prior())
    ref = appendix(u, f, (phi["red"], phi["green"], phi["blue"]))
    _assert_same(ours, ref)
    for k, c in enumerate(("red", "green", "blue")):
        assert ours.limits[c] == pytest.approx(ref["limits"][k], rel=0, abs=0)
    assert ours.limits["rgb"] == (ref["limits"][0][0], ref["limits"][2][1])
    np.testing.assert_array_equal(ours["difference"], ref["difference"])
    assert ours["difference"].dtype == np.int16 and ours["difference"].min() < 0


def test_float_and_uint16_inputs_match_the_appendix(rng):
    u, f = _awkward_pair(rng, dtype=np.uint16)
    _assert_same(thesis.estimate(u, f), appendix(u, f))
    uf = u.astype(np.float64) / 7.0
    ff = f.astype(np.float64) / 7.0
    _assert_same(thesis.estimate(uf, ff), appendix(uf, ff))


def test_zero_over_zero_stays_nan_and_infinities_take_the_extremes(rng):
    u, f = _awkward_pair(rng)
    m = thesis.estimate(u, f)
    assert np.isnan(m["red"][2, :3]).all() and np.isnan(m["rgb"][2, :3]).all()
    lo, hi = m.limits["red"]
    assert np.all(m["red"][1, :5] == hi)       # F = 0: log(0)/(-phi) = +inf -> max_Red
    assert np.all(m["red"][0, :5] == lo)       # U = 0: -inf -> min_Red
    assert np.isfinite(m["red"][3:]).all()
    ur, fr = u[..., 0], f[..., 0]
    assert m.zero_over_zero["red"] == np.count_nonzero((ur == 0) & (fr == 0)) >= 3
    assert m.replaced["red.+inf"] == np.count_nonzero((fr == 0) & (ur > 0)) >= 5
    assert m.replaced["red.-inf"] == np.count_nonzero((ur == 0) & (fr > 0)) >= 5


def test_min_and_max_come_from_all_three_channels(rng):
    # the only extreme ratios are in the blue channel; red's min/max must still be them
    u = np.full((4, 5, 3), 100, np.uint8)
    f = np.full((4, 5, 3), 100, np.uint8)
    f[0, 0, 2], u[0, 1, 2] = 200, 200
    f[1, 1, 0] = 0                                   # a red +inf to replace
    m = thesis.estimate(u, f)
    phi_r = sim_thesis.APPENDIX_PHI_PER_M["red"]
    assert m["red"][1, 1] == pytest.approx(np.log(100 / 200) / -phi_r)
    _assert_same(m, appendix(u, f))


def test_no_finite_ratio_anywhere_fails_as_matlab_does():
    u = np.zeros((3, 4, 3), np.uint8)
    f = np.full((3, 4, 3), 9, np.uint8)
    with pytest.raises(MatlabError):
        appendix(u, f)
    with pytest.raises(InputError, match="no pixel has a finite ratio"):
        thesis.estimate(u, f)
    z = np.zeros((3, 4, 3), np.uint8)                  # all 0/0: nothing to replace
    m = thesis.estimate(z, z)
    assert np.isnan(m["red"]).all() and np.isnan(m["rgb"]).all()


def test_sign_equation_is_eq_3_2(rng):
    u, f = _awkward_pair(rng)
    a = thesis.estimate(u, f)
    e = thesis.estimate(u, f, sign="equation")
    ok = (u[..., 0] > 0) & (f[..., 0] > 0)
    expected = -np.log(u[..., 0][ok] / f[..., 0][ok]) / sim_thesis.APPENDIX_PHI_PER_M["red"]
    np.testing.assert_allclose(e["red"][ok], expected, rtol=1e-12)
    np.testing.assert_allclose(e["red"][ok], -a["red"][ok], rtol=1e-12)
    assert colorshift.estimator.estimate("thesis", u, f).sense == -1
    assert colorshift.estimator.estimate("thesis", u, f, sign="equation").sense == 1


def test_coefficients_as_printed():
    assert thesis.phi_per_m("appendix") == {"red": 0.00689, "green": 0.00689, "blue": 0.00331}
    assert thesis.phi_per_m("table3") == {"red": 6.89e-3, "green": 3.31e-2, "blue": 6.39e-3}
    c = thesis.phi_per_m("corrected", prior=thesis_water_prior())
    assert c["red"] == pytest.approx(0.27, abs=0.02) and c["blue"] < c["green"] < c["red"]
    # the prior's pure sea water at the thesis's conditions is colorshift.sim.thesis.corrected's
    np.testing.assert_allclose([c["blue"], c["green"], c["red"]],
                               sim_thesis.corrected([440.0, 510.0, 620.0]), rtol=1e-12)
    with pytest.raises(InputError, match="'corrected' need an optics prior"):
        thesis.phi_per_m("corrected")
    assert thesis.phi_per_m({"red": 1, "green": 2, "blue": 3})["blue"] == 3.0
    with pytest.raises(InputError, match="missing blue"):
        thesis.phi_per_m({"red": 1, "green": 2})
    with pytest.raises(InputError, match="appendix, table3, corrected"):
        thesis.phi_per_m("tabel3")


def test_size_mismatch_is_an_error_unless_crop(rng):
    u, f = _awkward_pair(rng, shape=(10, 12))
    big = rng.integers(0, 256, (14, 17, 3)).astype(np.uint8)
    big[:10, :12] = f
    with pytest.raises(InputError, match="crop=True"):
        thesis.estimate(u, big)
    _assert_same(thesis.estimate(u, big, crop=True), thesis.estimate(u, f))
    _assert_same(thesis.estimate(u, big, crop=True), appendix(u, big))   # widths differ
    with pytest.raises(InputError, match="must not be smaller"):
        thesis.estimate(big, u, crop=True)


def test_out_buffers_are_filled_and_inputs_untouched(rng):
    u, f = _awkward_pair(rng)
    u0, f0 = u.copy(), f.copy()
    u.setflags(write=False)
    f.setflags(write=False)
    out = {k: np.full(u.shape[:2], 7.0) for k in ("red", "green", "blue", "rgb")}
    m = thesis.estimate(u, f, out=out)
    assert m["red"] is out["red"]
    _assert_same(m, appendix(u0, f0))
    assert np.array_equal(u, u0) and np.array_equal(f, f0)
    with pytest.raises(InputError, match="out\\['red'\\]"):
        thesis.estimate(u, f, out={"red": np.empty((2, 2))})


def test_uniform_entry_point():
    p = pair(width=24, height=16)
    r = colorshift.estimator.estimate("thesis", p.unfiltered, p.filtered)
    assert set(r.maps) == {"red", "green", "blue", "rgb"} and r.primary == "red"
    assert r.quantity == "relative" and r.sense == -1 and r.valid.all()
    assert all(m.dtype == np.float64 and m.shape == (16, 24) for m in r.maps.values())
    assert r.extras["difference"].shape == (16, 24, 3)


def test_red_map_grows_with_path_against_the_thesis_reading():
    """The thesis reads a high value as close (sense -1). Behind a red filter the appendix's red
    value ln(U/F)/phi actually grows with the light's path: a finding, kept as a test."""
    p = pair(width=48, height=32, yaw_deg=40.0, distance_m=3.0, camera_depth_m=5.0)
    m = thesis.estimate(p.unfiltered, p.filtered)
    r = np.corrcoef(m["red"].ravel(), p.truth["path_m"].ravel())[0, 1]
    assert r > 0.99
    # negative control: a map that really is "high = close" correlates negatively
    assert np.corrcoef(-p.truth["range_m"].ravel(), p.truth["path_m"].ravel())[0, 1] < 0


def test_figures_are_written(tmp_path, rng):
    from PIL import Image

    from colorshift.estimator import figures

    u, f = _awkward_pair(rng, shape=(12, 16))
    m = thesis.estimate(u, f)
    paths = figures.thesis_figures(m, tmp_path, unfiltered=u, filtered=f, max_grid=12)
    names = sorted(p.name for p in paths)
    assert names == sorted(["unfiltered.png", "filtered.png", "difference.png", "Red1.png",
                            "Red2.png", "Green.png", "Blue.png", "RGB.png"])
    for p in paths:
        with Image.open(p) as im:
            assert im.size[0] >= (16 if p.name.endswith("filtered.png") or
                                  p.name == "difference.png" else 400)
    diff = np.asarray(Image.open(tmp_path / "difference.png"))
    assert np.array_equal(diff, np.clip(f.astype(int) - u.astype(int), 0, 255))


def test_limits_without_zeros_match_the_appendix(rng):
    """8-bit pairs with no zero take the one-pass path; their min/max are found from the maps
    on first use and must be the appendix's."""
    u = rng.integers(1, 256, (17, 19, 3)).astype(np.uint8)
    f = rng.integers(1, 256, (17, 19, 3)).astype(np.uint8)
    m = thesis.estimate(u, f, coefficients="table3")
    phi = thesis.phi_per_m("table3")
    ref = appendix(u, f, (phi["red"], phi["green"], phi["blue"]))
    _assert_same(m, ref)
    for k, c in enumerate(("red", "green", "blue")):
        assert m.limits[c] == ref["limits"][k]
    assert m.replaced == {f"{c}.{s}": 0 for c in ("red", "green", "blue") for s in ("+inf", "-inf")}
