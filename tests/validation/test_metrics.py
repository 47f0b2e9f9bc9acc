"""colorshift.validation.metrics: hand-computed values, invariances and refusals."""

import math

import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.validation.metrics import METRIC_KEYS, compute, pearson, spearman


def test_hand_computed_values_without_alignment():
    g = np.array([1.0, 2.0, 4.0])
    p = np.array([1.5, 2.0, 3.0])
    m = compute(p, g, align="none")
    # errors 0.5, 0, -1
    assert m.abs_rel == pytest.approx((0.5 / 1 + 0 + 1 / 4) / 3)
    assert m.sq_rel == pytest.approx((0.25 / 1 + 0 + 1 / 4) / 3)
    assert m.rmse == pytest.approx(math.sqrt((0.25 + 0 + 1) / 3))
    assert m.rmse_log == pytest.approx(math.sqrt((math.log(1.5) ** 2 + math.log(0.75) ** 2) / 3))
    # ratios max(p/g, g/p) = 1.5, 1, 4/3: below 1.25 only the middle one; all below 1.5625
    assert m.delta1 == pytest.approx(1 / 3)
    assert m.delta2 == 1.0 and m.delta3 == 1.0
    assert m.spearman == pytest.approx(1.0)
    assert m.valid_fraction == 1.0 and m.n_valid == 3
    assert (m.scale, m.shift) == (1.0, 0.0)


def test_scale_shift_alignment_recovers_an_affine_map_exactly():
    g = np.array([1.0, 2.0, 4.0])
    p = np.array([1.5, 2.0, 3.0])          # p = g / 2 + 1, so g = 2 p - 2
    m = compute(p, g)
    assert m.scale == pytest.approx(2.0) and m.shift == pytest.approx(-2.0)
    assert m.abs_rel == pytest.approx(0.0, abs=1e-12) and m.rmse == pytest.approx(0.0, abs=1e-12)
    assert m.delta1 == 1.0 and m.pearson == pytest.approx(1.0)


def test_correlations_hand_computed():
    # p ranks 1..4, g ranks 1,3,2,4: deviations (-1.5,-.5,.5,1.5) and (-1.5,.5,-.5,1.5), r = 4/5
    assert pearson([1, 2, 3, 4], [1, 3, 2, 4]) == pytest.approx(0.8)
    assert spearman([1, 2, 3, 4], [1, 3, 2, 4]) == pytest.approx(0.8)
    # a monotone but non-linear map: ranks agree perfectly, values do not
    assert spearman([1, 2, 3, 100], [1, 2, 3, 4]) == pytest.approx(1.0)
    assert pearson([1, 2, 3, 100], [1, 2, 3, 4]) < 0.8
    # ties take the average rank: ranks (1.5, 1.5, 3) against (1, 2, 3)
    r = np.array([1.5, 1.5, 3.0]) - 2
    assert spearman([5, 5, 7], [1, 2, 3]) == pytest.approx(r @ np.array([-1, 0, 1]) / math.sqrt((r @ r) * 2))


def test_median_alignment_hand_computed():
    m = compute([1.0, 2.0, 3.0], [2.0, 4.0, 8.0], align="median")
    assert m.scale == pytest.approx(2.0) and m.shift == 0.0        # aligned 2, 4, 6
    assert m.abs_rel == pytest.approx((2 / 8) / 3)
    assert m.rmse == pytest.approx(math.sqrt(4 / 3))


def test_backwards_estimator_is_exposed_by_sign_not_hidden_by_alignment():
    rng = np.random.default_rng(1)
    g = rng.uniform(1, 10, size=(6, 5))
    m = compute(-g + 3.0, g)
    assert m.scale == pytest.approx(-1.0) and m.shift == pytest.approx(3.0)
    assert m.abs_rel == pytest.approx(0.0, abs=1e-12)     # errors alone would not tell
    assert m.spearman == pytest.approx(-1.0) and m.ranks_backwards
    # declaring sense = -1 makes the same numbers correct
    ok = compute(-g + 3.0, g, sense=-1)
    assert ok.spearman == pytest.approx(1.0) and ok.scale == pytest.approx(1.0) and not ok.ranks_backwards


def test_invariance_to_positive_scale_and_shift_of_the_prediction():
    rng = np.random.default_rng(2)
    g = rng.uniform(1, 10, size=(8, 9))
    p = g + rng.normal(0, 0.7, size=g.shape)
    base = compute(p, g)
    for a, b in ((3.0, 0.0), (0.01, -5.0), (250.0, 1e3)):
        other = compute(a * p + b, g)
        for key in METRIC_KEYS:
            assert other[key] == pytest.approx(base[key], rel=1e-9, abs=1e-12), key
    flipped = compute(-2.0 * p + 1.0, g)
    assert flipped.abs_rel == pytest.approx(base.abs_rel)
    assert flipped.spearman == pytest.approx(-base.spearman)
    assert flipped.pearson == pytest.approx(-base.pearson)
    # median alignment is invariant to scale (not shift)
    med = compute(p, g, align="median")
    assert compute(7.0 * p, g, align="median").abs_rel == pytest.approx(med.abs_rel)
    assert compute(p + 5.0, g, align="median").abs_rel != pytest.approx(med.abs_rel)


def test_invariance_to_a_common_permutation_of_pixels():
    rng = np.random.default_rng(3)
    g = rng.uniform(1, 10, size=60)
    p = np.log(g) + rng.normal(0, 0.2, 60)
    mask = rng.uniform(size=60) > 0.2
    base = compute(p, g, mask=mask)
    perm = rng.permutation(60)
    other = compute(p[perm].reshape(6, 10), g[perm].reshape(6, 10), mask=mask[perm].reshape(6, 10))
    for key in base:
        if isinstance(base[key], float):
            assert other[key] == pytest.approx(base[key], rel=1e-12, abs=1e-15), key
    # negative control: permuting only the prediction destroys the agreement
    broken = compute(p[perm], g, mask=mask)
    assert broken.spearman < 0.5 < base.spearman


def test_mask_excludes_pixels_and_sets_valid_fraction():
    g = np.array([[1.0, 2.0], [3.0, 4.0]])
    p = np.array([[1.0, np.nan], [3.0, 40.0]])
    mask = np.array([[True, False], [True, False]])
    m = compute(p, g, mask=mask, align="none")
    assert m.n_valid == 2 and m.valid_fraction == 0.5 and m.abs_rel == 0.0


def test_nonpositive_truth_and_prediction_are_excluded_and_counted():
    g = np.array([0.0, 1.0, 2.0, 4.0])
    p = np.array([0.5, -1.0, 2.0, 4.0])
    m = compute(p, g, align="none")
    assert m.n_truth_nonpositive == 1 and m.n_pred_nonpositive == 1
    assert m.abs_rel == pytest.approx((2 / 1 + 0 + 0) / 3)         # over g > 0
    assert m.rmse_log == pytest.approx(0.0)                         # over a > 0 and g > 0
    assert m.delta1 == pytest.approx(2 / 3)                         # a <= 0 fails every delta
    assert m.rmse == pytest.approx(math.sqrt((0.25 + 4) / 4))       # over all valid pixels


def test_constant_prediction_has_no_ranking_information():
    m = compute(np.full(5, 2.0), np.arange(1.0, 6.0))
    assert math.isnan(m.spearman) and math.isnan(m.pearson)
    assert m.scale == 0.0 and m.shift == pytest.approx(3.0)


def test_inputs_are_not_mutated():
    g = np.linspace(1, 5, 12).reshape(3, 4)
    p = g * 2 + 0.1
    mask = np.ones_like(g, bool)
    copies = [a.copy() for a in (p, g, mask)]
    compute(p, g, mask=mask)
    for a, b in zip((p, g, mask), copies):
        assert np.array_equal(a, b)


def test_result_is_a_frozen_mapping():
    m = compute([1.0, 2.0, 3.0], [1.0, 2.0, 3.5])
    assert set(METRIC_KEYS) <= set(m) and m["abs_rel"] == m.abs_rel
    with pytest.raises(Exception):
        m.abs_rel = 0.0  # frozen
    with pytest.raises(KeyError):
        m["nope"]


@pytest.mark.parametrize("kwargs, match", [
    (dict(pred=np.ones(3), truth=np.ones(4)), "shape"),
    (dict(pred=np.ones(3), truth=np.ones(3), mask=np.ones(2, bool)), "mask has shape"),
    (dict(pred=np.ones(3), truth=np.ones(3), mask=np.zeros(3, bool)), "no pixels"),
    (dict(pred=np.array([1.0, np.nan, 2.0]), truth=np.ones(3)), "NaN"),
    (dict(pred=np.ones(3), truth=np.array([1.0, np.inf, 2.0])), "truth has 1 NaN"),
    (dict(pred=np.ones(3), truth=np.ones(3), align="scale-shift"), "did you mean .scale_shift."),
    (dict(pred=np.ones(3), truth=np.ones(3), sense=0), "sense"),
    (dict(pred=-np.ones(3), truth=np.ones(3), align="median"), "median"),
    (dict(pred=np.ones(3), truth=np.ones(3), mask=np.ones(3)), "boolean"),
    (dict(pred=1.0, truth=1.0), "scalar"),
])
def test_bad_input_is_one_clear_error(kwargs, match):
    with pytest.raises(InputError, match=match) as info:
        compute(kwargs.pop("pred"), kwargs.pop("truth"), **kwargs)
    assert "\n" not in str(info.value)


# --- range resolution (colorshift.validation.resolution) -------------------------------------------------

from colorshift.validation.resolution import range_resolution  # noqa: E402

SEC_W = 1.0 / math.cos(math.radians(22.0))


def _scene(shape=(40, 50), seed=0):
    rng = np.random.default_rng(seed)
    r = rng.uniform(1.0, 6.0, shape)
    z = rng.uniform(5.0, 10.0, shape)
    return r, z, z * SEC_W + r


def test_resolution_recovers_sigma_over_slope_from_realisations():
    r, z, p = _scene()
    rng = np.random.default_rng(5)
    slope, sigma = -0.8, 0.05
    clean = 3.0 + slope * r + 0.5 * z
    est = clean[None] + rng.normal(0, sigma, (8,) + r.shape)
    curve = range_resolution(est, range_m=r, path_m=p, depth_m=z)
    assert curve.noise == "realisations" and curve.fit == ("range+depth",)
    assert curve.slope_per_m[0] == pytest.approx(slope, rel=0.01)
    assert curve.noise_sigma[0] == pytest.approx(sigma, rel=0.03)
    assert curve.resolution_m[0] == pytest.approx(sigma / abs(slope), rel=0.04)
    # negative control: twice the noise must not pass the same tolerance
    noisy = clean[None] + rng.normal(0, 2 * sigma, (8,) + r.shape)
    worse = range_resolution(noisy, range_m=r, path_m=p, depth_m=z).resolution_m[0]
    assert worse != pytest.approx(sigma / abs(slope), rel=0.04)
    assert worse == pytest.approx(2 * sigma / abs(slope), rel=0.04)


def test_residual_noise_from_one_map_agrees_when_the_estimator_is_linear():
    r, z, p = _scene()
    est = 1.0 + 0.4 * r - 0.1 * z + np.random.default_rng(6).normal(0, 0.02, r.shape)
    curve = range_resolution(est, range_m=r, path_m=p, depth_m=z)
    assert curve.noise == "residual" and curve.n_realisations == 1
    assert curve.resolution_m[0] == pytest.approx(0.02 / 0.4, rel=0.04)


def test_resolution_binned_by_path_follows_an_exponential_signal():
    # E = A exp(-k P): dE/dr = -k E, so dr_min(P) = sigma / (k A exp(-k P)).
    r, z, p = _scene((120, 150), seed=1)
    a, k, sigma = 50.0, 0.35, 0.01
    rng = np.random.default_rng(7)
    est = a * np.exp(-k * p)[None] + rng.normal(0, sigma, (6,) + r.shape)
    edges = np.arange(7.0, 16.0, 1.0)
    curve = range_resolution(est, range_m=r, path_m=p, depth_m=z, path_edges_m=edges)
    expected = sigma / (k * a * np.exp(-k * curve.path_m))
    assert all(f == "range+depth" for f in curve.fit)
    assert np.allclose(curve.resolution_m, expected, rtol=0.06)
    assert np.all(np.diff(curve.resolution_m) > 0)          # resolution worsens with path
    rows = curve.rows()
    assert len(rows) == len(edges) - 1 and rows[0]["fit"] == "range+depth"


def test_an_estimator_blind_to_range_has_no_resolution():
    r, z, p = _scene()
    rng = np.random.default_rng(8)
    est = (2.0 * z)[None] + rng.normal(0, 0.05, (4,) + r.shape)
    res = range_resolution(est, range_m=r, path_m=p, depth_m=z).resolution_m[0]
    assert res > 2.0      # versus 0.0625 m for the informative estimator above
    # without the depth covariate the fit cannot tell depth from range: must not be trusted
    # to be finite-and-small either; it is the documented 'range only' fit
    only = range_resolution(est, range_m=r, path_m=p)
    assert only.fit == ("range",)


def test_collinear_range_and_depth_and_sparse_bins_are_reported_not_fitted():
    r = np.linspace(1, 5, 200).reshape(10, 20)
    z = 10.0 - r                          # path constant: depth and range cannot be separated
    est = np.stack([r, r + 0.01])
    curve = range_resolution(est, range_m=r, path_m=z + r, depth_m=z)
    assert curve.fit == ("collinear",) and math.isnan(curve.resolution_m[0])
    r2, z2, p2 = _scene((10, 10))
    sparse = range_resolution(np.stack([r2, r2]), range_m=r2, path_m=p2, depth_m=z2,
                              path_edges_m=[0.0, 1.0, 100.0])
    assert sparse.fit[0] == "too-few-pixels" and sparse.n_pixels[0] == 0
    assert sparse.fit[1] == "range+depth"


@pytest.mark.parametrize("kwargs, match", [
    (dict(noise="realisations"), "at least 2 realisations"),
    (dict(noise="bootstrap"), "noise source"),
    (dict(path_edges_m=[3.0, 2.0]), "increasing"),
    (dict(mask=np.ones((2, 2), bool)), "mask"),
    (dict(min_pixels=1), "min_pixels"),
])
def test_resolution_refuses_bad_input(kwargs, match):
    r, z, p = _scene((6, 6))
    with pytest.raises(InputError, match=match):
        range_resolution(r + 0.0, range_m=r, path_m=p, depth_m=z, **kwargs)


def test_ranks_agree_with_scipy_including_ties():
    from scipy.stats import rankdata, spearmanr

    rng = np.random.default_rng(11)
    x = rng.integers(0, 6, 200).astype(float)      # many ties
    y = x + rng.normal(0, 2, 200)
    from colorshift.validation.metrics import _rank
    assert np.allclose(_rank(x), rankdata(x))
    assert spearman(x, y) == pytest.approx(spearmanr(x, y).statistic, rel=1e-12)


def test_block_mean_hand_computed_and_partial_blocks():
    from colorshift.validation.resolution import block_mean

    x = np.arange(16.0).reshape(4, 4)
    mask = np.ones((4, 4), bool)
    mask[0, 0] = False
    out, ok = block_mean(x, mask, block_px=2)
    assert ok.all()
    assert out[0, 0] == pytest.approx((1 + 4 + 5) / 3)          # the masked pixel is left out
    assert out[1, 1] == pytest.approx((10 + 11 + 14 + 15) / 4)
    _, ok = block_mean(x, mask, block_px=2, min_fraction=1.0)
    assert not ok[0, 0] and ok[1, 1]
    stack, _ = block_mean(np.stack([x, 2 * x]), mask, block_px=2)
    assert stack.shape == (2, 2, 2) and stack[1, 1, 1] == pytest.approx(2 * 12.5)
    trimmed, _ = block_mean(np.ones((5, 7)), np.ones((5, 7), bool), block_px=2)
    assert trimmed.shape == (2, 3)
    with pytest.raises(InputError, match="do not fit"):
        block_mean(np.ones((3, 3)), np.ones((3, 3), bool), block_px=4)


def test_blocks_average_down_independent_noise_but_not_correlated_noise():
    from colorshift.validation.resolution import block_mean

    rng = np.random.default_rng(9)
    shape = (96, 120)
    r = np.repeat(np.repeat(rng.uniform(1, 6, (24, 30)), 4, 0), 4, 1)   # constant per 4 x 4 block
    z = np.repeat(np.repeat(rng.uniform(5, 10, (24, 30)), 4, 0), 4, 1)
    p = z * SEC_W + r
    clean = 2.0 * r + 0.3 * z
    mask = np.ones(shape, bool)
    iid = clean[None] + rng.normal(0, 0.4, (6,) + shape)
    per_block = np.repeat(np.repeat(rng.normal(0, 0.4, (6, 24, 30)), 4, 1), 4, 2)
    corr = clean[None] + per_block
    res = {}
    for name, est in (("iid", iid), ("corr", corr)):
        bs, bm = block_mean(est, mask, block_px=4)
        bt = {k: block_mean(v, mask, block_px=4)[0] for k, v in (("r", r), ("z", z), ("p", p))}
        res[name] = range_resolution(bs, range_m=bt["r"], path_m=bt["p"], depth_m=bt["z"],
                                     mask=bm).resolution_m[0]
    assert res["iid"] == pytest.approx(0.4 / 4 / 2.0, rel=0.1)        # sigma / sqrt(16) / slope
    assert res["corr"] == pytest.approx(0.4 / 2.0, rel=0.1)           # no gain


def test_group_intercepts_stop_colour_leaking_into_the_slope():
    from colorshift.validation.resolution import block_mean, one_hot

    rng = np.random.default_rng(12)
    shape = (64, 80)
    r, z, p = _scene(shape, seed=4)
    # "coral" (group 1) is where the range is short and reads 3 units higher: colour, not range
    groups = (r < 2.5).astype(int)
    clean = 1.0 * r + 0.2 * z + 3.0 * groups
    est = clean[None] + rng.normal(0, 0.1, (4,) + shape)
    naive = range_resolution(est, range_m=r, path_m=p, depth_m=z)
    fixed = range_resolution(est, range_m=r, path_m=p, depth_m=z, groups=groups)
    assert fixed.fit == ("range+depth+groups",)
    assert fixed.slope_per_m[0] == pytest.approx(1.0, rel=0.01)
    assert abs(naive.slope_per_m[0] - 1.0) > 0.3                       # biased without groups
    assert fixed.resolution_m[0] == pytest.approx(0.1, rel=0.05)
    # on 4 x 4 blocks, with the groups' fractions per block
    mask = np.ones(shape, bool)
    bs, bm = block_mean(est, mask, block_px=4)
    frac, _ = block_mean(np.moveaxis(one_hot(groups), -1, 0), mask, block_px=4)
    bt = {k: block_mean(v, mask, block_px=4)[0] for k, v in (("r", r), ("z", z), ("p", p))}
    blk = range_resolution(bs, range_m=bt["r"], path_m=bt["p"], depth_m=bt["z"], mask=bm,
                           groups=np.moveaxis(frac, 0, -1))
    assert blk.slope_per_m[0] == pytest.approx(1.0, rel=0.05)
    assert blk.resolution_m[0] == pytest.approx(0.1 / 4, rel=0.1)
