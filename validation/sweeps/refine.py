"""Refining D_max: new cases placed where a criterion crosses, evaluated on the fly.

With ``[dmax] refine_steps = N`` (N > 0) the sweep, once its grid is done, runs up to N rounds
of bisection (:func:`colorshift.validation.dmax_ci.next_point`). In each round, for every D_max
setting (``[dmax] setting``, methods included) and every criterion of ``refine_criteria``:

* **along the path** (``depth_plus_range_m``): where the criterion crosses between the cases at
  paths p_pass and p_fail, a new case is placed half-way between the two cases in (depth,
  range), so at path (p_pass + p_fail) / 2, with the other keys of the p_pass case;
* **along range at each camera depth** (``[dmax] boundary = true``): where the criterion crosses
  between two ranges at one grid depth, a new case at that depth half-way in range
  (:mod:`colorshift.validation.boundary` reads these).

The round's new points (the same point asked for by several methods or criteria is run once)
are cases like the grid's: a checked scene, a content id and seed (:mod:`.grid`), every method
on it, a case file in ``cases/`` (so a rerun resumes them too); their result rows carry
``refined = true`` and ``refine_round`` (1, 2, ...; 0 for the grid). Depth and range are rounded to 1 mm. A bracket narrower than 0.1 m is not
split further. Rendered sweeps refine the same way, at the cost of a render per new case, so
keep N small there.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Callable

from colorshift.validation import dmax_ci
from colorshift.validation.dmax import CRITERIA
from colorshift.validation.sweeps.grid import Case, build_case
from colorshift.validation.sweeps.spec import SweepSpec

MIN_STEP_M = 0.05     # half the narrowest bracket that is still split


def grid_givens(spec: SweepSpec, cases: list[Case]) -> dict:
    """case id -> the given keys of each grid case (``[case]`` and the grid point), in the order
    :func:`colorshift.validation.sweeps.grid.expand` built them."""
    axes = list(spec.grid)
    combos = itertools.product(*(spec.grid[a] for a in axes))
    return {c.case_id: {**spec.case, **dict(zip(axes, combo))} for c, combo in zip(cases, combos)}


def _float(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return float("nan")


def _requests(spec: SweepSpec, rows: list, givens: dict) -> list[dict]:
    """The new points of one round: given-key dicts (depth and range set), not yet deduplicated."""
    keys = spec.dmax_setting
    groups: dict = {}
    for r in rows:
        groups.setdefault(tuple(str(r.get(k)) for k in keys), []).append(r)
    out = []
    kw = dict(aggregate=spec.dmax_aggregate, fit=spec.dmax_fit, min_step_m=MIN_STEP_M)
    thresholds = dict(spec.dmax_criteria)
    for group in groups.values():
        for name in spec.dmax_refine_criteria:
            metric = CRITERIA[name].metric
            vals = [_float(r.get(metric)) for r in group]
            paths = [_float(r.get("depth_plus_range_m")) for r in group]
            nxt = dmax_ci.next_point(paths, vals, criterion_name=name, threshold=thresholds[name], **kw)
            if nxt is not None:
                res = dmax_ci.d_max(paths, vals, criterion_name=name, threshold=thresholds[name],
                                    aggregate=spec.dmax_aggregate, fit=spec.dmax_fit)
                a = _at(group, "depth_plus_range_m", res.path_pass_m)
                b = _at(group, "depth_plus_range_m", res.path_fail_m)
                if a is not None and b is not None:
                    g = dict(givens[a["case_id"]])
                    g["depth_m"] = 0.5 * (_float(a["depth_m"]) + _float(b["depth_m"]))
                    g["range_m"] = 0.5 * (_float(a["range_m"]) + _float(b["range_m"]))
                    out.append(g)
            if not spec.dmax_boundary:
                continue
            for depth in sorted({_float(v) for v in spec.grid["depth_m"]}):
                at = [r for r in group if abs(_float(r.get("depth_m")) - depth) < 1e-9]
                rng = [_float(r.get("range_m")) for r in at]
                nxt = dmax_ci.next_point(rng, [_float(r.get(metric)) for r in at], criterion_name=name,
                                         threshold=thresholds[name], **kw)
                if nxt is not None:
                    g = dict(givens[at[0]["case_id"]])
                    g["range_m"] = nxt
                    out.append(g)
    return out


def _at(group: list, key: str, value: float):
    hits = [r for r in group if abs(_float(r.get(key)) - value) < 1e-6]
    return min(hits, key=lambda r: int(r["case_index"])) if hits else None


def refine(spec: SweepSpec, cases: list[Case], done: dict, compute: Callable, *,
           progress: Callable | None = None, max_new: int | None = None) -> list[Case]:
    """Run the refinement rounds (module docstring). ``done``: case id -> result rows of every
    finished case (grid and refined; updated); ``compute(case)`` runs one case (or reuses its
    case file) and returns its rows; at most ``max_new`` cases are made (None: no limit); ``compute(case, round)``, round 1, 2, ... (the rows'
    ``refine_round``; grid cases have 0). Returns the refined cases in the order they were made."""
    if spec.dmax_refine_steps <= 0:
        return []
    givens = grid_givens(spec, cases)
    extra: list[Case] = []
    files: dict = {}
    known = {c.case_id for c in cases}
    for round_ in range(1, spec.dmax_refine_steps + 1):
        rows = [r for c in [*cases, *extra] if c.case_id in done for r in done[c.case_id]]
        new: dict = {}
        for g in _requests(spec, rows, givens):
            g["depth_m"], g["range_m"] = round(float(g["depth_m"]), 3), round(float(g["range_m"]), 3)
            new.setdefault(json.dumps(g, sort_keys=True, default=str), g)
        todo = []
        for g in new.values():
            c = build_case(spec, len(cases) + len(extra) + len(todo), g, files)
            if c.case_id not in known:
                known.add(c.case_id)
                givens[c.case_id] = g
                todo.append(c)
        if max_new is not None:
            todo = todo[:max(0, int(max_new) - len(extra))]
        if not todo:
            break
        if progress is not None:
            progress(len(todo))
        for c in todo:
            done[c.case_id] = compute(c, round_)
            extra.append(c)
    return extra
