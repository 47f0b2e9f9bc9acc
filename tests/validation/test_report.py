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


def test_summary_comes_first_with_the_dmax_table_and_the_baseline(swept):
    page = swept.report_html.read_text()
    assert page.index("<h2 id='summary'>") < page.index("<img ")
    assert page.index("id='dmax-summary'") < page.index("<img ")
    assert "constant baseline" in page
    assert "Intervals [d_max_lo_m, d_max_hi_m] from dmax.csv" in page     # dmax.csv has intervals now
    assert "compared with the constant (no-information) predictor" in page.lower()
    assert not re.search(r">\s*nan\s*<", page), "a cell prints nan"


def test_intervals_are_shown_where_dmax_csv_has_them(swept):
    from colorshift.files import read_csv
    from colorshift.validation.report import figures as rf
    from colorshift.validation.report.html import _convert, _dmax_summary_table

    rows = [{k: v for k, v in _convert(r).items() if k not in ("d_max_lo_m", "d_max_hi_m")}
            for r in read_csv(swept.dmax_csv)]
    for r in rows:
        r["dmax_lo"], r["dmax_hi"] = 4.25, 6.75
    assert rf.interval_columns(rows) == ("dmax_lo", "dmax_hi")
    table = _dmax_summary_table(rows, setting=["water", "isp"], criteria={"spearman": 0.5}, path_key="path_m")
    assert "[4.2, 6.8]" in table and "Intervals [dmax_lo, dmax_hi]" in table
    assert "No interval was computed" not in table
    plain = _dmax_summary_table([{k: v for k, v in r.items() if k not in ("dmax_lo", "dmax_hi")} for r in rows],
                                setting=["water", "isp"], criteria={}, path_key="path_m")
    assert "No interval was computed" in plain and "[4.2" not in plain


def test_interval_columns_and_path_key_read_what_the_files_have():
    from colorshift.validation.report import figures as rf
    from colorshift.validation.report.html import _path_key

    assert rf.interval_columns([{"d_max_m": 1, "d_max_lo_m": 0, "d_max_hi_m": 2}]) == ("d_max_lo_m", "d_max_hi_m")
    assert rf.interval_columns([{"d_max_m": 1}]) is None
    assert _path_key({"dmax_path": "depth_plus_range_m"}, [{"depth_plus_range_m": 3.0}]) == "depth_plus_range_m"
    assert _path_key({"dmax_path": "path_m"}, [{"depth_plus_range_m": 3.0}]) == "depth_plus_range_m"
    assert _path_key({}, [{"path_m": 3.0}]) == "path_m"


def test_mesh_decimation_keeps_shape_not_noise():
    from colorshift.validation.report import figures as rf

    z = np.add.outer(np.arange(54.0), np.arange(96.0))
    valid = np.ones_like(z, bool)
    valid[:10, :10] = False
    dz = rf.decimate(z, valid)
    assert dz.shape[0] <= rf.MESH_CELLS[1] and dz.shape[1] <= rf.MESH_CELLS[0]
    assert np.isnan(dz[0, 0]) and np.all(np.diff(dz[-1]) > 0)


def test_report_file_follows_the_umask(swept):
    import os
    import stat

    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(swept.report_html.stat().st_mode) == 0o666 & ~mask
