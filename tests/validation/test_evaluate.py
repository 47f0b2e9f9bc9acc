"""`colorshift evaluate` on the shipped smoke dataset: built-in methods, a prediction folder and an
entry-point plug-in give identical metrics for the same maps; the quantity contract; refusals.

The entry-point plug-in is the example package docs/examples/colorshift-plugin-example, made
visible to importlib.metadata by an importlib.metadata stand-in (a ``.dist-info`` folder with its
entry_points.txt on sys.path), not by ``pip install``: the test environment is left unchanged.
"""

from __future__ import annotations

import csv
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SMOKE = ROOT / "scenes" / "datasets" / "smoke.toml"
EXAMPLE = ROOT / "docs" / "examples" / "colorshift-plugin-example"
METRICS = ("abs_rel", "sq_rel", "rmse", "rmse_log", "delta1", "spearman", "pearson", "n_valid", "coverage")

pytestmark = pytest.mark.slow   # renders the 8-sample smoke dataset (about a minute)


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    from colorshift.validation.datasets import generate

    out = tmp_path_factory.mktemp("evaluate") / "smoke"
    generate(SMOKE, out, workers=2, progress=False)
    return out


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    """The example plug-in, registered in colorshift.estimators as an installed package would be."""
    dist = tmp_path / "site" / "colorshift_plugin_example-0.1.0.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: colorshift-plugin-example\nVersion: 0.1.0\n")
    ep = (EXAMPLE / "pyproject.toml").read_text().split('[project.entry-points."colorshift.estimators"]')[1]
    line = ep.strip().splitlines()[0]                  # green-red = "colorshift_plugin_example:green_red"
    name, value = (s.strip().strip('"') for s in line.split("="))
    (dist / "entry_points.txt").write_text(f"[colorshift.estimators]\n{name} = {value}\n")
    monkeypatch.syspath_prepend(str(EXAMPLE / "src"))
    monkeypatch.syspath_prepend(str(tmp_path / "site"))
    return name


def _rows(path: Path) -> list[dict]:
    with open(path / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def _same(a: dict, b: dict):
    for k in METRICS:
        x, y = float(a[k]), float(b[k])
        assert (math.isnan(x) and math.isnan(y)) or x == y, (k, a["method"], b["method"], x, y)


def _write_predictions(smoke: Path, folder: Path, method: str, fmt: str = "npy"):
    """The maps of ``method`` as a prediction folder: NaN where the method has no value."""
    from colorshift import imageio
    from colorshift.validation.datasets import open_dataset
    from colorshift.validation.priors import estimate_pair
    from colorshift.validation.quantities import from_result

    folder.mkdir()
    q = None
    for s in open_dataset(smoke, parts=("images",)):
        res = estimate_pair(method, s.images["unfiltered"], s.images["filtered"], s.meta)
        m = np.where(res.valid, res.maps[res.primary], np.nan).astype(np.float32)
        if fmt == "npy":
            np.save(folder / f"{s.sample_id}.npy", m)
        else:
            imageio.write_exr(folder / f"{s.sample_id}.exr", {"Y": m})
        q = from_result(res)
    (folder / "quantity.json").write_text(f'{{"kind": "{q.kind}", "scale": "{q.scale}", "sense": {q.sense}}}')


def test_built_in_method_prediction_folder_and_plugin_give_identical_metrics(smoke, tmp_path, run_cli,
                                                                              plugin):
    code, out, err = run_cli("evaluate", smoke, "--out", tmp_path / "builtin", "--method", "beer-lambert",
                             "--method", "thesis", "--method", "constant", "--no-report")
    assert code == 0, err
    assert "constant: no rank correlation; does no better than the constant" in out
    builtin = _rows(tmp_path / "builtin")
    assert len(builtin) == 8 * 3 and {r["status"] for r in builtin} == {"ok"}
    _write_predictions(smoke, tmp_path / "pred_bl", "beer-lambert")
    code, out, err = run_cli("evaluate", smoke, "--out", tmp_path / "fromfiles", "--predictions",
                             tmp_path / "pred_bl", "--no-report")
    assert code == 0, err
    files = _rows(tmp_path / "fromfiles")
    bl = [r for r in builtin if r["method"] == "beer-lambert"]
    assert len(files) == 8
    for a, b in zip(bl, files):
        assert a["sample_id"] == b["sample_id"] and a["truth"] == b["truth"] == "path"
        _same(a, b)
    # the plug-in by entry-point name, by module:function, and its maps as EXR files
    code, _, err = run_cli("evaluate", smoke, "--out", tmp_path / "ep", "--method", plugin, "--method",
                           "colorshift_plugin_example:green_red")
    assert code == 0, err
    ep = _rows(tmp_path / "ep")
    assert (tmp_path / "ep" / "report.html").is_file() and (tmp_path / "ep" / "dmax.csv").is_file()
    _write_predictions_plugin(smoke, tmp_path / "pred_gr")
    code, _, err = run_cli("evaluate", smoke, "--out", tmp_path / "grfiles", "--predictions",
                           tmp_path / "pred_gr", "--quantity", "range,relative,+1", "--no-report")
    assert code == 0, err
    by_ep = [r for r in ep if r["method"] == plugin]
    by_mf = [r for r in ep if r["method"] == "colorshift_plugin_example:green_red"]
    for a, b, c in zip(by_ep, by_mf, _rows(tmp_path / "grfiles")):
        _same(a, b)
        _same(a, c)


def _write_predictions_plugin(smoke, folder):
    from colorshift import imageio
    from colorshift.validation.datasets import open_dataset
    from colorshift_plugin_example import green_red

    folder.mkdir()
    for s in open_dataset(smoke, parts=("images",)):
        res = green_red(s.images["unfiltered"], s.images["filtered"])
        imageio.write_exr(folder / f"{s.sample_id}.exr", {"Y": res.maps["green_red"].astype(np.float32)})


def test_plugins_run_in_a_sweep_exactly_as_built_in_methods(plugin):
    """A sweep spec's methods name a plug-in and a baseline beside a built-in method."""
    from colorshift.validation.sweeps import spec as sw
    from colorshift.validation.sweeps.backend import default_backend
    from colorshift.validation.sweeps.evaluate import evaluate_method
    from colorshift.validation.sweeps.runners import runner_for

    spec = sw.parse_spec({"fast": True, "seed": 5, "methods": ["thesis", plugin, "udcp"],
                          "case": {"width": 32, "height": 18}})
    backend = default_backend(spec.methods)
    assert backend.methods[:3] == ("thesis", "beer-lambert", "absolute") and plugin in backend.methods
    from colorshift.validation.sweeps.grid import expand
    case = expand(spec)[0]
    data = runner_for(spec).run(case, realisations=1)
    for m in spec.methods:
        row, results = evaluate_method(spec, data, backend, m)
        assert row["status"] == "ok", (m, row["status"])
        assert math.isfinite(row["spearman"])
    assert results[0].quantity == "relative"
    with pytest.raises(Exception, match="unknown estimator method 'green-rd'.*did you mean 'green-red'"):
        default_backend(("green-rd",))


def test_mis_declared_and_bad_predictions_are_refused_or_warned(smoke, tmp_path, run_cli):
    from colorshift.validation.datasets import open_dataset

    pred = tmp_path / "pred"
    pred.mkdir()
    ds = open_dataset(smoke, parts=("ground_truth",))
    for s in ds:
        np.save(pred / f"{s.sample_id}.npy", s.ground_truth["path"])     # a path map ...
    code, out, err = run_cli("evaluate", smoke, "--out", tmp_path / "o", "--predictions", pred,
                             "--quantity", "range,absolute", "--no-report")   # ... declared as range
    assert code == 0
    assert "look mis-declared" in err and "is it a path map?" in err
    assert all("path map" in r["quantity_check"] for r in _rows(tmp_path / "o"))
    # negative control: declared correctly, no warning and perfect metrics
    code, out, err = run_cli("evaluate", smoke, "--out", tmp_path / "p", "--predictions", pred,
                             "--quantity", "path,absolute", "--no-report")
    assert code == 0 and "mis-declared" not in err
    assert all(float(r["abs_rel"]) < 1e-6 and r["quantity_check"] == "" for r in _rows(tmp_path / "p"))
    # reversed sense is warned about
    code, out, err = run_cli("evaluate", smoke, "--out", tmp_path / "q", "--predictions", pred,
                             "--quantity", "path,relative,-1", "--no-report")
    assert "sense looks reversed" in err
    # no declaration at all, a missing and a mis-sized sample: refused, naming the sample
    code, _, err = run_cli("evaluate", smoke, "--out", tmp_path / "r", "--predictions", pred)
    assert code == 2 and "quantity.json" in err and "Traceback" not in err
    (pred / "s000003.npy").unlink()
    code, _, err = run_cli("evaluate", smoke, "--out", tmp_path / "r", "--predictions", pred, "--quantity", "z")
    assert code == 2 and "no prediction for sample s000003" in err
    np.save(pred / "s000003.npy", np.zeros((10, 10), np.float32))
    code, _, err = run_cli("evaluate", smoke, "--out", tmp_path / "r", "--predictions", pred, "--quantity", "z")
    assert code == 2 and "s000003" in err and "(10, 10)" in err
    code, _, err = run_cli("evaluate", smoke, "--out", tmp_path / "r", "--method", "beer-lamber")
    assert code == 2 and "did you mean" in err


def test_png16_predictions_use_the_stated_scale(smoke, tmp_path, run_cli):
    from PIL import Image

    from colorshift.validation.datasets import open_dataset

    pred = tmp_path / "png"
    pred.mkdir()
    for s in open_dataset(smoke, parts=("ground_truth",)):
        dn = np.round(s.ground_truth["range"] / 0.002).astype(np.uint16)      # 2 mm per count
        Image.fromarray(dn).save(pred / f"{s.sample_id}.png")
    code, _, err = run_cli("evaluate", smoke, "--out", tmp_path / "o", "--predictions", pred, "--quantity",
                           "range", "--png-scale-m", "0.002", "--no-report")
    assert code == 0, err
    assert all(float(r["rmse"]) < 0.002 for r in _rows(tmp_path / "o"))
    code, _, err = run_cli("evaluate", smoke, "--out", tmp_path / "o2", "--predictions", pred, "--quantity",
                           "range", "--no-report")                                # wrong scale: 1 mm
    assert all(float(r["abs_rel"]) > 0.4 for r in _rows(tmp_path / "o2"))
    # --split keeps the samples of one split (the manifest's column)
    code, _, err = run_cli("evaluate", smoke, "--out", tmp_path / "o3", "--predictions", pred, "--quantity",
                           "range", "--png-scale-m", "0.002", "--split", "val", "--no-report")
    assert code == 0, err
    rows = _rows(tmp_path / "o3")
    assert rows and {r["split"] for r in rows} == {"val"} and len(rows) < 8
    code, _, err = run_cli("evaluate", smoke, "--out", tmp_path / "o4", "--predictions", pred, "--quantity",
                           "range", "--split", "tset")
    assert code == 2 and "no sample of split 'tset'" in err


def test_baselines_declare_relative_maps_and_the_constant_has_no_ranking():
    from colorshift.estimator import estimate

    rng = np.random.default_rng(13)
    u = rng.uniform(0.1, 0.9, (20, 30, 3))
    for m, sense in (("constant", 1), ("red-channel", -1), ("udcp", 1)):
        r = estimate(m, u, u)
        assert r.quantity == "relative" and r.sense == sense and r.valid.all()
    assert np.ptp(estimate("constant", u, u).primary_map) == 0
    from colorshift.errors import InputError
    with pytest.raises(InputError, match="odd"):
        estimate("udcp", u, u, patch_px=4)


def test_a_constant_map_has_no_range_resolution():
    """Regression: the constant predictor got resolution 0 m (sigma 0 over a round-off slope) and so
    passed every resolution D_max criterion; a map that does not change has infinite resolution."""
    from colorshift.validation.resolution import range_resolution

    rng = np.random.default_rng(3)
    r = rng.uniform(1.0, 8.0, (30, 40))
    depth = rng.uniform(2.0, 10.0, (30, 40))
    flat = np.full((3, 30, 40), 0.7)
    res = range_resolution(flat, range_m=r, path_m=r + depth, depth_m=depth, min_pixels=4)
    assert np.isinf(res.resolution_m[0])
    # negative control: a map that follows range, with noise, has a finite resolution near sigma/slope
    noisy = 2.0 * r[None] + rng.normal(0.0, 0.1, (3, 30, 40))
    good = range_resolution(noisy, range_m=r, path_m=r + depth, depth_m=depth, min_pixels=4)
    assert 0.03 < good.resolution_m[0] < 0.08


def test_an_interrupted_evaluation_resumes_and_rescoring_follows_the_inputs(smoke, tmp_path, monkeypatch, run_cli):
    from colorshift.validation.datasets import open_dataset
    from colorshift.validation.datasets.reader import Dataset
    from colorshift.validation.evaluate import evaluate_dataset

    pred = tmp_path / "pred"
    pred.mkdir()
    for s in open_dataset(smoke, parts=("ground_truth",)):
        np.save(pred / f"{s.sample_id}.npy", s.ground_truth["range"])
    loaded = []
    real_getitem = Dataset.__getitem__
    monkeypatch.setattr(Dataset, "__getitem__", lambda self, i: loaded.append(i) or real_getitem(self, i))

    class Stop(Exception):
        pass

    def stop_after_three(i, n):
        if i == 3:
            raise Stop

    out = tmp_path / "o"
    kw = dict(predictions=pred, quantity="range", report=False)
    with pytest.raises(Stop):
        evaluate_dataset(smoke, out, on_sample=stop_after_three, **kw)
    assert len(list((out / "samples").glob("*.json"))) == 3 and not (out / "results.csv").exists()
    loaded.clear()
    first = evaluate_dataset(smoke, out, **kw)
    assert len(loaded) == 5                      # only the five unfinished samples were read again
    assert len(first.rows) == 8 and all(r["abs_rel"] < 1e-6 for r in first.rows)
    # an edited prediction is scored again; the others are reused
    np.save(pred / "s000001.npy", 2 * np.load(pred / "s000001.npy"))
    loaded.clear()
    second = evaluate_dataset(smoke, out, **kw)
    assert len(loaded) == 1
    by_id = {r["sample_id"]: r for r in second.rows}
    assert by_id["s000001"]["abs_rel"] > 0.9 and by_id["s000000"]["abs_rel"] < 1e-6
    # a hand-edited row file is not trusted (negative control of the checksum)
    f = out / "samples" / "s000002.json"
    f.write_text(f.read_text().replace('"abs_rel": 0', '"abs_rel": 5', 1))
    loaded.clear()
    evaluate_dataset(smoke, out, **kw)
    assert len(loaded) == 1
    # another evaluation into the same folder is refused, not mixed in; --overwrite replaces it
    code, _, err = run_cli("evaluate", smoke, "--out", out, "--predictions", pred, "--quantity", "z",
                           "--no-report")
    assert code == 2 and "another spec" in err and "Traceback" not in err
    code, _, err = run_cli("evaluate", smoke, "--out", out, "--predictions", pred, "--quantity", "z",
                           "--no-report", "--overwrite")
    assert code == 0, err
    assert all(r["declared"].startswith("z") for r in _rows(out))
