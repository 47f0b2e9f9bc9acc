"""The passes of :func:`colorshift.estimator.beer_lambert.estimate` over a whole image: the 8-bit
look-up tables (every code pair's log ratio, path and weight, cached per setup), the numpy
row-block pass, the compiled pass (:mod:`colorshift.estimator._kernels`) and the general pass for
16-bit and float images. Every pass computes the same maps with the same floating-point
operations; they differ only in speed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from colorshift.estimator import _kernels
from colorshift.estimator.inputs import CHANNELS, OK, REASONS, given_buffer
from colorshift.estimator.beer_lambert import MAP_KEYS, Setup, channel_estimate, channel_log_ratio


@dataclass(frozen=True, eq=False)
class _Tables8:
    path: tuple        # per channel, (65536,) float64 (NaN where unusable)
    status: tuple      # per channel, (65536,) uint8
    sigma_m: tuple     # per channel, (65536,) float64: sigma of the log ratio


_LUT_CACHE: dict = {}
# Quiet NaNs carrying a reason code in their payload: the 8-bit path tables store these for
# unusable code pairs, so that counting the reasons is a comparison of the looked-up words.
_NAN_BITS = {code: np.uint64(0x7FF8000000000000 + code) for code in REASONS}


def _cache_get(key, owner):
    hit = _LUT_CACHE.get(key)
    return hit[1] if hit is not None and hit[0] is owner else None


def _cache_put(key, owner, value):
    if len(_LUT_CACHE) > 64:
        _LUT_CACHE.clear()
    _LUT_CACHE[key] = (owner, value)
    return value


def _tables_uint8(setup_: Setup, *, min_snr: float) -> _Tables8:
    """Per channel, everything that depends on the two 8-bit codes only, at index f*256 + u."""
    key = ("t8", id(setup_.model), setup_.calibration, float(min_snr))
    hit = _cache_get(key, setup_.model)
    if hit is not None:
        return hit
    idx = np.arange(65536)
    fv = (idx >> 8).astype(np.uint8)
    uv = (idx & 255).astype(np.uint8)
    paths, sts, sms = [], [], []
    for k in range(3):
        _, sm, p, st = channel_log_ratio(setup_.model, k, *setup_.calibration, uv, fv,
                                         min_snr=min_snr)
        sm = np.where(st == OK, sm, np.inf)                    # sigma of the log ratio
        bits = p.view(np.uint64)
        for code in REASONS:            # NaN whose payload is the reason (see _run_uint8)
            bits[st == code] = _NAN_BITS[code]
        for a in (p, st, sm):
            a.setflags(write=False)
        paths.append(p)
        sts.append(st)
        sms.append(sm)
    return _cache_put(key, setup_.model, _Tables8(tuple(paths), tuple(sts), tuple(sms)))


def _weights_uint8(setup_: Setup, t8: _Tables8, *, min_snr: float, fused: tuple,
                   pilot_m: float) -> tuple:
    """Per channel, z = w P + i w with w = g'(pilot)^2 / sigma_m^2 (0 where unusable or not
    fused), at index f*256 + u. complex64: half the bytes to gather and add; the combined path
    keeps 7 significant digits (a micrometre at 10 m), far below its noise."""
    key = ("z", id(setup_.model), setup_.calibration, float(min_snr), fused, pilot_m)
    hit = _cache_get(key, setup_.model)
    if hit is not None:
        return hit
    zs = []
    for k in range(3):
        if k not in fused:
            zs.append(None)
            continue
        slope = abs(float(setup_.model.slope_at(k, pilot_m)))
        usable = np.isfinite(t8.path[k])
        with np.errstate(divide="ignore", over="ignore"):
            w = np.clip((slope / t8.sigma_m[k]) ** 2, _W_MIN, _W_MAX)
        # unusable: weight -_W_UNUSABLE, so that a sum over channels is negative exactly when
        # none is usable (then sqrt(1/w) is NaN, see _fuse), and no value
        w = np.where(usable, w, -_W_UNUSABLE)
        z = (np.where(usable, w * np.nan_to_num(t8.path[k]), 0.0) + 1j * w).astype(np.complex64)
        z.setflags(write=False)
        zs.append(z)
    return _cache_put(key, setup_.model, tuple(zs))


def _output_buffers(out, shape) -> dict:
    """The buffers given in ``out`` (checked); the others new, in one block
    (:func:`colorshift.estimator._kernels.new_arrays`: fewer page faults than separate arrays)."""
    bufs, missing = {}, []
    for key, dtype in [(k, np.float64) for k in MAP_KEYS] + [("valid", np.bool_)]:
        arr = given_buffer(out, key, shape, dtype)
        if arr is None:
            missing.append((key, dtype))
        else:
            bufs[key] = arr
    if missing:
        arrays = _kernels.new_arrays([(shape, dt) for _, dt in missing])
        bufs.update((key, a) for (key, _), a in zip(missing, arrays))
    return bufs


_W_MIN, _W_MAX, _W_UNUSABLE = 1e-25, 1e25, 1e-30


def _fuse(zsum, path, sigma, valid):
    """path = sum(w P) / sum(w), sigma = sum(w)^-1/2, NaN where no channel was usable (the sum
    of weights is then negative: see _weights_uint8). No masked assignments: four passes."""
    w = zsum.imag
    np.greater(w, 0.0, out=valid)
    with np.errstate(divide="ignore", invalid="ignore"):
        np.divide(1.0, w, out=sigma)
        np.sqrt(sigma, out=sigma)                      # NaN where sum(w) < 0
        np.multiply(zsum.real, sigma, out=path)
        np.multiply(path, sigma, out=path)


def _run_uint8(u, f, setup_, *, min_snr, fused, bufs, pilot_m):
    from colorshift.estimator.thesis_uint8 import _Blocks

    t8 = _tables_uint8(setup_, min_snr=min_snr)
    zt = _weights_uint8(setup_, t8, min_snr=min_snr, fused=fused, pilot_m=pilot_m)
    blocks = _Blocks(u, f)
    rows, w = blocks.rows, u.shape[1]
    z = np.empty((rows, w), dtype=np.complex64)
    zsum = np.empty((rows, w), dtype=np.complex64)
    counts = np.zeros((3, 5), dtype=np.int64)
    chan_out = [bufs[f"path_{c}_m"] for c in CHANNELS]
    first = fused[0]
    for r0, r1 in blocks.ranges():
        n = r1 - r0
        ii = blocks.index(r0, r1)
        zs = zsum[:n]
        for k in range(3):
            ik = ii[..., k]
            pk = chan_out[k][r0:r1]
            np.take(t8.path[k], ik, mode="clip", out=pk)
            # a NaN anywhere makes the block's sum NaN (cheaper to test than isnan); then the
            # reasons are counted from the NaNs' payloads
            if np.isnan(np.add.reduce(pk, axis=None)):
                bits = pk.view(np.uint64)
                for code, pattern in _NAN_BITS.items():
                    counts[k, code] += np.count_nonzero(bits == pattern)
            if zt[k] is not None:
                if k == first:
                    np.take(zt[k], ik, mode="clip", out=zs)
                else:
                    np.take(zt[k], ik, mode="clip", out=z[:n])
                    np.add(zs, z[:n], out=zs)
        _fuse(zs, bufs["path_m"][r0:r1], bufs["path_sigma_m"][r0:r1], bufs["valid"][r0:r1])
    return counts


def _packed_uint8(setup_, t8: _Tables8, zt: tuple, *, min_snr: float, fused: tuple,
                  pilot_m: float):
    """The 8-bit tables packed for the compiled pass (:func:`colorshift.estimator._kernels.bl_table`),
    as float64, uint64 and float32 views of the same words."""
    key = ("packed", id(setup_.model), setup_.calibration, float(min_snr), fused, pilot_m)
    hit = _cache_get(key, setup_.model)
    if hit is not None:
        return hit
    base_key = ("packed-base", id(setup_.model), setup_.calibration, float(min_snr))
    base = _cache_get(base_key, setup_.model)
    if base is None:
        base = _cache_put(base_key, setup_.model, _kernels.bl_base_table(t8.path))
    t = _kernels.bl_table(t8.path, zt, base)
    t.setflags(write=False)
    return _cache_put(key, setup_.model, (t.view(np.float64), t, t.view(np.float32)))


def _run_uint8_jit(kern, u, f, setup_, *, min_snr, fused, bufs, pilot_m):
    """:func:`_run_uint8` in one compiled pass (:mod:`colorshift.estimator._kernels`): the same table
    values, the same single-precision sums of the weights in the same order and the same
    float64 steps of :func:`_fuse`. Returns the reason counts and the number of valid pixels."""
    t8 = _tables_uint8(setup_, min_snr=min_snr)
    zt = _weights_uint8(setup_, t8, min_snr=min_snr, fused=fused, pilot_m=pilot_m)
    tab = _packed_uint8(setup_, t8, zt, min_snr=min_snr, fused=fused, pilot_m=pilot_m)
    counts = np.zeros((3, _kernels.N_REASON_CODES), dtype=np.int64)
    n_valid = kern.bl_u8(_kernels.flat(u), _kernels.flat(f), *tab,
                         *(bufs[f"path_{c}_m"].reshape(-1) for c in CHANNELS),
                         bufs["path_m"].reshape(-1), bufs["path_sigma_m"].reshape(-1),
                         bufs["valid"].reshape(-1), counts)
    return counts, int(n_valid)


def _run_general(u, f, setup_, *, min_snr, fused, bufs, pilot_m):
    counts = np.zeros((3, 5), dtype=np.int64)
    shape = u.shape[:2]
    zsum = np.zeros(shape, dtype=np.complex128)
    for k, c in enumerate(CHANNELS):
        p, _, w, st = channel_estimate(setup_.model, k, *setup_.calibration, u[..., k], f[..., k],
                                       min_snr=min_snr, slope_path_m=pilot_m)
        bufs[f"path_{c}_m"][...] = p
        counts[k] = np.bincount(st.ravel(), minlength=5)[:5]
        if k in fused:
            usable = np.isfinite(p)
            w = np.where(usable, np.clip(w, _W_MIN, _W_MAX), -_W_UNUSABLE)
            zsum += np.where(usable, w * np.nan_to_num(p), 0.0) + 1j * w
    _fuse(zsum, bufs["path_m"], bufs["path_sigma_m"], bufs["valid"])
    return counts
