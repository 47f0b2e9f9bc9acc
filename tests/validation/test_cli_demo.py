"""The main job: colorshift demo (quick mode) writes every part and the report."""

import pytest


@pytest.mark.slow
def test_demo_quick_writes_the_report(run_cli, tmp_path):
    out = tmp_path / "demo"
    code, stdout, err = run_cli("demo", "--out", out, "--quick")
    assert code == 0, err
    assert (out / "render" / "meta.json").exists() and (out / "render" / "ground_truth.exr").exists()
    for method in ("thesis", "beer-lambert", "absolute"):
        assert (out / f"estimate-{method}" / "maps.exr").exists()
        assert list((out / f"estimate-{method}" / "figures").glob("*.png"))
    assert len(list((out / "thesis").glob("depth-*"))) == 5
    for case in (out / "thesis").iterdir():
        assert (case / "unfiltered.jpg").exists() and (case / "filtered.jpg").exists()
    report = out / "validation" / "report.html"
    assert report.exists() and f"report: {report}" in stdout
    assert "Figs. 5-10" in stdout


def test_doctor_reports_llvm_and_variant(run_cli):
    code, out, _ = run_cli("doctor")
    assert code == 0 and "llvm:" in out and "mitsuba variant (auto):" in out
