"""The thesis method's 8-bit fast path (:mod:`colorshift.estimator.thesis`): look-up tables of
``log(f/u)/(-phi)`` for every 8-bit pair, the row-block numpy pass and the compiled pass.

Each channel's map is a look-up in a 65536-entry table indexed by ``f * 256 + u`` whose values are
the same doubles the formula gives; the infinities of a zero code are replaced by the extreme
finite values, exactly as the appendix does (see :mod:`colorshift.estimator.thesis`).
"""

from __future__ import annotations

import threading
from functools import lru_cache

import numpy as np

from colorshift.errors import InputError
from colorshift.estimator import _kernels
from colorshift.estimator.inputs import CHANNELS
from colorshift.estimator.thesis import MAP_KEYS, _limits, _no_finite_error

@lru_cache(maxsize=1)
def _log_ratio_table() -> np.ndarray:
    """log(f ./ u) for every 8-bit pair, at index f * 256 + u (MATLAB's operation order)."""
    idx = np.arange(65536)
    fv = (idx >> 8).astype(np.float64)
    uv = (idx & 255).astype(np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.log(fv / uv)
    t.setflags(write=False)
    return t


@lru_cache(maxsize=16)
def _scaled_table(div: float) -> np.ndarray:
    with np.errstate(invalid="ignore"):
        t = _log_ratio_table() / div
    t.setflags(write=False)
    return t


# Quiet NaNs whose payload says which infinity they stand for (the provisional tables).
_NAN_PLUS_INF = np.uint64(_kernels.NAN_PLUS_INF)
_NAN_MINUS_INF = np.uint64(_kernels.NAN_MINUS_INF)


@lru_cache(maxsize=16)
def _provisional_table(div: float) -> np.ndarray:
    """The scaled table with +inf and -inf turned into NaNs (so that min/max skip them) that
    remember which infinity they were, in their payload."""
    t = _scaled_table(div).copy()
    bits = t.view(np.uint64)
    pos, neg = t == np.inf, t == -np.inf
    bits[pos] = _NAN_PLUS_INF
    bits[neg] = _NAN_MINUS_INF
    t.setflags(write=False)
    return t


def _rows_per_block(width: int) -> int:
    return max(1, 16384 // max(1, width))


def _exact_log_ratio(value: float, div: float) -> float:
    """The table's log(f/u) whose scaled value is ``value`` (exact: no division undone)."""
    return float(_log_ratio_table()[np.flatnonzero(_scaled_table(div) == value)[0]])


def _limits_from_maps(maps: dict, div: dict) -> dict:
    """The appendix's (min, max) per channel, from finished 8-bit maps with no replacements."""
    found = []
    for c in CHANNELS:
        m = maps[c]
        if m.size:
            a, b = np.fmin.reduce(m, axis=None), np.fmax.reduce(m, axis=None)
            found += [_exact_log_ratio(float(v), div[c]) for v in (a, b) if np.isfinite(v)]
    if not found:
        return _limits(np.nan, np.nan, div)
    return _limits(min(found), max(found), div)


class _Blocks:
    """Row blocks of an 8-bit pair with their table indices f * 256 + u (all three channels)."""

    def __init__(self, u, f):
        self.u, self.f = u, f
        h, w = u.shape[:2]
        self.rows = _rows_per_block(w)
        self.q16 = np.empty((self.rows, w, 3), dtype=np.uint16)
        self.idx = np.empty((self.rows, w, 3), dtype=np.intp)
        self.h = h

    def ranges(self):
        for r0 in range(0, self.h, self.rows):
            yield r0, min(self.h, r0 + self.rows)

    def index(self, r0, r1):
        q = self.q16[: r1 - r0]
        np.left_shift(self.f[r0:r1], 8, out=q, dtype=np.uint16)
        np.bitwise_or(q, self.u[r0:r1], out=q, casting="unsafe")
        ii = self.idx[: r1 - r0]
        np.copyto(ii, q)
        return ii


def _sum_rgb(bufs, r0, r1):
    rgb = bufs["rgb"][r0:r1]
    np.add(bufs["red"][r0:r1], bufs["green"][r0:r1], out=rgb)
    np.add(rgb, bufs["blue"][r0:r1], out=rgb)


def _maps_uint8(u, f, div, bufs):
    blocks = _Blocks(u, f)
    outs = tuple(bufs[c] for c in CHANNELS)
    if u.min() > 0 and f.min() > 0:
        # No zero anywhere: every ratio is finite, nothing to replace; one pass.
        tables = [_scaled_table(div[c]) for c in CHANNELS]
        for r0, r1 in blocks.ranges():
            ii = blocks.index(r0, r1)
            for k in range(3):
                np.take(tables[k], ii[..., k], mode="clip", out=outs[k][r0:r1])
            _sum_rgb(bufs, r0, r1)
        zero = {c: 0 for c in CHANNELS}
        return None, ({f"{c}.{s}": 0 for c in CHANNELS for s in ("+inf", "-inf")}, zero)

    # Zeros somewhere: first the maps with the infinities as NaN and their finite extremes...
    prov = [_provisional_table(div[c]) for c in CHANNELS]
    lo, hi = [np.inf] * 3, [-np.inf] * 3
    flagged = []
    for r0, r1 in blocks.ranges():
        ii = blocks.index(r0, r1)
        for k in range(3):
            o = outs[k][r0:r1]
            np.take(prov[k], ii[..., k], mode="clip", out=o)
            a, b = np.fmin.reduce(o, axis=None), np.fmax.reduce(o, axis=None)
            lo[k] = a if a < lo[k] else lo[k]
            hi[k] = b if b > hi[k] else hi[k]
        if f[r0:r1].min() == 0 or u[r0:r1].min() == 0:
            flagged.append((r0, r1))
        else:
            _sum_rgb(bufs, r0, r1)
    found = [_exact_log_ratio(float(v), div[c]) for k, c in enumerate(CHANNELS)
             for v in (lo[k], hi[k]) if np.isfinite(v)]
    if not found:
        if any(np.any((f[r0:r1] == 0) != (u[r0:r1] == 0)) for r0, r1 in flagged):
            raise _no_finite_error()
        limits = _limits(np.nan, np.nan, div)
    else:
        limits = _limits(min(found), max(found), div)
    # ...then, in the blocks with zeros, the infinities (NaNs that remember them) replaced by
    # the extremes, as the appendix does; 0/0 stays an ordinary NaN.
    for r0, r1 in flagged:
        for k, c in enumerate(CHANNELS):
            o = outs[k][r0:r1]
            bits = o.view(np.uint64)
            np.copyto(o, limits[c][1], where=bits == _NAN_PLUS_INF)
            np.copyto(o, limits[c][0], where=bits == _NAN_MINUS_INF)
        _sum_rgb(bufs, r0, r1)
    return limits, None


def _no_zeros_counted():
    zero = {c: 0 for c in CHANNELS}
    return {f"{c}.{s}": 0 for c in CHANNELS for s in ("+inf", "-inf")}, zero


def _maps_uint8_jit(kern, u, f, div, bufs, diff_out):
    """The 8-bit path in one compiled pass (:mod:`colorshift.estimator._kernels`): the same table values
    and the same sums as :func:`_maps_uint8`, the difference image written in the same pass.

    No zero code anywhere (checked chunk by chunk inside the pass): done, limits found from
    the maps on first use. Otherwise a second pass also marks which code pairs occur (the
    appendix's min and max over all three channels are the extremes of log(f/u) over them:
    the same doubles, as the tables hold them) and where the NaNs are; those that stand for
    +-inf are then replaced by the limits."""
    h, w = u.shape[:2]
    diff = _difference_buffer(u, diff_out)
    work = diff if diff.flags.c_contiguous else np.empty(diff.shape, diff.dtype)
    uc, fc, dc = _kernels.flat(u), _kernels.flat(f), work.reshape(-1)
    prov = [_provisional_table(div[c]) for c in CHANNELS]
    outs = [bufs[k].reshape(-1) for k in MAP_KEYS]
    flags = np.zeros(_kernels.n_chunks(h * w), dtype=np.uint8)
    pos, seen = _scratch()
    first = kern.thesis_u8(uc, fc, *prov, *outs, dc, seen, flags, pos, False)
    if first < 0:
        limits, counted = None, _no_zeros_counted()
    else:
        seen.fill(0)
        n_nan = kern.thesis_u8(uc, fc, *prov, *outs, dc, seen, flags, pos, True)
        occurring = _log_ratio_table()[seen.view(bool)]     # log(f/u) of the pairs that occur
        finite = occurring[np.isfinite(occurring)]
        if finite.size:
            limits = _limits(float(finite.min()), float(finite.max()), div)
        elif np.isinf(occurring).any():
            raise _no_finite_error()
        else:
            limits = _limits(np.nan, np.nan, div)
        lim = np.array([limits[c][s] for c in CHANNELS for s in (0, 1)], dtype=np.float64)
        bits = [o.view(np.uint64) for o in outs[:3]]
        if n_nan <= pos.size:
            kern.thesis_replace_at(*outs, *bits, pos[:n_nan], lim)
        else:
            kern.thesis_replace(*outs, *bits, flags, lim)
        counted = None
    if work is not diff:
        np.copyto(diff, work)
    return limits, counted, diff


_NAN_POSITIONS = 1 << 16    # pixels with a NaN remembered for the replacement (else chunks)
_SCRATCH = threading.local()


def _scratch():
    """This thread's scratch arrays (kept: no page faults a frame; one set per thread, as
    the kernels release the GIL): positions of NaN pixels, and the code pairs seen."""
    pos = getattr(_SCRATCH, "pos", None)
    if pos is None or pos.size != _NAN_POSITIONS:
        pos = _SCRATCH.pos = np.empty(_NAN_POSITIONS, dtype=np.int64)
    seen = getattr(_SCRATCH, "seen", None)
    if seen is None:
        seen = _SCRATCH.seen = np.zeros(65536, dtype=np.uint8)
    return pos, seen


def _difference_buffer(u, out):
    """out['difference'] checked (as :func:`_difference` does), or a new int16 array."""
    if out is None:
        return np.empty(u.shape, dtype=np.int16)
    if not (isinstance(out, np.ndarray) and out.shape == u.shape and out.dtype == np.int16
            and out.flags.writeable):
        raise InputError(f"out['difference'] must be a writeable int16 array of shape {u.shape}")
    return out
