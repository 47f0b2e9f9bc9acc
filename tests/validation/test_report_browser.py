"""report.html in a real browser: headless Chromium (Debian's package) through Playwright.

Skips, saying why, where Playwright or Chromium is missing; ``scripts/bootstrap.sh`` installs
Chromium where it runs as root and the ``test`` extra has Playwright, so CI (``.ci/run``, whose
``make test-slow`` runs it) does. Slow: a sweep of the test doubles, its report and three browser
starts take well over 20 s.
"""

import sys
from pathlib import Path

import pytest

from colorshift.validation.report import screenshots as shots
from colorshift.validation import sweeps as sw

HERE = Path(__file__).parent
REASON = shots.why_not_available()
pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(REASON is not None, reason=f"browser check skipped: {REASON}")]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """The doubles of test_sweep on their 2 x 2 grid with one sample and a D_max table."""
    sys.path.insert(0, str(HERE))
    import test_sweep as ts

    tmp = tmp_path_factory.mktemp("browser")
    spec = tmp / "spec.toml"
    spec.write_text(ts.SPEC_TEXT.replace("enabled = false", "enabled = true\nmax_samples = 1"))
    res = sw.run_sweep(spec, tmp / "out", quiet=True, estimate=ts.DOUBLES)
    return res.report_html


def test_report_in_headless_chromium_at_1400px_and_its_screenshots(report, tmp_path):
    """The screenshot command: it checks the page at 1400 px and writes what a reviewer looks at."""
    import json

    out = tmp_path / "shots"
    assert shots.main([str(report.parent), "--out", str(out)]) == 0
    res = json.loads((out / "checks.json").read_text())
    assert res["images"] >= 8
    assert res["broken_images"] == [], "images that do not decode"
    assert res["console_errors"] == [] and res["page_errors"] == []
    assert res["requests"] == [], "the page asked for something outside itself (it must load offline)"
    assert res["overflow_px"] <= 0, f"horizontal overflow of {res['overflow_px']} px at 1400 px"
    assert res["dmax_summary"], "no D_max summary table (table#dmax-summary)"
    assert not res["nan_in_text"], "'nan' printed in the page"
    assert res["min_font_px"] >= 10
    assert res["ok"]
    names = {p.name for p in out.iterdir()}
    assert {"page.png", "index.txt", "checks.json", "figure-01.png"} <= names
    assert len([n for n in names if n.startswith("figure-")]) == res["images"]
    assert (out / "page.png").stat().st_size > 0


@pytest.mark.parametrize("width", [1280, 1920])
def test_report_has_no_horizontal_overflow_at_common_widths(report, width):
    res = shots.check_report(report, width=width)
    assert res["overflow_px"] <= 0 and res["broken_images"] == [] and res["console_errors"] == []


def test_the_command_refuses_a_missing_report(tmp_path, capsys):
    assert shots.main([str(tmp_path / "nothing"), "--out", str(tmp_path / "t")]) == 2
    assert "is not a report.html" in capsys.readouterr().err
