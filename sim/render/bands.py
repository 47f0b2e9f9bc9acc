"""One pass of a Python sampling integrator over a band of image rows, without ``mi.render``.

Why: ``mi.render`` always covers the whole film, so a pass can never hold less than one sample
per pixel, and a film's crop window (the only way to render part of it) is a literal in the
kernels: every band at another offset compiled its kernels again (2-5 of them, seconds each,
measured with Dr.Jit's kernel history). Here the band's first row is an opaque number, so one
compiled set of kernels serves every band, and a pass can take all of a pixel's samples for a
few rows at a time. That is both faster and less noisy (the samples of a pixel stay one
stratified set, and neighbouring lanes trace neighbouring rays). The thesis scene at
1920 x 1080, 16 spp, with ground truth and the ISP:

* full-transport took 66.4-71.7 s in 16 whole-film passes of 1 spp (beer-lambert 44.2-44.3 s in
  the same run) and, in a later run, 34.5-43.5 s in bands of 2e6 samples;
* beer-lambert took 42.1-43.0 s in 4 whole-film passes of 4 spp and 32.7-38.2 s in bands of
  8e6 samples, alternated in one process; at 160 x 90, 16 spp in Jerlov I, one band's relative
  MSE was 1.71e-3 against 2.66e-3 for 4 whole-film passes of 4 spp (medians of 8 seeds).

README, "Passes in bands of rows".

The camera samples are drawn as Mitsuba's ``SamplingIntegrator`` draws them (pixel jitter,
then the wavelength sample of a spectral variant, through the sensor's ``sample_ray``), and a
pixel's samples are consecutive lanes, so a band covering the whole film gives the image
``mi.render`` gives (``tests/sim/test_bands.py``). The box filter without border sampling
puts each sample in its own pixel with weight 1, so a pixel's value is the plain sum of its
samples (:func:`drjit.block_sum`: no atomics, the same order every run).
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np


def check_film(scene) -> None:
    """Refuse a film this renderer would get wrong: a crop window, border sampling or a pixel
    filter other than the box (each would spread or shift samples between pixels)."""
    film = scene.sensors()[0].film()
    if tuple(film.crop_offset()) != (0, 0) or tuple(film.crop_size()) != tuple(film.size()):
        raise ValueError("band rendering needs an uncropped film")
    if film.sample_border() or film.rfilter().border_size() != 0:
        raise ValueError("band rendering needs a box filter without border sampling")


def render_band(scene, *, row0: int, rows: int, spp: int, seed: int) -> np.ndarray:
    """Sums over each pixel's ``spp`` samples of the integrator's AOVs for image rows
    ``row0 .. row0 + rows - 1``: a ``rows x width x channels`` float64 array (channels in the
    integrator's ``aov_names`` order). ``seed`` seeds the sensor's sampler for this pass."""
    sensor = scene.sensors()[0]
    integrator = scene.integrator()
    width, height = (int(v) for v in sensor.film().size())
    lanes = rows * width * spp
    sampler = sensor.sampler().fork()
    sampler.set_sample_count(spp)
    sampler.set_samples_per_wavefront(spp)
    # Opaque: the seed and the band's first row change from pass to pass, the kernels do not.
    sampler.seed(dr.opaque(mi.UInt32, int(seed)), lanes)
    pixel = dr.arange(mi.UInt32, lanes) // spp
    y = pixel // width
    x = pixel - y * width
    y += dr.opaque(mi.UInt32, int(row0))
    jitter = sampler.next_2d()
    # Times the reciprocal, as Mitsuba scales its film positions (the same rounding).
    position = mi.Point2f((mi.Float(x) + jitter.x) * (1.0 / width), (mi.Float(y) + jitter.y) * (1.0 / height))
    wavelength_sample = sampler.next_1d() if mi.is_spectral else mi.Float(0.0)
    ray, _ = sensor.sample_ray(sensor.shutter_open(), wavelength_sample, position, mi.Point2f(0.5))
    _, _, aovs = integrator.sample(scene, sampler, ray, None, mi.Bool(True))
    # All channels in one kernel first: each block sum would otherwise evaluate its channel's
    # pending expression on its own (the ground truth traced the camera ray again for each map;
    # 160 x 90 at 16 spp took 0.43 s against mi.render's 0.29 s).
    dr.eval(aovs)
    sums = [dr.block_sum(a, spp) for a in aovs]
    dr.eval(sums)
    return np.stack([np.asarray(s, dtype=np.float64) for s in sums], axis=-1).reshape(rows, width, len(sums))
