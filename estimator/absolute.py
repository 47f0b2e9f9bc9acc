"""Absolute range: beyond the thesis.

Two ways, both returning maps ``range_m`` (metres from the camera along each pixel's ray) and
``range_sigma_m`` (standard error from the noise model):

``mode="physics"`` (default). The camera's depth z_c (a pressure sensor), its pose and field of
view, the water's IOPs, the camera's sensitivities and the filter are known (the prior). For the
pixel whose unit ray is d, a point at range r lies at depth z = z_c - r d_z; the sun's light
reaching it crossed P_s = z sec(theta_w) + r of water, the sky's at angle theta_q
P_q = z sec(theta_q) + r (:mod:`colorshift.estimator.attenuation`). The six measured values (three channels
x two images) give three within-channel log ratios m_k = ln(U_k/F_k), from which the unknown
reflectance cancels for a surface that is grey within each band; r is the weighted least-squares
solution of

    m_k = g_k(r; d_z),   k = red, green, blue,   weights 1/sigma_mk^2 (noise model),

solved per pixel by Gauss-Newton from the beer-lambert path estimate, with g_k tabulated over
(d_z, r). The standard error is (sum_k g_k'^2 / sigma_mk^2)^-1/2. Surfaces are assumed square
to the optical axis unless ``normal`` says otherwise (it sets the sun/sky balance).

``mode="anchor"``: one range known at one pixel (a single-point laser rangefinder, the thesis's
recommendation, chapter V). The beer-lambert path map is shifted by the constant that makes the
anchor pixel's range right (an unknown exposure ratio shifts all log ratios by one constant,
and to first order the paths too) and converted to range with the camera geometry; without
camera geometry in the prior, range differences are taken equal to path differences (level camera,
objects near its depth). :func:`anchor_map` anchors any relative map, e.g. the thesis's.
"""

from __future__ import annotations

import numpy as np

from colorshift.errors import InputError, check_choice

from colorshift.estimator import beer_lambert as bl
from colorshift.estimator.geometry import camera_from_prior, path_from_range, range_from_path
from colorshift.estimator.inputs import CHANNELS, OK, REASONS, check_pair
from colorshift.estimator.prior import require as require_prior
from colorshift.estimator.result import EstimateResult

from .options import ABSOLUTE_MODES as MODES
DZ_STEP = 0.01          # ray elevation (sine) grid of the range tables


# ---------------------------------------------------------------------------------------------
# Physics inversion


def _range_tables(tables, normal, *, depth_m, dz_nodes, range_max_m, range_step_m):
    """g_k(r; d_z) and U, F on the grid dz_nodes x ranges: arrays (3, n_dz, n_r)."""
    r = np.arange(0.0, range_max_m + range_step_m / 2, range_step_m)
    cos_s, a_q = tables.light_weights(normal)
    sec_w = 1.0 / np.cos(tables.sun_water_angle_rad)
    dz = np.asarray(dz_nodes, dtype=float)[:, None]
    z = depth_m - r[None, :] * dz                                 # (n_dz, n_r)
    above = z < 0
    z = np.where(above, 0.0, z)
    v = cos_s * tables.lookup(tables.sun, z * sec_w + r[None, :]) if cos_s > 0 else 0.0
    for theta, a in zip(tables.sky_theta_rad, a_q):
        if a > 0:
            v = v + a * tables.lookup(tables.sky, z / np.cos(theta) + r[None, :])
    v = np.broadcast_to(v, (2, 3) + z.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.log(v[0] / v[1])
    g = np.where(above[None], np.nan, g)
    return r, g


def _interp2(table, dz_nodes, r_nodes, dz, r):
    """Bilinear interpolation of table (..., n_dz, n_r) at per-pixel (dz, r); NaN outside."""
    ndz, nr = len(dz_nodes), len(r_nodes)
    x = (dz - dz_nodes[0]) / (dz_nodes[1] - dz_nodes[0]) if ndz > 1 else np.zeros_like(dz)
    y = (r - r_nodes[0]) / (r_nodes[1] - r_nodes[0])
    inside = (x >= 0) & (x <= ndz - 1) & (y >= 0) & (y <= nr - 1)
    x = np.clip(np.where(inside, x, 0.0), 0, max(ndz - 1, 0))
    y = np.clip(np.where(inside, y, 0.0), 0, nr - 1)
    i = np.minimum(np.floor(x).astype(np.intp), max(ndz - 2, 0))
    j = np.minimum(np.floor(y).astype(np.intp), nr - 2)
    fx = x - i if ndz > 1 else np.zeros_like(x)
    fy = y - j
    i1 = np.minimum(i + 1, ndz - 1)
    t00, t01 = table[..., i, j], table[..., i, j + 1]
    t10, t11 = table[..., i1, j], table[..., i1, j + 1]
    v = (t00 * (1 - fx) * (1 - fy) + t10 * fx * (1 - fy) + t01 * (1 - fx) * fy + t11 * fx * fy)
    dv = ((t01 - t00) * (1 - fx) + (t11 - t10) * fx) / (r_nodes[1] - r_nodes[0])
    return np.where(inside, v, np.nan), np.where(inside, dv, np.nan)


def _physics(u, f, *, prior, min_snr, iterations, range_max_m, range_step_m, normal,
             model_options):
    s = bl.setup(u, prior=prior, method="absolute", normal=normal, **model_options)
    for cal, img, name in zip(s.calibration, (u, f), ("unfiltered", "filtered")):
        cal.check_values(img, name=name)
    for cal, name in zip(s.calibration, ("unfiltered", "filtered")):
        if not cal.exposure_known:
            raise InputError(f"method 'absolute' needs the {name} image's exposure: the "
                             f"prior's exposure_scales[{name == 'filtered':d}] is unknown (or give "
                             "exposure_scales=(u, f), or radiance input)")
    cam = camera_from_prior(prior, method="absolute", shape=u.shape)
    rays = cam.rays()
    dz_pix = rays[..., 2]
    # pilot: the beer-lambert path, as range; it also bounds the range grid
    pilot = bl.estimate(u, f, prior=prior, min_snr=min_snr, normal=normal, **model_options)
    r_pilot = range_from_path(cam, pilot.maps["path_m"], s.tables.sun_water_angle_rad, rays)
    fin = r_pilot[np.isfinite(r_pilot) & (r_pilot > 0)]
    grid_max = min(range_max_m, (1.5 * float(fin.max()) + 2.0) if fin.size else range_max_m)
    lo, hi = float(dz_pix.min()) - DZ_STEP, float(dz_pix.max()) + DZ_STEP
    dz_nodes = np.linspace(lo, hi, max(2, int(np.ceil((hi - lo) / DZ_STEP)) + 1))
    r_nodes, g_tab = _range_tables(s.tables, s.normal, depth_m=float(cam.depth_m),
                                   dz_nodes=dz_nodes, range_max_m=grid_max,
                                   range_step_m=range_step_m)
    # per-channel log ratios, their noise, and status
    shape = u.shape[:2]
    m = np.empty((3,) + shape)
    wgt = np.zeros((3,) + shape)
    status = np.zeros((3,) + shape, dtype=np.uint8)
    cal_u, cal_f = s.calibration
    from colorshift.estimator.inputs import combine_status
    for k in range(3):
        uk, fk = u[..., k], f[..., k]
        status[k] = combine_status(cal_u.status(uk, min_snr=min_snr, channel=k),
                                   cal_f.status(fk, min_snr=min_snr, channel=k))
        with np.errstate(divide="ignore", invalid="ignore"):
            m[k] = np.log(cal_u.linear(uk, k) / cal_f.linear(fk, k))
            sig = np.hypot(cal_u.log_sigma(uk, k), cal_f.log_sigma(fk, k))
            wgt[k] = np.where(status[k] == OK, 1.0 / sig**2, 0.0)
    m = np.where(status == OK, m, 0.0)
    r = r_pilot
    usable = (wgt > 0).any(axis=0) & np.isfinite(r)
    r = np.clip(np.where(usable, r, 1.0), 0.0, grid_max)
    info_sum = np.zeros(shape)
    for _ in range(int(iterations)):
        g, dg = _interp2(g_tab, dz_nodes, r_nodes, dz_pix, r)
        res = np.where(wgt > 0, m - np.nan_to_num(g), 0.0)
        dg = np.nan_to_num(dg)
        info_sum = np.sum(wgt * dg**2, axis=0)
        grad = np.sum(wgt * dg * res, axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(info_sum > 0, grad / info_sum, 0.0)
        step = np.clip(step, -2.0, 2.0)
        r = np.clip(r + step, 0.0, grid_max)
    g, dg = _interp2(g_tab, dz_nodes, r_nodes, dz_pix, r)
    dg = np.nan_to_num(dg)
    info_sum = np.sum(wgt * dg**2, axis=0)
    # converged inside the model? (not pinned at a bound, and the residual is noise-sized)
    z_point = float(cam.depth_m) - r * dz_pix
    inside = (r > 0) & (r < grid_max) & (z_point >= 0) & np.isfinite(g).all(axis=0)
    valid = usable & inside & (info_sum > 0)
    with np.errstate(divide="ignore"):
        sigma = np.where(valid, 1.0 / np.sqrt(np.where(info_sum > 0, info_sum, 1.0)), np.nan)
    range_map = np.where(valid, r, np.nan)
    masked = {f"{c}.{REASONS[code]}": int(np.count_nonzero(status[k] == code))
              for k, c in enumerate(CHANNELS) for code in REASONS if REASONS[code] != "outside_model"}
    masked["no_usable_channel"] = int(np.count_nonzero(~usable))
    masked["outside_model"] = int(np.count_nonzero(usable & ~inside))
    notes = s.notes + (f"camera at {cam.depth_m:g} m, pitch {cam.pitch_deg:g} deg; range solved "
                       f"per pixel by {iterations} Gauss-Newton steps on the three log ratios",)
    info = {"model": s.model.description, "range_max_m": range_max_m,
            "dz_nodes": len(dz_nodes), "range_step_m": range_step_m}
    maps = {"range_m": range_map, "range_sigma_m": sigma,
            "path_m": np.where(valid, path_from_range(cam, r, s.tables.sun_water_angle_rad, rays),
                               np.nan)}
    return EstimateResult("absolute", maps, "range_m", 1, valid, masked, "range", notes, info)


# ---------------------------------------------------------------------------------------------
# One known range


def _anchor_value(values, valid, row: int, col: int, radius: int) -> float:
    h, w = values.shape
    if not (0 <= row < h and 0 <= col < w):
        raise InputError(f"anchor pixel (row {row}, col {col}) is outside the {w}x{h} image")
    r0, r1 = max(0, row - radius), min(h, row + radius + 1)
    c0, c1 = max(0, col - radius), min(w, col + radius + 1)
    win = values[r0:r1, c0:c1][valid[r0:r1, c0:c1]]
    if win.size == 0:
        raise InputError(f"no valid pixel within {radius} px of the anchor (row {row}, col {col}); "
                         "choose an anchor on a surface with usable signal")
    return float(np.median(win))


def _check_anchor(anchor):
    try:
        row, col, rng = anchor
        row, col, rng = int(row), int(col), float(rng)
    except (TypeError, ValueError):
        raise InputError(f"anchor must be (row, col, range_m), not {anchor!r}") from None
    if not (np.isfinite(rng) and rng > 0):
        raise InputError(f"anchor range {rng!r} m must be a positive number")
    return row, col, rng


def anchor_map(values, valid, *, anchor, sense: int = 1, scale_m_per_unit: float = 1.0,
               radius_px: int = 2):
    """range = r_a + sense * scale * (value - value_a): anchor a relative map at one pixel.

    ``value_a`` is the median of the valid values within ``radius_px`` of the anchor pixel.
    Returns the range map (NaN where not ``valid``)."""
    row, col, rng = _check_anchor(anchor)
    v = np.asarray(values, dtype=float)
    ok = np.asarray(valid, dtype=bool) & np.isfinite(v)
    va = _anchor_value(v, ok, row, col, int(radius_px))
    return np.where(ok, rng + int(sense) * float(scale_m_per_unit) * (v - va), np.nan)


def _anchor(u, f, *, prior, anchor, radius_px, min_snr, model_options):
    row, col, rng = _check_anchor(anchor)
    base = bl.estimate(u, f, prior=prior, min_snr=min_snr, **model_options)
    path = base.maps["path_m"]
    valid = base.valid.copy()
    p_a = _anchor_value(path, valid & np.isfinite(path), row, col, int(radius_px))
    sigma_p = base.maps["path_sigma_m"]
    notes = list(base.notes)
    try:
        cam = camera_from_prior(prior, method="absolute", shape=u.shape)
    except InputError:
        cam = None
    if cam is not None:
        s = bl.setup(u, prior=prior, method="absolute", **model_options)
        rays = cam.rays()
        theta_w = s.tables.sun_water_angle_rad
        target_p = float(path_from_range(cam, np.array(rng), theta_w, rays[row, col][None, :])[0])
        shift = target_p - p_a
        r = range_from_path(cam, path + shift, theta_w, rays)
        k = np.abs(1.0 - rays[..., 2] / np.cos(theta_w))
        sigma = sigma_p / k
        notes.append(f"anchored at (row {row}, col {col}) = {rng:g} m: path shifted by {shift:+.3f} m")
    else:
        r = rng + (path - p_a)
        sigma = sigma_p
        notes.append("no camera geometry in the prior: range differences taken equal to path "
                     "differences (level camera, objects near its depth)")
    sig_a = _anchor_value(sigma, valid & np.isfinite(sigma), row, col, int(radius_px))
    sigma = np.hypot(sigma, sig_a)
    valid &= np.isfinite(r) & (r > 0)
    maps = {"range_m": np.where(valid, r, np.nan), "range_sigma_m": np.where(valid, sigma, np.nan),
            "path_m": path}
    masked = dict(base.masked)
    masked["negative_range"] = int(np.count_nonzero(base.valid & ~valid))
    info = {"anchor": {"row": row, "col": col, "range_m": rng, "path_m": p_a},
            "base": base.info}
    return EstimateResult("absolute", maps, "range_m", 1, valid, masked, "range",
                          tuple(notes), info, base.extras)


def estimate(unfiltered, filtered, *, prior=None, mode: str = "physics", anchor=None,
             anchor_radius_px: int = 2, min_snr: float = 3.0, iterations: int = 6,
             range_max_m: float = 30.0, range_step_m: float = 0.02, normal="auto",
             crop: bool = False, **model_options) -> EstimateResult:
    """Absolute range maps (see the module docstring). ``prior``: the
    :class:`~colorshift.estimator.prior.OpticsPrior` (required). ``mode``: ``"physics"`` (the
    prior must know the camera depth, pose and field of view and both exposures) or
    ``"anchor"`` (needs ``anchor=(row, col, range_m)``). Other options as
    :func:`colorshift.estimator.beer_lambert.estimate`."""
    prior = require_prior(prior, method="absolute")
    check_choice(mode, MODES, name="absolute mode")
    u, f = check_pair(unfiltered, filtered, crop=crop)
    if mode == "anchor":
        if anchor is None:
            raise InputError("mode 'anchor' needs anchor=(row, col, range_m): one known range")
        return _anchor(u, f, prior=prior, anchor=anchor, radius_px=anchor_radius_px,
                       min_snr=min_snr, model_options=dict(model_options, normal=normal))
    if anchor is not None:
        raise InputError("anchor is only used with mode='anchor'")
    for name, v, lo, hi in (("iterations", iterations, 1, 50), ("range_max_m", range_max_m, 0.5, 90.0),
                            ("range_step_m", range_step_m, 0.001, 0.5)):
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise InputError(f"{name} must be a number, not {v!r}") from None
        if not (lo <= x <= hi):
            raise InputError(f"{name} = {v!r} is outside {lo:g} to {hi:g}")
    return _physics(u, f, prior=prior, min_snr=float(min_snr), iterations=int(iterations),
                    range_max_m=float(range_max_m), range_step_m=float(range_step_m),
                    normal=normal, model_options=model_options)
