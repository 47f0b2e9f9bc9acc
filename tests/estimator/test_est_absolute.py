"""colorshift.estimator.absolute: range from the camera depth and the optics, or from one known range."""

import numpy as np
import pytest
from conftest import pair

import colorshift.estimator
from colorshift.validation.priors import prior_from_meta
from colorshift.estimator import absolute
from colorshift.errors import InputError

LOCKED16 = (("exposure", "locked"), ("noise", False), ("bit_depth", 16), ("encoding", "linear"))

# (camera depth m, wall distance m, yaw deg): every path (sun path + range) at most 8 m
CLEAR_CASES = [(1.5, 4.0, 0.0), (3.0, 3.0, 0.0), (5.0, 1.5, 0.0), (1.5, 3.0, 30.0)]


CASES = ([(c, "I", None) for c in CLEAR_CASES] + [(c, "pure", None) for c in CLEAR_CASES[1:3]]
         + [(c, "I", LOCKED16) for c in CLEAR_CASES[::2]])


@pytest.mark.parametrize("case, water, isp", CASES)
def test_absolute_range_within_2_percent_up_to_8_m_of_path(case, water, isp):
    """Noise-free pairs (linear radiance, or 16-bit linear after the ISP) of walls in clear
    water, every path at most 8 m: every pixel's range within 2 %."""
    depth, distance, yaw = case
    p = pair(isp=isp, camera_depth_m=depth, distance_m=distance, yaw_deg=yaw, width=32,
             height=24, water=water)
    assert np.nanmax(p.truth["path_m"]) <= 8.0
    r = colorshift.estimator.estimate("absolute", p.unfiltered, p.filtered, prior=prior_from_meta(p.meta))
    assert r.quantity == "range" and r.primary == "range_m" and r.sense == 1
    assert r.valid.all()
    rel = r.maps["range_m"] / p.truth["range_m"] - 1
    assert np.max(np.abs(rel)) < 0.02
    assert np.all(r.maps["range_sigma_m"] > 0)


def test_given_normal_makes_a_tilted_plane_exact_and_the_default_does_not():
    """The sun/sky balance depends on the surface's orientation: a plane tilted 20 deg about
    the camera's right axis is recovered to 0.1 % with its true normal, and is off by more than
    2 % with the default (square to the camera) assumption."""
    p = pair(camera_depth_m=4.0, distance_m=2.5, tilt_deg=20.0, width=32, height=24)
    fwd, right, _ = p.camera.frame()
    t = np.radians(20.0)
    n = -fwd * np.cos(t) + np.cross(right, -fwd) * np.sin(t)
    good = colorshift.estimator.estimate("absolute", p.unfiltered, p.filtered, prior=prior_from_meta(p.meta), normal=n)
    assert np.max(np.abs(good.maps["range_m"] / p.truth["range_m"] - 1)) < 1e-3
    bad = colorshift.estimator.estimate("absolute", p.unfiltered, p.filtered, prior=prior_from_meta(p.meta))
    assert np.max(np.abs(bad.maps["range_m"] / p.truth["range_m"] - 1)) > 0.02


def test_range_uncertainty_is_calibrated():
    """(range - truth) / sigma: standard deviation 1 within 25 % on a noisy 12-bit pair of a
    square wall; negative control: ignoring the noise in meta claims far too small errors."""
    isp = (("exposure", "locked"), ("noise", True), ("bit_depth", 12), ("encoding", "linear"),
           ("full_well_electrons", 40000.0))
    p = pair(isp=isp, seed=4, camera_depth_m=3.0, distance_m=3.0, width=48, height=36)
    r = colorshift.estimator.estimate("absolute", p.unfiltered, p.filtered, prior=prior_from_meta(p.meta))
    z = ((r.maps["range_m"] - p.truth["range_m"]) / r.maps["range_sigma_m"])[r.valid]
    assert r.valid.mean() > 0.95
    assert 0.75 < np.std(z) < 1.25 and abs(np.mean(z)) < 0.25
    wrong = dict(p.meta, isp=dict(p.meta["isp"], noise=False))
    r2 = colorshift.estimator.estimate("absolute", p.unfiltered, p.filtered, prior=prior_from_meta(wrong))
    z2 = ((r2.maps["range_m"] - p.truth["range_m"]) / r2.maps["range_sigma_m"])[r2.valid]
    assert np.std(z2) > 4


def test_anchor_recovers_range_without_exposure_metadata():
    """One known range (a laser rangefinder at the centre pixel) fixes the unknown exposure
    ratio: ranges within 3 % on a noise-free slanted plane whose meta has no exposures."""
    isp = (("exposure", "auto"), ("noise", False), ("bit_depth", 16), ("encoding", "linear"))
    p = pair(isp=isp, camera_depth_m=4.0, distance_m=3.0, yaw_deg=35.0, width=40, height=30)
    blind = {k: v for k, v in p.meta.items() if k != "images"}
    with pytest.raises(InputError, match="exposure"):
        colorshift.estimator.estimate("absolute", p.unfiltered, p.filtered, prior=prior_from_meta(blind))
    row, col = 15, 20
    anchor = (row, col, float(p.truth["range_m"][row, col]))
    r = colorshift.estimator.estimate("absolute", p.unfiltered, p.filtered, prior=prior_from_meta(blind), mode="anchor",
                           anchor=anchor)
    assert r.quantity == "range" and r.info["anchor"]["range_m"] == anchor[2]
    rel = r.maps["range_m"][r.valid] / p.truth["range_m"][r.valid] - 1
    assert r.valid.mean() > 0.95 and np.max(np.abs(rel)) < 0.03
    with pytest.raises(InputError, match="outside"):
        colorshift.estimator.estimate("absolute", p.unfiltered, p.filtered, prior=prior_from_meta(blind), mode="anchor",
                           anchor=(99, 0, 2.0))
    with pytest.raises(InputError, match="needs anchor"):
        colorshift.estimator.estimate("absolute", p.unfiltered, p.filtered, prior=prior_from_meta(blind), mode="anchor")


def test_anchoring_the_thesis_map_its_way_fails():
    """anchor_map applies the thesis's own reading (sense -1, its units): the ranges it gives
    are wrong by metres, and they fall where the truth rises."""
    p = pair(camera_depth_m=5.0, distance_m=3.0, yaw_deg=40.0, width=40, height=30)
    th = colorshift.estimator.estimate("thesis", p.unfiltered, p.filtered)
    row, col = 15, 20
    rng_map = absolute.anchor_map(th.maps["red"], th.valid, sense=th.sense,
                                  anchor=(row, col, float(p.truth["range_m"][row, col])))
    err = rng_map - p.truth["range_m"]
    assert np.sqrt(np.nanmean(err**2)) > 2.0
    assert np.corrcoef(rng_map.ravel(), p.truth["range_m"].ravel())[0, 1] < -0.5


@pytest.mark.parametrize("drop, match", [
    (("camera", "depth_m"), r"needs the prior's camera_depth_m"),
    (("camera", "fov_deg"), r"needs the prior's fov_deg"),
    (("sun",), r"meta\['sun'\]"),
])
def test_missing_meta_is_named(drop, match):
    p = pair(width=8, height=6)
    meta = {k: (dict(v) if isinstance(v, dict) else v) for k, v in p.meta.items()}
    if len(drop) == 1:
        del meta[drop[0]]
    else:
        del meta[drop[0]][drop[1]]
    with pytest.raises(InputError, match=match):
        colorshift.estimator.estimate("absolute", p.unfiltered, p.filtered, prior=prior_from_meta(meta))


def test_bad_options():
    p = pair(width=8, height=6)
    with pytest.raises(InputError, match="physics, anchor"):
        colorshift.estimator.estimate("absolute", p.unfiltered, p.filtered, prior=prior_from_meta(p.meta), mode="laser")
    with pytest.raises(InputError, match="range_max_m"):
        colorshift.estimator.estimate("absolute", p.unfiltered, p.filtered, prior=prior_from_meta(p.meta), range_max_m=-1)
    with pytest.raises(InputError, match="anchor must be"):
        colorshift.estimator.estimate("absolute", p.unfiltered, p.filtered, prior=prior_from_meta(p.meta), mode="anchor",
                           anchor=(1, 2))
