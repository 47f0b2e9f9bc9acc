"""One-pass compiled kernels for the 8-bit fast paths of ``thesis`` and ``beer-lambert``.

Each kernel reads the two H x W x 3 uint8 images once and writes every output once, looking
each pixel-channel up in the same 65536-entry tables (index ``f * 256 + u``) that the
pure-numpy paths use, and doing the same floating-point operations in the same order and
precision, so the results are the same bits (``tests/estimator/test_est_kernels.py`` checks
this against the numpy paths, and the numpy ``thesis`` path against the appendix).

Compiled with numba (one core, no parallel loops) on first use, and cached on disk next to
this file when the directory is writable. Not used when numba cannot be imported or the
environment variable ``COLORSHIFT_JIT`` is ``0`` (then the numpy paths run: the same bits,
2.5 (``thesis``) to 4 (``beer-lambert``) times slower). This module imports numba only when a
kernel is first asked for. No parallel loops: the kernels release the GIL (``nogil``), so a
caller may run frames on several threads, each with its own ``out=`` buffers.
"""

from __future__ import annotations

import os
from functools import lru_cache
from types import SimpleNamespace

import numpy as np

# NaN payloads (see colorshift.estimator.thesis and colorshift.estimator.beer_lambert): the provisional thesis
# tables mark +inf and -inf with these; the beer-lambert path tables mark reason codes 1-4.
NAN_PLUS_INF = 0x7FF8000000000001
NAN_MINUS_INF = 0x7FF8000000000002
NAN_REASON_BASE = 0x7FF8000000000000
N_REASON_CODES = 5
CHUNK = 2048          # pixels a chunk: < 4096 (the packed 12-bit reason counters)

_OFF = ("0", "false", "no", "off")


def enabled() -> bool:
    """True when the compiled kernels are to be used (numba importable, ``COLORSHIFT_JIT``
    not set to 0)."""
    if os.environ.get("COLORSHIFT_JIT", "1").strip().lower() in _OFF:
        return False
    return kernels() is not None


def get():
    """The compiled kernels (a namespace), or None when they are switched off or numba is
    missing."""
    return kernels() if enabled() else None


@lru_cache(maxsize=1)
def kernels():
    try:
        import numba
    except ImportError:
        return None
    try:
        return _build(numba, cache=True)
    except RuntimeError:            # no writable cache location: compile in memory only
        return _build(numba, cache=False)


def _build(numba, *, cache: bool):
    jit = numba.njit(nogil=True, cache=cache, boundscheck=False, error_model="numpy")
    plus_inf = np.uint64(NAN_PLUS_INF)
    minus_inf = np.uint64(NAN_MINUS_INF)

    # The pixel loops run over chunks of CHUNK pixels, each handed to an inner function as
    # slices so that its loops start at 0 (numba then needs no negative-index wrap-around
    # and LLVM vectorises the byte scans and the arithmetic).

    @jit
    def has_zero(u, f):
        m = np.uint8(255)
        for q in range(u.size):
            m = min(m, u[q])
            m = min(m, f[q])
        return m == 0

    @jit
    def thesis_pixel(u, f, p, tr, tg, tb, red, green, blue, rgb, diff, seen, mark):
        q = 3 * p
        u0, u1, u2 = u[q], u[q + 1], u[q + 2]
        f0, f1, f2 = f[q], f[q + 1], f[q + 2]
        i0 = (np.intp(f0) << 8) | np.intp(u0)
        i1 = (np.intp(f1) << 8) | np.intp(u1)
        i2 = (np.intp(f2) << 8) | np.intp(u2)
        r = tr[i0]
        g = tg[i1]
        b = tb[i2]
        if mark:                                         # which code pairs occur
            seen[i0] = 1
            seen[i1] = 1
            seen[i2] = 1
        red[p] = r
        green[p] = g
        blue[p] = b
        rgb[p] = (r + g) + b                            # MATLAB's Red + Green + Blue
        diff[q] = np.int16(f0) - np.int16(u0)
        diff[q + 1] = np.int16(f1) - np.int16(u1)
        diff[q + 2] = np.int16(f2) - np.int16(u2)
        return r, g, b

    @jit
    def thesis_chunk(u, f, tr, tg, tb, red, green, blue, rgb, diff, seen):
        for p in range(red.size):
            thesis_pixel(u, f, p, tr, tg, tb, red, green, blue, rgb, diff, seen, False)

    @jit
    def thesis_chunk_marked(u, f, tr, tg, tb, red, green, blue, rgb, diff, seen, pos, k, p0):
        # as thesis_chunk, and: seen[f * 256 + u] = 1 for every pixel-channel; the pixels with
        # a NaN in any channel go to pos[k], pos[k + 1], ... (pixel p0 + p) while there is
        # room; returns the new k
        for p in range(red.size):
            r, g, b = thesis_pixel(u, f, p, tr, tg, tb, red, green, blue, rgb, diff, seen, True)
            if (r != r) or (g != g) or (b != b):
                if k < pos.size:
                    pos[k] = p0 + p
                k += 1
        return k

    @jit
    def thesis_u8(u, f, tr, tg, tb, red, green, blue, rgb, diff, seen, flags, pos, marked):
        """All arrays flat (C order): u, f (3N,) uint8; tr, tg, tb (65536,) provisional
        tables; red, green, blue, rgb (N,) float64; diff (3N,) int16; seen (65536,) uint8,
        zero; flags (ceil(N / CHUNK),) uint8; pos (any size,) int64.

        marked False: stops at the first chunk of CHUNK pixels with a zero code and returns
        its number (the caller then runs again with marked True); -1 if there is none.
        marked True: every chunk; seen[f * 256 + u] = 1 for every code pair that occurs in
        any channel (the appendix's min and max are over the finite values of all three
        channels: those of these pairs); flags[c] = 1 where chunk c has a zero code; pos[:k]
        = the pixels with a NaN in any channel, when k, the number returned, is <= pos.size
        (else they are in the flagged chunks)."""
        n = red.size
        n_nan = 0
        for c in range(flags.size):
            p0 = c * CHUNK
            p1 = min(n, p0 + CHUNK)
            us, fs, ds = u[3 * p0:3 * p1], f[3 * p0:3 * p1], diff[3 * p0:3 * p1]
            z = has_zero(us, fs)
            if not marked:
                if z:
                    return c
                thesis_chunk(us, fs, tr, tg, tb, red[p0:p1], green[p0:p1], blue[p0:p1],
                             rgb[p0:p1], ds, seen)
                continue
            flags[c] = z
            n_nan = thesis_chunk_marked(us, fs, tr, tg, tb, red[p0:p1], green[p0:p1],
                                        blue[p0:p1], rgb[p0:p1], ds, seen, pos, n_nan, p0)
        return n_nan if marked else -1

    @jit
    def replaced(bits, value, lo, hi):
        return hi if bits == plus_inf else lo if bits == minus_inf else value

    @jit
    def thesis_replace_at(red, green, blue, rgb, bits_r, bits_g, bits_b, pos, lim):
        """:func:`thesis_replace` at the pixels pos only."""
        for k in range(pos.size):
            p = pos[k]
            r = replaced(bits_r[p], red[p], lim[0], lim[1])
            g = replaced(bits_g[p], green[p], lim[2], lim[3])
            b = replaced(bits_b[p], blue[p], lim[4], lim[5])
            red[p] = r
            green[p] = g
            blue[p] = b
            rgb[p] = (r + g) + b

    @jit
    def thesis_replace_chunk(red, green, blue, rgb, bits_r, bits_g, bits_b, lim):
        for p in range(red.size):
            r = replaced(bits_r[p], red[p], lim[0], lim[1])
            g = replaced(bits_g[p], green[p], lim[2], lim[3])
            b = replaced(bits_b[p], blue[p], lim[4], lim[5])
            red[p] = r
            green[p] = g
            blue[p] = b
            rgb[p] = (r + g) + b

    @jit
    def thesis_replace(red, green, blue, rgb, bits_r, bits_g, bits_b, flags, lim):
        """In the chunks flagged, the NaNs that stand for +inf / -inf become lim[2c + 1] /
        lim[2c] (channel c), and rgb is summed again (all arrays flat)."""
        n = red.size
        for c in range(flags.size):
            if flags[c]:
                p0 = c * CHUNK
                p1 = min(n, p0 + CHUNK)
                thesis_replace_chunk(red[p0:p1], green[p0:p1], blue[p0:p1], rgb[p0:p1],
                                     bits_r[p0:p1], bits_g[p0:p1], bits_b[p0:p1], lim)

    @jit
    def bl_chunk(u, f, tab, tab_u, tab_z, p0, p1, p2, path, sigma, valid, counts):
        n = path.size
        # reasons, without branches (a third of the pixels may be masked, in no predictable
        # order): packed counters, 12 bits a code, emptied every chunk (CHUNK < 4096)
        n0 = np.uint64(0)
        n1 = np.uint64(0)
        n2 = np.uint64(0)
        one = np.float32(1.0)
        nvalid = 0
        for p in range(n):
            q = 3 * p
            e0 = 4 * ((np.intp(f[q]) << 8) | np.intp(u[q]))
            e1 = 4 * (65536 + ((np.intp(f[q + 1]) << 8) | np.intp(u[q + 1])))
            e2 = 4 * (131072 + ((np.intp(f[q + 2]) << 8) | np.intp(u[q + 2])))
            p0[p] = tab[e0]
            p1[p] = tab[e1]
            p2[p] = tab[e2]
            n0 += tab_u[e0 + 1]
            n1 += tab_u[e1 + 1]
            n2 += tab_u[e2 + 1]
            zr = ((np.float32(-0.0) + tab_z[2 * e0 + 4]) + tab_z[2 * e1 + 4]) + tab_z[2 * e2 + 4]
            zi = ((np.float32(-0.0) + tab_z[2 * e0 + 5]) + tab_z[2 * e1 + 5]) + tab_z[2 * e2 + 5]
            # the divider works beside the load and store ports: one loop, no second pass
            s = np.sqrt(np.float64(one / zi))                 # NaN where the sum < 0
            path[p] = (np.float64(zr) * s) * s
            sigma[p] = s
            ok = zi > np.float32(0.0)
            valid[p] = ok
            nvalid += ok
        for code in range(1, N_REASON_CODES):
            sh = np.uint64(12 * (code - 1))
            counts[0, code] += np.intp((n0 >> sh) & np.uint64(0xFFF))
            counts[1, code] += np.intp((n1 >> sh) & np.uint64(0xFFF))
            counts[2, code] += np.intp((n2 >> sh) & np.uint64(0xFFF))
        return nvalid

    @jit
    def bl_u8(u, f, tab, tab_u, tab_z, p0, p1, p2, path, sigma, valid, counts):
        """beer-lambert's fused 8-bit pass; all arrays flat (C order).

        u, f: (3N,) uint8. tab: the packed table (:func:`bl_table`) as float64, tab_u the
        same words as uint64, tab_z as float32. Writes the channel paths p0, p1, p2, the
        fused path, sigma and valid (N,); adds the reason counts to counts (3, 5); returns the
        number of valid pixels.

        As the numpy path: z = the sum over the fused channels, in channel order, of (w P, w)
        in single precision (a channel not fused adds -0.0, which changes no sum), sigma =
        sqrt(float64(1f / w)), path = float64(w P) * sigma * sigma, valid = w > 0 (the sum of
        weights is negative when no channel was usable). In chunks of CHUNK pixels (the
        reason counters)."""
        n = path.size
        nvalid = 0
        for c0 in range(0, n, CHUNK):
            c1 = min(n, c0 + CHUNK)
            nvalid += bl_chunk(u[3 * c0:3 * c1], f[3 * c0:3 * c1], tab, tab_u, tab_z,
                               p0[c0:c1], p1[c0:c1], p2[c0:c1], path[c0:c1], sigma[c0:c1],
                               valid[c0:c1], counts)
        return nvalid

    @jit
    def pilot_samples(u, f, path, step, channel, out):
        """out[:k] = the finite path[f * 256 + u] of channel ``channel`` at pixels 0, step,
        2 step, ... (u, f flat (3N,) uint8); returns k."""
        k = 0
        for p in range(0, u.size // 3, step):
            q = 3 * p + channel
            v = path[(np.intp(f[q]) << 8) | np.intp(u[q])]
            if np.isfinite(v):
                out[k] = v
                k += 1
        return k

    return SimpleNamespace(
        pilot_samples=pilot_samples, thesis_u8=thesis_u8, thesis_replace=thesis_replace,
        thesis_replace_at=thesis_replace_at, bl_u8=bl_u8,
        dispatchers=(pilot_samples, thesis_u8, thesis_replace, thesis_replace_at, bl_u8,
                     has_zero, thesis_chunk, thesis_chunk_marked, replaced,
                     thesis_replace_chunk, bl_chunk))


def bl_base_table(paths) -> np.ndarray:
    """The part of :func:`bl_table` that depends on the paths only (z words zero)."""
    t = np.zeros((3, 65536, 4), dtype=np.uint64)
    for k in range(3):
        t.view(np.float64)[k, :, 0] = paths[k]
        code = paths[k].view(np.uint64) - np.uint64(NAN_REASON_BASE)
        isreason = np.isnan(paths[k]) & (code >= 1) & (code < N_REASON_CODES)
        inc = np.left_shift(np.uint64(1), np.uint64(12) * (np.where(isreason, code, 1) - 1))
        t[k, :, 1] = np.where(isreason, inc, np.uint64(0))
    return t.reshape(-1)


def bl_table(paths, zs, base=None) -> np.ndarray:
    """beer-lambert's 8-bit tables packed for :func:`bl_u8`: for channel k and code pair
    ``idx = f * 256 + u``, entry ``k * 65536 + idx`` is four 8-byte words: the path (float64,
    NaN with the reason code in its payload where unusable), the packed reason increment
    (uint64, ``1 << 12 (code - 1)``, 0 where usable), (w P, w) as two float32 (-0.0 for a
    channel not fused, ``zs[k] is None``) and padding: one cache line serves a look-up.
    ``base``: :func:`bl_base_table` of the same paths, if at hand."""
    t = (bl_base_table(paths) if base is None else base).copy().reshape(3, 65536, 4)
    t_z = t.view(np.float32).reshape(3, 65536, 8)
    for k in range(3):
        if zs[k] is None:
            t_z[k, :, 4:6] = np.float32(-0.0)
        else:
            t_z[k, :, 4:6] = zs[k].view(np.float32).reshape(65536, 2)
    return t.reshape(-1)


def new_arrays(specs) -> list:
    """Fresh output arrays, ``specs`` = [(shape, dtype), ...], carved out of one allocation
    (64-byte aligned, C-contiguous views). One large block lets the OS back it with huge
    pages (numpy advises that for large allocations), which at 1920 x 1080 makes the page
    faults of ~80 MB of new outputs about 2 ms cheaper than separate arrays. All parts live as
    long as any one of them."""
    sizes = [int(np.prod(shape)) * np.dtype(dt).itemsize for shape, dt in specs]
    offsets, total = [], 0
    for n in sizes:
        offsets.append(total)
        total += -(-n // 64) * 64
    raw = np.empty(total + 64, dtype=np.uint8)
    start = (-raw.ctypes.data) % 64
    return [raw[start + o:start + o + n].view(dt).reshape(shape)
            for (shape, dt), o, n in zip(specs, offsets, sizes)]


def flat(a: np.ndarray) -> np.ndarray:
    """``a`` as a flat C-order array (a view when it is C-contiguous, else a copy)."""
    return np.ascontiguousarray(a).reshape(-1)


def n_chunks(n_pixels: int) -> int:
    return -(-n_pixels // CHUNK)
