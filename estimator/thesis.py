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

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property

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
            from colorshift.estimator.thesis_uint8 import _limits_from_maps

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
    from colorshift.estimator.thesis_uint8 import _maps_uint8, _maps_uint8_jit  # no cycle at import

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
