"""colorshift.validation.dmax_ci: D_max's interval covers a known D_max at its nominal rate,
refinement narrows the bracket, and the edge cases say what they are."""

import math

import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.validation.dmax_ci import dmax_interval, expanded_alpha, next_point, refine_curve

GRID = np.linspace(2.0, 14.0, 7)


def _straight(p):
    return 1.0 - 0.08 * p                      # Spearman-like; crosses 0.5 at 6.25 m


def _logistic(p):
    return 1.0 / (1.0 + np.exp((p - 8.0) / 2.0))   # crosses 0.5 at 8 m


def _one(seed, f, sd, steps=4):
    gen = np.random.default_rng(seed)

    def noisy(p):
        return float(f(p) + sd * gen.standard_normal())

    p, v = refine_curve(GRID, [noisy(x) for x in GRID], noisy, steps=steps, criterion_name="spearman",
                        threshold=0.5)
    return dmax_interval(p, v, criterion_name="spearman", threshold=0.5, seed=seed, label="synthetic")


@pytest.mark.parametrize("f, truth, sd", [(_straight, 6.25, 0.05), (_logistic, 8.0, 0.05),
                                          (_straight, 6.25, 0.02)])
def test_interval_covers_the_known_dmax_at_its_nominal_rate(f, truth, sd):
    """100 seeds, nominal 90 %: the count of intervals that contain the true D_max is Binomial
    (100, 0.9) if the interval is right (sigma = 3); accept 90 +- 3 sigma, i.e. 81..99."""
    hits, widths = 0, []
    for seed in range(100):
        res, iv = _one(seed, f, sd)
        assert res.outcome == "crossed" and iv.ci_method == "residual-bootstrap"
        hits += iv.d_max_lo_m <= truth <= iv.d_max_hi_m
        widths.append(iv.d_max_hi_m - iv.d_max_lo_m)
    assert 81 <= hits <= 99, hits
    assert np.median(widths) < 2.0          # an interval, not the whole sweep


def test_a_wrong_truth_is_not_covered():
    """Negative control: the same intervals hardly ever contain a D_max 1.5 m off."""
    hits = sum(iv.d_max_lo_m <= 6.25 + 1.5 <= iv.d_max_hi_m
               for iv in (_one(s, _straight, 0.05)[1] for s in range(40)))
    assert hits <= 4


def test_same_seed_same_interval_other_seed_other_draw():
    p = GRID
    v = _straight(p) + 0.05 * np.random.default_rng(1).standard_normal(p.size)
    a = dmax_interval(p, v, criterion_name="spearman", seed=3, label="x")[1]
    b = dmax_interval(p, v, criterion_name="spearman", seed=3, label="x")[1]
    c = dmax_interval(p, v, criterion_name="spearman", seed=4, label="x")[1]
    assert a == b
    assert (c.d_max_lo_m, c.d_max_hi_m) != (a.d_max_lo_m, a.d_max_hi_m)
    assert a.d_max_m == c.d_max_m                      # the estimate itself draws nothing


def test_refinement_shrinks_the_bracket_noise_free():
    p, v = refine_curve(GRID, _straight(GRID), _straight, steps=5, criterion_name="spearman",
                        threshold=0.5)
    assert p.size == GRID.size + 5
    res, iv = dmax_interval(p, v, criterion_name="spearman", threshold=0.5)
    assert res.path_fail_m - res.path_pass_m == pytest.approx(2.0 / 2 ** 5)
    assert iv.d_max_m == pytest.approx(6.25, abs=1e-6)     # a straight line is fitted exactly
    assert iv.d_max_hi_m - iv.d_max_lo_m < 1e-6


def test_resolution_criteria_fit_in_log():
    p = np.linspace(3.0, 15.0, 9)
    v = 0.05 * np.exp(0.3 * p)                        # 0.5 m at ln(10) / 0.3 = 7.675 m
    res, iv = dmax_interval(p, v, criterion_name="resolution", threshold=0.5)
    assert iv.d_max_m == pytest.approx(math.log(10) / 0.3, abs=1e-6)
    assert iv.d_max_isotonic_m == pytest.approx(res.d_max_m)


def test_outcomes_without_a_fit():
    _, up = dmax_interval([3, 6, 9, 12], [0.9, 0.9, 0.8, 0.8], criterion_name="spearman")
    assert up.ci_method == "none" and math.isnan(up.d_max_lo_m) and math.isnan(up.d_max_m)
    res, nan = dmax_interval([3, 6, 9], [0.9, 0.7, np.nan], criterion_name="spearman")
    assert res.outcome == "crossed-not-interpolable" and nan.ci_method == "bracket"
    assert (nan.d_max_lo_m, nan.d_max_hi_m) == (6.0, 9.0)
    _, few = dmax_interval([3, 6, 9], [0.9, 0.7, 0.2], criterion_name="spearman")
    assert few.ci_method == "bracket" and (few.d_max_lo_m, few.d_max_hi_m) == (6.0, 9.0)
    # a metric that recovers after failing: the interval is the whole ambiguous range
    res, amb = dmax_interval([3, 6, 9, 12], [0.9, 0.3, 0.7, np.nan], criterion_name="spearman")
    assert res.outcome == "crossed" and res.n_fail_below == 1 and amb.ci_method == "bracket"
    assert (amb.d_max_lo_m, amb.d_max_hi_m) == (3.0, 9.0)
    assert next_point([3, 6, 9], [0.9, 0.9, 0.9], criterion_name="spearman") is None
    assert next_point([3, 6, 9], [0.9, 0.7, 0.2], criterion_name="spearman") == 7.5
    assert next_point([3, 3.05], [0.9, 0.2], criterion_name="spearman", min_step_m=0.05) is None


@pytest.mark.parametrize("kw, match", [({"level": 1.0}, "level"), ({"n_boot": 3}, "replicates"),
                                       ({"window": 2}, "window")])
def test_bad_settings(kw, match):
    with pytest.raises(InputError, match=match):
        dmax_interval([3, 6, 9], [0.9, 0.7, 0.2], criterion_name="spearman", **kw)


def test_expanded_alpha_widens_small_samples():
    assert expanded_alpha(0.1, 8) < 0.1 and expanded_alpha(0.1, 1000) == pytest.approx(0.1, abs=2e-3)
