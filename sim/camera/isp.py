"""The camera pipeline (ISP): linear camera RGB in, the image a user would get out.

Steps, in the order a camera does them:

1. Exposure: the linear signal is scaled so that 1.0 is the sensor's full well. ``"auto"``
   chooses the scale per image so that the mean of the green channel sits at ``auto_key``
   (0.18, mid-grey), as the GoPro's auto-exposure did for each frame; ``"locked"`` takes the
   unfiltered image's auto scale for every image of the pair (a careful experimenter's fixed
   exposure); a number is an exposure value EV, scale = 2**EV, applied as is.
2. Noise (optional): photon shot noise, Poisson in electrons (full well ``full_well_electrons``),
   plus Gaussian read noise (``read_noise_electrons``), then clipping at the full well.
   Seeded: the same seed gives the same noise.
3. White balance: ``none``, ``grey-world`` (gains that equalise the channel means to green's) or
   three fixed gains.
4. Clipping to [0, 1], then the encoding: ``srgb`` (IEC 61966-2-1 transfer curve, on camera RGB:
   no colour matrix is applied, so hues are the camera's) or ``linear`` (RAW-like).
5. Quantisation to ``bit_depth`` bits (8, 10, 12, 14 or 16).
6. JPEG at ``jpeg_quality`` (1-95, 8-bit sRGB only), encoded and decoded with Pillow so the
   returned array is what a reader of the file sees.

Every image's exposure scale, white-balance gains and clipped fraction are returned, so an
estimator can undo them when it is given the metadata.
"""

from __future__ import annotations

import io
from dataclasses import asdict, dataclass

import numpy as np

from colorshift.errors import InputError, check_choice, check_range

BIT_DEPTHS = (8, 10, 12, 14, 16)
ENCODINGS = ("srgb", "linear")
WHITE_BALANCES = ("none", "grey-world")


@dataclass(frozen=True)
class ISPSettings:
    exposure: str | float = "auto"
    auto_key: float = 0.18
    white_balance: str | tuple[float, float, float] = "none"
    noise: bool = True
    full_well_electrons: float = 10000.0
    read_noise_electrons: float = 3.0
    bit_depth: int = 8
    encoding: str = "srgb"
    jpeg_quality: int | None = None

    def __post_init__(self):
        if isinstance(self.exposure, str):
            check_choice(self.exposure, ("auto", "locked"), name="exposure mode")
        else:
            check_range(self.exposure, -40.0, 40.0, name="exposure EV")
        check_range(self.auto_key, 1e-4, 1.0, name="auto_key")
        if isinstance(self.white_balance, str):
            check_choice(self.white_balance, WHITE_BALANCES, name="white balance")
        else:
            gains = tuple(self.white_balance)
            if len(gains) != 3 or any(not np.isfinite(g) or g <= 0 for g in gains):
                raise InputError("white_balance gains must be three positive numbers [r, g, b]")
        check_range(self.full_well_electrons, 1.0, 1e7, name="full_well_electrons")
        check_range(self.read_noise_electrons, 0.0, 1e4, name="read_noise_electrons")
        check_choice(int(self.bit_depth), BIT_DEPTHS, name="bit depth")
        check_choice(self.encoding, ENCODINGS, name="encoding")
        if self.jpeg_quality is not None:
            check_range(self.jpeg_quality, 1, 95, name="jpeg_quality")
            if int(self.bit_depth) != 8 or self.encoding != "srgb":
                raise InputError("JPEG needs bit_depth = 8 and encoding = 'srgb'")

    def describe(self) -> dict:
        d = asdict(self)
        if not isinstance(self.white_balance, str):
            d["white_balance"] = list(self.white_balance)
        return d


@dataclass(frozen=True, eq=False)
class ProcessedImage:
    """One image after the ISP: integer pixels plus what was done to them."""

    pixels: np.ndarray           # H x W x 3, uint8 (<= 8 bits) or uint16
    bit_depth: int
    encoding: str
    exposure_scale: float        # linear input x this = fraction of full well
    white_balance_gains: tuple[float, float, float]
    clipped_fraction: float      # pixels with any channel at full scale
    jpeg_bytes: bytes | None

    def normalised(self) -> np.ndarray:
        """Pixel values as floats in [0, 1] (still encoded)."""
        return self.pixels.astype(np.float64) / (2**self.bit_depth - 1)

    def meta(self) -> dict:
        return {"bit_depth": self.bit_depth, "encoding": self.encoding,
                "exposure_scale": self.exposure_scale,
                "white_balance_gains": list(self.white_balance_gains),
                "clipped_fraction": self.clipped_fraction, "jpeg": self.jpeg_bytes is not None}


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1 sRGB transfer function on values in [0, 1]."""
    x = np.clip(linear, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def srgb_decode(encoded: np.ndarray) -> np.ndarray:
    """Inverse of :func:`srgb_encode`."""
    v = np.clip(encoded, 0.0, 1.0)
    return np.where(v <= 0.04045, v / 12.92, np.power((v + 0.055) / 1.055, 2.4))


def auto_exposure_scale(linear_rgb: np.ndarray, key: float = 0.18) -> float:
    """Scale that puts the mean of the green channel at ``key`` (1.0 = full well)."""
    g = float(np.mean(linear_rgb[..., 1]))
    if not np.isfinite(g) or g <= 0:
        raise InputError("auto-exposure needs an image with some green signal; it is all black")
    return key / g


def _check_linear(linear_rgb) -> np.ndarray:
    img = np.asarray(linear_rgb, dtype=np.float64)
    if img.ndim != 3 or img.shape[2] != 3:
        raise InputError(f"the ISP takes an H x W x 3 linear image, not shape {img.shape}")
    if not np.all(np.isfinite(img)) or np.any(img < 0):
        raise InputError("the linear image has NaN, infinite or negative values")
    return img


def process(linear_rgb, settings: ISPSettings, *, seed: int,
            exposure_scale: float | None = None) -> ProcessedImage:
    """Run the ISP on one linear camera-RGB image. ``exposure_scale`` overrides the exposure
    (used for the filtered image under ``exposure = "locked"``)."""
    img = _check_linear(linear_rgb)
    if exposure_scale is None:
        if isinstance(settings.exposure, str):
            exposure_scale = auto_exposure_scale(img, settings.auto_key)
        else:
            exposure_scale = float(2.0 ** float(settings.exposure))
    signal = img * exposure_scale
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(int(seed))))
    if settings.noise:
        fw = settings.full_well_electrons
        electrons = rng.poisson(np.clip(signal, 0.0, None) * fw).astype(np.float64)
        electrons += rng.normal(0.0, settings.read_noise_electrons, size=electrons.shape)
        signal = np.clip(electrons, 0.0, fw) / fw
    else:
        signal = np.clip(signal, 0.0, 1.0)
    if isinstance(settings.white_balance, str):
        if settings.white_balance == "none":
            gains = (1.0, 1.0, 1.0)
        else:
            means = signal.reshape(-1, 3).mean(axis=0)
            if np.any(means <= 0):
                raise InputError("grey-world white balance needs signal in every channel")
            gains = tuple(float(means[1] / m) for m in means)
    else:
        gains = tuple(float(g) for g in settings.white_balance)
    signal = np.clip(signal * np.asarray(gains), 0.0, 1.0)
    clipped = float(np.mean(np.any(signal >= 1.0, axis=2)))
    encoded = srgb_encode(signal) if settings.encoding == "srgb" else signal
    top = 2 ** int(settings.bit_depth) - 1
    dtype = np.uint8 if settings.bit_depth <= 8 else np.uint16
    pixels = np.round(encoded * top).astype(dtype)
    jpeg = None
    if settings.jpeg_quality is not None:
        from PIL import Image

        buf = io.BytesIO()
        Image.fromarray(pixels, "RGB").save(buf, "JPEG", quality=int(settings.jpeg_quality))
        jpeg = buf.getvalue()
        pixels = np.asarray(Image.open(io.BytesIO(jpeg)).convert("RGB"), dtype=np.uint8)
    pixels.setflags(write=False)
    return ProcessedImage(pixels, int(settings.bit_depth), settings.encoding, float(exposure_scale),
                          gains, clipped, jpeg)


def process_pair(unfiltered, filtered: dict, settings: ISPSettings, *, seed: int):
    """Process the unfiltered image and each filtered image with independent noise streams.

    Returns ``(unfiltered_processed, {filter_name: processed})``. Under ``exposure = "locked"``
    every image uses the unfiltered image's auto-exposure scale.
    """
    seeds = np.random.SeedSequence(int(seed)).generate_state(1 + len(filtered))
    u = process(unfiltered, settings, seed=int(seeds[0]))
    locked = u.exposure_scale if settings.exposure == "locked" else None
    out = {}
    for i, (name, img) in enumerate(filtered.items()):
        out[name] = process(img, settings, seed=int(seeds[i + 1]), exposure_scale=locked)
    return u, out
