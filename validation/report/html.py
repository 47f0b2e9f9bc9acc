"""``report.html``: one self-contained page (figures inlined as base64 PNG, no external assets,
no scripts) from a sweep's results directory.

Sections (each an ``<h2>`` with the ``id`` given):

``summary``        the key numbers in words and one table: D_max per water type and pipeline
                   (with intervals where dmax.csv has them), the cases of a small sweep (the
                   five thesis cases in the demo), each method beside the constant baseline
``about``          what was run, and how to read the numbers
``sign-check``     every method that ranks distance backwards (Spearman < 0), said in words
``dmax``           D_max as a matrix and a bar chart per water type, the depth-range working
                   boundary, and ``dmax.csv`` with each outcome spelled out, next to the thesis's claim
``pair``           the image pair, the difference image and the ground truth of each sample case
``maps``           per method: its map, the prediction in m beside the ground truth, the error map
``meshes``         thesis-style 3-D meshes of each map, beside the true geometry
``heatmaps``       error (Spearman, AbsRel) over depth x range, per water type and setting
``error-vs-path``  Spearman and range resolution against total path, D_max marked
``channels``       the per-channel comparison of the thesis's Fig. 35
``results``        medians per method and setting

:func:`write_report` is called at the end of :func:`colorshift.validation.sweeps.run_sweep`; it can be
rerun on a finished directory.
"""

from __future__ import annotations

import base64
import html
import math
import os
from pathlib import Path

from colorshift.errors import InputError

from colorshift.validation.report import figures as rf
from colorshift.files import _umask, atomic_write_text, read_csv, read_json

SECTIONS = (("summary", "Summary"), ("about", "What was run"), ("sign-check", "Sign check: does any method rank distance backwards?"),
            ("dmax", "D_max"), ("pair", "Sample pairs and ground truth"), ("maps", "Method maps"),
            ("meshes", "3-D meshes"), ("heatmaps", "Error over depth x range"),
            ("error-vs-path", "Error against path"), ("channels", "Per-channel comparison (thesis Fig. 35)"),
            ("results", "Results by method and setting"))

NUMERIC_COLUMNS = {"depth_m", "range_m", "depth_plus_range_m", "true_path_median_m", "true_range_median_m",
                   "true_range_min_m", "true_range_max_m", "abs_rel", "sq_rel", "rmse", "rmse_log",
                   "delta1", "delta2", "delta3", "spearman", "pearson", "valid_fraction", "scale",
                   "shift", "n_valid", "coverage", "abs_rel_constant", "spearman_within",
                   "spearman_range", "spearman_path", "resolution_m", "resolution_total_m",
                   "resolution_slope_per_m", "resolution_sigma", "resolution_block_m", "d_max_m", "path_pass_m", "path_fail_m",
                   "metric_pass", "metric_fail", "threshold", "path_min_m", "path_max_m", "case_index",
                   "d_max_lo_m", "d_max_hi_m", "d_max_isotonic_m", "abs_rel_median", "abs_rel_constant_median"}

THESIS_CLAIM = ("The thesis (Jones 2017, ch. IV) places the local limit D_max,l between 10.3 and "
                "13.3 m of total path (depth + range) for clear Oahu water and an 8-bit GoPro; "
                "it had no ground truth.")

CSS = """
html{font-size:16px}
body{font-family:system-ui,sans-serif;margin:0 auto;padding:1em 1.5em;max-width:1920px;color:#222;
     line-height:1.4;box-sizing:border-box}
h1{font-size:1.6em}h2{font-size:1.3em;border-bottom:1px solid #ccc;margin-top:2em}h3{font-size:1.05em}
table{border-collapse:collapse;font-size:0.9em;margin:0.5em 0;max-width:100%}
.scroll{overflow-x:auto;max-width:100%}
caption{caption-side:bottom;text-align:left;color:#555;font-size:0.9em;padding-top:0.3em}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:left;vertical-align:top}th{background:#f0f0f0}
td.num{text-align:right;font-variant-numeric:tabular-nums}
#dmax-summary td,#dmax-summary th{white-space:nowrap;padding:2px 5px}
.warn{background:#fff0f0;border-left:4px solid #c00;padding:0.4em 0.8em}
.ok{background:#f0fff0;border-left:4px solid #080;padding:0.4em 0.8em}
.key{background:#f4f8ff;border-left:4px solid #0072B2;padding:0.4em 0.8em}
.note{color:#555;font-size:0.9em}
figure{margin:0.8em 0}figure img{display:block;max-width:100%;height:auto}
figcaption{color:#555;font-size:0.9em}
.swatch{display:inline-block;width:0.9em;height:0.9em;border-radius:2px;vertical-align:middle;margin-right:0.3em}
"""


def _convert(row: dict) -> dict:
    out = {}
    for k, v in row.items():
        if k in NUMERIC_COLUMNS or k.startswith("spearman_map_"):
            out[k] = rf._num(v) if v != "" else float("nan")
        else:
            out[k] = v
    return out


def _img(data: bytes | None, alt: str, caption: str = "") -> str:
    """A figure, inlined, with ``alt`` text (what it shows) and an optional caption."""
    if not data:
        return f"<p class='note'>({html.escape(alt)}: nothing to plot)</p>"
    cap = f"<figcaption>{html.escape(caption)}</figcaption>" if caption else ""
    return (f"<figure><img alt=\"{html.escape(alt)}\" "
            f"src=\"data:image/png;base64,{base64.b64encode(data).decode('ascii')}\">{cap}</figure>")


def _cell(v) -> str:
    if isinstance(v, float):
        return "<td class='num'>" + ("&ndash;" if math.isnan(v) else f"{v:.4g}") + "</td>"
    return f"<td>{html.escape(str(v))}</td>"


def _table(rows: list, columns: list, *, caption: str = "", table_id: str = "") -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = ["<tr>" + "".join(_cell(r.get(c, "")) for c in columns) + "</tr>" for r in rows]
    cap = f"<caption>{html.escape(caption)}</caption>" if caption else ""
    tid = f" id='{html.escape(table_id)}'" if table_id else ""
    return f"<div class='scroll'><table{tid}>{cap}<tr>{head}</tr>{''.join(body)}</table></div>"


def _median(vals):
    v = sorted(x for x in vals if isinstance(x, float) and math.isfinite(x))
    if not v:
        return float("nan")
    n = len(v)
    return v[n // 2] if n % 2 else (v[n // 2 - 1] + v[n // 2]) / 2


def _path_key(info: dict, rows: list) -> str:
    """The results column of total path (depth + range): sweep.json's ``dmax_path`` where the rows
    have it, else whichever of the known names the rows carry (``depth_plus_range_m``, ``path_m``)."""
    have = set(rows[0]) if rows else set()
    for k in (info.get("dmax_path"), "depth_plus_range_m", "path_m"):
        if k and (not rows or k in have):
            return k
    return str(info.get("dmax_path") or "path_m")


def _swatch(colour: str) -> str:
    return f"<span class='swatch' style='background:{colour}'></span>"


def _dmax_text(d: dict, iv) -> str:
    v, t = rf.dmax_value(d)
    if iv:
        lo, hi = rf._num(d.get(iv[0])), rf._num(d.get(iv[1]))
        if math.isfinite(lo) and math.isfinite(hi):
            t += f" [{lo:.1f}, {hi:.1f}]"
    return t


def _pipeline_key(setting: list, dmax_rows: list) -> str | None:
    """The setting that varies besides water (the camera pipeline, ``isp``, where it varies)."""
    keys = [k for k in setting if k != "water"]
    varying = [k for k in keys if len({str(d.get(k, "")) for d in dmax_rows}) > 1]
    for k in ("isp", *varying, *keys):
        if k in varying or (k in keys and k == "isp"):
            return k
    return varying[0] if varying else None


def _summary(rows, dmax_rows, *, methods, setting, criteria, path_key, colour) -> list:
    out = []
    words = []
    # the key numbers in words
    for m in methods:
        mr = [r for r in rows if r["method"] == m]
        sp, ar, ac = (_median([r.get(k) for r in mr]) for k in ("spearman", "abs_rel", "abs_rel_constant"))
        beats = [r for r in mr if math.isfinite(r.get("abs_rel", NAN)) and math.isfinite(r.get("abs_rel_constant", NAN))]
        n_better = sum(1 for r in beats if r["abs_rel"] < r["abs_rel_constant"])
        line = f"{_swatch(colour[m])}<b>{html.escape(m)}</b>: median Spearman {_f(sp)}, median AbsRel {_f(ar)}"
        if math.isfinite(ac):
            line += f" against {_f(ac)} for the constant baseline (the mean distance everywhere)"
            if beats and n_better == 0:
                line += "; <b>it does no better than the constant baseline in any case</b>"
            elif beats and (math.isfinite(ar) and ar >= ac):
                line += (f"; <b>it does no better than the constant baseline</b> in the median "
                         f"(better in {n_better} of {len(beats)} cases)")
            elif beats:
                line += f"; better than the baseline in {n_better} of {len(beats)} cases"
        per = []
        for c in dict.fromkeys(d["criterion"] for d in dmax_rows):
            ds = [d for d in dmax_rows if d["method"] == m and d.get("criterion") == c]
            crossed = [rf._num(d["d_max_m"]) for d in ds if math.isfinite(rf._num(d.get("d_max_m")))]
            nr = sum(1 for d in ds if d.get("outcome") == "not-reached")
            fe = sum(1 for d in ds if d.get("outcome") == "fails-everywhere")
            if not ds:
                continue
            t = (f"{min(crossed):.1f}-{max(crossed):.1f} m in {len(crossed)}" if crossed else "crossed in none")
            per.append(f"{html.escape(str(c))}: {t} of {len(ds)} settings"
                       + (f", not reached in {nr}" if nr else "") + (f", fails everywhere in {fe}" if fe else ""))
        if per:
            line += ". D_max by " + "; ".join(per)
        words.append(f"<li>{line}.</li>")
    out.append("<div class='key'><ul>" + "".join(words) + "</ul><p>" + html.escape(THESIS_CLAIM) + "</p></div>")
    # the one table: D_max per criterion x water type (columns) and method x pipeline (rows)
    if dmax_rows:
        from colorshift.validation.report.dmax_sections import constant_flags

        out.append(_dmax_summary_table(dmax_rows, setting=setting, criteria=criteria, path_key=path_key))
        out.append(constant_flags(dmax_rows, setting=setting))
    # the cases of a small sweep (the five thesis cases in the demo), each method beside the baseline
    cases = list(dict.fromkeys((r.get("depth_m"), r.get("range_m")) for r in rows))
    if rows and len(cases) <= 10:
        crow = []
        for dep, rng in cases:
            rr = [r for r in rows if (r.get("depth_m"), r.get("range_m")) == (dep, rng)]
            row = {"depth (m)": dep, "range (m)": rng, "path (m)": rr[0].get(path_key, NAN)}
            row["constant baseline AbsRel"] = _median([r.get("abs_rel_constant") for r in rr])
            for m in methods:
                mr = [r for r in rr if r["method"] == m]
                row[f"{m} Spearman"] = _median([r.get("spearman") for r in mr])
                row[f"{m} AbsRel"] = _median([r.get("abs_rel") for r in mr])
            crow.append(row)
        cols = ["depth (m)", "range (m)", "path (m)", *[f"{m} {k}" for m in methods for k in ("Spearman", "AbsRel")],
                "constant baseline AbsRel"]
        out.append(_table(crow, cols, table_id="cases",
                          caption=f"The {len(cases)} case(s) of this sweep (median over settings and noise "
                                  "realisations): Spearman with the true distance, AbsRel after alignment, and "
                                  "the AbsRel of the constant (no-information) baseline."))
    return out


def _direction(name: str) -> str:
    from colorshift.validation import dmax as dm

    try:
        return "&ge;" if dm.criterion(name).direction == "at_least" else "&le;"
    except InputError:
        return ""


def _dmax_summary_table(dmax_rows, *, setting, criteria, path_key) -> str:
    """``table#dmax-summary``: one row per method x other setting (the pipeline), one column per
    criterion x water type, each cell the D_max text (with its interval where dmax.csv has one)."""
    iv = rf.interval_columns(dmax_rows)
    crits = list(dict.fromkeys(d["criterion"] for d in dmax_rows))
    waters = list(dict.fromkeys(str(d.get("water", "")) for d in dmax_rows)) if "water" in setting else [""]
    other = [k for k in setting if k != "water"]
    cells: dict = {}
    for d in dmax_rows:
        key = (d["method"], *(str(d.get(k, "")) for k in other))
        cells.setdefault(key, {})[(d["criterion"], str(d.get("water", "")) if "water" in setting else "")] = \
            _dmax_text(d, iv)
    keys = sorted(cells, key=lambda k: tuple(str(x) for x in k))
    head1 = "".join(f"<th rowspan='2'>{html.escape(c)}</th>" for c in ["method", *other])
    head1 += "".join(f"<th colspan='{len(waters)}'>{html.escape(c)}"
                     + (f" ({_direction(c)} {criteria[c]:g})" if c in criteria else "") + "</th>" for c in crits)
    head2 = "".join(f"<th>{html.escape(w or 'D_max')}</th>" for _ in crits for w in waters)
    body = []
    for k in keys:
        tds = "".join(f"<td>{html.escape(str(x))}</td>" for x in k)
        tds += "".join(f"<td class='num'>{html.escape(cells[k].get((c, w), '-'))}</td>" for c in crits for w in waters)
        body.append(f"<tr>{tds}</tr>")
    cap = (f"D_max in m of total path ({path_key}) per criterion (threshold in brackets) and Jerlov water type; "
           "> x: not reached within the longest path run (a lower bound); < x: fails already at the "
           "shortest (an upper bound); a-b: crossed between those paths but not interpolable. "
           + (f"Intervals [{iv[0]}, {iv[1]}] from dmax.csv." if iv else
              "No interval was computed (dmax.csv has no interval columns): the value alone."))
    return (f"<div class='scroll'><table id='dmax-summary'><caption>{html.escape(cap)}</caption>"
            f"<tr>{head1}</tr><tr>{head2}</tr>{''.join(body)}</table></div>")


def _dmax_figures(dmax_rows, rows, *, setting, criteria, colour) -> list:
    if not dmax_rows:
        return []
    out = []
    iv = rf.interval_columns(dmax_rows)
    pk = _pipeline_key(setting, dmax_rows)
    methods = list(dict.fromkeys(d["method"] for d in dmax_rows))
    crits = list(dict.fromkeys(d["criterion"] for d in dmax_rows))
    has_water = any(d.get("water") for d in dmax_rows)
    bk = pk or "method"                       # the bars: one per pipeline (per method if none varies)
    per = methods if bk != "method" else [None]
    bc = colour if bk == "method" else rf.colours(str(d.get(bk, "")) for d in dmax_rows)
    for c in crits:
        out.append(f"<h3>D_max by {html.escape(c)}" + (f" (threshold {criteria[c]:g})" if c in criteria else "") + "</h3>")
        for m in per:
            tag = f", {m}" if m and len(methods) > 1 else ""
            if has_water and pk:
                out.append(_img(rf.dmax_matrix_figure(dmax_rows, criterion=c, row_key=pk, col_key="water", method=m),
                                f"D_max by {c}{tag} as a matrix: {pk} down, Jerlov water type across, the value "
                                "in each cell" + (" with its interval" if iv else "")))
            if has_water:
                out.append(_img(rf.dmax_bars_figure(dmax_rows, criterion=c, group_key="water", bar_key=bk,
                                                    bar_colours=bc, method=m),
                                f"D_max by {c}{tag}: bars per Jerlov water type, one per {bk}"
                                + (", with intervals" if iv else ", no interval computed")))
                out.append(_img(rf.boundary_figure(dmax_rows, rows, criterion=c, panel_key=pk, method=m),
                                f"working boundary by {c}{tag}: depth + range = D_max per water type, "
                                f"one panel per {pk or 'setting'}"))
    if not iv:
        out.append("<p class='note'>No interval was computed for D_max: each figure and table shows the "
                   "value alone.</p>")
    return out


def _f(x) -> str:
    return "&ndash;" if not (isinstance(x, float) and math.isfinite(x)) else f"{x:.3g}"


NAN = float("nan")


def write_report(results_dir, *, out=None, samples=None) -> Path:
    """Write ``report.html`` for the sweep in ``results_dir`` (``out`` overrides the path;
    ``samples`` lists ``.npz`` sample files, by default ``results_dir/samples/*.npz``)."""
    d = Path(results_dir)
    if not (d / "results.csv").exists():
        raise InputError(f"{d} has no results.csv: run the sweep first")
    info = read_json(d / "sweep.json") if (d / "sweep.json").exists() else {}
    rows = [_convert(r) for r in read_csv(d / "results.csv")]
    dmax_rows = [_convert(r) for r in read_csv(d / "dmax.csv")] if (d / "dmax.csv").exists() else []
    sample_paths = sorted((d / "samples").glob("*.npz")) if samples is None else [Path(p) for p in samples]
    loaded = [rf.load_sample(p) for p in sample_paths]
    order = {r["case_id"]: r["case_index"] for r in rows}
    loaded.sort(key=lambda s: order.get(s.case_id, math.inf))
    methods = list(dict.fromkeys(r["method"] for r in rows))
    colour = rf.colours(methods)          # one colour per method across the whole report
    relative_truth = str(info.get("relative_truth", "range"))
    axes = info.get("grid_axes") or [k for k in ("water", "isp", "filter", "camera")
                                     if k in (rows[0] if rows else {})]
    setting = [k for k in (info.get("dmax_setting") or axes + ["method"]) if k != "method"]
    panel_keys = [k for k in setting if k != "water"]
    criteria = {c[0]: c[1] for c in info.get("dmax_criteria", [])}
    path_key = _path_key(info, rows)
    aggregate, fit = str(info.get("dmax_aggregate", "median")), str(info.get("dmax_fit", "isotonic"))

    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>colorshift validation: "
             f"{html.escape(str(info.get('name', d.name)))}</title><style>{CSS}</style></head><body>",
             f"<h1>colorshift validation report: {html.escape(str(info.get('name', d.name)))}</h1>"]
    sec = dict(SECTIONS)

    def h2(key):
        parts.append(f"<h2 id='{key}'>{html.escape(sec[key])}</h2>")

    # summary: the key numbers in words and one table, before any figure
    h2("summary")
    parts.extend(_summary(rows, dmax_rows, methods=methods, setting=setting, criteria=criteria,
                          path_key=path_key, colour=colour))
    # what was run
    h2("about")
    n_err = sum(1 for r in rows if r.get("status") != "ok")
    parts.append("<p>" + html.escape(str(info.get("description", ""))) + "</p><ul>"
                 f"<li>{info.get('n_cases', len({r['case_id'] for r in rows}))} cases"
                 + (f" + {n_ref} added by refining D_max" if (n_ref := len({r['case_id'] for r in rows
                                                                       if str(r.get('refined')).lower() == 'true'})) else "")
                 + f" x {len(methods)} "
                 f"method(s): {html.escape(', '.join(methods))}; {len(rows)} result rows, {n_err} without "
                 "metrics (see their status)</li>"
                 f"<li>runner: {html.escape(str(info.get('runner', '?')))} (fast = the analytic model: "
                 "direct light only, no backscatter, light attenuated by c = a + b, which holds within "
                 "5 % only in pure water, Jerlov I and IA at these depths, IB in the top metre, and not "
                 "in II-9C, whose light at depth is mostly scattered: there its numbers describe the "
                 "unscattered beam, not that water; README, 'Where the analytic model holds'); "
                 "estimator backend: "
                 f"{html.escape(str(info.get('backend', '?')))}</li>"
                 f"<li>grid axes: {html.escape(', '.join(axes))}; noise realisations per case: "
                 f"{info.get('noise_realisations', '?')}; relative maps judged against true "
                 f"{html.escape(str(info.get('relative_truth', 'range')))} after a signed least-squares "
                 "scale and shift</li></ul>"
                 "<p class='note'>AbsRel, SqRel, RMSE, RMSE(log), delta_k as in Eigen et al. (2014), "
                 "arXiv:1406.2283; Spearman and Pearson on sense-corrected raw values before alignment "
                 "(negative = ranks distance backwards). Range resolution: sigma of the estimate over "
                 "noise realisations divided by |d estimate / d range| at fixed depth (m). depth_plus_range_m = "
                 "camera depth + range, the thesis's total path (the maps' path is sun path + range). abs_rel_constant: AbsRel of predicting "
                 "the mean distance everywhere (a method must beat it to carry information).</p>")

    # sign check
    h2("sign-check")
    any_back = False
    for m in methods:
        mr = [r for r in rows if r["method"] == m and math.isfinite(r.get("spearman", float("nan")))]
        back = [r for r in mr if r["spearman"] < 0]
        if back:
            any_back = True
            worst = min(back, key=lambda r: r["spearman"])
            parts.append(f"<p class='warn'><b>{html.escape(m)} ranks distance backwards</b> in "
                         f"{len(back)} of {len(mr)} cases (Spearman &lt; 0 with its declared sense); "
                         f"worst {worst['spearman']:.3f} at {html.escape(rf._setting_label(worst, setting))}, "
                         f"depth {worst['depth_m']:g} m, range {worst['range_m']:g} m.</p>")
        elif mr:
            parts.append(f"<p class='ok'>{html.escape(m)}: Spearman &gt;= 0 in all {len(mr)} cases "
                         "with a value.</p>")
        else:
            parts.append(f"<p class='warn'>{html.escape(m)}: no case produced a rank correlation.</p>")
    if not any_back:
        parts.append("<p class='note'>No method ranks distance backwards in any case.</p>")

    # dmax
    h2("dmax")
    parts.append(f"<p>{html.escape(THESIS_CLAIM)} Criteria: "
                 + html.escape(", ".join(f"{k} (threshold {v:g})" for k, v in criteria.items()) or "see table")
                 + f"; paths from column {html.escape(path_key)}; cases at one path combined by "
                 f"{html.escape(str(info.get('dmax_aggregate', 'median')))}, then a "
                 f"{html.escape(str(info.get('dmax_fit', 'isotonic')))} fit in path (isotonic: the "
                 "metric is not allowed to improve with path; n_fail_below counts raw violations)."
                 "</p>")
    parts.extend(_dmax_figures(dmax_rows, rows, setting=setting, criteria=criteria, colour=colour))
    from colorshift.validation.report.dmax_sections import boundary_section

    parts.extend(boundary_section(d, setting=setting))
    if dmax_rows:
        iv = rf.interval_columns(dmax_rows)
        parts.append("<details><summary>Every row of dmax.csv</summary>"
                     + _table(dmax_rows, [*setting, "method", "criterion", "threshold", "outcome", "d_max_m",
                                          *(iv or ()), "path_pass_m", "path_fail_m", "n_fail_below",
                                          *(["vs_constant"] if "vs_constant" in dmax_rows[0] else []), "note"],
                              caption="" if iv else "No interval was computed for D_max (dmax.csv has no "
                                                    "interval columns): the value alone.")
                     + "</details>")
    else:
        parts.append("<p class='note'>no dmax.csv</p>")

    # samples
    h2("pair")
    if not loaded:
        parts.append("<p class='note'>No sample case was saved (see [report] in the sweep spec).</p>")
    for s in loaded:
        parts.append(f"<h3>{html.escape(s.title)}</h3>"
                     + _img(rf.pair_figure(s), f"image pair, {s.title}: unfiltered, filtered and the red "
                            "difference")
                     + _img(rf.truth_figure(s), f"ground truth, {s.title}: range, path, depth (m) and object ids"))
    h2("maps")
    for s in loaded:
        parts.append(f"<h3>{html.escape(s.title)}</h3>" + _img(rf.maps_figure(s, colour, relative_truth),
                                                                  f"method maps, {s.title}: per method its map, the "
                                                                  "prediction in m beside the ground truth, and the "
                                                                  "error map; grey = masked pixels"))
    if not loaded:
        parts.append("<p class='note'>No sample case.</p>")
    h2("meshes")
    for s in loaded:
        parts.append(f"<h3>{html.escape(s.title)}</h3>" + _img(rf.meshes_figure(s), f"3-D meshes, {s.title}: true "
                                                                    "nearness and each method's map as height"))
    if not loaded:
        parts.append("<p class='note'>No sample case.</p>")

    # heat maps
    h2("heatmaps")
    for m in methods:
        parts.append(f"<h3>{html.escape(m)}</h3>")
        parts.append(_img(rf.heatmap_figure(rows, method=m, metric="spearman", panel_keys=panel_keys,
                                            cmap="RdBu", vmin=-1, vmax=1),
                          f"{m}: Spearman over camera depth x range, one panel per water type and setting"))
        parts.append(_img(rf.heatmap_figure(rows, method=m, metric="abs_rel", panel_keys=panel_keys,
                                            cmap="magma_r", vmin=0),
                          f"{m}: AbsRel over camera depth x range, one panel per water type and setting"))

    # error vs path
    h2("error-vs-path")
    for m in methods:
        parts.append(f"<h3>{html.escape(m)}</h3>")
        parts.append(_img(rf.path_figure(rows, dmax_rows, method=m, metric="spearman", criterion="spearman",
                                         panel_keys=panel_keys, path_key=path_key, aggregate=aggregate, fit=fit, method_colour=colour[m],
                                         threshold=criteria.get("spearman")), f"{m} spearman vs path"))
        parts.append(_img(rf.path_figure(rows, dmax_rows, method=m, metric="resolution_m",
                                         criterion="resolution", panel_keys=panel_keys, log=True,
                                         path_key=path_key, aggregate=aggregate, fit=fit, method_colour=colour[m], threshold=criteria.get("resolution")),
                          f"{m} resolution vs path"))
        if "spearman_within" in criteria:
            parts.append(_img(rf.path_figure(rows, dmax_rows, method=m, metric="spearman_within",
                                             criterion="spearman_within", panel_keys=panel_keys,
                                             path_key=path_key, aggregate=aggregate, fit=fit, method_colour=colour[m], threshold=criteria.get("spearman_within")),
                              f"{m} within-material spearman vs path"))
        if "resolution_block" in criteria:
            parts.append(_img(rf.path_figure(rows, dmax_rows, method=m, metric="resolution_block_m",
                                             criterion="resolution_block", panel_keys=panel_keys, log=True,
                                             path_key=path_key, aggregate=aggregate, fit=fit, method_colour=colour[m], threshold=criteria.get("resolution_block")),
                              f"{m} object (block) resolution vs path"))

    # channels
    h2("channels")
    any_channels = False
    for s in loaded:
        for m in s.methods:
            fig = rf.channels_figure(s, m)
            if fig:
                any_channels = True
                parts.append(f"<h3>{html.escape(m)}, {html.escape(s.title)}</h3>" + _img(fig, "channels"))
    for m in methods:
        fig = rf.channel_path_figure(rows, method=m, path_key=path_key)
        if fig:
            any_channels = True
            parts.append(_img(fig, f"{m} per-channel Spearman vs path"))
    if not any_channels:
        parts.append("<p class='note'>No method returned per-channel maps.</p>")

    # results
    h2("results")
    groups: dict = {}
    for r in rows:
        groups.setdefault((r["method"], rf._setting_label(r, setting)), []).append(r)
    summary = []
    for (m, label), g in groups.items():
        summary.append({"method": m, "setting": label, "cases": len(g),
                        "without metrics": sum(1 for r in g if r.get("status") != "ok"),
                        "median spearman": _median([r.get("spearman") for r in g]),
                        "median spearman_path": _median([r.get("spearman_path") for r in g]),
                        "median spearman_within": _median([r.get("spearman_within") for r in g]),
                        "median abs_rel": _median([r.get("abs_rel") for r in g]),
                        "median abs_rel_constant": _median([r.get("abs_rel_constant") for r in g]),
                        "median resolution_m": _median([r.get("resolution_m") for r in g])})
    parts.append(_table(summary, list(summary[0]) if summary else ["method"]))
    parts.append("<p class='note'>Full per-case numbers: results.csv and dmax.csv beside this file.</p>")
    parts.append("</body></html>\n")
    target = Path(out) if out is not None else d / "report.html"
    atomic_write_text(target, "\n".join(parts))
    os.chmod(target, 0o666 & ~_umask())     # a page to share: readable as the umask allows, not 0600
    return target
