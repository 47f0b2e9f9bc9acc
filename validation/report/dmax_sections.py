"""The report's D_max additions: the plain-words comparison of every method with the constant
(no-information) predictor (``dmax.csv``'s ``vs_constant``), and the measured depth-range
boundary (``boundary.csv``, ``boundary-fit.csv``) with its slope test. Called by
:func:`colorshift.validation.report.html.write_report`."""

from __future__ import annotations

import html
from pathlib import Path

from colorshift.files import read_csv

from colorshift.validation.report import boundary_figure as bf

NO_BETTER = "no better than the constant predictor"


def constant_flags(dmax_rows: list, *, setting: list) -> str:
    """One line per method: in how many settings x criteria it is no better than the constant
    predictor, and why, in words (empty where dmax.csv has no ``vs_constant`` column)."""
    if not dmax_rows or "vs_constant" not in dmax_rows[0]:
        return ""
    items = []
    for m in dict.fromkeys(d["method"] for d in dmax_rows):
        ds = [d for d in dmax_rows if d["method"] == m]
        bad = [d for d in ds if str(d.get("vs_constant", "")).startswith(NO_BETTER)]
        if m == "constant":
            items.append(f"<li><b>{html.escape(m)}</b> is the constant predictor itself (the mean distance "
                         "everywhere): it carries no range information and fails every D_max criterion.</li>")
        elif bad:
            where = "; ".join(
                f"{', '.join(str(d.get(k, '')) for k in setting if k != 'method')} {d['criterion']}: "
                f"{str(d['vs_constant'])[len(NO_BETTER) + 2:]}" for d in bad[:6])
            items.append(f"<li class='warn'><b>{html.escape(m)} is {NO_BETTER}</b> in {len(bad)} of {len(ds)} "
                         f"settings x criteria ({html.escape(where)}{' ...' if len(bad) > 6 else ''}).</li>")
        else:
            items.append(f"<li class='ok'><b>{html.escape(m)}</b> is better than the constant predictor in all "
                         f"{len(ds)} settings x criteria (a D_max crossed or not reached, and a lower median "
                         "AbsRel).</li>")
    return ("<div class='key'><p>Compared with the constant (no-information) predictor, per D_max setting "
            "and criterion (dmax.csv's vs_constant):</p><ul>" + "".join(items) + "</ul></div>")


def boundary_section(results_dir, *, setting: list) -> list:
    """The boundary figures (one per method x criterion with a crossing) and the slope-test table,
    as HTML parts; empty without boundary.csv."""
    from colorshift.validation.report.html import _img, _pipeline_key, _table

    d = Path(results_dir)
    if not (d / "boundary.csv").exists():
        return []
    brows = read_csv(d / "boundary.csv")
    frows = read_csv(d / "boundary-fit.csv") if (d / "boundary-fit.csv").exists() else []
    out = ["<h3 id='boundary'>Depth-range boundary (boundary.csv)</h3>"
           "<p>range_max: the largest range at which the criterion holds, at each camera depth, with its "
           "interval (the same estimator as D_max, along range). If depth + range = const described the "
           "boundary, range_max would fall 1 m per m of depth (slope -1); the slope's interval says whether "
           "it does (boundary-fit.csv).</p>"]
    pk = _pipeline_key(setting, brows)
    for m in dict.fromkeys(b["method"] for b in brows):
        for c in dict.fromkeys(b["criterion"] for b in brows):
            fig = bf.boundary_figure(brows, frows, criterion=c, method=m, panel_key=pk)
            if fig:
                out.append(_img(fig, f"depth-range boundary by {c}, {m}: range_max against camera depth "
                                "with intervals, per water type, beside the thesis's band of constant path"))
    if frows:
        rows, cols = bf.boundary_table(frows, setting=[k for k in setting if k != "method"])
        out.append(_table(rows, cols, caption="Slope of range_max against depth (m per m) with its interval; "
                          "const_path: whether depth + range = const (slope -1) is consistent with it; "
                          "path_max_*: depth + range_max over the depths (the thesis's single number "
                          "summarises these)."))
    return out
