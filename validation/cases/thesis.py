"""The thesis's five dive cases: what the thesis said about each, and our measured table.

J. A. Jones (2017), ch. IV.B: five image pairs near Oahu, each depth / range (m) with the total
path depth + range that the thesis reasons with. The verdicts below paraphrase its text (figure
numbers given) so the table can put the thesis's reading beside our measurements.
"""

from __future__ import annotations

import math

#: (depth_m, range_m) -> (figures, the thesis's verdict)
VERDICTS = {
    (8.3, 2.0): ("Figs. 5-10", "10.3 m, near D_max,t: coral and raised ridges resolved; 'good resolution'"),
    (8.3, 5.0): ("Figs. 11-16", "13.3 m: 'significantly less resolution'; features visible but less prominent"),
    (10.0, 2.0): ("Figs. 17-21", "12.0 m: outline visible, 'not as much depth' as 8.3 / 2.0"),
    (5.0, 2.0): ("Figs. 22-26", "7.0 m: 'good contrast', better than 8.3 / 2.0; sand false return"),
    (5.0, 8.3): ("Figs. 27-30", "13.3 m: 'outside D_max,l'; coral lost, red line appears nearest"),
}


def verdict(depth_m: float, range_m: float):
    return VERDICTS.get((round(float(depth_m), 1), round(float(range_m), 1)))


def is_thesis_sweep(rows) -> bool:
    cases = {(round(float(r["depth_m"]), 1), round(float(r["range_m"]), 1)) for r in rows}
    return bool(rows) and cases <= set(VERDICTS)


def _fmt(x, nd=2):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return "-"
    return "-" if not math.isfinite(v) else f"{v:.{nd}f}"


CHANNEL_MAPS = {"thesis": ("red", "green", "blue", "rgb"),
                "beer-lambert": ("path_red_m", "path_green_m", "path_blue_m", "path_m"),
                "absolute": ("range_m",)}


MAP_LABELS = {"path_red_m": "red", "path_green_m": "green", "path_blue_m": "blue", "path_m": "fused",
              "range_m": "range"}


def table(rows) -> str:
    """A plain-text table: one line per case x method, with Spearman per channel map."""
    lines = [f"{'depth':>5} {'range':>5} {'path':>5}  {'method':<12} {'status':<6} {'rho':>6} "
             f"{'rho_in':>6} {'AbsRel':>6} {'res_m':>6}  per-map rho (sign-corrected)      thesis said"]
    order = sorted(rows, key=lambda r: (float(r["depth_m"]) + float(r["range_m"]), float(r["depth_m"]), r["method"]))
    last = None
    for r in order:
        key = (float(r["depth_m"]), float(r["range_m"]))
        v = verdict(*key)
        maps = "  ".join(f"{MAP_LABELS.get(m, m)}={_fmt(r.get('spearman_map_' + m))}"
                         for m in CHANNEL_MAPS.get(r["method"], ()) if ("spearman_map_" + m) in r)
        said = f"{v[0]}: {v[1]}" if (v and key != last) else ""
        last = key
        status = "ok" if r.get("status") == "ok" else "error"
        lines.append(f"{key[0]:>5.1f} {key[1]:>5.1f} {sum(key):>5.1f}  {r['method']:<12} {status:<6} "
                     f"{_fmt(r.get('spearman')):>6} {_fmt(r.get('spearman_within')):>6} "
                     f"{_fmt(r.get('abs_rel')):>6} {_fmt(r.get('resolution_m')):>6}  {maps:<34} {said}")
    return "\n".join(lines)
