"""Colour-shift ranging done right: per-channel effective attenuation, linear signal, masks.

The thesis's idea, kept: in each colour channel the ratio of the unfiltered to the filtered
value depends on how much water the light crossed. What changes:

1. Pixel values are linearised (sRGB decoded, or linear/RAW input taken as is) and the
   exposure scale and white-balance gains of each image are divided out when the prior
   gives them (:class:`colorshift.estimator.inputs.Calibration`). Without them the log ratio has an unknown
   offset and the result is relative.
2. The ratio's dependence on path comes from the spectral model of the camera, filter, water
   and daylight that the prior describes (:mod:`colorshift.estimator.prior`,
   :mod:`colorshift.estimator.attenuation`): per channel,
   g_k(P) = ln(U_k/F_k) for a grey surface, whose slope is the difference of two wide-band
   effective attenuations (Akkaynak & Treibitz, CVPR 2018, DOI 10.1109/CVPR.2018.00703). A
   single wavelength's coefficient (the thesis's phi) would predict no dependence at all.
   Each channel's measured log ratio is inverted on the monotone branch of g_k, giving a path
   estimate P_k (m of water, surface -> object -> camera) with a standard error from the noise
   model, sigma_P = sigma_m / |g_k'(P)|.
3. The channels are combined by inverse-variance weighting: P = sum w_k P_k / sum w_k,
   w_k = 1 / sigma_Pk^2, sigma_P = (sum w_k)^-1/2. Red carries most of the information behind a
   red filter (|g'| ~ 0.03 /m in clear water, green ~ 0.01, blue ~ 0.001).
4. Pixel-channels with no usable signal are masked, never clamped: ``saturated`` (the code a
   full well gives), ``zero``, ``below_noise_floor`` (SNR < ``min_snr`` in either image),
   ``outside_model`` (a log ratio the model cannot produce on its monotone branch). The result
   counts them per channel (``"red.zero"``, ...) and counts pixels with no usable channel at all.
5. Optionally (``segment=True``), open water and bright bottom (sand) are found from the blue
   channel, as the thesis recommends, and masked (:func:`segment_blue`).

The model assumes a grey surface within each channel's band, direct sun and sky light only
(no backscatter, no forward scattering into the beam), and a surface orientation (``normal``)
that sets the sun/sky balance; the sky's extra path below the surface uses the camera's depth
as the object's (``depth_hint_m``). Each is a source of error the validation harness measures.

Speed: for 8-bit pairs every per-channel quantity is a function of the two codes only, so it is
tabulated once per calibration over the 65536 code pairs and looked up per pixel, in one
compiled pass (:mod:`colorshift.estimator._kernels`, numba) that writes every map once; without numba, or
with ``COLORSHIFT_JIT=0``, numpy does the same look-ups in row blocks (the same bits, about 4
times slower). For video, pass ``out=`` buffers and reuse them (docs/estimators.md, Speed).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from colorshift.errors import InputError, check_choice

from colorshift.estimator import _kernels
from colorshift.estimator import attenuation as att
from colorshift.estimator.inputs import (CHANNELS, OK, OUTSIDE_MODEL, REASONS, Calibration, calibrations,
                                        check_pair, combine_status)
from colorshift.estimator.prior import require as require_prior
from colorshift.estimator.result import EstimateResult

MAP_KEYS = ("path_m", "path_sigma_m", "path_red_m", "path_green_m", "path_blue_m")
from .options import NORMALS
from .segment import SEGMENT_LABELS, otsu_threshold, segment_blue  # noqa: F401  (the segment option; re-exported)


# ---------------------------------------------------------------------------------------------
# Setting up the model from the prior and options


@dataclass(frozen=True, eq=False)
class Setup:
    """Everything an estimate needs besides the pixels."""

    tables: att.SpectralTables
    model: att.PathModel
    calibration: tuple[Calibration, Calibration]
    normal: np.ndarray
    depth_hint_m: float
    notes: tuple[str, ...]


def _resolve_normal(normal, prior, *, method: str):
    from colorshift import pinhole

    if isinstance(normal, str):
        check_choice(normal, NORMALS, name="surface normal")
        if normal == "up":
            return np.array([0.0, 0.0, 1.0]), "surfaces assumed horizontal (facing up)"
        if normal == "auto" and prior.pitch_deg is None:
            return np.array([0.0, -1.0, 0.0]), ("no camera pose in the prior: surfaces assumed "
                                                "vertical, facing a camera that looks along +y")
        if prior.pitch_deg is None:
            raise InputError(f"method {method!r} with normal='camera-axis' needs the prior's "
                             "pitch_deg (optical-axis elevation, deg); it is unknown")
        fwd = pinhole.forward_from_angles(prior.azimuth_deg or 0.0, prior.pitch_deg)
        return -fwd, "surfaces assumed square to the optical axis (fronto-parallel)"
    n = np.asarray(normal, dtype=float)
    if n.shape != (3,) or not np.all(np.isfinite(n)) or np.linalg.norm(n) == 0:
        raise InputError(f"normal must be 'auto', 'camera-axis', 'up' or a 3-vector, not {normal!r}")
    return n / np.linalg.norm(n), "surface normal given"


_SETUP_CACHE: dict = {}


def setup(unfiltered, *, prior, method: str = "beer-lambert", **kwargs) -> Setup:
    """Build the spectral model and the calibrations from ``prior``
    (:class:`~colorshift.estimator.prior.OpticsPrior`) and explicit options (options win).
    Cached on the prior's digest and the options, when they are plain values (names,
    numbers), so a video loop pays it once."""
    import json

    prior = require_prior(prior, method=method)
    dtype = np.asarray(unfiltered).dtype
    try:
        key = json.dumps({"dtype": dtype.str, "options": kwargs, "method": method,
                          "prior": prior.digest}, sort_keys=True, allow_nan=True)
    except (TypeError, ValueError):
        key = None                      # arrays among the options: no caching
    if key is not None and key in _SETUP_CACHE:
        return _SETUP_CACHE[key]
    out = _setup(dtype, prior=prior, method=method, **kwargs)
    if key is not None:
        if len(_SETUP_CACHE) > 32:
            _SETUP_CACHE.clear()
        _SETUP_CACHE[key] = out
    return out


def _setup(dtype, *, prior, method: str, kind=None, encoding=None, bit_depth=None,
           exposure_scales=None, white_balance_gains=None, normal="auto", depth_hint_m=None,
           attenuation: str = "beam", reflectance=None) -> Setup:
    notes = []
    tables = att.spectral_tables(prior, reflectance=reflectance, attenuation=attenuation)
    n, note = _resolve_normal(normal, prior, method=method)
    notes.append(note)
    if depth_hint_m is None:
        depth_hint_m = prior.camera_depth_m
        if depth_hint_m is None:
            depth_hint_m = 0.0
            notes.append("no camera depth in the prior: sky light taken to cross as much water "
                         "as the sun's")
        else:
            notes.append("sky light's extra path below the surface computed at the camera's depth")
    model = _cached_model(tables, n, float(depth_hint_m))
    cal = calibrations(prior, dtype=dtype, kind=kind, encoding=encoding, bit_depth=bit_depth,
                       exposure_scales=exposure_scales, white_balance_gains=white_balance_gains)
    if any(c.jpeg for c in cal):
        notes.append("JPEG input: block artefacts are not in the noise model")
    notes.append(f"model: {prior.summary()}, attenuation {attenuation}, grey surfaces")
    return Setup(tables, model, cal, n, float(depth_hint_m), tuple(notes))


_MODEL_CACHE: dict = {}


def _cached_model(tables, normal, depth_hint_m):
    key = (id(tables), tuple(np.round(normal, 12)), round(depth_hint_m, 9))
    hit = _MODEL_CACHE.get(key)
    if hit is not None and hit[0] is tables:
        return hit[1]
    model = att.path_model(tables, normal=normal, depth_hint_m=depth_hint_m)
    if len(_MODEL_CACHE) > 32:
        _MODEL_CACHE.clear()
    _MODEL_CACHE[key] = (tables, model)
    return model


# ---------------------------------------------------------------------------------------------
# Per-channel evaluation: the same function for a whole image or for the 65536 code pairs


def channel_log_ratio(model: att.PathModel, k: int, cal_u: Calibration, cal_f: Calibration,
                      u_values, f_values, *, min_snr: float):
    """For one channel's values: the measured log ratio m = ln(U/F) of the linear signals, its
    standard deviation from the noise model, the path on the model's branch (NaN where
    unusable) and the status code (``outside_model`` where m is off the branch)."""
    lu = cal_u.linear(u_values, k)
    lf = cal_f.linear(f_values, k)
    status = combine_status(cal_u.status(u_values, min_snr=min_snr, channel=k),
                            cal_f.status(f_values, min_snr=min_snr, channel=k))
    with np.errstate(divide="ignore", invalid="ignore"):
        m = np.log(lu / lf)
        sigma_m = np.hypot(cal_u.log_sigma(u_values, k), cal_f.log_sigma(f_values, k))
    ok = status == OK
    path = model.invert(k, np.where(ok, m, 0.0))
    status = np.where(ok & ~np.isfinite(path), OUTSIDE_MODEL, status).astype(np.uint8)
    ok = status == OK
    return np.where(ok, m, np.nan), np.where(ok, sigma_m, np.nan), np.where(ok, path, np.nan), status


def channel_estimate(model: att.PathModel, k: int, cal_u: Calibration, cal_f: Calibration,
                     u_values, f_values, *, min_snr: float, slope_path_m: float | None = None):
    """For one channel's unfiltered and filtered values (same shape): the path P (m, NaN where
    unusable), its standard error (m), the weight 1/sigma^2 (0 where unusable) and the status
    code. ``u_values``, ``f_values`` are never modified.

    sigma = sigma_m / |g_k'| with g_k' taken at ``slope_path_m`` (the image's pilot path) when
    given, else at each pixel's own estimate. A common slope keeps a wild estimate in a weak
    channel from claiming a small error where its model curve happens to be steep."""
    _, sigma_m, path, status = channel_log_ratio(model, k, cal_u, cal_f, u_values, f_values,
                                                 min_snr=min_snr)
    ok = status == OK
    at = np.where(ok, path, 0.0) if slope_path_m is None else float(slope_path_m)
    slope = np.abs(model.slope_at(k, at))
    with np.errstate(divide="ignore", invalid="ignore"):
        sigma = sigma_m / slope
        weight = np.where(ok & (sigma > 0) & np.isfinite(sigma), 1.0 / sigma**2, 0.0)
    # a channel with no sensitivity to path (zero slope) is usable but carries no weight
    return path, np.where(ok, sigma, np.nan), weight, status


def reference_channel(model: att.PathModel, path_m: float) -> int:
    """The channel whose log ratio changes fastest with path near ``path_m``."""
    slopes = [abs(float(model.slope_at(k, max(0.0, float(path_m))))) for k in range(3)]
    return int(np.argmax(slopes))


_SCRATCH = threading.local()


def _pilot_scratch(n: int) -> np.ndarray:
    """This thread's scratch array for the pilot's samples (kept from call to call)."""
    a = getattr(_SCRATCH, "pilot", None)
    if a is None or a.size < n:
        a = _SCRATCH.pilot = np.empty(n)
    return a


def pilot_path(u, f, setup_: Setup, *, min_snr: float, max_samples: int = 20000) -> float:
    """The median path of the most sensitive channel over a subsample of pixels: the point at
    which the channels' slopes are evaluated for their weights (rounded to 5 cm)."""
    p_hint = setup_.depth_hint_m / np.cos(setup_.tables.sun_water_angle_rad)
    ref = reference_channel(setup_.model, p_hint)
    n = u.shape[0] * u.shape[1]
    step = max(1, int(np.ceil(n / max_samples)))
    from colorshift.estimator.beer_lambert_passes import _tables_uint8   # no cycle at import

    kern = _kernels.get() if u.dtype == np.uint8 else None
    if kern is not None:              # the same samples, gathered in one compiled loop
        t8 = _tables_uint8(setup_, min_snr=min_snr)
        p = _pilot_scratch(-(-n // step))
        p = p[:kern.pilot_samples(_kernels.flat(u), _kernels.flat(f), t8.path[ref], step, ref,
                                  p)]                          # the finite ones only
        p0 = float(np.median(p, overwrite_input=True)) if p.size else p_hint   # a scratch
        return round(p0 / 0.05) * 0.05
    uu = u.reshape(-1, 3)[::step, ref]
    ff = f.reshape(-1, 3)[::step, ref]
    if u.dtype == np.uint8:
        t8 = _tables_uint8(setup_, min_snr=min_snr)
        p = t8.path[ref][(ff.astype(np.intp) << 8) | uu]
    else:
        p, *_ = channel_estimate(setup_.model, ref, *setup_.calibration, uu, ff,
                                 min_snr=min_snr, slope_path_m=p_hint)
    p = p[np.isfinite(p)]
    p0 = float(np.median(p)) if p.size else p_hint
    return round(p0 / 0.05) * 0.05


def _relative_setup(u, f, setup_: Setup, *, min_snr: float, max_samples: int = 20000):
    """Unknown exposures: one ratio x = s_f / s_u shifts every channel's log ratio by the same
    ln x (white balance known or none). Estimate it from the channels' consistency: the shift
    that makes the two most path-sensitive channels agree on the median pixel's path. If they
    cannot agree (too few usable pixels, no crossing), fall back to putting the median of the
    most sensitive channel at the depth-only path. Returns (setup, how, shift)."""
    from dataclasses import replace

    model = setup_.model
    p_nom = setup_.depth_hint_m / np.cos(setup_.tables.sun_water_angle_rad)
    cal_u, cal_f = (replace(c, exposure_scale=1.0) for c in setup_.calibration)
    n = u.shape[0] * u.shape[1]
    step = max(1, int(np.ceil(n / max_samples)))
    uu = u.reshape(-1, 3)[::step]
    ff = f.reshape(-1, 3)[::step]
    m, ok = [], []
    for k in range(3):
        ok_k = combine_status(cal_u.status(uu[:, k], min_snr=min_snr, channel=k),
                              cal_f.status(ff[:, k], min_snr=min_snr, channel=k)) == OK
        with np.errstate(divide="ignore", invalid="ignore"):
            m.append(np.log(cal_u.linear(uu[:, k], k) / cal_f.linear(ff[:, k], k)))
        ok.append(ok_k)
    order = np.argsort([-abs(float(model.slope_at(k, max(p_nom, 0.0)))) for k in range(3)])
    a, b = int(order[0]), int(order[1])
    both = ok[a] & ok[b]
    shift, how = None, "nominal"
    if np.count_nonzero(both) >= 20:
        deltas = np.arange(-4.0, 4.0001, 0.01)
        ma, mb = m[a][both], m[b][both]
        h = np.full(len(deltas), np.nan)
        for i, d in enumerate(deltas):
            diff = model.invert(a, ma + d) - model.invert(b, mb + d)
            fin = np.isfinite(diff)
            if np.count_nonzero(fin) >= 0.5 * diff.size:
                h[i] = np.median(diff[fin])
        # P_a - P_b falls as the shift grows (the less sensitive channel's path grows faster):
        # only a crossing from + to - is the consistent one
        cross = np.flatnonzero((h[:-1] > 0) & (h[1:] < 0))
        if cross.size == 1:
            i = int(cross[0])
            shift = float(deltas[i] - h[i] * (deltas[i + 1] - deltas[i]) / (h[i + 1] - h[i]))
            how = f"{CHANNELS[a]}/{CHANNELS[b]} consistency"
    if shift is None:
        ref_ok = ok[a]
        g_nom = float(np.interp(p_nom, model.path_m, model.log_ratio[a]))
        shift = g_nom - float(np.median(m[a][ref_ok])) if ref_ok.any() else 0.0
    # m' = ln(U / 1) - ln(F / x) = m + ln x
    cal_f = replace(cal_f, exposure_scale=float(np.exp(round(shift, 5))))
    return replace(setup_, calibration=(cal_u, cal_f)), a, how, shift


def estimate(unfiltered, filtered, *, prior=None, min_snr: float = 3.0, channels=CHANNELS,
             segment: bool = False, crop: bool = False, out: dict | None = None,
             **model_options) -> EstimateResult:
    """Path-length maps from one pair (see the module docstring).

    Returns an :class:`~colorshift.estimator.result.EstimateResult` with maps ``path_m`` (the combined
    estimate, primary), ``path_sigma_m`` (its standard error from the noise model) and
    ``path_red_m``, ``path_green_m``, ``path_blue_m`` (each channel alone). ``quantity`` is
    ``"path"`` when both exposures are known, else ``"relative"`` (then ``path_m`` is the most
    path-sensitive channel's estimate, with an unknown offset). ``sense`` is +1.

    Options: ``min_snr`` (noise floor, default 3), ``channels`` combined (default all three),
    ``segment`` (mask open water and sand, :func:`segment_blue`), ``crop`` (as the thesis),
    ``out`` (preallocated H x W C-contiguous float64 maps under the keys of :data:`MAP_KEYS`
    and a bool ``valid``, overwritten and returned: reusing them from frame to frame is the
    real-time mode, as new 1920 x 1080 maps cost more than 16 ms in page faults alone), and
    for the model ``kind`` ("processed"/"radiance"), ``encoding``, ``bit_depth``,
    ``exposure_scales`` (unfiltered, filtered), ``white_balance_gains``, ``normal``,
    ``depth_hint_m``, ``attenuation`` ("beam"/"absorption"), ``reflectance`` (on the prior's
    grid), each overriding the prior.

    ``prior``: the :class:`~colorshift.estimator.prior.OpticsPrior` the model is built from
    (required; :mod:`colorshift.validation.priors` builds one from a pair's metadata).
    """
    prior = require_prior(prior, method="beer-lambert")
    u, f = check_pair(unfiltered, filtered, crop=crop)
    try:
        min_snr = float(min_snr)
    except (TypeError, ValueError):
        raise InputError(f"min_snr must be a number, not {min_snr!r}") from None
    if not (np.isfinite(min_snr) and min_snr >= 0):
        raise InputError(f"min_snr = {min_snr!r} must be a finite number >= 0")
    chans = (channels,) if isinstance(channels, str) else tuple(channels)
    for c in chans:
        check_choice(c, CHANNELS, name="channel")
    if not chans:
        raise InputError("channels must name at least one of red, green, blue")
    s = setup(u, prior=prior, **model_options)
    for cal, img, name in zip(s.calibration, (u, f), ("unfiltered", "filtered")):
        if not (img.dtype == np.uint8 and cal.top >= 255):     # else no code can be too high
            cal.check_values(img, name=name)
    notes = list(s.notes)
    relative = not all(c.exposure_known for c in s.calibration)
    fused = tuple(sorted(CHANNELS.index(c) for c in set(chans)))
    if relative:
        s, ref, how, shift = _relative_setup(u, f, s, min_snr=min_snr)
        if how == "nominal":
            fused = (ref,)
            notes.append(f"exposure scales unknown: the log ratios' common offset ({shift:+.4f}) "
                         "is set so that the median pixel's path is the depth-only path; path_m "
                         f"is the {CHANNELS[ref]} channel's alone: relative, up to a constant")
        else:
            notes.append(f"exposure scales unknown: the log ratios' common offset ({shift:+.4f}) "
                         f"was estimated from {how} (grey surfaces assumed); still reported "
                         "as relative")
    pilot_m = pilot_path(u, f, s, min_snr=min_snr)
    from colorshift.estimator.beer_lambert_passes import _output_buffers, _run_general, _run_uint8, _run_uint8_jit

    bufs = _output_buffers(out, u.shape[:2])
    kern = _kernels.get() if u.dtype == np.uint8 else None
    n_valid = None
    if kern is not None:
        counts, n_valid = _run_uint8_jit(kern, u, f, s, min_snr=min_snr, fused=fused, bufs=bufs,
                                         pilot_m=pilot_m)
    elif u.dtype == np.uint8:
        counts = _run_uint8(u, f, s, min_snr=min_snr, fused=fused, bufs=bufs, pilot_m=pilot_m)
    else:
        counts = _run_general(u, f, s, min_snr=min_snr, fused=fused, bufs=bufs, pilot_m=pilot_m)
    masked = {f"{c}.{REASONS[code]}": int(counts[k, code]) for k, c in enumerate(CHANNELS)
              for code in REASONS}
    valid = bufs["valid"]
    if n_valid is None:
        n_valid = int(np.count_nonzero(valid))
    masked["no_usable_channel"] = int(valid.size - n_valid)
    extras = {}
    if segment:
        labels = segment_blue(u, f, calibration=s.calibration, model=s.model, min_snr=min_snr)
        extras["segment"] = labels
        for code, name in SEGMENT_LABELS.items():
            if code:
                hit = labels == code
                masked[name] = int(np.count_nonzero(hit & valid))   # usable pixels removed
                valid &= ~hit
        for key in MAP_KEYS:
            np.copyto(bufs[key], np.nan, where=labels != 0)
        notes.append("open water and sand (from the blue channel) masked")
    maps = {k: bufs[k] for k in MAP_KEYS}
    info = {"model": s.model.description, "fused_channels": [CHANNELS[k] for k in fused],
            "exposure_offset": None if not relative else {"method": how, "log_shift": shift},
            "pilot_path_m": pilot_m,
            "min_snr": min_snr, "calibration": [c.describe() for c in s.calibration]}
    return EstimateResult("beer-lambert", maps, "path_m", 1, valid, masked,
                          "relative" if relative else "path", tuple(notes), info, extras)
