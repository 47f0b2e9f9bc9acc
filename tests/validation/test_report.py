"""colorshift.validation.report: a self-contained report.html with every section."""

import re
from pathlib import Path

import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.validation import sweeps as sw
from colorshift.validation.report.html import SECTIONS, write_report

HERE = Path(__file__).parent


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """The doubles of test_sweep on a 2 x 2 grid with one sample, report on."""
    import sys
    sys.path.insert(0, str(HERE))
    import test_sweep as ts

    tmp = tmp_path_factory.mktemp("report")
    spec = tmp / "spec.toml"
    spec.write_text(ts.SPEC_TEXT.replace("enabled = false", "enabled = true\nmax_samples = 1"))
    res = sw.run_sweep(spec, tmp / "out", quiet=True, estimate=ts.DOUBLES)
    return res


def test_report_is_written_by_the_sweep_and_has_every_section(swept):
    page = swept.report_html.read_text()
    assert swept.report_html == swept.out_dir / "report.html"
    for key, title in SECTIONS:
        assert f"<h2 id='{key}'>" in page, key
    assert page.count("<img ") >= 8
    assert "data:image/png;base64," in page


def test_report_is_self_contained(swept):
    page = swept.report_html.read_text()
    assert "http://" not in page and "https://" not in page
    srcs = re.findall(r"src=[\"']([^\"']*)", page)
    assert srcs and all(s.startswith("data:image/png;base64,") for s in srcs)
    assert "<link" not in page and "<script" not in page and "url(" not in page
    # every inlined image decodes as a PNG
    import base64
    for s in srcs:
        assert base64.b64decode(s.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"


def test_report_says_when_a_method_ranks_backwards(swept):
    page = swept.report_html.read_text()
    assert "<b>reversed ranks distance backwards</b> in 4 of 4 cases" in page
    assert "truth-range: Spearman &gt;= 0 in all" in page
    # D_max outcomes are spelled out, with the thesis claim beside them
    assert "fails-everywhere" in page and "not-reached" in page and "10.3 and 13.3 m" in page


def test_report_reruns_on_a_finished_directory_without_samples(swept, tmp_path):
    import shutil
    d = tmp_path / "copy"
    shutil.copytree(swept.out_dir, d)
    shutil.rmtree(d / "samples")
    page = write_report(d, out=tmp_path / "other.html").read_text()
    assert "No sample case was saved" in page
    for key, _ in SECTIONS:
        assert f"<h2 id='{key}'>" in page


def test_report_needs_results(tmp_path):
    with pytest.raises(InputError, match="no results.csv"):
        write_report(tmp_path)
