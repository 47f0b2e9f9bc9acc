"""The README's D_max tables are made from dmax.csv by a command, not by hand."""

import csv

import pytest

from colorshift.errors import InputError
from colorshift.validation.report import dmax_markdown as md

BASE = {"criterion": "resolution_block", "isp": "gopro-8bit", "path_min_m": "3.0", "path_max_m": "20.0",
        "path_pass_m": "9.0", "path_fail_m": "11.0", "d_max_lo_m": "nan", "d_max_hi_m": "nan",
        "d_max_m": "nan", "vs_constant": "better"}


def _rows():
    return [
        {**BASE, "water": "I", "method": "beer-lambert", "outcome": "crossed", "d_max_m": "10.04",
         "d_max_lo_m": "8.96", "d_max_hi_m": "12.51"},
        {**BASE, "water": "III", "method": "beer-lambert", "outcome": "fails-everywhere"},
        {**BASE, "water": "I", "method": "thesis", "outcome": "fails-everywhere",
         "vs_constant": "no better than the constant predictor: fails this criterion at every path"},
        {**BASE, "water": "I", "method": "constant", "outcome": "fails-everywhere"},
        {**BASE, "water": "III", "method": "constant", "outcome": "not-reached",
         "vs_constant": "no better than the constant predictor by AbsRel"},
        {**BASE, "criterion": "spearman", "water": "I", "method": "constant", "outcome": "crossed", "d_max_m": "5"},
    ]


def test_cells_say_each_outcome_and_the_interval():
    assert md.cell(_rows()[0]) == "10.0 [9.0, 12.5]"
    assert md.cell(_rows()[1]) == "<3"
    assert md.cell(_rows()[4]) == ">20"
    assert md.cell({**BASE, "outcome": "crossed-not-interpolable"}) == "9-11"


def test_the_table_has_a_line_per_setting_and_a_column_per_water(tmp_path):
    path = tmp_path / "dmax.csv"
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(_rows()[0]))
        w.writeheader()
        w.writerows(_rows())
    text = md.table(md.read(tmp_path), criterion="resolution_block")
    assert text.splitlines()[0] == "| isp | method | I | III | compared with the constant predictor |"
    assert "| gopro-8bit | beer-lambert | 10.0 [9.0, 12.5] | <3 | better |" in text
    assert "| gopro-8bit | constant | <3 | >20 | the constant itself |" in text
    assert "| gopro-8bit | thesis | <3 |  | **no better than the constant predictor** in I |" in text
    assert "5.0" not in text          # the spearman row is another criterion's


def test_a_missing_file_or_criterion_is_refused(tmp_path):
    with pytest.raises(InputError, match="no dmax.csv"):
        md.read(tmp_path)
    with pytest.raises(InputError, match="no D_max rows for criterion 'nope'"):
        md.table(_rows(), criterion="nope")
