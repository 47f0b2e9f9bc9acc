"""The committed regression reference: metrics of fixed cases and seeds, and the check.

A sweep spec with ``reference = "PATH.json"`` (relative to the spec) has a reference: for every
case x method the metrics of :data:`CHECKED` as they were when the reference was last written
(``colorshift validate SPEC --update-reference``). :func:`compare` reruns nothing; it compares a
finished run's rows with the reference within the tolerances of :data:`TOLERANCES`, so that a
change of any estimator (or of the simulator under it) that moves a metric beyond them is seen
by ``make test`` and has to be accepted by rewriting the reference, in the same commit.

Everything in these sweeps is seeded, so on one machine a rerun reproduces the reference
exactly; the tolerances allow for floating-point differences between platforms and library
versions, not for changes of behaviour.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from colorshift.errors import InputError

from colorshift.files import atomic_write_json

SCHEMA = "colorshift.reference/1"
#: metric -> (absolute tolerance, relative tolerance); a value passes if within either.
TOLERANCES = {
    "spearman": (0.01, 0.0),
    "spearman_within": (0.01, 0.0),
    "pearson": (0.01, 0.0),
    "abs_rel": (0.002, 0.02),
    "rmse": (0.002, 0.02),
    "delta1": (0.01, 0.0),
    "resolution_m": (0.01, 0.03),
    "coverage": (0.005, 0.0),
}
CHECKED = tuple(TOLERANCES)


def _key(row) -> str:
    return f"{row['case_id']}/{row['method']}"


def snapshot(rows) -> dict:
    """The reference document for a run's rows."""
    entries = {}
    for r in rows:
        entries[_key(r)] = {"case_index": int(r["case_index"]), "method": r["method"],
                            "status": r["status"],
                            "metrics": {m: (None if r.get(m) is None or not math.isfinite(float(r[m]))
                                            else float(r[m])) for m in CHECKED if m in r}}
    return {"schema": SCHEMA, "tolerances": {k: list(v) for k, v in TOLERANCES.items()}, "entries": entries}


def write(path, rows) -> Path:
    return atomic_write_json(Path(path), snapshot(rows))


def load(path) -> dict:
    p = Path(path)
    try:
        doc = json.loads(p.read_text())
    except FileNotFoundError:
        raise InputError(f"reference {p} does not exist; create it with --update-reference") from None
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read reference {p}: {exc}") from None
    if doc.get("schema") != SCHEMA:
        raise InputError(f"reference {p} is not a {SCHEMA} file")
    return doc


def compare(rows, reference: dict) -> list[str]:
    """Every difference between a run and the reference, as one line each (empty: all within)."""
    problems = []
    entries = reference["entries"]
    seen = set()
    for r in rows:
        k = _key(r)
        seen.add(k)
        ref = entries.get(k)
        if ref is None:
            problems.append(f"case {r['case_index']} / {r['method']}: not in the reference")
            continue
        if ref["status"] != r["status"]:
            problems.append(f"case {r['case_index']} / {r['method']}: status {r['status']!r}, "
                            f"reference {ref['status']!r}")
        for m, want in ref["metrics"].items():
            got = r.get(m)
            got = None if got is None or not math.isfinite(float(got)) else float(got)
            if want is None or got is None:
                if (want is None) != (got is None):
                    problems.append(f"case {r['case_index']} / {r['method']}: {m} = {got}, reference {want}")
                continue
            atol, rtol = TOLERANCES.get(m, (0.0, 0.0))
            if abs(got - want) > max(atol, rtol * abs(want)):
                problems.append(f"case {r['case_index']} / {r['method']}: {m} = {got:.6g}, reference "
                                f"{want:.6g} (tolerance {max(atol, rtol * abs(want)):.3g})")
    for k in sorted(set(entries) - seen):
        problems.append(f"{k}: in the reference but not in the run")
    return problems
