"""Running a sweep: the loop over cases, resume, samples, results.csv, dmax.csv and the report."""

from __future__ import annotations

import hashlib
import io
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from colorshift.errors import check_choice

from colorshift.validation import dmax as dmax_mod
from colorshift.validation.metrics import METRIC_KEYS
from colorshift.files import (_json_safe, atomic_write_bytes, atomic_write_csv, atomic_write_json, claim_run_folder,
                              read_json, restore_value)
from colorshift.validation.sweeps.backend import EstimatorBackend, default_backend
from colorshift.validation.sweeps.evaluate import case_columns, evaluate_method
from colorshift.validation.sweeps.grid import Case, expand
from colorshift.validation.sweeps.runners import CaseData, runner_for
from colorshift.validation.sweeps.spec import CASE_KEYS, PATH_AXES, SweepSpec, load_spec

@dataclass(frozen=True)
class SweepResult:
    out_dir: Path
    results_csv: Path
    dmax_csv: Path
    report_html: Path | None
    n_cases: int
    n_computed: int
    n_resumed: int
    n_errors: int
    rows: tuple
    dmax_rows: tuple


FIXED_COLUMNS = ("case_index", "case_id", "method", "quantity", "primary", "truth", "align", "sense",
                 "status")


def result_columns(rows) -> list[str]:
    extra_keys = []
    for r in rows:
        for k in r:
            if k not in extra_keys:
                extra_keys.append(k)
    head = list(FIXED_COLUMNS) + list(CASE_KEYS) + ["depth_plus_range_m"]
    metrics = list(METRIC_KEYS) + ["scale", "shift", "n_valid", "n_truth_nonpositive",
                                   "n_pred_nonpositive", "coverage", "abs_rel_constant",
                                   "spearman_within", "spearman_range", "spearman_path",
                                   "resolution_m", "resolution_total_m", "resolution_noise",
                                   "resolution_slope_per_m", "resolution_sigma", "resolution_fit",
                                   "resolution_block_px", "resolution_block_m", "resolution_block_fit",
                                   "n_realisations"]
    known = set(head) | set(metrics)
    maps = sorted(k for k in extra_keys if k.startswith("spearman_map_"))
    rest = [k for k in extra_keys if k not in known and k not in maps]
    return head + metrics + maps + rest


def _choose_samples(spec: SweepSpec, cases: list[Case]) -> set[str]:
    if not spec.report_enabled or spec.report_max_samples == 0:
        return set()
    chosen: list[Case] = []
    if spec.report_samples:
        for want in spec.report_samples:
            for c in cases:
                if all(c.values.get(k) == v for k, v in want.items()):
                    chosen.append(c)
                    break
    else:
        # One per water: the case nearest the thesis's first dive (8.3 m deep, 2.0 m range),
        # first value of every other axis.
        others = [a for a in spec.grid if a not in PATH_AXES + ("water",)]
        first = {a: spec.grid[a][0] for a in others}
        waters = spec.grid.get("water", [None])
        for w in waters:
            pool = [c for c in cases if (w is None or c.values["water"] == w)
                    and all(c.values[a] == v for a, v in first.items())]
            if pool:
                chosen.append(min(pool, key=lambda c: (abs(float(c.values["depth_m"]) - 8.3)
                                                       + abs(float(c.values["range_m"]) - 2.0), c.index)))
    return {c.case_id for c in chosen[:spec.report_max_samples]}


def _write_sample(path: Path, case: Case, data: CaseData, method_results: dict) -> None:
    arrays = {
        "unfiltered": np.asarray(data.realisations[0].unfiltered.pixels),
        "filtered": np.asarray(data.realisations[0].filtered.pixels),
        "linear_unfiltered": np.asarray(data.linear_unfiltered, np.float32),
        "linear_filtered": np.asarray(data.linear_filtered, np.float32),
    }
    for k in ("range", "path", "depth", "sun_path", "z", "valid", "object_id"):
        if k in data.truth:
            arrays[f"truth__{k}"] = np.asarray(data.truth[k])
    info = {"case_id": case.case_id, "values": case.values, "meta": data.meta, "methods": {}}
    for method, res in method_results.items():
        info["methods"][method] = {"primary": res.primary, "sense": int(res.sense),
                                   "quantity": res.quantity, "maps": list(res.maps)}
        arrays[f"valid__{method}"] = np.asarray(res.valid, bool)
        for name, m in res.maps.items():
            arrays[f"map__{method}__{name}"] = np.asarray(m, np.float32)
    arrays["info_json"] = np.frombuffer(json.dumps(info, default=str).encode(), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def _rows_sha256(case_id, rows) -> str:
    """SHA-256 of a case file's content as written (NaN as null): an edited or torn file differs."""
    text = json.dumps(_json_safe({"case_id": case_id, "rows": rows}), sort_keys=True, allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def _write_case_file(path: Path, case: Case, rows: list, seconds: float) -> Path:
    return atomic_write_json(path, {"case_id": case.case_id, "rows": rows, "seconds": seconds,
                                    "sha256": _rows_sha256(case.case_id, rows)})


_SCALAR = (str, int, float, bool, type(None))


def _load_case_file(path: Path, case: Case, methods=None):
    """The rows of a finished case, or None when the file is absent or damaged: unreadable, not
    this case, rows that are not a list of flat records with a method and a status, or content
    that does not match its recorded SHA-256 (hand-edited metric values are recomputed, not
    reused)."""
    try:
        doc = read_json(path)
    except (OSError, ValueError, RecursionError):
        return None
    if not isinstance(doc, dict) or doc.get("case_id") != case.case_id \
            or not isinstance(doc.get("rows"), list) or not isinstance(doc.get("sha256"), str):
        return None
    if doc["sha256"] != _rows_sha256(doc["case_id"], doc["rows"]):
        return None
    for r in doc["rows"]:
        if not isinstance(r, dict) or not all(isinstance(k, str) and isinstance(v, _SCALAR) for k, v in r.items()):
            return None
        if not isinstance(r.get("method"), str) or not isinstance(r.get("status"), str):
            return None
    if methods is not None and sorted(r["method"] for r in doc["rows"]) != sorted(methods):
        return None
    return [{k: restore_value(v) for k, v in r.items()} for r in doc["rows"]]


def _legacy_run(out: Path, spec_hash: str) -> bool:
    """A folder written before run markers existed: its sweep.json records the same spec."""
    try:
        doc = read_json(out / "sweep.json")
    except (OSError, ValueError):
        return False
    return isinstance(doc, dict) and doc.get("spec_hash") == spec_hash


def run_sweep(spec_path, out_dir, *, quiet: bool = False, resume: bool = True,
              estimate: EstimatorBackend | None = None, report: bool | None = None,
              max_cases: int | None = None, overwrite: bool = False) -> SweepResult:
    """Run (or resume) the sweep ``spec_path`` into ``out_dir``.

    ``quiet`` hides the progress bar; ``resume=False`` recomputes finished cases; ``estimate``
    replaces the ``estimator`` package (tests, other estimators); ``report`` overrides the
    spec's ``[report] enabled``; ``max_cases`` stops after computing that many new cases (the
    CSVs then hold what is finished, and a later call resumes; refinement cases, made once the
    grid is done, count against it too). ``out_dir`` must be new, empty or
    an earlier run of the same spec (:func:`colorshift.files.claim_run_folder`); ``overwrite``
    replaces any other folder. Damaged case files (hash, layout) are recomputed.
    """
    spec = load_spec(spec_path) if not isinstance(spec_path, SweepSpec) else spec_path
    out = Path(out_dir)
    runner = runner_for(spec)
    runner.check()
    backend = estimate or default_backend(spec.methods)
    methods = spec.methods or backend.methods
    for m in methods:
        check_choice(m, backend.methods, name="estimator method")
    for m in spec.estimator_options:
        check_choice(m, methods, name="method of an [colorshift.estimator.METHOD] table")
    cases = expand(spec)
    prior_names = list(spec.priors) or [None]            # [priors.NAME]: every method once per prior
    expected = [m for m in methods for _ in prior_names]
    claim_run_folder(out, command="validate", key=spec.spec_hash, overwrite=overwrite,
                     inputs=[spec.path] if getattr(spec, "path", None) else [],
                     legacy=lambda d: _legacy_run(d, spec.spec_hash))
    (out / "cases").mkdir(parents=True, exist_ok=True)
    from colorshift.files import clean_stale

    clean_stale(out / "cases")
    atomic_write_json(out / "sweep.json", {
        "name": spec.name, "description": spec.raw.get("description", ""), "spec_hash": spec.spec_hash,
        "spec": spec.raw, "n_cases": len(cases), "methods": list(methods), "backend": backend.name,
        "runner": runner.name, "grid_axes": list(spec.grid), "dmax_setting": list(spec.dmax_setting),
        "dmax_criteria": [list(c) for c in spec.dmax_criteria], "dmax_path": spec.dmax_path,
        "dmax_fit": spec.dmax_fit, "dmax_aggregate": spec.dmax_aggregate,
        "relative_truth": spec.relative_truth, "noise_realisations": spec.noise_realisations,
        **({"priors": list(spec.priors)} if spec.priors else {})})
    samples = _choose_samples(spec, cases)
    done: dict[str, list] = {}
    damaged = []
    if resume:
        for c in cases:
            path = out / "cases" / f"{c.case_id}.json"
            rows = _load_case_file(path, c, expected)
            if rows is None and path.exists():
                damaged.append(path.name)
            if rows is not None and (c.case_id not in samples
                                     or (out / "samples" / f"{c.case_id}.npz").exists()):
                done[c.case_id] = rows
    if damaged and not quiet:
        import sys
        print(f"colorshift validate: recomputing {len(damaged)} damaged or edited case file(s): "
              + ", ".join(damaged[:5]) + (" ..." if len(damaged) > 5 else ""), file=sys.stderr)
    n_resumed = len(done)
    todo = [c for c in cases if c.case_id not in done]
    if max_cases is not None:
        todo = todo[:max(0, int(max_cases))]
    bar = None
    if not quiet:
        from tqdm import tqdm
        bar = tqdm(total=len(cases), initial=n_resumed, desc=spec.name, unit="case")

    def compute(c: Case, refined: int = 0) -> list:
        path = out / "cases" / f"{c.case_id}.json"
        if resume and refined:
            rows = _load_case_file(path, c, expected)
            if rows is not None:
                return rows
        t_start = time.perf_counter()
        data = runner.run(c, realisations=spec.noise_realisations)
        common = {"case_index": c.index, "case_id": c.case_id, **c.values,
                  "depth_plus_range_m": float(c.values["depth_m"]) + float(c.values["range_m"]),
                  "refined": bool(refined), "refine_round": int(refined), **case_columns(data)}
        rows, per_method = [], {}
        for m in methods:
            for p in prior_names:
                row, results = evaluate_method(spec, data, backend, m, p)
                rows.append({**common, "method": m, **row})
                if results and m not in per_method:      # the samples: the first prior's
                    per_method[m] = results[0]
        if c.case_id in samples:
            _write_sample(out / "samples" / f"{c.case_id}.npz", c, data, per_method)
        _write_case_file(path, c, rows, time.perf_counter() - t_start)
        return _load_case_file(path, c)

    extra: list[Case] = []
    try:
        for c in todo:
            done[c.case_id] = compute(c)
            if bar is not None:
                bar.update(1)
        if spec.dmax_refine_steps and all(c.case_id in done for c in cases):
            from colorshift.validation.sweeps.refine import refine

            def more(n):
                if bar is not None:
                    bar.total += n
                    bar.set_description(f"{spec.name} (refining D_max)")
                    bar.refresh()

            def step(c, round_):
                rows = compute(c, refined=round_)
                if bar is not None:
                    bar.update(1)
                return rows

            budget = None if max_cases is None else max(0, int(max_cases) - len(todo))
            extra = refine(spec, cases, done, step, progress=more, max_new=budget)
    finally:
        if bar is not None:
            bar.close()
        all_rows = [r for c in [*cases, *extra] if c.case_id in done for r in done[c.case_id]]
        results_csv = atomic_write_csv(out / "results.csv", all_rows, result_columns(all_rows))
    dmax_rows = dmax_mod.dmax_table(all_rows, setting_keys=spec.dmax_setting, criteria=spec.dmax_criteria,
                                    path_key=spec.dmax_path, aggregate=spec.dmax_aggregate,
                                    fit=spec.dmax_fit, level=spec.dmax_level, n_boot=spec.dmax_bootstrap,
                                    seed=spec.seed) if all_rows else []
    dmax_rows += pooled_dmax_rows(spec, all_rows)
    dmax_csv = dmax_mod.write_dmax_csv(out / "dmax.csv", dmax_rows, setting_keys=spec.dmax_setting)
    if spec.dmax_boundary and all_rows:
        from colorshift.validation import boundary

        boundary.write(out, all_rows, spec)
    report_html = None
    if (spec.report_enabled if report is None else report) and all_rows:
        from colorshift.validation.report import write_report
        report_html = write_report(out)
    n_errors = sum(1 for r in all_rows if r["status"] != "ok")
    if n_errors and not quiet:
        import sys
        print(f"colorshift validate: {n_errors} result row(s) have no metrics; see the status "
              f"column of {results_csv}", file=sys.stderr)
    return SweepResult(out_dir=out, results_csv=results_csv, dmax_csv=dmax_csv, report_html=report_html,
                       n_cases=len(cases) + len(extra), n_computed=len(done) - n_resumed, n_resumed=n_resumed,
                       n_errors=n_errors, rows=tuple(all_rows), dmax_rows=tuple(dmax_rows))


#: The ``scene`` value of dmax.csv's rows that pool every scene of the sweep.
POOLED = "pooled"


def pooled_dmax_rows(spec, rows) -> list[dict]:
    """With ``scene`` among the ``[dmax] setting`` keys and more than one scene in the sweep (scene
    families, issue 12), D_max also over all scenes together: rows with ``scene = "pooled"``, the
    cases of every scene at a path combined by the spec's ``aggregate``."""
    setting = tuple(spec.dmax_setting)
    if "scene" not in setting or len({str(r.get("scene", "")) for r in rows}) < 2:
        return []
    rest = tuple(k for k in setting if k != "scene")
    pooled = dmax_mod.dmax_table(rows, setting_keys=rest, criteria=spec.dmax_criteria, path_key=spec.dmax_path,
                                 aggregate=spec.dmax_aggregate, fit=spec.dmax_fit, level=spec.dmax_level,
                                 n_boot=spec.dmax_bootstrap, seed=spec.seed)
    return [{**r, "scene": POOLED} for r in pooled]
