"""The committed regression reference of the estimators (scenes/sweeps/reference/*.json).

A rerun of each regression sweep must reproduce the reference within the tolerances of
colorshift.validation.reference.TOLERANCES. If an intended change moves a metric, rewrite the reference
with `colorshift validate scenes/sweeps/regression-<x>.toml --out DIR --update-reference` in the
same commit, and say why in its message.
"""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from colorshift.validation import reference
from colorshift.validation.sweeps import EstimatorBackend, default_backend, load_spec, run_sweep

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name", ["regression-fast", "regression-render"])
def test_estimators_reproduce_the_committed_reference(name, tmp_path):
    spec = load_spec(ROOT / "scenes" / "sweeps" / f"{name}.toml")
    result = run_sweep(spec, tmp_path, quiet=True, report=False)
    problems = reference.compare(list(result.rows), reference.load(spec.reference_path))
    assert problems == [], "\n".join(problems)


def test_reference_check_catches_a_changed_estimator(tmp_path):
    # Negative control: the thesis method with its red map scaled by 1.5 and offset (a plausible
    # bug: a wrong phi) leaves Spearman alone but must move AbsRel or RMSE out of tolerance
    # somewhere, or the check could not see such a change.
    real = default_backend()

    def broken(method, u, f, *, meta=None, **opts):
        res = real.estimate(method, u, f, meta=meta, **opts)
        if method != "beer-lambert":
            return res
        maps = dict(res.maps)
        maps[res.primary] = np.asarray(maps[res.primary]) * 1.05 + 0.3
        return replace(res, maps=maps)

    spec = load_spec(ROOT / "scenes" / "sweeps" / "regression-fast.toml")
    result = run_sweep(spec, tmp_path, quiet=True, report=False,
                       estimate=EstimatorBackend(broken, real.methods, "broken"))
    problems = reference.compare(list(result.rows), reference.load(spec.reference_path))
    assert any("beer-lambert" in p for p in problems)
    assert not any("/ thesis" in p for p in problems)


def test_update_reference_round_trip(run_cli, tmp_path):
    spec_text = (ROOT / "scenes" / "sweeps" / "regression-fast.toml").read_text()
    spec_text = spec_text.replace('reference = "reference/regression-fast.json"', 'reference = "ref.json"')
    spec_text = spec_text.replace('water = ["I", "III"]', 'water = ["I"]').replace("depth_m = [3.0, 8.3]", "depth_m = [3.0]")
    (tmp_path / "s.toml").write_text(spec_text)
    code, out, err = run_cli("validate", tmp_path / "s.toml", "--out", tmp_path / "o", "--quiet",
                             "--update-reference")
    assert code == 0, err
    assert (tmp_path / "ref.json").exists()
    code, out, err = run_cli("validate", tmp_path / "s.toml", "--out", tmp_path / "o2", "--quiet",
                             "--check-reference")
    assert code == 0 and "within tolerance" in out
    code, _, err = run_cli("validate", ROOT / "scenes" / "sweeps" / "smoke-fast.toml", "--out", tmp_path / "o3",
                           "--quiet", "--update-reference")
    assert code == 2 and "no `reference` key" in err


def test_check_reference_failure_exits_1(run_cli, tmp_path):
    spec_text = (ROOT / "scenes" / "sweeps" / "regression-fast.toml").read_text()
    spec_text = spec_text.replace('reference = "reference/regression-fast.json"', 'reference = "ref.json"')
    spec_text = spec_text.replace('water = ["I", "III"]', 'water = ["I"]').replace("depth_m = [3.0, 8.3]", "depth_m = [3.0]")
    (tmp_path / "s.toml").write_text(spec_text)
    assert run_cli("validate", tmp_path / "s.toml", "--out", tmp_path / "o", "--quiet", "--update-reference")[0] == 0
    import json
    doc = json.loads((tmp_path / "ref.json").read_text())
    first = next(iter(doc["entries"].values()))
    first["metrics"]["spearman"] = (first["metrics"]["spearman"] or 0.0) + 0.5
    (tmp_path / "ref.json").write_text(json.dumps(doc))
    code, out, err = run_cli("validate", tmp_path / "s.toml", "--out", tmp_path / "o", "--quiet", "--check-reference")
    assert code == 1 and "reference:" in err and "spearman" in err
