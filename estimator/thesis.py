"""The thesis's method, exactly as its MATLAB appendix computes it.

J. A. Jones, 'A new technique for robot vision in autonomous underwater vehicles using the colour
shift in underwater imaging', M.S. thesis, Naval Postgraduate School (2017), chapter III (eq. 3.2),
chapter IV (eq. 4.1-4.3, Table 3) and the appendix (MATLAB code). No DOI; DTIC, approved for
public release.

What the appendix does, line by line, for images U (unfiltered) and F (filtered), both
``double(imread(...))`` so 0-255 for 8-bit JPEG frames:

1. If the widths differ, F is cropped to U's size from the top-left corner (``imcrop``). Here a
   size mismatch is an error unless ``crop=True``.
2. The difference image ``F - U`` (signed; ``imshow(uint8(...))`` later clips it to 0-255).
3. Per channel c with phi_c (1/m): ``Shift = log(F./U) / (-phi_c)`` evaluated on *all three*
   channels, then ``min_c``, ``max_c`` = min and max of its finite values over all three
   channels, then only column c's ``+Inf`` (F = 0 < U) become ``max_c`` and its ``-Inf``
   (U = 0 < F) become ``min_c``. ``0/0`` gives NaN, which stays NaN. If there are infinities
   but no finite value anywhere, MATLAB's assignment of an empty min fails; so does this port.
4. ``RGB = Red + Green + Blue`` (NaN propagates).
5. Figures: ``mesh(fliplr(map))`` straight on (``view(180,90)``) for red, rotated
   (``view(150,70)``) for red, green, blue and RGB, the RGB one with z limits [min_Red, max_Blue]
   (:mod:`colorshift.estimator.figures`).

Where the appendix and the text disagree (the appendix wins by default):

* Sign. Eq. 3.2 is d_r = -(1/phi) ln(R_u/R_f); the appendix computes log(F/U)/(-phi) =
  +(1/phi) ln(U/F) = -d_r. ``sign="equation"`` gives eq. 3.2 instead. The text reads its maps as
  "bright yellow (high value) = close", which is the appendix's sign if d_r is a distance: the
  maps' claimed ``sense`` is -1 (larger = nearer) with the appendix sign, +1 with eq. 3.2's.
  The physics says otherwise: behind a red filter, ln(U/F) per channel *grows* with the light's
  path (the band's light shifts to the wavelengths the filter passes less), so with the
  appendix sign a larger value is farther. The validation harness measures which is right.
* phi. The appendix uses 0.00689 for red and green and 0.00331 for blue; Table 3 prints 0.00689
  (620 nm), 0.0331 (510 nm) and 0.00639 (440 nm): ``coefficients="table3"``. Both rest on a
  1/cm value read as 1/m (docs/design.md section 1); ``"corrected"`` uses the
  absorption a(l) of the water an :class:`~colorshift.estimator.prior.OpticsPrior` describes, at
  620/510/440 nm (pure sea water at the thesis's 27.55 C and 34.60 PSU gives about 0.27, 0.035
  and 0.007 1/m). The printed numbers come from :mod:`colorshift.jones2017`; no other method
  option needs a prior. Eq. 4.1's 0.14517 "with d in mm" is 1/phi_620 = 145.14 m.
* The text divides "the R value from the unfiltered image by the R value from the filtered
  image" (U/F); the appendix computes F./U.
* The text says pixels whose value "exceed a threshold" were set to "a nominal value"; the
  appendix replaces exactly the infinities, by the extreme finite values.

Speed: for 8-bit images each channel's map is a look-up in a 65536-entry table of
``log(f/u)/(-phi)`` indexed by ``f * 256 + u``; the values are the same doubles the formula
gives. One compiled pass (:mod:`colorshift.estimator._kernels`, numba) reads both images once and writes
the four maps and the difference image once; a pair with a zero code takes a second pass that
also finds the finite extremes, then the infinities (NaNs whose payload remembers which) are
replaced where they are. Without numba, or with ``COLORSHIFT_JIT=0``, the same tables are used
by numpy in row blocks that stay in cache: the same bits, 2-3 times slower. For video, pass
``out=`` buffers and reuse them from frame to frame: new 1920 x 1080 float64 maps cost about
as much in page faults as the whole computation (docs/estimators.md, Speed).
"""

from __future__ import annotations

import threading
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from colorshift.errors import InputError, check_choice

from colorshift.estimator import _kernels
from colorshift.estimator.inputs import CHANNELS, check_pair, given_buffer

from .options import THESIS_COEFFICIENTS as COEFFICIENTS, THESIS_SIGNS as SIGNS
MAP_KEYS = ("red", "green", "blue", "rgb")


def phi_per_m(coefficients="appendix", *, prior=None) -> dict[str, float]:
    """phi per colour channel, 1/m: ``"appendix"``, ``"table3"``, ``"corrected"`` (the
    absorption of ``prior``, an :class:`~colorshift.estimator.prior.OpticsPrior`, at 620, 510 and
    440 nm; linear interpolation on its grid) or a mapping ``{"red": .., "green": .., "blue": ..}``
    of non-zero numbers."""
    from colorshift import jones2017 as th

    if isinstance(coefficients, Mapping):
        missing = [c for c in CHANNELS if c not in coefficients]
        extra = sorted(set(coefficients) - set(CHANNELS))
        if missing or extra:
            raise InputError("coefficients must give phi (1/m) for exactly red, green and blue"
                             + (f"; missing {', '.join(missing)}" if missing else "")
                             + (f"; unknown {', '.join(extra)}" if extra else ""))
        out = {}
        for c in CHANNELS:
            try:
                v = float(coefficients[c])
            except (TypeError, ValueError):
                raise InputError(f"phi for {c} must be a number, not {coefficients[c]!r}") from None
            if not np.isfinite(v) or v == 0:
                raise InputError(f"phi for {c} = {coefficients[c]!r} 1/m; it must be finite and "
                                 "non-zero")
            out[c] = v
        return out
    check_choice(coefficients, COEFFICIENTS, name="thesis coefficients")
    if coefficients == "appendix":
        return dict(th.APPENDIX_PHI_PER_M)
    if coefficients == "table3":
        return {"red": th.TABLE3[620].phi_per_m, "green": th.TABLE3[510].phi_per_m,
                "blue": th.TABLE3[440].phi_per_m}
    from colorshift.estimator.prior import require

    if prior is None:
        raise InputError("thesis coefficients 'corrected' need an optics prior (its "
                         "absorption_per_m at 620, 510 and 440 nm); give prior=, or choose "
                         "appendix or table3")
    prior = require(prior, method="thesis")
    wl = prior.wavelength_nm
    out = {}
    for c in CHANNELS:
        x = float(th.CHANNEL_WAVELENGTH_NM[c])
        if not wl[0] <= x <= wl[-1]:
            raise InputError(f"the prior's wavelength_nm ({wl[0]:g}-{wl[-1]:g} nm) does not "
                             f"reach {x:g} nm, which thesis coefficients 'corrected' need")
        out[c] = float(np.interp(x, wl, prior.absorption_per_m))
    return out


@dataclass(frozen=True, eq=False)
class ThesisMaps(Mapping):
    """The appendix's outputs: a mapping with keys ``red``, ``green``, ``blue``, ``rgb``
    (H x W float64) and ``difference`` (F - U, H x W x 3: int16 for 8-bit input, int32 for
    16-bit, float64 for floats: the same numbers MATLAB's doubles hold)."""

    red: np.ndarray
    green: np.ndarray
    blue: np.ndarray
    rgb: np.ndarray
    difference: np.ndarray
    phi_per_m: dict
    sign: str
    counted: tuple | None = None           # (replaced, zero_over_zero), or None: count later
    computed_limits: dict | None = None    # None: from the maps, on first use
    inputs: tuple | None = None            # (U, F) as given, for counting later

    _KEYS = ("red", "green", "blue", "rgb", "difference")
    __eq__ = object.__eq__
    __hash__ = object.__hash__

    @cached_property
    def _counts(self):
        if self.counted is not None:
            return self.counted
        u, f = self.inputs
        replaced, nans = {}, {}
        for k, c in enumerate(CHANNELS):
            fz, uz = f[..., k] == 0, u[..., k] == 0
            both = int(np.count_nonzero(fz & uz))
            n_f, n_u = int(np.count_nonzero(fz)) - both, int(np.count_nonzero(uz)) - both
            appendix_sign = self.sign == "appendix"
            replaced[f"{c}.+inf"] = n_f if appendix_sign else n_u
            replaced[f"{c}.-inf"] = n_u if appendix_sign else n_f
            nans[c] = both
        return replaced, nans

    @property
    def replaced(self) -> dict:
        """``"red.+inf"`` -> number of pixels whose +inf became max_Red, and so on. Counted on
        first use (8-bit input with zeros), from the input arrays as they are then."""
        return self._counts[0]

    @property
    def zero_over_zero(self) -> dict:
        """Channel -> number of 0/0 pixels (NaN in the map)."""
        return self._counts[1]

    @cached_property
    def limits(self) -> dict:
        """Per key (min, max) as the appendix computes them (``min_Red``, ``max_Red``, ...);
        ``rgb``: the z limits its RGB figure uses, (min_Red, max_Blue)."""
        lim = self.computed_limits
        if lim is None:
            lim = _limits_from_maps({c: self[c] for c in CHANNELS},
                                    _divisors(self.phi_per_m, self.sign))
        lim = dict(lim)
        lim["rgb"] = (lim["red"][0], lim["blue"][1])
        return lim

    def __getitem__(self, key):
        if key not in self._KEYS:
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self):
        return iter(self._KEYS)

    def __len__(self):
        return len(self._KEYS)


def _difference(u: np.ndarray, f: np.ndarray, out=None) -> np.ndarray:
    dtype = {np.dtype(np.uint8): np.int16, np.dtype(np.uint16): np.int32}.get(u.dtype, np.float64)
    if out is None:
        return np.subtract(f, u, dtype=dtype)
    if not (isinstance(out, np.ndarray) and out.shape == u.shape and out.dtype == dtype
            and out.flags.writeable):
        raise InputError(f"out['difference'] must be a writeable {np.dtype(dtype)} array of "
                         f"shape {u.shape}")
    return np.subtract(f, u, out=out, dtype=dtype)


def _divisors(phi: dict, sign: str) -> dict:
    # appendix: log(F./U) / (-phi); eq. 3.2: -(1/phi) ln(U/F) = log(F/U) / phi
    return {c: (-phi[c] if sign == "appendix" else phi[c]) for c in CHANNELS}


def _limits(lmin, lmax, div) -> dict:
    out = {}
    for c in CHANNELS:
        a, b = lmin / div[c], lmax / div[c]
        out[c] = (min(a, b), max(a, b))
    return out


def _no_finite_error():
    return InputError("no pixel has a finite ratio F/U in any channel (every value is 0 in one "
                      "image or the other), so the appendix's min and max, which replace the "
                      "infinities, do not exist; MATLAB stops here too")


def estimate(unfiltered, filtered, *, coefficients="appendix", sign: str = "appendix",
             crop: bool = False, out: dict | None = None, prior=None) -> ThesisMaps:
    """The appendix's maps for one pair (see the module docstring for its semantics).

    ``unfiltered``, ``filtered``: H x W x 3 arrays, uint8, uint16 or float (values as MATLAB's
    ``double(imread(...))``: not rescaled). ``coefficients``: ``"appendix"`` (default),
    ``"table3"``, ``"corrected"`` (needs ``prior``) or a mapping of phi per channel (1/m). ``sign``:
    ``"appendix"`` (default, log(F/U)/(-phi)) or ``"equation"`` (eq. 3.2). ``crop``: cut the
    filtered image to the unfiltered one's size, as the appendix did silently. ``out``: optional
    preallocated H x W float64 C-contiguous arrays for ``red``, ``green``, ``blue``, ``rgb``
    and an H x W x 3 array for ``difference`` (int16 for 8-bit input); they are overwritten
    and returned. Reusing them from frame to frame is the real-time mode: at 1920 x 1080 it
    saves the page faults of ~80 MB of new arrays a frame, which alone exceed 16 ms.
    """
    check_choice(sign, SIGNS, name="thesis sign")
    u, f = check_pair(unfiltered, filtered, crop=crop)
    phi = phi_per_m(coefficients, prior=prior)
    div = _divisors(phi, sign)
    h, w = u.shape[:2]
    kern = _kernels.get() if u.dtype == np.uint8 else None
    bufs = _output_buffers(out, (h, w), difference_dtype=np.int16 if kern is not None else None)
    diff_out = bufs.pop("difference", None)           # new, with the maps
    if diff_out is None and out is not None:
        diff_out = out.get("difference")              # given (checked below), or None
    if kern is not None:
        limits, counted, diff = _maps_uint8_jit(kern, u, f, div, bufs, diff_out)
    else:
        if u.dtype == np.uint8:
            limits, counted = _maps_uint8(u, f, div, bufs)
        else:
            limits, counted = _maps_float(u, f, div, bufs)
        diff = _difference(u, f, diff_out)
    return ThesisMaps(bufs["red"], bufs["green"], bufs["blue"], bufs["rgb"], diff,
                      phi, sign, counted, limits, None if counted is not None else (u, f))


def _output_buffers(out, shape, *, difference_dtype=None) -> dict:
    """The maps' buffers: those given in ``out`` (checked), the others new, in one block
    (:func:`colorshift.estimator._kernels.new_arrays`) with, when ``difference_dtype`` is given and
    ``out`` has none, the difference image's."""
    bufs, missing = {}, []
    for key in MAP_KEYS:
        arr = given_buffer(out, key, shape)
        if arr is None:
            missing.append(key)
        else:
            bufs[key] = arr
    specs = [(shape, np.float64)] * len(missing)
    if difference_dtype is not None and (out is None or out.get("difference") is None):
        missing.append("difference")
        specs.append((shape + (3,), difference_dtype))
    if missing:
        bufs.update(zip(missing, _kernels.new_arrays(specs)))
    return bufs


def _maps_float(u, f, div, bufs):
    """uint16 and float input: the formula on the whole arrays."""
    uf = u.astype(np.float64, copy=False)
    ff = f.astype(np.float64, copy=False)
    with np.errstate(divide="ignore", invalid="ignore"):
        lr = np.log(ff / uf)                      # MATLAB's log(F./U), all three channels
    finite = np.isfinite(lr)
    any_inf = bool(np.any(np.isinf(lr)))
    if finite.any():
        lmin, lmax = float(lr[finite].min()), float(lr[finite].max())
    elif any_inf:
        raise _no_finite_error()
    else:
        lmin = lmax = np.nan
    limits = _limits(lmin, lmax, div)
    replaced, nans = {}, {}
    for k, c in enumerate(CHANNELS):
        o = bufs[c]
        np.divide(lr[..., k], div[c], out=o)
        pos, neg = o == np.inf, o == -np.inf
        replaced[f"{c}.+inf"] = int(np.count_nonzero(pos))
        replaced[f"{c}.-inf"] = int(np.count_nonzero(neg))
        o[pos] = limits[c][1]
        o[neg] = limits[c][0]
        nans[c] = int(np.count_nonzero(np.isnan(o)))
    np.add(bufs["red"], bufs["green"], out=bufs["rgb"])
    np.add(bufs["rgb"], bufs["blue"], out=bufs["rgb"])
    return limits, (replaced, nans)


# ---------------------------------------------------------------------------------------------
# 8-bit fast path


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


# ---------------------------------------------------------------------------------------------
# The uniform entry point


def _valid_buffer(v, shape):
    if v is None:
        return np.empty(shape, dtype=bool)
    if not (isinstance(v, np.ndarray) and v.shape == shape and v.dtype == np.bool_
            and v.flags.writeable):
        raise InputError(f"out['valid'] must be a writeable bool array of shape {shape}")
    return v


def run(unfiltered, filtered, *, prior=None, coefficients="appendix", sign: str = "appendix",
        crop: bool = False, channel: str = "red", out: dict | None = None):
    """:func:`estimate` as an :class:`~colorshift.estimator.result.EstimateResult` (primary: ``channel``,
    the red map by default: "the analysis focuses on the R matrices"). ``out`` as for
    :func:`estimate`, and optionally ``out["valid"]``, an H x W bool array for the mask.
    ``prior`` is read only by ``coefficients="corrected"``."""
    from colorshift.estimator.result import EstimateResult

    check_choice(channel, MAP_KEYS, name="thesis primary map")
    v_out = None if out is None else out.get("valid")
    m = estimate(unfiltered, filtered, coefficients=coefficients, sign=sign, crop=crop, prior=prior,
                 out=None if out is None else {k: a for k, a in out.items() if k != "valid"})
    maps = {k: m[k] for k in MAP_KEYS}
    prim = maps[channel]
    valid = _valid_buffer(v_out, prim.shape)
    if m.counted is not None and not any(m.counted[1].values()):
        valid.fill(True)                 # no 0/0 anywhere (counted in the pass): no NaN
        n_nan = 0
    else:
        np.isnan(prim, out=valid)
        np.logical_not(valid, out=valid)
        n_nan = int(prim.size - np.count_nonzero(valid))
    sense = -1 if sign == "appendix" else 1
    phi_txt = ", ".join(f"{c} {m.phi_per_m[c]:.5g}" for c in CHANNELS)
    notes = (
        f"thesis appendix, sign {sign!r}: map = "
        + ("log(F/U)/(-phi)" if sign == "appendix" else "-(1/phi) ln(U/F) (eq. 3.2)")
        + f"; phi (1/m): {phi_txt}",
        f"sense {sense:+d} is the thesis's reading ('bright yellow = close' with the appendix "
        "sign); our spectral model predicts ln(U/F) grows with path behind a red filter, i.e. "
        "the opposite",
        "pixel-channels with F or U = 0 are set to the extreme finite values (the appendix's "
        "rule; counts in extras['thesis_maps'].replaced); 0/0 stays NaN (masked)",
    )
    info = {"phi_per_m": m.phi_per_m, "sign": sign,
            "coefficients": coefficients if isinstance(coefficients, str) else "custom"}
    return EstimateResult("thesis", maps, channel, sense, valid,
                          {"zero_over_zero": n_nan},
                          "relative", notes, info,
                          {"difference": m.difference, "thesis_maps": m})
