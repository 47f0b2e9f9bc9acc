"""Checking image pairs, and turning pixel values back into linear signal with its noise.

Every estimator takes two H x W x 3 arrays (RGB), ``uint8``, ``uint16`` or floating point.
:func:`check_pair` refuses everything else with one line naming what is wrong and what is
allowed. Nothing here modifies its inputs.

:class:`Calibration` undoes the simulator's camera pipeline (its ISP) for one image, with the
settings an :class:`~colorshift.estimator.prior.OpticsPrior` holds (:func:`calibrations`):

* ``kind="processed"``: integer codes (or floats in [0, 1]) out of the ISP. Code ``v`` of
  ``bit_depth`` bits is ``v / (2**bit_depth - 1)``, decoded with the IEC 61966-2-1 sRGB curve
  when ``encoding="srgb"``, divided by the white-balance gain of its channel (giving the
  fraction of the full well) and by the exposure scale (giving linear camera RGB). Noise per
  value: photon shot noise and read noise in electrons (when the ISP added noise) plus the
  quantisation step, sigma^2 = (s FW + read^2) / FW^2 + (step * dlinear/dcode)^2 / 12.
* ``kind="radiance"``: linear camera RGB straight from the renderer (EXR), no pipeline to undo;
  its only noise is a relative ``relative_noise`` (the renderer's Monte-Carlo error is not known
  per pixel).

Masks per value: ``saturated`` (the code a full well produces, or above), ``zero`` (no
signal: the logarithm of a ratio is undefined), ``below_noise_floor`` (signal-to-noise ratio
below ``min_snr``). JPEG's block errors are not in the noise model.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from colorshift.errors import InputError

CHANNELS = ("red", "green", "blue")

# Reason codes, in the order they take precedence for a pixel-channel.
OK, SATURATED, ZERO, BELOW_NOISE_FLOOR, OUTSIDE_MODEL = 0, 1, 2, 3, 4
REASONS = {SATURATED: "saturated", ZERO: "zero", BELOW_NOISE_FLOOR: "below_noise_floor",
           OUTSIDE_MODEL: "outside_model"}

_ALLOWED_DTYPES = "uint8, uint16 or floating point"


def check_image(image, *, name: str) -> np.ndarray:
    """``image`` as an array after checking it is H x W x 3 with a supported, finite dtype."""
    if image is None:
        raise InputError(f"the {name} image is missing")
    arr = np.asarray(image)
    if arr.dtype == object or not (arr.dtype.kind in "uf" or arr.dtype == np.bool_):
        raise InputError(f"the {name} image has dtype {arr.dtype}; allowed: {_ALLOWED_DTYPES}")
    if arr.ndim != 3:
        raise InputError(f"the {name} image must be H x W x 3 (RGB), not shape {arr.shape}")
    if arr.shape[2] != 3:
        hint = " (drop the alpha channel first)" if arr.shape[2] == 4 else ""
        raise InputError(f"the {name} image has {arr.shape[2]} channels{hint}; allowed: 3 (RGB)")
    if arr.shape[0] < 1 or arr.shape[1] < 1:
        raise InputError(f"the {name} image is empty (shape {arr.shape})")
    if arr.dtype.kind == "u" and arr.dtype not in (np.uint8, np.uint16):
        raise InputError(f"the {name} image has dtype {arr.dtype}; allowed: {_ALLOWED_DTYPES}")
    if arr.dtype == np.bool_:
        raise InputError(f"the {name} image has dtype bool; allowed: {_ALLOWED_DTYPES}")
    if arr.dtype.kind == "f":
        finite = np.isfinite(arr)
        if not finite.all():
            n_nan = int(np.count_nonzero(np.isnan(arr)))
            n_inf = int(arr.size - np.count_nonzero(finite) - n_nan)
            raise InputError(f"the {name} image has {n_nan} NaN and {n_inf} infinite values; "
                             "allowed: finite values >= 0")
        if np.any(arr < 0):
            raise InputError(f"the {name} image has negative values; allowed: finite values >= 0")
    return arr


def given_buffer(out, key: str, shape, dtype=np.float64):
    """``out[key]`` if the caller gave a usable output buffer for it, None if not given; an
    InputError if it cannot be written into (shape, dtype, layout)."""
    arr = None if out is None else out.get(key)
    if arr is None:
        return None
    if (not isinstance(arr, np.ndarray) or arr.shape != tuple(shape) or arr.dtype != np.dtype(dtype)
            or not arr.flags.c_contiguous or not arr.flags.writeable):
        raise InputError(f"out[{key!r}] must be a writeable C-contiguous {np.dtype(dtype).name} array of "
                         f"shape {tuple(shape)}")
    return arr


def check_pair(unfiltered, filtered, *, crop: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Both images checked; same dtype; same size, or (``crop=True``) the filtered image cut to
    the unfiltered one's size from the top-left corner, which is what the thesis's MATLAB
    appendix did with ``imcrop(filtered, [0, 0, W_u, H_u])``."""
    u = check_image(unfiltered, name="unfiltered")
    f = check_image(filtered, name="filtered")
    if u.dtype != f.dtype:
        raise InputError(f"the unfiltered image is {u.dtype} but the filtered one is {f.dtype}; "
                         "give both with the same dtype")
    if u.shape != f.shape:
        if not crop:
            raise InputError(f"image sizes differ: unfiltered {u.shape[1]}x{u.shape[0]}, filtered "
                             f"{f.shape[1]}x{f.shape[0]} (W x H); give equal sizes, or crop=True "
                             "to cut the filtered image to the unfiltered one's size")
        if f.shape[0] < u.shape[0] or f.shape[1] < u.shape[1]:
            raise InputError(f"crop=True cuts the filtered image ({f.shape[1]}x{f.shape[0]}) to the "
                             f"unfiltered one's size ({u.shape[1]}x{u.shape[0]}), so it must not "
                             "be smaller in either direction")
        f = f[: u.shape[0], : u.shape[1]]
    return u, f


def srgb_decode(v):
    """IEC 61966-2-1 decoding of values in [0, 1] (the curve the simulator's ISP encodes with)."""
    v = np.clip(v, 0.0, 1.0)
    return np.where(v <= 0.04045, v / 12.92, np.power((v + 0.055) / 1.055, 2.4))


def srgb_encode(x):
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def _srgb_slope(v):
    """d(linear)/d(encoded) of the sRGB curve."""
    v = np.clip(v, 0.0, 1.0)
    return np.where(v <= 0.04045, 1 / 12.92, 2.4 / 1.055 * np.power((v + 0.055) / 1.055, 1.4))


@dataclass(frozen=True)
class Calibration:
    """How one image's values map to linear camera RGB, and how noisy they are."""

    kind: str = "processed"                 # "processed" (ISP output) or "radiance"
    encoding: str = "srgb"                  # "srgb" or "linear" (processed only)
    bit_depth: int | None = 8               # None: float values in [0, 1]
    exposure_scale: float | None = None     # None: unknown (results become relative)
    white_balance_gains: tuple[float, float, float] = (1.0, 1.0, 1.0)
    noise: bool = True                      # did the ISP add shot and read noise?
    full_well_electrons: float = 10000.0
    read_noise_electrons: float = 3.0
    relative_noise: float = 1e-6            # radiance input: relative error per value
    jpeg: bool = False

    def __post_init__(self):
        if self.kind not in ("processed", "radiance"):
            raise InputError(f"input kind {self.kind!r} unknown; choose processed or radiance")
        if self.encoding not in ("srgb", "linear"):
            raise InputError(f"encoding {self.encoding!r} unknown; choose srgb or linear")
        if self.bit_depth is not None and int(self.bit_depth) not in (8, 10, 12, 14, 16):
            raise InputError(f"bit depth {self.bit_depth!r} unknown; choose 8, 10, 12, 14 or 16")
        if self.exposure_scale is not None and not (np.isfinite(self.exposure_scale)
                                                    and self.exposure_scale > 0):
            raise InputError(f"exposure_scale must be a positive number, not {self.exposure_scale!r}")
        g = tuple(float(x) for x in self.white_balance_gains)
        if len(g) != 3 or not all(np.isfinite(x) and x > 0 for x in g):
            raise InputError("white_balance_gains must be three positive numbers [r, g, b]")
        object.__setattr__(self, "white_balance_gains", g)
        for name in ("full_well_electrons", "read_noise_electrons", "relative_noise"):
            v = float(getattr(self, name))
            if not np.isfinite(v) or v < 0 or (name == "full_well_electrons" and v <= 0):
                raise InputError(f"{name} must be a positive number, not {getattr(self, name)!r}")

    @property
    def exposure_known(self) -> bool:
        return self.kind == "radiance" or self.exposure_scale is not None

    @property
    def top(self) -> float:
        return float(2 ** int(self.bit_depth) - 1) if self.bit_depth is not None else 1.0

    def with_dtype(self, dtype) -> "Calibration":
        """Fill in the bit depth from an integer dtype when it is not known."""
        dtype = np.dtype(dtype)
        if self.kind == "radiance":
            if dtype.kind != "f":
                raise InputError("radiance input (linear camera RGB) must be floating point, "
                                 f"not {dtype}; integer images are processed (ISP output)")
            return self
        if dtype.kind == "u":
            bits = 8 if dtype == np.uint8 else 16
            if self.bit_depth is None:
                return replace(self, bit_depth=bits)
            if int(self.bit_depth) > bits:
                raise InputError(f"bit depth {self.bit_depth} does not fit in {dtype}")
            return self
        # Floats out of the ISP are codes / (2**bit_depth - 1) in [0, 1]; the bit depth, when
        # known, only sets the quantisation step of the noise model.
        return self

    def check_values(self, image: np.ndarray, *, name: str) -> None:
        """Refuse codes the calibration cannot have produced (above 2**bit_depth - 1 or 1.0)."""
        if self.kind == "radiance":
            return
        hi = self.top if image.dtype.kind == "u" else 1.0
        if image.size and float(image.max()) > hi:
            raise InputError(f"the {name} image has values above {hi:g}, the largest a "
                             f"{self.bit_depth or 'float'}-bit processed image can hold; "
                             "give the bit depth (bit_depth=, or the prior's bit_depths) or use "
                             "kind='radiance' for linear camera RGB")

    def _encoded(self, values):
        v = np.asarray(values, dtype=np.float64)
        return v / self.top if self.bit_depth is not None and np.asarray(values).dtype.kind == "u" \
            else v

    def _gains(self, channel):
        g = np.asarray(self.white_balance_gains)
        return g if channel is None else g[int(channel)]

    def fraction_of_full_well(self, values, channel=None):
        """Signal before white balance as a fraction of the full well (processed input).
        ``values``: (..., 3) arrays, or one channel's values with ``channel`` = 0, 1 or 2."""
        v = self._encoded(values)
        lin = srgb_decode(v) if self.encoding == "srgb" else v
        return lin / self._gains(channel)

    def linear(self, values, channel=None):
        """Linear camera RGB (radiance units when the exposure is known, else up to a scale)."""
        if self.kind == "radiance":
            return np.asarray(values, dtype=np.float64)
        s = self.fraction_of_full_well(values, channel)
        return s / (self.exposure_scale if self.exposure_scale is not None else 1.0)

    def log_sigma(self, values, channel=None):
        """Standard deviation of ln(value) per value, from the noise model (inf where zero)."""
        if self.kind == "radiance":
            v = np.asarray(values, dtype=np.float64)
            return np.where(v > 0, float(self.relative_noise), np.inf)
        v = self._encoded(values)
        s = self.fraction_of_full_well(values, channel)
        gains = self._gains(channel)
        fw = float(self.full_well_electrons)
        var = np.zeros_like(s)
        if self.noise:
            var = var + (np.clip(s, 0, None) * fw + float(self.read_noise_electrons) ** 2) / fw**2
        step = 1.0 / self.top if self.bit_depth is not None else 0.0
        slope = _srgb_slope(v) if self.encoding == "srgb" else np.ones_like(v)
        var = var + (step * slope / gains) ** 2 / 12.0
        with np.errstate(divide="ignore", invalid="ignore"):
            out = np.sqrt(var) / s
        return np.where(s > 0, out, np.inf)

    def saturation_code(self, channel=None):
        """Per channel, the lowest value that a full (clipped) well can produce."""
        if self.kind == "radiance":
            return np.full(3, np.inf) if channel is None else np.inf
        level = np.minimum(1.0, self._gains(channel))
        enc = srgb_encode(level) if self.encoding == "srgb" else level
        if self.bit_depth is None:
            return enc * (1 - 1e-9)
        return np.floor(enc * self.top + 0.5)

    def status(self, values, *, min_snr: float, channel=None):
        """uint8 reason code per value: OK, SATURATED, ZERO or BELOW_NOISE_FLOOR."""
        vals = np.asarray(values)
        code = np.zeros(vals.shape, dtype=np.uint8)
        sigma = self.log_sigma(vals, channel)
        with np.errstate(divide="ignore"):
            snr = 1.0 / sigma
        fv = vals.astype(np.float64)
        code[snr < float(min_snr)] = BELOW_NOISE_FLOOR
        code[fv <= 0] = ZERO
        code[fv >= self.saturation_code(channel)] = SATURATED
        return code

    def describe(self) -> dict:
        return {"kind": self.kind, "encoding": self.encoding, "bit_depth": self.bit_depth,
                "exposure_scale": self.exposure_scale,
                "white_balance_gains": list(self.white_balance_gains), "noise": self.noise,
                "full_well_electrons": self.full_well_electrons,
                "read_noise_electrons": self.read_noise_electrons, "jpeg": self.jpeg}


def combine_status(a, b):
    """The pair's reason: OK only if both are; otherwise the more important (lower) code."""
    a = np.asarray(a, dtype=np.uint8)
    b = np.asarray(b, dtype=np.uint8)
    return np.where(a == OK, b, np.where(b == OK, a, np.minimum(a, b))).astype(np.uint8)


def calibrations(prior, *, dtype, kind: str | None = None, encoding: str | None = None,
                 bit_depth: int | None = None, exposure_scales=None,
                 white_balance_gains=None) -> tuple[Calibration, Calibration]:
    """(unfiltered, filtered) :class:`Calibration` from an
    :class:`~colorshift.estimator.prior.OpticsPrior` and the explicit options, which win.
    ``kind`` defaults to ``processed`` for integer images and ``radiance`` for floats; exposure
    scales unknown to both stay unknown (None: the result is relative)."""
    dtype = np.dtype(dtype)
    if kind is None:
        kind = "processed" if dtype.kind == "u" else "radiance"
    out = []
    for i in range(2):
        bits = bit_depth or prior.bit_depths[i]
        if bits is None and dtype.kind == "u":
            bits = 8 if dtype == np.uint8 else 16
        if exposure_scales is not None:
            scale = None if exposure_scales[i] is None else float(exposure_scales[i])
        else:
            scale = prior.exposure_scales[i]
        gains = (white_balance_gains[i] if white_balance_gains is not None
                 else tuple(float(g) for g in prior.white_balance_gains[i]))
        cal = Calibration(
            kind=kind, encoding=str(encoding or prior.encodings[i]),
            bit_depth=None if bits is None else int(bits), exposure_scale=scale,
            white_balance_gains=tuple(gains), noise=prior.noise,
            full_well_electrons=prior.full_well_electrons,
            read_noise_electrons=prior.read_noise_electrons, jpeg=prior.jpeg[i])
        out.append(cal.with_dtype(dtype))
    return out[0], out[1]
