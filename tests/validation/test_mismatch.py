"""Priors that are not the truth (colorshift.validation.mismatch, a sweep's [priors] tables)."""

from __future__ import annotations

import csv
import functools

import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.validation import sweeps as sw
from colorshift.validation.mismatch import (JERLOV_LADDER, build_prior, overrides_for, parse_priors,
                                            step_water_type)

LOCKED16 = dict(exposure="locked", noise=False, bit_depth=16, encoding="linear")
TINY = dict(width=32, height=18, depth_m=5.0, range_m=2.0)
MISMATCHES = {"water-murkier": {"water_step": 1}, "water-clearer": {"water_step": -1},
              "filter-red10": {"filter_shift_nm": 10.0}, "filter-blue10": {"filter_shift_nm": -10.0},
              "other-camera": {"camera": "Sigma SDMerill (NPL)"}}


@functools.lru_cache(maxsize=None)
def _plane():
    from colorshift.sim.camera.isp import ISPSettings
    from colorshift.validation.cases.synthetic import plane_pair

    return plane_pair(camera_depth_m=5.0, distance_m=3.0, yaw_deg=40.0, width=32, height=24,
                      water="IB", scattering=True, isp=ISPSettings(**LOCKED16))


def _abs_rel(prior):
    import colorshift.estimator

    p = _plane()
    r = colorshift.estimator.estimate("beer-lambert", p.unfiltered, p.filtered, prior=prior)
    m = r.valid & p.truth["valid"]
    assert m.mean() > 0.9
    g = p.truth["path_m"][m]
    return float(np.mean(np.abs(r.maps["path_m"][m] - g) / g))


def test_a_mismatched_prior_degrades_the_estimator_where_the_exact_prior_works():
    """Negative control of the mismatch study: a grey plane, noise-free 16-bit pair in Jerlov IB.
    With the exact prior beer-lambert's path is within 1 % (AbsRel); each mismatch of the sweep's
    list - the water one class off either way, the filter edge 10 nm off either way, the other
    camera - makes it at least 3 times worse and over 3 %."""
    p = _plane()
    named = parse_priors({"exact": {}, **MISMATCHES})
    exact = _abs_rel(build_prior(named["exact"], p.meta)[0])
    assert exact < 0.01
    for name in MISMATCHES:
        prior, info = build_prior(named[name], p.meta)
        wrong = _abs_rel(prior)
        assert wrong > max(0.03, 3 * exact), (name, wrong, exact)
    # temperature and salinity 5 units off barely matter at these paths (pure-water absorption
    # changes by < 1 % per 5 C in the red): stated, and checked, rather than hidden
    small = parse_priors({"t": {"temperature_offset_c": 5.0}, "s": {"salinity_offset_psu": -5.0}})
    for n in ("t", "s"):
        assert _abs_rel(build_prior(small[n], p.meta)[0]) < 0.02


def test_relative_mismatches_resolve_against_the_case():
    meta = _plane().meta
    named = parse_priors({"a": {"water_step": 1, "temperature_offset_c": -5.0, "salinity_offset_psu": 5.0},
                          "b": {"water_type": "3C", "salinity_psu": 0.0, "exposure_known": False}})
    ov = overrides_for(named["a"], meta)
    assert ov == {"water_type": "II", "temperature_c": meta["water"]["temperature_c"] - 5.0,
                  "salinity_psu": meta["water"]["salinity_psu"] + 5.0}
    prior, info = build_prior(named["b"], meta)
    assert info["prior_water"] == "3C" and not prior.exposure_known
    assert [step_water_type(t, 1) for t in JERLOV_LADDER[:-1]] == list(JERLOV_LADDER[1:])
    with pytest.raises(InputError, match="no Jerlov type 1 class.*clearer than I"):
        step_water_type("I", -1)


@pytest.mark.parametrize("table,match", [
    ({"x": {"water_stp": 1}}, "did you mean 'water_step'"),
    ({"x": {"water_step": 0}}, "non-zero whole number"),
    ({"x": {"water_step": 1, "water_type": "II"}}, "give one of them"),
    ({"x": {"temperature_offset_c": "warm"}}, "must be a number"),
    ({"x": {"calibrate": "board"}}, "choose rangefinder"),
    ({"x": {"calibrate_block_px": 4}}, "needs calibrate"),
    ({"x": 3}, "must be a table"),
])
def test_bad_prior_tables_are_refused_in_one_line(table, match):
    with pytest.raises(InputError, match=match):
        parse_priors(table)


def test_spec_checks_priors_against_its_waters_and_adds_the_prior_axis():
    base = {"fast": True, "case": TINY, "grid": {"water": ["I", "IB"]}}
    with pytest.raises(InputError, match=r"\[priors.clearer\].*clearer than I"):
        sw.parse_spec({**base, "priors": {"clearer": {"water_step": -1}}})
    spec = sw.parse_spec({**base, "priors": {"exact": {}, "murkier": {"water_step": 1}}})
    assert spec.dmax_setting == ("water", "method", "prior")
    plain = sw.parse_spec(base)
    assert plain.priors == {} and "prior" not in plain.dmax_setting
    # a case is known by its priors too (resume never reuses rows of another list of priors)
    assert sw.expand(spec)[0].case_id != sw.expand(plain)[0].case_id


def _sweep(priors, width=32, height=18):
    return sw.parse_spec({"fast": True, "seed": 5, "methods": ["beer-lambert"],
                          "case": {**TINY, "width": width, "height": height, "isp": "raw"},
                          "isp": {"raw": LOCKED16}, "grid": {"water": ["IB"]}, "priors": priors,
                          "dmax": {"criteria": [{"name": "abs_rel", "threshold": 0.25}]},
                          "report": {"enabled": False}}, name="mm")


def test_a_sweep_runs_every_method_once_per_prior_and_resumes(tmp_path):
    """A one-case 16 x 9 sweep with the exact prior and a murkier water: two rows, a prior column
    in results.csv and dmax.csv, different results, and a second run that resumes the case."""
    res = sw.run_sweep(_sweep({"exact": {}, "murkier": {"water_step": 1}}, 16, 9), tmp_path / "out",
                       quiet=True)
    rows = {r["prior"]: r for r in csv.DictReader(open(res.results_csv))}
    assert set(rows) == {"exact", "murkier"}
    assert all(r["status"] == "ok" for r in rows.values())
    assert rows["murkier"]["prior_water"] == "II" and rows["exact"]["prior_water"] == "IB"
    # the named prior reached the estimator (on this coloured wall the exact prior is no better:
    # the grey-surface error dominates; the negative control above is on a grey plane)
    assert abs(float(rows["murkier"]["abs_rel"]) - float(rows["exact"]["abs_rel"])) > 1e-3
    dm = list(csv.DictReader(open(res.dmax_csv)))
    assert {r["prior"] for r in dm} == {"exact", "murkier"}
    again = sw.run_sweep(_sweep({"exact": {}, "murkier": {"water_step": 1}}, 16, 9), tmp_path / "out",
                         quiet=True)
    assert again.n_resumed == 1 and again.n_computed == 0


@pytest.mark.slow
def test_a_sweep_with_a_calibrated_prior(tmp_path):
    """The calibrated mode in a sweep: fitted once on the first frame's centre block, the known
    path matched to 1 cm, its row labelled with the water it found."""
    res = sw.run_sweep(_sweep({"exact": {}, "calibrated": {"water_step": 1, "calibrate": "rangefinder",
                                                           "calibrate_block_px": 4}}),
                       tmp_path / "out", quiet=True)
    rows = {r["prior"]: r for r in csv.DictReader(open(res.results_csv))}
    assert rows["calibrated"]["status"] == "ok"
    assert rows["calibrated"]["prior_water"].startswith("calibrated ~")
    assert abs(float(rows["calibrated"]["calibration_residual_m"])) < 0.01
    assert float(rows["calibrated"]["calibration_known_range_m"]) > 0


def test_the_jerlov_ladder_is_ordered_by_turbidity():
    """The calibration's family and water_step's order: c rises from I to 9C at the five
    wavelengths the docstring names (scattering included, as the pair's water has it). The
    absorption alone does not quite: at 650 nm 7C absorbs 0.008 /m less than 5C."""
    from colorshift.sim.spectral import GRID_NM
    from colorshift.validation.mismatch import ladder_family

    labels, att, absn = ladder_family(_plane().meta, temperature_c=27.55, salinity_psu=34.6)
    assert labels == JERLOV_LADDER
    idx = [int(np.argmin(np.abs(GRID_NM - w))) for w in (450, 500, 550, 600, 650)]
    assert np.all(np.diff(att[:, idx], axis=0) > 0)
    da = np.diff(absn[:, idx], axis=0)
    assert np.all(da > -0.01) and not np.all(da >= 0)
