"""colorshift.validation.dmax: the crossing, its interpolation and every explicit outcome."""

import math

import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.validation.dmax import d_max, dmax_columns, dmax_table, write_dmax_csv
from colorshift.files import read_csv


def test_linear_crossing_hand_computed():
    r = d_max([3, 6, 9, 12], [0.9, 0.8, 0.6, 0.2], criterion_name="spearman", threshold=0.5)
    assert r.outcome == "crossed"
    # between (9, 0.6) and (12, 0.2): 9 + 3 * (0.5 - 0.6) / (0.2 - 0.6) = 9.75
    assert r.d_max_m == pytest.approx(9.75)
    assert (r.path_pass_m, r.path_fail_m, r.metric_pass, r.metric_fail) == (9.0, 12.0, 0.6, 0.2)
    assert r.threshold == 0.5 and r.direction == "at_least" and r.n_fail_below == 0
    assert "9.75" in r.note


def test_resolution_crossing_interpolates_in_log():
    r = d_max([5.0, 10.0], [0.1, 1.0], criterion_name="resolution", threshold=0.5)
    assert r.outcome == "crossed"
    assert r.d_max_m == pytest.approx(5.0 + 5.0 * math.log(5.0) / math.log(10.0))
    assert r.direction == "at_most" and r.metric == "resolution_m"


def test_order_of_cases_does_not_matter():
    p = np.array([12.0, 3.0, 9.0, 6.0])
    v = np.array([0.2, 0.9, 0.6, 0.8])
    a = d_max(p, v, criterion_name="spearman", threshold=0.5)
    b = d_max(p[::-1], v[::-1], criterion_name="spearman", threshold=0.5)
    assert a == b and a.d_max_m == pytest.approx(9.75)


def test_not_reached_and_fails_everywhere_are_explicit():
    up = d_max([3, 6, 9], [0.9, 0.9, 0.8], criterion_name="spearman", threshold=0.5)
    assert up.outcome == "not-reached" and math.isnan(up.d_max_m) and up.path_pass_m == 9
    assert "D_max > 9" in up.note
    down = d_max([3, 6, 9], [0.1, -0.2, 0.0], criterion_name="spearman", threshold=0.5)
    assert down.outcome == "fails-everywhere" and math.isnan(down.d_max_m) and down.path_fail_m == 3
    assert "D_max < 3" in down.note
    none = d_max([], [], criterion_name="spearman")
    assert none.outcome == "no-data" and none.threshold == 0.5


def test_nan_fails_and_blocks_interpolation():
    r = d_max([3, 6, 9], [0.9, 0.7, np.nan], criterion_name="spearman", threshold=0.5)
    assert r.outcome == "crossed-not-interpolable" and math.isnan(r.d_max_m)
    assert (r.path_pass_m, r.path_fail_m) == (6.0, 9.0)
    inf = d_max([3, 6, 9], [0.1, 0.3, np.inf], criterion_name="resolution", threshold=0.5)
    assert inf.outcome == "crossed-not-interpolable" and inf.path_fail_m == 9.0


def test_non_monotone_metric_is_flagged():
    raw = d_max([3, 6, 9, 12], [0.9, 0.3, 0.7, 0.1], criterion_name="spearman", threshold=0.5,
                fit="raw")
    assert raw.outcome == "crossed" and raw.n_fail_below == 1 and raw.path_pass_m == 9.0
    # the isotonic fit pools (0.3, 0.7) to the less favourable 0.3: the loss at 6 m stands
    iso = d_max([3, 6, 9, 12], [0.9, 0.3, 0.7, 0.1], criterion_name="spearman", threshold=0.5)
    assert iso.fit == "isotonic" and iso.n_fail_below == 1
    assert (iso.path_pass_m, iso.path_fail_m) == (3.0, 6.0)
    assert iso.d_max_m == pytest.approx(3 + 3 * (0.5 - 0.9) / (0.3 - 0.9))


def test_isotonic_median_hand_computed():
    from colorshift.validation.dmax import isotonic_median

    # non-increasing: (0.6, 0.7) pool to 0.6, then (0.3, 0.55) pool to 0.3
    fit = isotonic_median([0.9, 0.6, 0.7, 0.3, 0.55], increasing=False)
    assert np.allclose(fit, [0.9, 0.6, 0.6, 0.3, 0.3])
    # non-decreasing, with weights: (5, 1 x3) pool to the weighted median 1, then (1, 1, 4) stays
    fit = isotonic_median([2.0, 5.0, 1.0, 4.0], [1, 1, 3, 1], increasing=True)
    assert np.allclose(fit, [1.0, 1.0, 1.0, 4.0])
    # infinities are order statistics, and of the pooled (inf, 0.2) the less favourable (for a
    # resolution: the larger) is kept; an already monotone sequence is left alone
    assert np.array_equal(isotonic_median([0.1, np.inf, 0.2], increasing=True), [0.1, np.inf, np.inf])
    assert np.array_equal(isotonic_median([3.0, 2.0, 1.0], increasing=False), [3.0, 2.0, 1.0])
    with pytest.raises(InputError, match="NaN"):
        isotonic_median([1.0, np.nan], increasing=True)


def test_a_lucky_case_at_a_long_path_does_not_decide_d_max():
    paths = [3, 6, 9, 12, 15, 18]
    vals = [0.9, 0.8, 0.6, 0.3, 0.2, 0.55]          # 18 m passes by chance
    raw = d_max(paths, vals, criterion_name="spearman", threshold=0.5, fit="raw")
    assert raw.outcome == "not-reached"
    iso = d_max(paths, vals, criterion_name="spearman", threshold=0.5)
    assert iso.outcome == "crossed" and iso.d_max_m == pytest.approx(9 + 3 * (0.1 / 0.3))
    assert iso.n_fail_below == 2


def test_cases_at_the_same_path_are_combined_by_median_or_worst():
    paths = [5, 5, 5, 10, 10, 10]
    vals = [0.9, 0.2, 0.8, 0.6, 0.1, 0.7]
    med = d_max(paths, vals, criterion_name="spearman", threshold=0.5)
    assert med.n_paths == 2 and med.n_cases == 6 and med.outcome == "not-reached"   # 0.8, 0.6
    worst = d_max(paths, vals, criterion_name="spearman", threshold=0.5, aggregate="worst")
    assert worst.outcome == "fails-everywhere"                                     # 0.2, 0.1
    # a NaN case counts as the worst possible value, never silently dropped
    nan = d_max([5, 5, 5], [0.9, np.nan, np.nan], criterion_name="spearman", threshold=0.5)
    assert nan.outcome == "fails-everywhere"


def test_dmax_table_groups_settings_and_writes_the_threshold(tmp_path):
    rows = []
    for water, k in (("I", 0.05), ("3C", 0.3)):
        for p in (3.0, 6.0, 9.0, 12.0, 15.0):
            rows.append({"water": water, "method": "thesis", "depth_plus_range_m": p,
                         "spearman": 1.0 - k * p, "resolution_m": 0.01 * math.exp(k * p * 2)})
    out = dmax_table(rows, setting_keys=["water", "method"],
                     criteria=[("spearman", 0.5), ("resolution", 0.2)])
    assert len(out) == 4
    by = {(r["water"], r["criterion"]): r for r in out}
    assert by[("I", "spearman")]["d_max_m"] == pytest.approx(10.0)       # 1 - 0.05 P = 0.5
    assert by[("3C", "spearman")]["outcome"] == "fails-everywhere"       # 1 - 0.9 < 0.5 at 3 m
    # resolution: 0.01 exp(0.1 P) = 0.2 at P = 10 ln 20 = 29.96 m: beyond the sweep
    assert by[("I", "resolution")]["outcome"] == "not-reached"
    path = write_dmax_csv(tmp_path / "dmax.csv", out, setting_keys=["water", "method"])
    back = read_csv(path)
    assert list(back[0]) == dmax_columns(["water", "method"])
    assert {r["threshold"] for r in back if r["criterion"] == "spearman"} == {"0.5"}
    assert {r["outcome"] for r in back} >= {"crossed", "fails-everywhere", "not-reached"}
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.parametrize("kwargs, match", [
    (dict(criterion_name="spearmann"), "did you mean 'spearman'"),
    (dict(criterion_name="spearman", aggregate="mean"), "aggregate"),
    (dict(criterion_name="spearman", fit="loess"), "D_max fit"),
    (dict(criterion_name="resolution", threshold=0.0), "> 0 m"),
    (dict(criterion_name="spearman", threshold=float("nan")), "finite"),
])
def test_bad_criteria_are_refused(kwargs, match):
    with pytest.raises(InputError, match=match):
        d_max([1.0, 2.0], [0.5, 0.6], **kwargs)


def test_table_refuses_rows_without_the_needed_columns():
    with pytest.raises(InputError, match="depth_plus_range_m"):
        dmax_table([{"water": "I", "spearman": 0.3}], setting_keys=["water"],
                   criteria=[("spearman", 0.5)])
