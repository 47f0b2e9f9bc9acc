"""``report.html``: one self-contained page (figures inlined as base64 PNG, no external assets,
no scripts) from a sweep's results directory.

Sections (each an ``<h2>`` with the ``id`` given):

``summary``        what was run, and how to read the numbers
``sign-check``     every method that ranks distance backwards (Spearman < 0), said in words
``dmax``           ``dmax.csv`` with each outcome spelled out, next to the thesis's claim
``pair``           the image pair, the difference image and the ground truth of each sample case
``maps``           each method's primary map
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
from pathlib import Path

from colorshift.errors import InputError

from colorshift.validation.report import figures as rf
from colorshift.files import atomic_write_text, read_csv, read_json

SECTIONS = (("summary", "Summary"), ("sign-check", "Sign check: does any method rank distance backwards?"),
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
                   "metric_pass", "metric_fail", "threshold", "path_min_m", "path_max_m", "case_index"}

THESIS_CLAIM = ("The thesis (Jones 2017, ch. IV) places the local limit D_max,l between 10.3 and "
                "13.3 m of total path (depth + range) for clear Oahu water and an 8-bit GoPro; "
                "it had no ground truth.")

CSS = """
body{font-family:sans-serif;margin:1.5em;max-width:1400px;color:#222}
h1{font-size:1.5em}h2{font-size:1.2em;border-bottom:1px solid #ccc;margin-top:2em}
table{border-collapse:collapse;font-size:0.8em;margin:0.5em 0}
td,th{border:1px solid #ccc;padding:2px 6px;text-align:left}th{background:#f0f0f0}
.warn{background:#fff0f0;border-left:4px solid #c00;padding:0.4em 0.8em}
.ok{background:#f0fff0;border-left:4px solid #080;padding:0.4em 0.8em}
.note{color:#555;font-size:0.85em}img{max-width:100%}
"""


def _convert(row: dict) -> dict:
    out = {}
    for k, v in row.items():
        if k in NUMERIC_COLUMNS or k.startswith("spearman_map_"):
            out[k] = rf._num(v) if v != "" else float("nan")
        else:
            out[k] = v
    return out


def _img(data: bytes | None, alt: str) -> str:
    if not data:
        return f"<p class='note'>({html.escape(alt)}: nothing to plot)</p>"
    return (f"<img alt=\"{html.escape(alt)}\" "
            f"src=\"data:image/png;base64,{base64.b64encode(data).decode('ascii')}\">")


def _table(rows: list, columns: list) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = []
    for r in rows:
        cells = []
        for c in columns:
            v = r.get(c, "")
            if isinstance(v, float):
                v = "nan" if math.isnan(v) else f"{v:.4g}"
            cells.append(f"<td>{html.escape(str(v))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


def _median(vals):
    v = sorted(x for x in vals if isinstance(x, float) and math.isfinite(x))
    if not v:
        return float("nan")
    n = len(v)
    return v[n // 2] if n % 2 else (v[n // 2 - 1] + v[n // 2]) / 2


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
    axes = info.get("grid_axes") or [k for k in ("water", "isp", "filter", "camera")
                                     if k in (rows[0] if rows else {})]
    setting = [k for k in (info.get("dmax_setting") or axes + ["method"]) if k != "method"]
    panel_keys = [k for k in setting if k != "water"]
    criteria = {c[0]: c[1] for c in info.get("dmax_criteria", [])}
    path_key = info.get("dmax_path", "depth_plus_range_m")

    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>colorshift validation: "
             f"{html.escape(str(info.get('name', d.name)))}</title><style>{CSS}</style></head><body>",
             f"<h1>colorshift validation report: {html.escape(str(info.get('name', d.name)))}</h1>"]
    sec = dict(SECTIONS)

    def h2(key):
        parts.append(f"<h2 id='{key}'>{html.escape(sec[key])}</h2>")

    # summary
    h2("summary")
    n_err = sum(1 for r in rows if r.get("status") != "ok")
    parts.append("<p>" + html.escape(str(info.get("description", ""))) + "</p><ul>"
                 f"<li>{info.get('n_cases', len({r['case_id'] for r in rows}))} cases x {len(methods)} "
                 f"method(s): {html.escape(', '.join(methods))}; {len(rows)} result rows, {n_err} without "
                 "metrics (see their status)</li>"
                 f"<li>runner: {html.escape(str(info.get('runner', '?')))} (fast = the analytic model: "
                 "direct light only, no backscatter); estimator backend: "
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
    if dmax_rows:
        parts.append(_table(dmax_rows, [*setting, "method", "criterion", "threshold", "outcome", "d_max_m",
                                        "path_pass_m", "path_fail_m", "n_fail_below", "note"]))
    else:
        parts.append("<p class='note'>no dmax.csv</p>")

    # samples
    h2("pair")
    if not loaded:
        parts.append("<p class='note'>No sample case was saved (see [report] in the sweep spec).</p>")
    for s in loaded:
        parts.append(f"<h3>{html.escape(s.title)}</h3>" + _img(rf.pair_figure(s), "image pair")
                     + _img(rf.truth_figure(s), "ground truth"))
    h2("maps")
    for s in loaded:
        parts.append(f"<h3>{html.escape(s.title)}</h3>" + _img(rf.maps_figure(s), "method maps"))
    if not loaded:
        parts.append("<p class='note'>No sample case.</p>")
    h2("meshes")
    for s in loaded:
        parts.append(f"<h3>{html.escape(s.title)}</h3>" + _img(rf.meshes_figure(s), "3-D meshes"))
    if not loaded:
        parts.append("<p class='note'>No sample case.</p>")

    # heat maps
    h2("heatmaps")
    for m in methods:
        parts.append(f"<h3>{html.escape(m)}</h3>")
        parts.append(_img(rf.heatmap_figure(rows, method=m, metric="spearman", panel_keys=panel_keys,
                                            cmap="RdYlGn", vmin=-1, vmax=1), f"{m} spearman heat map"))
        parts.append(_img(rf.heatmap_figure(rows, method=m, metric="abs_rel", panel_keys=panel_keys,
                                            cmap="magma_r", vmin=0), f"{m} abs_rel heat map"))

    # error vs path
    h2("error-vs-path")
    for m in methods:
        parts.append(f"<h3>{html.escape(m)}</h3>")
        parts.append(_img(rf.path_figure(rows, dmax_rows, method=m, metric="spearman", criterion="spearman",
                                         panel_keys=panel_keys, path_key=path_key,
                                         threshold=criteria.get("spearman")), f"{m} spearman vs path"))
        parts.append(_img(rf.path_figure(rows, dmax_rows, method=m, metric="resolution_m",
                                         criterion="resolution", panel_keys=panel_keys, log=True,
                                         path_key=path_key, threshold=criteria.get("resolution")),
                          f"{m} resolution vs path"))
        if "spearman_within" in criteria:
            parts.append(_img(rf.path_figure(rows, dmax_rows, method=m, metric="spearman_within",
                                             criterion="spearman_within", panel_keys=panel_keys,
                                             path_key=path_key, threshold=criteria.get("spearman_within")),
                              f"{m} within-material spearman vs path"))
        if "resolution_block" in criteria:
            parts.append(_img(rf.path_figure(rows, dmax_rows, method=m, metric="resolution_block_m",
                                             criterion="resolution_block", panel_keys=panel_keys, log=True,
                                             path_key=path_key, threshold=criteria.get("resolution_block")),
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
    return atomic_write_text(target, "\n".join(parts))
