"""Judging one case: every estimator method run on its realisations, metrics against ground truth.

``quantity = "relative"``: the primary map against the true ``relative_truth`` (range by default)
after alignment (``align``); ``"path"``: against the true total path (sun path + range), unaligned;
``"range"``: against the true range, unaligned (the mapping is the public contract of
:mod:`colorshift.validation.quantities`). Metrics are those of
:mod:`colorshift.validation.metrics` on the first noise realisation; with ``noise_realisations >= 2``
the range resolution (:mod:`colorshift.validation.resolution`) uses the pixel-wise spread over
realisations, with one intercept per material of the ground truth.
"""

from __future__ import annotations

import math

import numpy as np

from colorshift.errors import InputError

from colorshift.validation.metrics import METRIC_KEYS, compute, spearman
from colorshift.validation.quantities import from_result
from colorshift.validation.resolution import block_mean, one_hot, range_resolution
from colorshift.validation.sweeps.backend import EstimatorBackend, _check_result
from colorshift.validation.sweeps.runners import CaseData, Realisation
from colorshift.validation.sweeps.spec import SweepSpec


def _inputs(data: CaseData, real: Realisation, how: str):
    if how == "pixels":
        return real.unfiltered.pixels, real.filtered.pixels
    if how == "normalised":
        return real.unfiltered.normalised(), real.filtered.normalised()
    return data.linear_unfiltered, data.linear_filtered


def _is_distance_map(name: str) -> bool:
    return "sigma" not in name


NAN = float("nan")


def _nan_row(n_valid: int, status: str) -> dict:
    row = {k: NAN for k in METRIC_KEYS}
    row.update(scale=NAN, shift=NAN, n_valid=int(n_valid), n_truth_nonpositive=0, n_pred_nonpositive=0,
               abs_rel_constant=NAN, spearman_within=NAN, spearman_range=NAN, spearman_path=NAN,
               status=status)
    return row


def _spearman_within(ps: np.ndarray, g: np.ndarray, truth: dict, mask: np.ndarray, min_n: int) -> float:
    """Spearman within each material (the truth's ``material``, else ``object_id``), averaged
    with weights n_g: does the map rank distance *on one surface*, colour held fixed?"""
    key = next((k for k in ("material", "object_id") if k in truth), None)
    if key is None:
        return NAN
    labels = np.asarray(truth[key])[mask]
    total, weight = 0.0, 0
    for lab in np.unique(labels):
        sel = labels == lab
        if sel.sum() >= min_n:
            rho = spearman(ps[sel], g[sel])
            if math.isfinite(rho):
                total += rho * sel.sum()
                weight += int(sel.sum())
    return total / weight if weight else NAN


def _named_priors(spec: SweepSpec, data: CaseData, prior_name: str) -> tuple[list, dict]:
    """The prior of ``[priors.prior_name]`` for each realisation, and what was done. A calibrated
    prior is fitted once, on the first realisation (the user's first frame), and kept."""
    from colorshift.validation.mismatch import build_prior

    named = spec.priors[prior_name]
    if named.calibrated:
        u, f = _inputs(data, data.realisations[0], spec.estimator_input)
        opts = {k: v for k, v in spec.estimator_options.get("beer-lambert", {}).items()
                if k in ("normal", "min_snr", "attenuation", "depth_hint_m")}
        prior, info = build_prior(named, data.realisations[0].meta, unfiltered=u, filtered=f,
                                  truth=data.truth, method_options=opts)
        return [prior] * len(data.realisations), info
    out = [build_prior(named, real.meta) for real in data.realisations]
    return [p for p, _ in out], out[0][1]


def evaluate_method(spec: SweepSpec, data: CaseData, backend: EstimatorBackend,
                    method: str, prior_name: str | None = None) -> tuple[dict, list]:
    """One row of results, and the estimator's result for every realisation, for one method
    (with the named prior ``[priors.prior_name]`` where given, else the exact one).

    An :class:`InputError` from the estimator (e.g. a black filtered image) or from building the
    named prior is recorded in the row's ``status`` with NaN metrics, which D_max counts as a
    failure; a result that breaks the ``EstimateResult`` interface is an error that stops the sweep.
    """
    opts = spec.estimator_options.get(method, {})
    shape = np.shape(data.truth["range"])
    results = []
    priors, prior_info = [None] * len(data.realisations), {}
    if prior_name is not None:
        prior_info = {"prior": prior_name}
        try:
            priors, info = _named_priors(spec, data, prior_name)
            prior_info.update(info)
        except InputError as exc:
            return {"quantity": "", "primary": "", "truth": "", "align": "", "sense": "",
                    "coverage": 0.0, **prior_info, **_nan_row(0, f"prior error: {exc}"),
                    **_resolution(spec, data, [], None)}, []
    for real, prior in zip(data.realisations, priors):
        u, f = _inputs(data, real, spec.estimator_input)
        try:
            if prior is None:
                res = backend.estimate(method, u, f, meta=real.meta, **opts)
            else:
                res = backend.estimate(method, u, f, meta=real.meta, prior=prior, **opts)
        except InputError as exc:
            return {"quantity": "", "primary": "", "truth": "", "align": "", "sense": "",
                    "coverage": 0.0, **prior_info, **_nan_row(0, f"estimator error: {exc}"),
                    **_resolution(spec, data, [], None)}, []
        _check_result(res, method, shape)
        results.append(res)
    res0 = results[0]
    truth_valid = np.asarray(data.truth["valid"], bool)
    q = from_result(res0, relative_truth=spec.relative_truth)     # the public quantity contract
    truth_key = q.truth_key
    align = spec.align if q.scale == "relative" else q.align      # the sweep may pick "median"
    g = np.asarray(data.truth[truth_key], float)
    pred = np.asarray(res0.maps[res0.primary], float)
    mask = truth_valid & np.asarray(res0.valid, bool)
    row = {"quantity": res0.quantity, "primary": res0.primary, "truth": truth_key, "align": align,
           "sense": int(res0.sense), "status": "ok", **prior_info,
           "coverage": float(mask.sum() / max(1, truth_valid.sum()))}
    if mask.sum() < spec.min_valid_pixels:
        row.update(_nan_row(mask.sum(), f"too few valid pixels ({int(mask.sum())} < "
                                        f"{spec.min_valid_pixels})"))
    else:
        try:
            m = compute(pred, g, mask=mask, align=align, sense=int(res0.sense))
        except InputError as exc:
            row.update(_nan_row(mask.sum(), f"metrics error: {exc}"))
        else:
            row.update({k: m[k] for k in (*METRIC_KEYS, "scale", "shift", "n_valid",
                                          "n_truth_nonpositive", "n_pred_nonpositive")})
            gm = g[mask]
            row["abs_rel_constant"] = (float(np.mean(np.abs(gm - gm.mean()) / gm))
                                       if np.all(gm > 0) else NAN)
            ps = res0.sense * pred[mask]
            row["spearman_range"] = spearman(ps, np.asarray(data.truth["range"], float)[mask])
            row["spearman_path"] = spearman(ps, np.asarray(data.truth["path"], float)[mask])
            row["spearman_within"] = _spearman_within(ps, g[mask], data.truth, mask,
                                                      spec.min_valid_pixels)
            for name, mp in res0.maps.items():
                if _is_distance_map(name):
                    mp = np.asarray(mp, float)
                    mm = mask & np.isfinite(mp)
                    row[f"spearman_map_{name}"] = (spearman(res0.sense * mp[mm], g[mm])
                                                   if mm.sum() >= spec.min_valid_pixels else NAN)
    row.update(_resolution(spec, data, results, truth_valid))
    return row, results


def _resolution(spec: SweepSpec, data: CaseData, results, truth_valid) -> dict:
    b = spec.resolution_block_px
    out = {"resolution_m": NAN, "resolution_total_m": NAN, "resolution_noise": "",
           "resolution_slope_per_m": NAN, "resolution_sigma": NAN, "resolution_fit": "",
           "resolution_block_px": b, "resolution_block_m": NAN, "resolution_block_fit": "",
           "n_realisations": len(results)}
    if not results:
        return out
    stack = np.stack([np.asarray(r.maps[r.primary], float) for r in results])
    mask = truth_valid.copy()
    for r in results:
        mask &= np.asarray(r.valid, bool)
    mask &= np.all(np.isfinite(stack), axis=0)
    stack = np.where(mask[None], stack, NAN)
    if mask.sum() < max(spec.min_valid_pixels, 4):
        out["resolution_fit"] = out["resolution_block_fit"] = "too-few-pixels"
        return out
    truth = {k: np.asarray(data.truth[k], float) for k in ("range", "path", "depth")}
    labels = next((np.asarray(data.truth[k]) for k in ("material", "object_id") if k in data.truth), None)
    kw = dict(range_m=truth["range"], path_m=truth["path"], depth_m=truth["depth"], mask=mask,
              groups=labels, min_pixels=max(4, spec.min_valid_pixels))
    try:
        total = range_resolution(stack[0], noise="residual", **kw)
        main = range_resolution(stack, noise="auto", **kw) if len(results) >= 2 else total
    except InputError as exc:
        out["resolution_fit"] = f"error: {exc}"
        return out
    out.update(resolution_m=float(main.resolution_m[0]), resolution_total_m=float(total.resolution_m[0]),
               resolution_noise=main.noise,
               resolution_slope_per_m=float(main.slope_per_m[0] * results[0].sense),
               resolution_sigma=float(main.noise_sigma[0]), resolution_fit=main.fit[0])
    if b > 1:
        try:
            bs, bm = block_mean(stack, mask, block_px=b)
            bt = {k: block_mean(v, mask, block_px=b)[0] for k, v in truth.items()}
            frac = None
            if labels is not None:
                frac = np.moveaxis(block_mean(np.moveaxis(one_hot(labels, mask), -1, 0), mask,
                                              block_px=b)[0], 0, -1)
            blk = range_resolution(bs if len(results) >= 2 else bs[0], range_m=bt["range"],
                                   path_m=bt["path"], depth_m=bt["depth"], mask=bm, groups=frac,
                                   min_pixels=8)
            out.update(resolution_block_m=float(blk.resolution_m[0]), resolution_block_fit=blk.fit[0])
        except InputError as exc:
            out["resolution_block_fit"] = f"error: {exc}"
    return out


def case_columns(data: CaseData) -> dict:
    t = data.truth
    v = np.asarray(t["valid"], bool)
    return {"true_path_median_m": float(np.median(np.asarray(t["path"])[v])) if v.any() else NAN,
            "true_range_median_m": float(np.median(np.asarray(t["range"])[v])) if v.any() else NAN,
            "true_range_min_m": float(np.min(np.asarray(t["range"])[v])) if v.any() else NAN,
            "true_range_max_m": float(np.max(np.asarray(t["range"])[v])) if v.any() else NAN,
            "truth_valid_fraction": float(v.mean()),
            "unfiltered_clipped_fraction": data.realisations[0].unfiltered.clipped_fraction,
            "filtered_clipped_fraction": data.realisations[0].filtered.clipped_fraction}

