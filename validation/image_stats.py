"""Natural image statistics: the power spectrum of a render's luminance and its slope alpha.

Natural scenes have a radially averaged power spectrum P(f) close to 1/f^alpha with alpha near
2 (D. J. Field, 'Relations between the statistics of natural images and the response properties
of cortical cells', J. Opt. Soc. Am. A 4(12), 2379-2394 (1987), DOI 10.1364/JOSAA.4.002379;
A. van der Schaaf and J. H. van Hateren, 'Modelling the power spectra of natural images:
statistics and information', Vision Res. 36(17), 2759-2770 (1996), DOI
10.1016/0042-6989(96)00002-8, alpha = 1.88 +- 0.43 over 276 images). Smooth renders fall
faster (alpha > 2.4 or so); white noise gives 0.

Method (:func:`spectral_slope`): luminance Y = 0.2126 R + 0.7152 G + 0.0722 B of a linear image,
mean removed, multiplied by a 2-D Hann window (edges would otherwise add a 1/f^2 cross), FFT,
|F|^2 averaged in log-spaced rings of radial frequency (cycles per pixel), and a least-squares
line through log P vs log f over the *middle octaves*: from :data:`LOW_CYCLES` cycles per image
(of the shorter side) up to :data:`HIGH_CPP` cycles per pixel (above it, anti-aliasing, the
pixel filter and Monte-Carlo noise shape the spectrum). alpha is minus that line's slope.
Monte-Carlo noise is white and lowers alpha (a reef render: 1.07 at 16 spp, 1.74 at 128 spp):
:func:`noise_corrected_slope` takes two renders with different seeds and subtracts the power
of their half difference, which is what the gallery and the benchmark report.
``python -m colorshift.validation.image_stats IMAGE_OR_RENDER_DIR ...`` prints alpha per image;
``--pair A B`` the noise-corrected alpha of two renders that differ only in their seed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from colorshift.errors import InputError

#: Lower end of the fit: this many cycles over the image's shorter side.
LOW_CYCLES = 4.0
#: Upper end of the fit, cycles per pixel (a period of 4 pixels).
HIGH_CPP = 0.25
_RINGS = 24
#: With a noise image: rings where the scene's power is below this multiple of the noise's are
#: not fitted (the subtraction there is noise itself).
MIN_SNR = 1.0


@dataclass(frozen=True)
class Spectrum:
    frequency_cpp: np.ndarray   # ring centres, cycles per pixel
    power: np.ndarray           # mean |F|^2 in each ring (arbitrary units)
    alpha: float                # -slope of log P vs log f over [f_lo, f_hi]
    f_lo_cpp: float
    f_hi_cpp: float


def luminance(rgb) -> np.ndarray:
    """Rec. 709 luminance of a linear H x W x 3 image (or the image itself when H x W)."""
    a = np.asarray(rgb, dtype=np.float64)
    if a.ndim == 2:
        return a
    if a.ndim != 3 or a.shape[2] < 3:
        raise InputError(f"image statistics take an H x W or H x W x 3 image, not shape {a.shape}")
    return 0.2126 * a[..., 0] + 0.7152 * a[..., 1] + 0.0722 * a[..., 2]


def _windowed_power(y: np.ndarray) -> np.ndarray:
    h, w = y.shape
    y = (y - y.mean()) * np.outer(np.hanning(h), np.hanning(w))
    return np.abs(np.fft.fft2(y)) ** 2


def power_spectrum(image, *, low_cycles: float = LOW_CYCLES, high_cpp: float = HIGH_CPP,
                   noise=None) -> Spectrum:
    """Radially averaged power spectrum of the luminance and its fitted slope (module docstring).

    ``noise``: an image of the same shape holding only the image's noise (for a Monte-Carlo
    render, half the difference of two renders with different seeds, whose mean is ``image``);
    its power is subtracted ring by ring, so that the slope is the scene's, not the sampler's
    white noise (which flattens the spectrum: alpha falls towards 0 as spp falls)."""
    y = luminance(image)
    h, w = y.shape
    if min(h, w) < 32:
        raise InputError(f"image statistics need at least 32 x 32 pixels, not {w} x {h}")
    if not np.all(np.isfinite(y)):
        raise InputError("the image has NaN or infinite values")
    p = _windowed_power(y)
    q = None
    if noise is not None:
        n = luminance(noise)
        if n.shape != y.shape or not np.all(np.isfinite(n)):
            raise InputError(f"the noise image must be finite and of the image's shape {y.shape}, not {n.shape}")
        q = _windowed_power(n)
        p = p - q
    fy = np.fft.fftfreq(h)[:, None]
    fx = np.fft.fftfreq(w)[None, :]
    f = np.sqrt(fx**2 + fy**2)
    f_lo, f_hi = low_cycles / min(h, w), float(high_cpp)
    if not f_lo < f_hi:
        raise InputError(f"the fit range {f_lo:g}-{f_hi:g} cycles/pixel is empty for a {w} x {h} image")
    edges = np.geomspace(f_lo, f_hi, _RINGS + 1)
    ring = np.digitize(f.ravel(), edges) - 1
    ok = (ring >= 0) & (ring < _RINGS)
    counts = np.bincount(ring[ok], minlength=_RINGS)
    sums = np.bincount(ring[ok], weights=p.ravel()[ok], minlength=_RINGS)
    keep = counts > 0
    keep &= sums > 0          # rings where the noise has all the power carry no slope
    if q is not None:
        # A ring whose scene power is below MIN_SNR times the noise's is mostly a difference of
        # two noisy numbers (its log swings by more than a unit): left out of the fit.
        noise_sums = np.bincount(ring[ok], weights=q.ravel()[ok], minlength=_RINGS)
        keep &= sums >= MIN_SNR * noise_sums
    centres = np.sqrt(edges[1:] * edges[:-1])[keep]
    power = sums[keep] / counts[keep]
    if keep.sum() < 4:
        raise InputError("the image is flat (or all noise): its luminance has no power to fit a slope to")
    slope = np.polyfit(np.log(centres), np.log(power), 1)[0]
    return Spectrum(centres, power, float(-slope), f_lo, float(centres.max()) if q is not None else f_hi)


def noise_corrected_spectrum(render_a, render_b, **kw) -> Spectrum:
    """:func:`power_spectrum` of the mean of two renders that differ only in their seed, with
    their noise ((a - b) / 2, the noise of the mean) subtracted."""
    a, b = np.asarray(render_a, dtype=np.float64), np.asarray(render_b, dtype=np.float64)
    if a.shape != b.shape:
        raise InputError(f"the two renders differ in size ({a.shape} and {b.shape})")
    return power_spectrum(0.5 * (a + b), noise=0.5 * (a - b), **kw)


def noise_corrected_slope(render_a, render_b, **kw) -> float:
    """alpha of :func:`noise_corrected_spectrum`."""
    return noise_corrected_spectrum(render_a, render_b, **kw).alpha


def spectral_slope(image, **kw) -> float:
    """alpha of :func:`power_spectrum`."""
    return power_spectrum(image, **kw).alpha


def pixel_means(image, factor: int) -> np.ndarray:
    """Each ``factor`` x ``factor`` block of ``image`` (H x W or H x W x C; H and W multiples of
    ``factor``) averaged into one pixel: an image point-sampled at ``factor`` times the resolution
    becomes one whose pixels integrate their footprint, as a render's box filter (and a sensor's
    pixel) do. Point sampling keeps the power near the Nyquist frequency that the footprint
    removes (sinc^2: 0.83 at 0.236 cycles/pixel), so a point-sampled image reads flatter."""
    a = np.asarray(image, dtype=np.float64)
    k = int(factor)
    if k < 1 or a.ndim not in (2, 3) or a.shape[0] % k or a.shape[1] % k:
        raise InputError(f"pixel_means needs an H x W (x C) image whose sides are multiples of the factor "
                         f"{factor}, not shape {a.shape}")
    h, w = a.shape[0] // k, a.shape[1] // k
    return a.reshape(h, k, w, k, *a.shape[2:]).mean(axis=(1, 3))


def power_law_noise(*, alpha: float, shape=(256, 256), seed: int = 0) -> np.ndarray:
    """A Gaussian random image whose power spectrum is exactly proportional to f^-alpha in
    expectation (random phases, Rayleigh amplitudes): the synthetic test image."""
    from colorshift import seeds

    rng = seeds.rng(seed, "power_law_noise")
    h, w = shape
    f = np.sqrt(np.fft.fftfreq(h)[:, None] ** 2 + np.fft.rfftfreq(w)[None, :] ** 2)
    f[0, 0] = 1.0
    amp = f ** (-alpha / 2.0)
    amp[0, 0] = 0.0
    spec = amp * (rng.normal(size=f.shape) + 1j * rng.normal(size=f.shape))
    return np.fft.irfft2(spec, s=shape)


def read_linear(path: str | Path) -> np.ndarray:
    """A linear image: an EXR's RGB (a render's ``unfiltered.exr``), or a PNG decoded from sRGB."""
    path = Path(path)
    if path.is_dir():
        path = path / "unfiltered.exr"
    if not path.exists():
        raise InputError(f"no image at {path}")
    if path.suffix.lower() == ".exr":
        import OpenEXR

        with OpenEXR.File(str(path)) as f:
            ch = f.channels()
            if "RGB" in ch:
                return np.asarray(ch["RGB"].pixels, dtype=np.float64)
            return np.stack([np.asarray(ch[c].pixels, dtype=np.float64) for c in ("R", "G", "B")], -1)
    from PIL import Image

    from colorshift.sim.camera.isp import srgb_decode

    return srgb_decode(np.asarray(Image.open(path).convert("RGB"), dtype=np.float64) / 255.0)


def main(argv=None) -> int:
    import argparse
    import sys

    ap = argparse.ArgumentParser(
        prog="python -m colorshift.validation.image_stats",
        description="Print the power-spectrum slope alpha of images or render folders (raw: Monte-Carlo "
                    "noise included), or with --pair the noise-corrected alpha of two renders of one scene "
                    "that differ only in render.seed (what colorshift gallery reports).")
    ap.add_argument("paths", nargs="*", help="images (EXR linear, PNG sRGB) or render folders (their unfiltered.exr)")
    ap.add_argument("--pair", nargs=2, action="append", default=[], metavar=("A", "B"),
                    help="two renders with different seeds: alpha of their mean with the power of their half "
                         "difference subtracted, and the frequency the fit reached. Repeatable.")
    args = ap.parse_args(argv)
    if not args.paths and not args.pair:
        ap.error("give images or render folders, or --pair A B")
    try:
        print(f"{'alpha':>6}  image (fit {LOW_CYCLES:g} cycles/image to {HIGH_CPP:g} cycles/pixel)")
        for p in args.paths:
            print(f"{spectral_slope(read_linear(p)):6.2f}  {p}")
        for a_path, b_path in args.pair:
            try:
                spec = noise_corrected_spectrum(read_linear(a_path), read_linear(b_path))
            except InputError as exc:
                raise InputError(f"--pair {a_path} {b_path}: {exc}") from None
            print(f"{spec.alpha:6.2f}  {a_path} + {b_path} (noise-corrected, fitted to {spec.f_hi_cpp:.3f} cycles/pixel)")
    except InputError as exc:
        print(f"image_stats: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
