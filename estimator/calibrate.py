"""A prior calibrated in the field: the water's attenuation fitted from the pair plus one known range.

A diver rarely knows the water's inherent optical properties; what they can have is the camera,
the filter they bought, the time and place (the sun), a depth gauge, and one measured distance in
the first frame: a single-point laser rangefinder, or a ColorChecker board set at a taped
distance (the thesis's own recommendation, chapter V). :func:`calibrate_water` fits the one
unknown that matters most, the water's beam attenuation spectrum, from exactly that:

1. The candidates are a one-parameter family of spectra the caller supplies, ordered by
   turbidity (:mod:`colorshift.validation.mismatch` gives the Jerlov ladder I ... 9C at the
   temperature and salinity the user assumes). A position ``t`` in [0, M-1] between members i and
   i+1 is their geometric interpolation, c(t) = c_i^(1-f) c_(i+1)^f with f = t - i (log-linear,
   so every c(t) stays positive and the members are hit exactly at whole t).
2. The known point's total light path follows from the prior's geometry: at range r* along the
   region's central ray d, the point lies at depth z = z_c - r* d_z and its path is
   P* = z sec(theta_w) + r* (:func:`colorshift.estimator.geometry.path_from_range`); without a
   camera pose the ray is taken level (z = z_c).
3. For a candidate t, the ``beer-lambert`` estimator runs on the region alone with the prior's
   attenuation replaced by c(t), giving P(t), the median path over the region's valid pixels.
   P(t) mostly *rises* with turbidity (scattering steepens the unfiltered red channel's green
   tail more than the filtered one's, so the colour shift per metre shrinks), but not
   monotonically: Jerlov I, IA and IB give nearly the same red-channel shift, and beyond 3C the
   measured ratios leave the model's branch. So P(t) - P* is evaluated at the members outwards
   from the assumed water (``start_index``) until it changes sign between two neighbours, and
   regula falsi (Illinois) refines the crossing to ``tolerance`` (default 1e-3 of a class) or
   0.1 mm of path. With no sign change anywhere, the closest member is returned and the residual
   says by how much it misses.

Nothing else of the prior is changed: a wrong camera or filter stays wrong, and the fitted water
absorbs part of that error (which is the point of calibrating: the fitted coefficients are the
*effective* ones for this camera and filter). The result's ``prior`` is an ordinary
:class:`~colorshift.estimator.prior.OpticsPrior` (saved with :func:`colorshift.estimator.prior.save`,
passed to any method). On a noise-free pair whose water is a family member, the fit recovers that
member (tests/estimator/test_calibrate.py states the tolerance).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from colorshift.errors import InputError

from colorshift.estimator.prior import OpticsPrior
from colorshift.estimator.prior import require as require_prior


@dataclass(frozen=True, eq=False)
class WaterCalibration:
    """What :func:`calibrate_water` found."""

    prior: OpticsPrior          # the input prior with the fitted attenuation and absorption
    index: float                # position t on the family, 0 .. M-1
    nearest_label: str          # the family member nearest t
    known_path_m: float         # P* of the known point
    estimated_path_m: float     # the beer-lambert median path at t
    residual_m: float           # estimated - known (0 within tolerance unless an end member)
    evaluations: int
    notes: tuple


def family_spectrum(family, index: float) -> np.ndarray:
    """The log-linear interpolation of the (M, N) ``family`` at position ``index`` in [0, M-1]."""
    fam = np.asarray(family, float)
    t = float(np.clip(index, 0.0, fam.shape[0] - 1))
    i = min(int(np.floor(t)), fam.shape[0] - 2)
    f = t - i
    lo, hi = np.maximum(fam[i], 1e-12), np.maximum(fam[i + 1], 1e-12)
    return np.exp((1 - f) * np.log(lo) + f * np.log(hi))


def known_path_m(prior: OpticsPrior, known_range_m: float, region, shape) -> float:
    """P* = z sec(theta_w) + r* of the point at ``known_range_m`` seen by the region's central pixel."""
    if prior.camera_depth_m is None:
        raise InputError("a calibration from one known range needs the camera's depth (the prior's "
                         "camera_depth_m, a depth gauge reading); it is unknown")
    sec = 1.0 / np.cos(prior.sun_water_angle_rad)
    if prior.fov_deg is None or prior.pitch_deg is None:
        return float(prior.camera_depth_m * sec + known_range_m)
    from colorshift.estimator.geometry import camera_from_prior, path_from_range

    cam = camera_from_prior(prior, method="calibration", shape=shape)
    ys, xs = np.nonzero(region)
    rays = cam.rays()
    d = rays[ys, xs].mean(axis=0)
    d = d / np.linalg.norm(d)
    return float(path_from_range(cam, known_range_m, prior.sun_water_angle_rad, rays=d))


def _check_family(att, absn, n: int, labels):
    att = np.asarray(att, float)
    if att.ndim != 2 or att.shape[0] < 2 or att.shape[1] != n:
        raise InputError(f"family_attenuation_per_m must be (M >= 2, {n}) spectra on the prior's grid, "
                         f"not shape {att.shape}")
    if not np.all(np.isfinite(att)) or np.any(att <= 0):
        raise InputError("family_attenuation_per_m must be finite and > 0")
    absn = att * 0.0 + np.nan if absn is None else np.asarray(absn, float)
    if absn.shape != att.shape:
        raise InputError(f"family_absorption_per_m must have the shape of the attenuations, {att.shape}")
    labels = tuple(str(x) for x in labels) if labels is not None else tuple(str(i) for i in range(len(att)))
    if len(labels) != len(att):
        raise InputError(f"family_labels has {len(labels)} names for {len(att)} spectra")
    return att, absn, labels


def calibrate_water(unfiltered, filtered, *, prior, known_range_m: float, region,
                    family_attenuation_per_m, family_absorption_per_m=None, family_labels=None,
                    start_index: float | None = None, tolerance: float = 1e-3,
                    **options) -> WaterCalibration:
    """Fit the water of ``prior`` from the pair and one known range (module docstring).

    ``region``: H x W bool mask of the pixels at ``known_range_m`` (m, > 0) from the camera (a
    board, or the rangefinder's spot); ``family_attenuation_per_m`` (M, N) and optionally
    ``family_absorption_per_m`` (M, N, else the prior's a/c ratio is kept) on the prior's grid,
    ordered from clearest to most turbid; ``family_labels`` their names; ``start_index`` the
    position of the water the user assumed (ties between several matching positions go to the
    nearest; default the family's middle); ``options`` go to the
    ``beer-lambert`` estimator (e.g. ``normal``). Returns a :class:`WaterCalibration`.
    """
    from colorshift.estimator import beer_lambert

    prior = require_prior(prior, method="calibration")
    u, f = np.asarray(unfiltered), np.asarray(filtered)
    if u.shape != f.shape or u.ndim != 3:
        raise InputError(f"the pair must be two H x W x 3 images of one shape, not {u.shape} and {f.shape}")
    reg = np.asarray(region, bool)
    if reg.shape != u.shape[:2] or not reg.any():
        raise InputError(f"region must be an H x W = {u.shape[:2]} bool mask with at least one pixel")
    try:
        r_known = float(known_range_m)
    except (TypeError, ValueError):
        raise InputError(f"known_range_m must be a number (m), not {known_range_m!r}") from None
    if not (np.isfinite(r_known) and r_known > 0):
        raise InputError(f"known_range_m = {known_range_m!r} must be a positive number of metres")
    att, absn, labels = _check_family(family_attenuation_per_m, family_absorption_per_m,
                                      prior.wavelength_nm.size, family_labels)
    p_star = known_path_m(prior, r_known, reg, u.shape[:2])
    ys, xs = np.nonzero(reg)
    box = (slice(ys.min(), ys.max() + 1), slice(xs.min(), xs.max() + 1))
    u_box, f_box, in_box = u[box], f[box], reg[box]
    ratio = np.divide(prior.absorption_per_m, prior.attenuation_per_m,
                      out=np.ones_like(prior.attenuation_per_m), where=prior.attenuation_per_m > 0)
    calls = [0]

    def prior_at(t):
        c = family_spectrum(att, t)
        a = family_spectrum(absn, t) if np.all(np.isfinite(absn)) else c * ratio
        return prior.replace(attenuation_per_m=c, absorption_per_m=np.minimum(a, c),
                             description=dict(prior.description, water=f"calibrated t={t:.4f}",
                                              calibrated=True))

    def path_at(t):
        calls[0] += 1
        res = beer_lambert.estimate(u_box, f_box, prior=prior_at(t), **options)
        p = np.asarray(res.maps["path_m"])[in_box & np.asarray(res.valid, bool)]
        p = p[np.isfinite(p)]
        return float(np.median(p)) if p.size else np.nan

    notes = []
    # P(t) is not monotone over the whole family, so the sign change of P(t) - P* nearest the
    # assumed water is sought outwards from it, member by member, then refined by regula falsi.
    m = len(att)
    t0 = float(np.clip(m // 2 if start_index is None else start_index, 0, m - 1))
    order = sorted(range(m), key=lambda i: (abs(i - t0), i))
    resid: dict = {}
    bracket = None
    for i in order:
        resid[i] = path_at(float(i)) - p_star
        hits = [j for j in (i - 1, i) if j in resid and j + 1 in resid
                and np.isfinite(resid[j]) and np.isfinite(resid[j + 1])
                and np.sign(resid[j]) != np.sign(resid[j + 1])]
        if hits:
            bracket = min(hits, key=lambda j: abs(j + 0.5 - t0))
            break
    if bracket is not None:
        lo, hi = float(bracket), float(bracket + 1)
        r_lo, r_hi = resid[bracket], resid[bracket + 1]
        t, r_t, side = lo, r_lo, 0
        for _ in range(60):
            if r_lo == 0.0 or r_hi == 0.0:
                t, r_t = (lo, r_lo) if r_lo == 0.0 else (hi, r_hi)
                break
            t = (lo * r_hi - hi * r_lo) / (r_hi - r_lo)          # the secant's zero
            r_t = path_at(t) - p_star
            if not np.isfinite(r_t):
                raise InputError(f"calibration: no usable pixels in the region at t = {t:.4f}")
            if np.sign(r_t) == np.sign(r_lo):
                lo, r_lo = t, r_t
                r_hi = r_hi / 2 if side == -1 else r_hi           # Illinois: no stalled end
                side = -1
            else:
                hi, r_hi = t, r_t
                r_lo = r_lo / 2 if side == 1 else r_lo
                side = 1
            if hi - lo <= tolerance or abs(r_t) <= 1e-4:
                break
        p_t = r_t + p_star
    else:
        fin = {i: r for i, r in resid.items() if np.isfinite(r)}
        if not fin:
            raise InputError("calibration: the region has no usable pixels for beer-lambert with "
                             "any member of the family (saturated, too dark or outside the model)")
        j = min(fin, key=lambda i: abs(fin[i]))
        t, p_t = float(j), float(fin[j] + p_star)
        notes.append(f"no member of the family gives the known path; the closest ({labels[j]}) "
                     f"misses it by {p_t - p_star:+.3f} m")
    nearest = labels[int(round(t))]
    notes.append(f"water fitted to t = {t:.4f} on the family {labels[0]}..{labels[-1]} "
                 f"(nearest {nearest}) from a known range of {r_known:.3f} m (path {p_star:.3f} m)")
    out = prior_at(t)
    out = out.replace(description=dict(out.description, calibration={
        "known_range_m": r_known, "known_path_m": p_star, "index": t, "nearest": nearest,
        "family": list(labels), "region_pixels": int(reg.sum())}))
    return WaterCalibration(out, float(t), nearest, p_star, float(p_t), float(p_t - p_star),
                            calls[0], tuple(notes))
