"""Refining D_max in a sweep (colorshift.validation.sweeps.refine), the depth-range boundary
(colorshift.validation.boundary), and `colorshift validate --set/--quick/--max-cases`."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.validation import boundary as bd
from colorshift.validation import sweeps as sw
from colorshift.validation.dmax import dmax_table
from colorshift.validation.sweeps.refine import refine

ROOT = Path(__file__).resolve().parents[2]
QUICK = ROOT / "scenes" / "sweeps" / "dmax-quick.toml"
DMAX_FAST = ROOT / "scenes" / "sweeps" / "dmax-fast.toml"


def _spec(**dmax):
    return sw.parse_spec({"fast": True, "seed": 5, "methods": ["m"],
                          "grid": {"depth_m": [2.0, 6.0, 10.0], "range_m": [1.0, 3.0, 5.0, 7.0]},
                          "case": {"width": 32, "height": 18},
                          "dmax": {"criteria": [{"name": "spearman", "threshold": 0.5}], **dmax}})


def _metric(depth, rng):
    """A synthetic case metric: passes (>= 0.5) while depth + 0.5 range < 7 (a boundary of
    slope -2 in range per depth... i.e. range_max = 14 - 2 depth)."""
    return 0.5 + 0.1 * (7.0 - depth - 0.5 * rng)


def _rows(c, round_=0):
    d, r = float(c.values["depth_m"]), float(c.values["range_m"])
    return [{"case_id": c.case_id, "case_index": c.index, "method": "m", "depth_m": d, "range_m": r,
             "depth_plus_range_m": d + r, "spearman": _metric(d, r), "refined": bool(round_),
             "refine_round": round_}]


def test_refinement_places_cases_in_the_bracket_and_narrows_it():
    spec = _spec(refine_steps=3)
    cases = sw.expand(spec)
    done = {c.case_id: _rows(c) for c in cases}
    made = []

    def compute(c, round_):
        made.append((round_, float(c.values["depth_m"]), float(c.values["range_m"])))
        return _rows(c, round_)

    extra = refine(spec, cases, done, compute)
    assert len(extra) == len(made) == 3 and [m[0] for m in made] == [1, 2, 3]
    rows = [r for c in [*cases, *extra] for r in done[c.case_id]]
    before = dmax_table([r for r in rows if not r["refined"]], setting_keys=["method"],
                        criteria=[("spearman", 0.5)])[0]
    after = dmax_table(rows, setting_keys=["method"], criteria=[("spearman", 0.5)])[0]
    assert after["path_fail_m"] - after["path_pass_m"] < (before["path_fail_m"] - before["path_pass_m"]) / 4
    for _, d, r in made:      # every new case lies on the path axis inside the first bracket
        assert before["path_pass_m"] <= d + r <= before["path_fail_m"]
    assert after["n_refined"] == 3
    again = {c.case_id: _rows(c) for c in cases}
    assert len(refine(spec, cases, again, lambda c, k: _rows(c, k), max_new=1)) == 1   # --max-cases


def test_boundary_refinement_at_each_depth_and_the_slope_test():
    spec = _spec(refine_steps=3, boundary=True)
    cases = sw.expand(spec)
    done = {c.case_id: _rows(c) for c in cases}
    extra = refine(spec, cases, done, lambda c, k: _rows(c, k))
    rows = [r for c in [*cases, *extra] for r in done[c.case_id]]
    brows = bd.boundary_rows(rows, setting_keys=["method"], criteria=[("spearman", 0.5)])
    got = {b["depth_m"]: b for b in brows}
    # range_max = 2 (7 - depth): 10 at depth 2 (not reached within 7 m), 2 at depth 6, fails at 10
    assert got[2.0]["outcome"] == "not-reached" and got[10.0]["outcome"] == "fails-everywhere"
    assert got[6.0]["outcome"] == "crossed" and got[6.0]["range_max_m"] == pytest.approx(2.0, abs=1e-6)
    fit = bd.fit_rows(brows, setting_keys=["method"])[0]
    assert fit["const_path"] == "too few depths" and fit["n_depths"] == 1


def test_slope_test_accepts_const_path_and_rejects_another_slope():
    gen = np.random.default_rng(3)
    d = np.array([2.0, 4.0, 6.0, 8.0, 10.0])
    half = 0.3
    ok = 12.0 - d + 0.1 * gen.standard_normal(d.size)
    st = bd.slope_test(d, ok, ok - half, ok + half)
    assert st["const_path"] == "consistent" and st["slope_lo"] < -1 < st["slope_hi"]
    flat = 6.0 - 0.3 * d + 0.1 * gen.standard_normal(d.size)      # negative control
    st2 = bd.slope_test(d, flat, flat - half, flat + half)
    assert st2["const_path"] == "rejected" and st2["slope"] == pytest.approx(-0.3, abs=0.1)
    # scatter far beyond the intervals widens the slope's interval (Birge ratio)
    noisy = 12.0 - d + np.array([2.0, -2.0, 2.0, -2.0, 2.0])
    st3 = bd.slope_test(d, noisy, noisy - half, noisy + half)
    assert st3["slope_hi"] - st3["slope_lo"] > 4 * (st["slope_hi"] - st["slope_lo"])
    assert bd.slope_test(d[:2], ok[:2], ok[:2] - 1, ok[:2] + 1)["const_path"] == "too few depths"


@pytest.mark.parametrize("dmax, match", [
    ({"refine_steps": -1}, "refine_steps must be from 0 to 12"),
    ({"refine_steps": 2, "path": "true_path_median_m"}, "depth_plus_range_m"),
    ({"refine_criteria": ["resolution"]}, "refine_criteria"),
    ({"level": 1.5}, "level must be from 0.5"),
    ({"bootstrap": 10}, "bootstrap must be from 50"),
    ({"boundary": "yes"}, "boundary must be true or false"),
])
def test_refine_keys_are_checked(dmax, match):
    with pytest.raises(InputError, match=match):
        _spec(**dmax)


def test_refinement_needs_depth_and_range_in_the_grid():
    with pytest.raises(InputError, match="depth_m and range_m in \\[grid\\]"):
        sw.parse_spec({"fast": True, "grid": {"depth_m": [2.0, 5.0]}, "case": {"width": 32, "height": 18},
                       "dmax": {"refine_steps": 1}})


# --- the CLI ------------------------------------------------------------------------------

@pytest.mark.parametrize("setting, match", [
    ("nosuchkey=1", "unknown key 'nosuchkey' in the sweep spec"),
    ("noise_realisations", "--set takes KEY.PATH=VALUE"),
    ("noise_realisations=0", "noise_realisations must be from 1 to 64"),
    ("dmax.refine_stepz=1", "unknown key 'refine_stepz' in \\[dmax\\]"),
])
def test_validate_set_errors_are_one_line(run_cli, tmp_path, setting, match):
    import re

    code, out, err = run_cli("validate", QUICK, "--out", tmp_path / "o", "--set", setting)
    assert code == 2, (out, err)
    assert "colorshift: error:" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert re.search(match, err), err
    assert not (tmp_path / "o").exists()


def test_set_and_quick_shrink_a_spec():
    from colorshift.cli.validate import quick_overrides

    full = sw.load_spec(QUICK, ["dmax.refine_steps=5"])
    quick = sw.load_spec(QUICK, ["dmax.refine_steps=5", *quick_overrides(full)])
    assert len(sw.expand(full)) == 40 and len(sw.expand(quick)) == 20
    assert quick.grid["water"] == ["I"] and quick.dmax_refine_steps == 2
    assert quick_overrides(quick) == []
    one = sw.load_spec(QUICK, ['grid.water=["III"]', "dmax.refine_steps=0"])
    assert one.grid["water"] == ["III"] and one.dmax_refine_steps == 0


def test_the_quick_spec_is_small_and_refines():
    spec = sw.load_spec(QUICK)
    assert len(sw.expand(spec)) <= 40 and spec.dmax_refine_steps >= 1 and spec.dmax_boundary
    assert "constant" in spec.methods and "beer-lambert" in spec.methods


@pytest.mark.slow
def test_max_cases_stops_and_a_rerun_resumes(run_cli, tmp_path):
    args = ["validate", str(QUICK), "--out", str(tmp_path / "o"), "--quiet", "--no-report",
            "--set", 'grid.water=["I"]', "--set", "grid.depth_m=[5.0]", "--set", "grid.range_m=[1.0, 8.0]",
            "--set", "case.width=24", "--set", "case.height=14", "--set", "noise_realisations=2",
            "--set", "dmax.refine_steps=0", "--set", "dmax.boundary=false"]
    code, out, err = run_cli(*args, "--max-cases", "1")
    assert code == 0, err
    assert "stopped after --max-cases 1" in out and "2 cases (1 computed, 0 resumed)" in out
    code, out, err = run_cli(*args)
    assert code == 0 and "2 cases (1 computed, 1 resumed)" in out, (out, err)


@pytest.mark.slow
def test_refining_further_moves_dmax_less_than_its_interval(tmp_path):
    """On the analytic model (water I, GoPro-like 8-bit, beer-lambert, object resolution): D_max
    after 4 refinement rounds lies inside the interval found after 2."""
    spec = sw.load_spec(QUICK, ['grid.water=["I"]', 'methods=["beer-lambert"]', "grid.depth_m=[2.0, 5.0, 8.3]",
                                "grid.range_m=[1.0, 3.5, 8.0]", "dmax.refine_steps=4", "dmax.boundary=false"])
    res = sw.run_sweep(spec, tmp_path / "o", quiet=True, report=False)
    rows = list(res.rows)
    crit = [("resolution_block", 0.5)]
    by = {k: dmax_table([r for r in rows if r["refine_round"] <= k], setting_keys=["method"], criteria=crit,
                        seed=spec.seed)[0] for k in (2, 4)}
    assert by[2]["outcome"] == "crossed" and by[4]["outcome"] == "crossed"
    assert by[2]["ci_method"] == "residual-bootstrap" or by[2]["d_max_hi_m"] > by[2]["d_max_lo_m"]
    assert by[2]["d_max_lo_m"] <= by[4]["d_max_m"] <= by[2]["d_max_hi_m"], (by[2], by[4])
    assert abs(by[4]["d_max_m"] - by[2]["d_max_m"]) < by[2]["d_max_hi_m"] - by[2]["d_max_lo_m"]
    assert max(r["refine_round"] for r in rows) >= 3      # it did refine further


def test_report_says_no_better_than_the_constant_and_draws_the_boundary(tmp_path):
    from colorshift.files import atomic_write_csv
    from colorshift.validation.report.dmax_sections import boundary_section, constant_flags

    dmax_rows = dmax_table(
        [{"method": m, "depth_plus_range_m": p, "spearman": s, "abs_rel": a, "abs_rel_constant": 0.1}
         for m, s, a in (("good", None, 0.05), ("bad", -0.2, 0.3), ("constant", float("nan"), 0.1))
         for p in (3.0, 6.0, 9.0, 12.0)
         for s in ([1.0 - 0.06 * p] if s is None else [s])],
        setting_keys=["method"], criteria=[("spearman", 0.5)])
    by = {d["method"]: d for d in dmax_rows}
    assert by["good"]["vs_constant"] == "better than the constant predictor"
    assert by["bad"]["vs_constant"].startswith("no better than the constant predictor: fails")
    assert "AbsRel 0.3 >= the constant's 0.1" in by["bad"]["vs_constant"]
    assert by["constant"]["vs_constant"].startswith("the constant predictor itself")
    text = constant_flags(dmax_rows, setting=["method"])
    assert "<b>bad is no better than the constant predictor</b> in 1 of 1" in text
    assert "good</b> is better than the constant predictor" in text
    # the boundary: range_max = 10 - depth, exactly
    rows = [{"method": "good", "depth_m": d, "range_m": r, "spearman": 0.5 + 0.05 * (10.0 - d - r)}
            for d in (2.0, 4.0, 6.0) for r in (1.0, 3.0, 5.0, 7.0, 9.0)]
    brows = bd.boundary_rows(rows, setting_keys=["method"], criteria=[("spearman", 0.5)])
    assert [round(b["range_max_m"], 6) for b in brows] == [8.0, 6.0, 4.0]
    frows = bd.fit_rows(brows, setting_keys=["method"])
    assert frows[0]["const_path"] == "consistent" and frows[0]["slope"] == pytest.approx(-1.0)
    assert frows[0]["path_max_median_m"] == pytest.approx(10.0)
    atomic_write_csv(tmp_path / "boundary.csv", brows, ["method", *bd.BOUNDARY_COLUMNS])
    atomic_write_csv(tmp_path / "boundary-fit.csv", frows, ["method", *bd.FIT_COLUMNS])
    parts = boundary_section(tmp_path, setting=[])
    assert any("data:image/png;base64," in p for p in parts)
    assert any("consistent" in p for p in parts)
