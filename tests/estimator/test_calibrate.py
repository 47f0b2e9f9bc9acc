"""The calibrated mode (colorshift.estimator.calibrate): the water fitted from a pair plus one
known range recovers the exact prior's coefficients on noise-free analytic pairs."""

import numpy as np
import pytest
from conftest import pair

from colorshift.errors import InputError
from colorshift.estimator.calibrate import calibrate_water, family_spectrum
from colorshift.validation.mismatch import JERLOV_LADDER, centre_block, ladder_family
from colorshift.validation.priors import prior_from_meta

LOCKED16 = (("exposure", "locked"), ("noise", False), ("bit_depth", 16), ("encoding", "linear"))
# a grey plane turned 40 deg, 5 m deep, ranges 2.2-5.5 m: the known range is its centre's
PLANE = dict(camera_depth_m=5.0, distance_m=3.0, yaw_deg=40.0, width=32, height=24)


def _region(p, block=4):
    rows, cols = centre_block(p.truth["range_m"].shape, block)
    reg = np.zeros(p.truth["range_m"].shape, bool)
    reg[rows, cols] = True
    return reg & p.truth["valid"]


def _fit(water, assumed_step):
    p = pair(isp=LOCKED16, water=water, scattering=True, **PLANE)
    exact = prior_from_meta(p.meta)
    assumed_type = JERLOV_LADDER[JERLOV_LADDER.index(water) + assumed_step]
    nominal = prior_from_meta(p.meta, water_type=assumed_type)      # what the user assumed
    labels, att, absn = ladder_family(p.meta, temperature_c=27.55, salinity_psu=34.6)
    reg = _region(p)
    fit = calibrate_water(p.unfiltered, p.filtered, prior=nominal,
                          known_range_m=float(np.median(p.truth["range_m"][reg])), region=reg,
                          family_attenuation_per_m=att, family_absorption_per_m=absn,
                          family_labels=labels, start_index=JERLOV_LADDER.index(assumed_type))
    return p, exact, nominal, fit


def _max_rel(a, b, wl, lo=400.0, hi=700.0):
    sel = (wl >= lo) & (wl <= hi)
    return float(np.max(np.abs(a[sel] / b[sel] - 1.0)))


def test_family_spectrum_hits_its_members_and_interpolates_in_log():
    fam = np.array([[0.1, 1.0], [0.4, 4.0], [1.6, 2.0]])
    assert np.array_equal(family_spectrum(fam, 1.0), fam[1])
    assert np.allclose(family_spectrum(fam, 0.5), [0.2, 2.0])     # geometric mean
    assert np.array_equal(family_spectrum(fam, 9.0), fam[2])      # clipped to the family


@pytest.mark.parametrize("water,step", [("IB", 1), pytest.param("III", -1, marks=pytest.mark.slow)])
def test_calibration_recovers_the_exact_coefficients_on_noise_free_pairs(water, step):
    """A grey plane, noise-free 16-bit linear pair, the user assuming a water one class off: the
    fit lands on the true Jerlov type within 0.02 of a class, and the fitted beam attenuation is
    the exact prior's within 2 % at every wavelength 400-700 nm (and its absorption within 2 %).

    Why these tolerances: what is left is the estimator's own model error at the known pixels
    (its sky term puts every point at the camera's depth; the plane's centre is within 1 cm of
    that, so the path it infers is within a few mm of the truth), and dP/dt is about 1 m per
    class around IB and III, so t is off by < 0.01; between IA and IB c(450 nm) changes by a
    factor of 6, so 0.01 of a class is 1.8 % there."""
    p, exact, nominal, fit = _fit(water, step)
    target = JERLOV_LADDER.index(water)
    assert fit.nearest_label == water
    assert abs(fit.index - target) < 0.02, fit
    assert abs(fit.residual_m) < 0.01
    wl = exact.wavelength_nm
    assert _max_rel(fit.prior.attenuation_per_m, exact.attenuation_per_m, wl) < 0.02
    assert _max_rel(fit.prior.absorption_per_m, exact.absorption_per_m, wl) < 0.02
    # negative control: the assumed prior was off by far more than the tolerance
    assert _max_rel(nominal.attenuation_per_m, exact.attenuation_per_m, wl) > 0.2
    # and the fit reads nothing of the case's water: the calibrated prior's description is the
    # nominal's plus the calibration, and only the water spectra changed
    assert fit.prior.description["calibration"]["nearest"] == water
    assert np.array_equal(fit.prior.sensitivity, nominal.sensitivity)
    assert np.array_equal(fit.prior.transmittance, nominal.transmittance)


def test_calibration_refuses_bad_input():
    p = pair(isp=LOCKED16, water="IB", scattering=True, **PLANE)
    prior = prior_from_meta(p.meta)
    reg = _region(p)
    fam = np.stack([prior.attenuation_per_m, 2 * prior.attenuation_per_m])
    kw = dict(prior=prior, family_attenuation_per_m=fam)
    with pytest.raises(InputError, match="known_range_m"):
        calibrate_water(p.unfiltered, p.filtered, known_range_m=-1.0, region=reg, **kw)
    with pytest.raises(InputError, match="region"):
        calibrate_water(p.unfiltered, p.filtered, known_range_m=3.0, region=np.zeros_like(reg), **kw)
    with pytest.raises(InputError, match="family_attenuation_per_m"):
        calibrate_water(p.unfiltered, p.filtered, known_range_m=3.0, region=reg, prior=prior,
                        family_attenuation_per_m=fam[:, :10])
    with pytest.raises(InputError, match="camera's depth"):
        calibrate_water(p.unfiltered, p.filtered, known_range_m=3.0, region=reg,
                        prior=prior.replace(camera_depth_m=None), family_attenuation_per_m=fam)


def test_the_calibrate_command_fits_the_water_and_writes_a_prior_estimate_reads(run_cli, tmp_path):
    """The field workflow on files: a noise-free IB pair whose meta.json guesses II; a box at the
    centre at the known range. The command lands on IB and writes a prior that ``estimate
    --prior`` takes; bad boxes and an existing --out are one-line errors (exit 2)."""
    import json

    from test_est_cli import _write_pair

    p = pair(isp=LOCKED16, water="IB", scattering=True, **PLANE)
    meta = json.loads(json.dumps(p.meta))
    meta["water"]["type"] = "II"
    u, f, m = _write_pair(tmp_path, p)
    m.write_text(json.dumps(meta))
    rows, cols = centre_block(p.truth["range_m"].shape, 4)
    known = float(np.median(p.truth["range_m"][rows, cols]))
    box = f"{rows.start},{cols.start},{rows.stop},{cols.stop}"
    out = tmp_path / "fitted.json"
    code, stdout, err = run_cli("calibrate", "--unfiltered", u, "--filtered", f, "--meta", m, "--box", box,
                                "--range", f"{known:.4f}", "--out", out)
    assert code == 0, err
    assert "nearest IB" in stdout and out.exists()
    code, _, err = run_cli("estimate", "--unfiltered", u, "--filtered", f, "--prior", out, "--method",
                           "beer-lambert", "--out", tmp_path / "maps", "--no-figures")
    assert code == 0, err
    code, _, err = run_cli("calibrate", "--unfiltered", u, "--filtered", f, "--meta", m, "--box", box,
                           "--range", "2", "--out", out)
    assert code == 2 and "exists" in err and "Traceback" not in err
    for bad in ("1,2,3", "0,0,999,4", "5,5,5,9"):
        code, _, err = run_cli("calibrate", "--unfiltered", u, "--filtered", f, "--meta", m, "--box", bad,
                               "--range", "2", "--out", tmp_path / "x.json")
        assert code == 2 and "--box" in err and not (tmp_path / "x.json").exists()
