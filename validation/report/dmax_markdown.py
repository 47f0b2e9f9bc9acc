"""D_max tables in Markdown, as the README shows them, from a sweep's ``dmax.csv``.

    python -m colorshift.validation.report.dmax_markdown OUT [--criterion resolution_block]
        [--columns water] [--rows isp,method]

One cell per (row keys, column key): ``d [lo, hi]`` (D_max in m and its interval, ``dmax.csv``'s
``d_max_m``, ``d_max_lo_m``, ``d_max_hi_m``), ``>P`` where the criterion holds over the whole
sweep (P: its longest path), ``<P`` where it fails at every path (P: its shortest), ``a-b`` for a
crossing that cannot be interpolated. The last column names the columns in which
``dmax.csv``'s ``vs_constant`` says the method is no better than the constant predictor (its
words: by AbsRel, or failing the criterion wherever the constant fails it). Nothing is computed
here: the numbers are the file's.
"""

from __future__ import annotations

import math
from pathlib import Path

from colorshift.errors import InputError


def _num(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def cell(row: dict) -> str:
    """The text of one D_max (module docstring)."""
    outcome = row.get("outcome", "")
    d, lo, hi = _num(row.get("d_max_m")), _num(row.get("d_max_lo_m")), _num(row.get("d_max_hi_m"))
    if outcome == "crossed" and math.isfinite(d):
        text = f"{d:.1f} [{lo:.1f}, {hi:.1f}]" if math.isfinite(lo) and math.isfinite(hi) else f"{d:.1f}"
    elif outcome == "not-reached":
        text = f">{_num(row.get('path_max_m')):g}"
    elif outcome == "fails-everywhere":
        text = f"<{_num(row.get('path_min_m')):g}"
    elif outcome == "crossed-not-interpolable":
        text = f"{_num(row.get('path_pass_m')):g}-{_num(row.get('path_fail_m')):g}"
    else:
        text = "no data"
    return text


def _no_better(row: dict) -> bool:
    return str(row.get("vs_constant", "")).startswith("no better than the constant")


def table(rows: list[dict], *, criterion: str, columns: str = "water", row_keys=("isp", "method")) -> str:
    """A Markdown table of :func:`cell` for ``criterion``: one line per distinct ``row_keys``."""
    rows = [r for r in rows if r.get("criterion") == criterion]
    if not rows:
        raise InputError(f"no D_max rows for criterion {criterion!r} in dmax.csv")
    for k in (columns, *row_keys):
        if k not in rows[0]:
            raise InputError(f"dmax.csv has no column {k!r}; it has: {', '.join(rows[0])}")
    cols = list(dict.fromkeys(r[columns] for r in rows))
    lines = list(dict.fromkeys(tuple(r[k] for k in row_keys) for r in rows))
    by = {(tuple(r[k] for k in row_keys), r[columns]): r for r in rows}
    out = ["| " + " | ".join(row_keys) + " | " + " | ".join(cols) + " | compared with the constant predictor |",
           "|" + "---|" * (len(row_keys) + len(cols) + 1)]
    for key in lines:
        worse = [c for c in cols if (key, c) in by and _no_better(by[(key, c)])]
        if "constant" in key:
            flag = "the constant itself"
        elif not worse:
            flag = "better"
        else:
            flag = "**no better than the constant predictor** in " + (
                "every column" if len(worse) == len(cols) else ", ".join(worse))
        out.append("| " + " | ".join(key) + " | "
                   + " | ".join(cell(by[(key, c)]) if (key, c) in by else "" for c in cols) + f" | {flag} |")
    return "\n".join(out)


def read(folder) -> list[dict]:
    path = Path(folder) / "dmax.csv" if Path(folder).is_dir() else Path(folder)
    if not path.is_file():
        raise InputError(f"no dmax.csv at {path}: give a sweep's output folder or its dmax.csv")
    from colorshift.files import read_csv

    return read_csv(path)


def main(argv=None) -> int:
    import argparse
    import sys

    ap = argparse.ArgumentParser(prog="python -m colorshift.validation.report.dmax_markdown",
                                 description=__doc__.split("\n")[0])
    ap.add_argument("out", help="a sweep's output folder (or its dmax.csv)")
    ap.add_argument("--criterion", default="resolution_block")
    ap.add_argument("--columns", default="water", help="the dmax.csv column across (default water)")
    ap.add_argument("--rows", default="isp,method", help="comma-separated dmax.csv columns down")
    a = ap.parse_args(argv)
    try:
        print(table(read(a.out), criterion=a.criterion, columns=a.columns, row_keys=tuple(a.rows.split(","))))
    except InputError as e:
        print(f"dmax_markdown: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
