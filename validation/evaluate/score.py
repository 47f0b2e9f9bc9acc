"""Score a dataset: every sample x method (or a prediction folder) against its ground truth.

Every route ends in :func:`score_map`, on a float32 map: a built-in method, a plug-in and a file
holding the same map give the same row, digit for digit. A row carries the metrics of
:func:`colorshift.validation.metrics.compute` (AbsRel, RMSE, δ, Spearman, ...), the declared
quantity and the truth it was judged against, ``abs_rel_constant`` (AbsRel of the no-information
predictor on the same pixels), ``beats_constant`` (AbsRel below :data:`BEATS_CONSTANT_FRACTION` of it) and ``quantity_check`` (a mis-declared quantity,
in words; also a :class:`QuantityWarning`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from colorshift.errors import InputError

from colorshift.validation.metrics import METRIC_KEYS, compute
from colorshift.validation.quantities import Quantity, check_declared, from_result

#: What ``evaluate`` runs without --method: colour-shift ranging beside the field's baselines.
DEFAULT_METHODS = ("thesis", "beer-lambert", "absolute", "constant", "red-channel", "udcp")
INPUTS = ("images", "linear")
#: D_max criteria of an evaluation (one image per sample: no range resolution).
DMAX_CRITERIA = (("spearman", 0.5),)
DMAX_SETTING = ("water",)
PREDICTIONS_METHOD = "predictions"
NAN = float("nan")
#: ``beats_constant`` is "yes" when AbsRel is below this fraction of the constant predictor's. A
#: margin, because a relative map's least-squares alignment can always fall back to the constant
#: (scale 0), so any weak correlation scrapes under it.
BEATS_CONSTANT_FRACTION = 0.9


class QuantityWarning(UserWarning):
    """A prediction looks like another quantity than the one it declares."""


def score_map(pred, truth: dict, quantity: Quantity, *, valid=None, min_valid_pixels: int = 16) -> dict:
    """One row: ``pred`` (H x W, judged as float32; NaN = no prediction) against the sample's
    ``truth`` maps, over the pixels where ``truth["valid"]``, ``valid`` (the estimator's own mask)
    and a finite prediction agree."""
    p = np.asarray(pred, np.float32).astype(np.float64)
    tv = np.asarray(truth["valid"]) > 0.5
    mask = tv & np.isfinite(p)
    if valid is not None:
        mask &= np.asarray(valid, bool)
    g = np.asarray(truth[quantity.truth_key], np.float64)
    row = {"quantity": quantity.scale if quantity.scale == "relative" else quantity.kind,
           "declared": quantity.label(), "truth": quantity.truth_key, "align": quantity.align,
           "sense": quantity.sense, "coverage": float(mask.sum() / max(1, tv.sum())), "status": "ok"}
    row.update({k: NAN for k in METRIC_KEYS}, scale=NAN, shift=NAN, n_valid=int(mask.sum()),
               abs_rel_constant=NAN, beats_constant="", quantity_check="",
               resolution_m=NAN)   # one image per sample: no range resolution (the report plots the column)
    if mask.sum() < min_valid_pixels:
        row["status"] = f"too few valid pixels ({int(mask.sum())} < {min_valid_pixels})"
        return row
    try:
        m = compute(p, g, mask=mask, align=quantity.align, sense=quantity.sense)
    except InputError as exc:
        row["status"] = f"metrics error: {exc}"
        return row
    row.update({k: m[k] for k in (*METRIC_KEYS, "scale", "shift", "n_valid")})
    gm = g[mask]
    if np.all(gm > 0):
        row["abs_rel_constant"] = float(np.mean(np.abs(gm - gm.mean()) / gm))
        row["beats_constant"] = ("yes" if row["abs_rel"] < BEATS_CONSTANT_FRACTION * row["abs_rel_constant"]
                                 else "no")
    note = check_declared(p, truth, mask, quantity)
    if note:
        row["quantity_check"] = note
        warnings.warn(note, QuantityWarning, stacklevel=2)
    return row


@dataclass(frozen=True)
class EvaluateResult:
    out_dir: Path
    results_csv: Path
    dmax_csv: Path
    report_html: Path | None
    rows: tuple
    dmax_rows: tuple


def _sample_columns(s) -> dict:
    r = s.row
    return {"case_index": s.index, "case_id": s.sample_id, "sample_id": s.sample_id,
            "split": r.get("split", ""), "water": r["water_type"], "depth_m": r["depth_m"],
            "range_m": r["range_m"], "depth_plus_range_m": float(r["depth_m"]) + float(r["range_m"])}


def _method_rows(s, methods, backend, est_input, options, min_valid_pixels):
    if est_input == "images":
        u, f = s.images["unfiltered"], s.images["filtered"]
    else:
        u, f = s.linear["unfiltered"], s.linear["filtered"]
    shape = np.shape(s.ground_truth["range"])
    from colorshift.validation.sweeps.backend import _check_result
    for m in methods:
        try:
            res = backend.estimate(m, u, f, meta=s.meta, **options.get(m, {}))
        except InputError as exc:
            yield m, {"status": f"estimator error: {exc}"}, None
            continue
        _check_result(res, m, shape)
        row = score_map(res.maps[res.primary], s.ground_truth, from_result(res), valid=res.valid,
                        min_valid_pixels=min_valid_pixels)
        yield m, {"primary": res.primary, **row}, res


def evaluate_dataset(dataset, out_dir, *, methods=None, predictions=None, quantity=None,
                     estimator_input: str = "images", options=None, png_scale_m: float | None = None,
                     split: str | None = None, min_valid_pixels: int = 16, report: bool = True,
                     on_sample=None, resume: bool = True, overwrite: bool = False) -> EvaluateResult:
    """Score ``dataset`` (a folder) into ``out_dir``: ``methods`` (names, ``module:function`` or
    entry-point names; :data:`DEFAULT_METHODS` if neither they nor ``predictions`` are given)
    and/or the prediction folder ``predictions`` (:mod:`.predictions`; ``quantity`` overrides its
    ``quantity.json``). ``estimator_input``: the processed ``images`` (PNG, as the sweeps' pixels)
    or the ``linear`` EXRs. ``split`` keeps only samples of that split. ``on_sample(i, n)`` is
    called after each sample. Writes results.csv, dmax.csv, sweep.json (what the report reads)
    and report.html; every file atomically. ``out_dir`` must be new, empty or an earlier
    evaluation with the same inputs and options (``overwrite`` replaces anything else); an
    interrupted evaluation resumes from its finished samples (:mod:`.resume`; ``resume=False``
    scores every sample again)."""
    from colorshift.errors import check_choice
    from colorshift.files import atomic_write_csv, atomic_write_json, claim_run_folder

    from colorshift.validation import dmax as dmax_mod
    from colorshift.validation.datasets import open_dataset
    from colorshift.validation.evaluate import resume as rs
    from colorshift.validation.evaluate.predictions import PNG_SCALE_M, prediction_file, read_prediction, read_quantity
    from colorshift.validation.sweeps.backend import default_backend

    check_choice(estimator_input, INPUTS, name="estimator input")
    if methods is None and predictions is None:
        methods = DEFAULT_METHODS
    methods = tuple(methods or ())
    if len(set(methods)) != len(methods):
        raise InputError("a method is named twice")
    ds = open_dataset(dataset, parts=("ground_truth", "linear" if estimator_input == "linear" else "images")
                      if methods else ("ground_truth",))
    if predictions is not None and not Path(predictions).is_dir():
        raise InputError(f"prediction folder {predictions} does not exist")
    pred_q = read_quantity(predictions, quantity) if predictions is not None else None
    backend = default_backend(methods) if methods else None
    indices = [i for i, r in enumerate(ds.rows) if split is None or r.get("split") == split]
    if split is not None and not indices:
        splits = sorted({str(r.get("split", "")) for r in ds.rows})
        raise InputError(f"no sample of split {split!r}; the dataset's splits: {', '.join(splits)}")
    out = Path(out_dir)
    png_scale = PNG_SCALE_M if png_scale_m is None else png_scale_m
    key = rs.run_key(dataset=ds.info, methods=methods, options=options or {}, estimator_input=estimator_input,
                     predictions=Path(predictions).name if predictions is not None else None,
                     quantity=pred_q.label() if pred_q else None, png_scale_m=png_scale, split=split,
                     min_valid_pixels=min_valid_pixels)
    # every prediction file is found (or refused, naming the sample) before anything is written
    pred_files = {i: prediction_file(predictions, str(ds.rows[i]["sample_id"])) if predictions is not None else None
                  for i in indices}
    claim_run_folder(out, command="evaluate", key=key, overwrite=overwrite,
                     inputs=[dataset, predictions])
    rows = []
    for n, i in enumerate(indices):
        sample_id = str(ds.rows[i]["sample_id"])
        pred_path = pred_files[i]
        fingerprint = rs.sample_fingerprint(ds.rows[i], pred_path)
        done = rs.load_rows(rs.rows_file(out, sample_id), fingerprint) if resume else None
        if done is None:
            done = []
            s = ds[i]
            common = _sample_columns(s)
            if methods:
                for m, row, _ in _method_rows(s, methods, backend, estimator_input, options or {}, min_valid_pixels):
                    done.append({**common, "method": m, **row})
            if predictions is not None:
                pred = read_prediction(predictions, s.sample_id, np.shape(s.ground_truth["range"]),
                                       png_scale_m=png_scale)
                done.append({**common, "method": PREDICTIONS_METHOD, "primary": Path(predictions).name,
                             **score_map(pred, s.ground_truth, pred_q, min_valid_pixels=min_valid_pixels)})
            rs.write_rows(rs.rows_file(out, sample_id), fingerprint, done)
        rows.extend(done)
        if on_sample is not None:
            on_sample(n + 1, len(indices))
    cols = list(dict.fromkeys(k for r in rows for k in r))
    for r in rows:
        for k in cols:
            r.setdefault(k, NAN if k in METRIC_KEYS else "")
    all_methods = list(dict.fromkeys(r["method"] for r in rows))
    atomic_write_json(out / "sweep.json", {
        "name": f"evaluate {ds.info.get('name', Path(dataset).name)}",
        "description": f"colorshift evaluate of dataset {Path(dataset).name}"
                       + (f" (split {split})" if split else ""),
        "n_cases": len(indices), "methods": all_methods, "backend": backend.name if backend else "predictions",
        "runner": f"dataset {ds.info.get('name', '')}", "grid_axes": list(DMAX_SETTING),
        "dmax_setting": list(DMAX_SETTING), "dmax_criteria": [list(c) for c in DMAX_CRITERIA],
        "dmax_path": "depth_plus_range_m", "dmax_fit": "isotonic", "dmax_aggregate": "median",
        "relative_truth": "range", "noise_realisations": 1,
        "predictions": str(predictions) if predictions is not None else None,
        "predictions_quantity": pred_q.label() if pred_q else None})
    results_csv = atomic_write_csv(out / "results.csv", rows, cols)
    setting = [*DMAX_SETTING, "method"]
    dmax_rows = dmax_mod.dmax_table(rows, setting_keys=setting, criteria=DMAX_CRITERIA,
                                    path_key="depth_plus_range_m") if rows else []
    dmax_csv = dmax_mod.write_dmax_csv(out / "dmax.csv", dmax_rows, setting_keys=setting)
    html = None
    if report and rows:
        from colorshift.validation.report import write_report
        html = write_report(out)
    return EvaluateResult(out, results_csv, dmax_csv, html, tuple(rows), tuple(dmax_rows))


def no_better_than_constant(rows) -> dict:
    """Method -> (samples with metrics, samples where AbsRel < the constant's): in words, which
    methods do no better than predicting one distance everywhere."""
    out: dict = {}
    for r in rows:
        if r.get("status") == "ok" and isinstance(r.get("abs_rel"), float) and math.isfinite(r["abs_rel"]):
            n, k = out.get(r["method"], (0, 0))
            out[r["method"]] = (n + 1, k + (r.get("beats_constant") == "yes"))
    return out
