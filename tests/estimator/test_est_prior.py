"""The optics prior: the estimators' only view of the world. They never import the simulator; a
prior saved to a file comes back bit for bit; a bad one is refused naming its field; and a
deliberately wrong prior measurably spoils the estimate (the negative control of the exact one)."""

import ast
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import pair

import colorshift.estimator
from colorshift.errors import InputError
from colorshift.estimator import beer_lambert as bl
from colorshift.estimator import prior as eprior
from colorshift.validation.priors import estimate_pair, prior_from_meta

ESTIMATOR_DIR = Path(colorshift.estimator.__file__).parent
FORBIDDEN = ("colorshift.sim", "mitsuba", "drjit")
SLANTED = dict(camera_depth_m=5.0, distance_m=3.0, yaw_deg=40.0, width=64, height=48)


def _imports(path: Path):
    """Every module name a file imports, at any depth (function-level imports included)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:                       # relative: inside the estimator package
                continue
            yield node.module or ""
            if node.module == "colorshift":      # from colorshift import sim
                yield from (f"colorshift.{a.name}" for a in node.names)


def test_no_estimator_module_imports_the_simulator():
    files = sorted(ESTIMATOR_DIR.glob("*.py"))
    assert len(files) > 8
    bad = [(f.name, m) for f in files for m in _imports(f)
           if any(m == x or m.startswith(x + ".") for x in FORBIDDEN)]
    assert bad == []


def test_importing_and_running_the_estimators_loads_no_simulator(tmp_path):
    """In a fresh interpreter: import every estimator module and run every method on a pair
    whose prior comes from a file; no simulator module, Mitsuba or Dr.Jit gets loaded."""
    p = pair(isp=(("exposure", "locked"), ("noise", True)), width=6, height=4)
    np.save(tmp_path / "u.npy", p.unfiltered)
    np.save(tmp_path / "f.npy", p.filtered)
    eprior.save(prior_from_meta(p.meta), tmp_path / "prior.json")
    modules = sorted(f"colorshift.estimator.{f.stem}" for f in ESTIMATOR_DIR.glob("*.py")
                     if f.stem != "__init__")
    code = (
        "import sys, importlib, numpy as np\n"
        "import colorshift.estimator as E\n"
        f"for m in {modules!r}: importlib.import_module(m)\n"
        "from colorshift.estimator import prior\n"
        f"pr = prior.load({str(tmp_path / 'prior.json')!r})\n"
        f"u, f = np.load({str(tmp_path / 'u.npy')!r}), np.load({str(tmp_path / 'f.npy')!r})\n"
        "for m in E.METHODS: E.estimate(m, u, f, prior=pr)\n"
        "E.estimate('thesis', u, f, prior=pr, coefficients='corrected')\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('mitsuba', 'drjit')\n"
        "             or m == 'colorshift.sim' or m.startswith('colorshift.sim.'))\n"
        "print('loaded:', bad)\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         cwd=tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "loaded: []" in res.stdout, res.stdout


def test_save_and_load_give_back_the_same_prior_and_estimate(tmp_path):
    p = pair(isp=(("exposure", "auto"), ("noise", True), ("bit_depth", 8)), seed=2, width=16,
             height=12)
    a = prior_from_meta(p.meta)
    path = eprior.save(a, tmp_path / "prior.json")
    b = eprior.load(path)
    for name in a.to_dict():
        if name == "format":
            continue
        x, y = getattr(a, name), getattr(b, name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and np.array_equal(x.view(np.uint64), y.view(np.uint64)), name
        else:
            assert x == y, name
    assert a.digest == b.digest and a.description["exact"] is True
    ra = colorshift.estimator.estimate("beer-lambert", p.unfiltered, p.filtered, prior=a)
    rb = colorshift.estimator.estimate("beer-lambert", p.unfiltered, p.filtered, prior=b)
    for k in ra.maps:
        np.testing.assert_array_equal(ra.maps[k], rb.maps[k], err_msg=k)
    # and estimate_pair is the same call
    rc = estimate_pair("beer-lambert", p.unfiltered, p.filtered, p.meta)
    np.testing.assert_array_equal(ra.maps["path_m"], rc.maps["path_m"])


def _edited(tmp_path, **changes):
    d = prior_from_meta(pair(width=4, height=3).meta).to_dict()
    for k, v in changes.items():
        if v is KeyError:
            del d[k]
        else:
            d[k] = v
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(d))
    return path


N = 471


@pytest.mark.parametrize("changes, match", [
    (dict(sensitivity=[[1.0] * N] * 2), r"prior field sensitivity must have shape \(3, 471\)"),
    (dict(attenuation_per_m=[1.0] * 10), r"prior field attenuation_per_m must have shape \(471,\)"),
    (dict(absorption_per_m=[-0.1] * N), "prior field absorption_per_m must be >= 0"),
    (dict(transmittance=[[1.0] * N, [1.5] * N]), r"prior field transmittance must be in \[0, 1\]"),
    (dict(sun_direction=[0.0, 0.0, -1.0]), "prior field sun_direction must be a unit vector"),
    (dict(sky_weights=[1.0, 2.0]), "prior field sky_weights must have shape"),
    (dict(camera_depth_m=-3.0), "prior field camera_depth_m = -3.0 is outside"),
    (dict(fov_axis="z"), "prior field fov_axis = 'z' is unknown"),
    (dict(encodings=["srgb", "gamma"]), r"prior field encodings\[1\] = 'gamma' is unknown"),
    (dict(exposure_scales=[1.0]), "prior field exposure_scales must be a pair"),
    (dict(wavelength_nm=KeyError), "prior field wavelength_nm is missing"),
    (dict(water="I"), "prior field water is unknown"),
])
def test_a_bad_prior_file_is_refused_naming_the_field(tmp_path, changes, match):
    path = _edited(tmp_path, **changes)
    with pytest.raises(InputError, match=match) as exc:
        eprior.load(path)
    assert "\n" not in str(exc.value) and str(path) in str(exc.value)


def test_non_finite_values_and_broken_files_are_refused(tmp_path):
    d = prior_from_meta(pair(width=4, height=3).meta).to_dict()
    d["sun_irradiance_w_m2_nm"][100] = float("nan")
    (tmp_path / "nan.json").write_text(json.dumps(d))        # Python writes NaN; JSON readers may not
    with pytest.raises(InputError, match="sun_irradiance_w_m2_nm has 1 NaN or infinite"):
        eprior.load(tmp_path / "nan.json")
    (tmp_path / "text.json").write_text("{nope")
    with pytest.raises(InputError, match="not valid JSON"):
        eprior.load(tmp_path / "text.json")
    with pytest.raises(InputError, match="cannot read prior file"):
        eprior.load(tmp_path / "absent.json")
    with pytest.raises(InputError, match="has no field 'wather'"):
        prior_from_meta(pair(width=4, height=3).meta).replace(wather=1)


def test_priors_are_built_from_anything_with_to_json():
    meta = pair(width=4, height=3).meta

    class Typed:                      # the shape of colorshift.metadata.PairMetadata
        def to_json(self):
            return json.dumps(meta)

    assert prior_from_meta(Typed()).digest == prior_from_meta(meta).digest
    with pytest.raises(InputError, match="meta must be a dict"):
        prior_from_meta(["camera"])
    with pytest.raises(InputError, match="unknown prior override 'water'"):
        estimate_pair("beer-lambert", None, None, meta, prior_overrides={"water": "I"})


def test_overrides_change_only_what_they_name():
    meta = pair(width=4, height=3).meta
    exact = prior_from_meta(meta)
    ia = prior_from_meta(meta, water_type="IA")
    assert ia.description["water"] == "IA" and ia.description["exact"] is False
    assert not np.array_equal(ia.attenuation_per_m, exact.attenuation_per_m)
    np.testing.assert_array_equal(ia.sensitivity, exact.sensitivity)
    np.testing.assert_array_equal(ia.transmittance, exact.transmittance)
    shifted = prior_from_meta(meta, filter_shift_nm=10.0)
    wl, t0, t1 = exact.wavelength_nm, exact.transmittance[1], shifted.transmittance[1]
    # the logistic edge (50 % point) moves 10 nm to the red
    half = (t0.min() + t0.max()) / 2
    assert np.interp(half, t1, wl) - np.interp(half, t0, wl) == pytest.approx(10.0, abs=0.01)
    with_isp = pair(isp=(("exposure", "locked"), ("noise", True)), width=4, height=3).meta
    assert prior_from_meta(with_isp).exposure_known
    blind = prior_from_meta(with_isp, exposure_known=False)
    assert blind.exposure_scales == (None, None) and not blind.exposure_known
    assert blind.description["overrides"] == {"exposure_known": False}


@pytest.mark.parametrize("override", [dict(water_type="IB"), dict(filter_shift_nm=10.0)],
                         ids=["jerlov-two-classes-off", "filter-edge-plus-10nm"])
def test_a_wrong_prior_spoils_the_estimate_by_what_its_model_predicts(override):
    """Negative control. On a noise-free slanted plane in Jerlov I water the exact prior
    recovers the red channel's path to ~3 cm RMS (its own model error: the sky's path taken at
    the camera's depth). A wrong prior (Jerlov IB, two classes off; or the filter's edge 10 nm to
    the red) shifts it by what the two models predict: the path whose *wrong* model log ratio
    equals the *exact* model's at the median true path, minus that path. (With the types
    calibrated to Jerlov's Kd, I and IA differ by about 2 % in red Kd, a shift of 3 cm, the
    exact prior's own error here: IA is no longer a visible mismatch on this case.)
    Asserted: that prediction exceeds 3x the exact prior's RMS error, the observed shift matches
    it within 10 %, and the RMS error grows by more than half of it."""
    p = pair(**SLANTED)
    truth = p.truth["path_m"]
    p_med = float(np.nanmedian(truth))
    exact, wrong = prior_from_meta(p.meta), prior_from_meta(p.meta, **override)
    r_exact = colorshift.estimator.estimate("beer-lambert", p.unfiltered, p.filtered, prior=exact)
    r_wrong = colorshift.estimator.estimate("beer-lambert", p.unfiltered, p.filtered, prior=wrong)
    e_exact = r_exact.maps["path_red_m"] - truth
    e_wrong = r_wrong.maps["path_red_m"] - truth
    rms_exact = float(np.sqrt(np.nanmean(e_exact**2)))
    rms_wrong = float(np.sqrt(np.nanmean(e_wrong**2)))
    m_exact = bl.setup(p.unfiltered, prior=exact).model
    m_wrong = bl.setup(p.unfiltered, prior=wrong).model
    g_true = np.interp(p_med, m_exact.path_m, m_exact.log_ratio[0])
    predicted = float(m_wrong.invert("red", g_true)) - p_med
    assert rms_exact < 0.05 and r_exact.valid.all()
    assert abs(predicted) > 3 * rms_exact
    observed = float(np.nanmedian(e_wrong) - np.nanmedian(e_exact))
    assert observed == pytest.approx(predicted, rel=0.10)
    assert rms_wrong > rms_exact + 0.5 * abs(predicted)


def test_beer_lambert_and_absolute_refuse_a_missing_prior_in_one_line():
    p = pair(width=6, height=4)
    for method in ("beer-lambert", "absolute"):
        with pytest.raises(InputError, match=f"method '{method}' needs an optics prior") as exc:
            colorshift.estimator.estimate(method, p.unfiltered, p.filtered)
        assert "\n" not in str(exc.value)
    colorshift.estimator.estimate("thesis", p.unfiltered, p.filtered)      # needs none
