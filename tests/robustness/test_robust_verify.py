"""Category "damaged files in a dataset": `dataset verify` reports every problem it finds, never
stops at the first and never crashes; a resumed `generate` re-renders a damaged sample."""

import json
import shutil

import pytest

from robust_helpers import ROOT, cli

SMOKE = ROOT / "scenes" / "datasets" / "smoke.toml"

# Generating the 8-sample dataset takes minutes: run by make test-slow (and CI).
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    from colorshift.validation.datasets import generate

    out = tmp_path_factory.mktemp("ds") / "smoke"
    generate(SMOKE, out, workers=1, progress=False)
    return out


def test_verify_reports_every_damage_and_never_crashes(dataset, tmp_path):
    out = tmp_path / "copy"
    shutil.copytree(dataset, out)
    s = out / "samples"
    (s / "s000000" / "sample.json").write_text("[1, 2, 3]")                 # valid JSON, not an object
    (s / "s000001" / "meta.json").write_text('{"camera": 5}')               # schema violation
    (s / "s000002" / "meta.json").write_bytes(b"\x00\xff\xfe")              # binary
    (s / "s000003" / "unfiltered.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\x00" * 50)   # a broken PNG
    (s / "s000004" / "ground_truth.exr").write_bytes(b"v/1\x01" + b"\x00" * 40)          # a broken EXR
    (out / "dataset.json").write_text("[]")
    code, stdout, err = cli("dataset", "verify", out, "--quiet")
    assert code == 1, err
    assert "Traceback" not in err
    text = stdout
    for sample in ("s000000", "s000001", "s000002", "s000003", "s000004"):
        assert f"samples/{sample}/" in text, text
    assert "dataset.json" in text


def test_generate_resumes_over_a_damaged_sample_json(dataset, tmp_path):
    out = tmp_path / "copy"
    shutil.copytree(dataset, out)
    target = out / "samples" / "s000002" / "sample.json"
    target.write_text('{"sample_id": "s000002", "files": "torn"')
    code, stdout, err = cli("dataset", "generate", SMOKE, "--out", out, "--quiet", timeout=600)
    assert code == 0, err
    assert "rendering the sample again" in err
    assert json.loads(target.read_text()) == json.loads((dataset / "samples" / "s000002" / "sample.json").read_text())
    code, stdout, _ = cli("dataset", "verify", out, "--quiet")
    assert code == 0, stdout
