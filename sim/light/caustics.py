"""Sunlight caustics under a wavy surface: a seeded irradiance pattern at depth (``[caustics]``).

Off by default (and in every shipped scene). When on, the direct sun on every lit point is
multiplied by a pattern M(x, y, depth) with mean 1 over the surface, the focusing of sunlight by
surface waves. For colour ranging it is a **confounder**: M does not depend on wavelength, but it
changes the brightness of a point from place to place and from frame to frame (with the default
keys a standard deviation of 0.12 about the mean at 2 m, 0.48 at 10 m), unrelated to range; estimators that read range from brightness or from
channel ratios of dim pixels see it as texture or noise. Use it to test how robust a method is,
not in a study of D_max itself.

Model (geometrical optics, small slopes):

* the surface is a seeded periodic height field h(x, y) on a ``tile_m`` square: a sum of plane
  waves on the tile's wave-vector lattice with a Gaussian spectrum around ``wavelength_m``,
  scaled to an RMS slope ``slope_rms`` (Cox & Munk 1954 give RMS slopes of about 0.1-0.2 for
  wind speeds of 2-10 m/s, JOSA 44(11), 838-850, DOI 10.1364/JOSA.44.000838; the default 0.05
  is a calm sea);
* a ray of the refracted sun entering at surface point u is tilted by (1 - 1/n) grad h(u) (the
  small-slope limit of Snell's law, exact in direction for the sun at the zenith; the mean
  direction is the refracted sun's), so at depth d it arrives at u + d (1 - 1/n) grad h(u),
  displaced along the mean refracted direction by d tan(theta_w);
* the irradiance at depth d is the density of arriving rays (a histogram of a fine grid of
  entry points, periodic, normalised to mean 1), blurred by the sun's angular radius (0.267 deg:
  a Gaussian of sigma = d tan(0.267 deg) / 2), which is why caustics fade with depth;
* the pattern is tabulated at :data:`DEPTHS_M` and interpolated linearly in depth and bilinearly
  in x and y (periodic).

Supported by the ``beer-lambert`` integrator (direct sun on objects and sun scattered once in
the water) and the ``analytic`` model (direct sun); ``volpath`` and ``volpathmis`` refuse a scene
with caustics on (their sun is Mitsuba's directional emitter, which has no spatial pattern).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from colorshift.errors import InputError
from colorshift.sim.scene.keys import Key

#: Integrators that apply the pattern (render.integrator values).
SUPPORTED = ("beer-lambert", "analytic")
#: Depths at which the pattern is tabulated, m (beyond the last it is held).
DEPTHS_M = np.array([0.0, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.5, 15.0, 20.0, 25.0,
                     30.0, 40.0, 60.0])
SUN_ANGULAR_RADIUS_RAD = np.radians(0.267)

KEYS = {
    "enabled": Key("bool", False, "Sunlight caustics from a wavy surface (a confounder of colour ranging; "
                   "beer-lambert and analytic only; colorshift.sim.light.caustics)."),
    "seed": Key("int", 0, "Seed of the surface height field.", 0, 2**31 - 1),
    "wavelength_m": Key("float", 1.0, "Dominant wavelength of the surface waves, m.", 0.05, 50.0),
    "slope_rms": Key("float", 0.05, "RMS slope of the surface (Cox & Munk 1954: 0.1-0.2 in 2-10 m/s wind).",
                     0.0, 0.4),
    "tile_m": Key("float", 4.0, "Period of the surface pattern, m.", 0.5, 100.0),
    "resolution": Key("int", 256, "Pattern samples per tile side.", 16, 1024),
}


@dataclass(frozen=True, eq=False)
class CausticPattern:
    pattern: np.ndarray          # (len(DEPTHS_M), res, res), mean 1 per depth
    tile_m: float
    offset_per_m: np.ndarray     # (2,) horizontal displacement of the mean refracted sun per m of depth

    def factor(self, points: np.ndarray) -> np.ndarray:
        """M at world points (n, 3) (z up, the surface at z = 0)."""
        p = np.asarray(points, dtype=float)
        d = np.maximum(-p[:, 2], 0.0)
        res = self.pattern.shape[1]
        u = (p[:, 0] - d * self.offset_per_m[0]) / self.tile_m * res
        v = (p[:, 1] - d * self.offset_per_m[1]) / self.tile_m * res
        k = np.clip(np.searchsorted(DEPTHS_M, d, side="right") - 1, 0, len(DEPTHS_M) - 2)
        fk = np.clip((d - DEPTHS_M[k]) / (DEPTHS_M[k + 1] - DEPTHS_M[k]), 0.0, 1.0)
        i0, j0 = np.floor(u).astype(np.int64), np.floor(v).astype(np.int64)
        fu, fv = u - i0, v - j0
        out = np.zeros(len(p))
        for kk, wk in ((k, 1 - fk), (k + 1, fk)):
            for di, wi in ((0, 1 - fu), (1, fu)):
                for dj, wj in ((0, 1 - fv), (1, fv)):
                    out += wk * wi * wj * self.pattern[kk, (j0 + dj) % res, (i0 + di) % res]
        return out


def surface_gradient(keys: dict) -> tuple[np.ndarray, np.ndarray]:
    """grad h (two (res, res) arrays, dimensionless) of the seeded height field on the tile."""
    res, L = keys["resolution"], keys["tile_m"]
    rng = np.random.Generator(np.random.PCG64(keys["seed"]))
    k = 2 * np.pi * np.fft.fftfreq(res, d=L / res)
    KX, KY = np.meshgrid(k, k, indexing="xy")
    kk = np.hypot(KX, KY)
    k0 = 2 * np.pi / keys["wavelength_m"]
    amp = np.exp(-0.5 * ((kk - k0) / (0.35 * k0)) ** 2) * (kk > 0)
    spec = amp * (rng.normal(size=kk.shape) + 1j * rng.normal(size=kk.shape))
    gx = np.real(np.fft.ifft2(1j * KX * spec))
    gy = np.real(np.fft.ifft2(1j * KY * spec))
    rms = np.sqrt(np.mean(gx ** 2 + gy ** 2))
    scale = keys["slope_rms"] / rms if rms > 0 else 0.0
    return gx * scale, gy * scale


def pattern(keys: dict, *, refractive_index: float, sun_travel_direction, oversample: int = 2) -> CausticPattern:
    """The tabulated pattern of a checked ``[caustics]`` table (module docstring)."""
    if not keys["enabled"]:
        raise InputError("caustics are off ([caustics] enabled = false)")
    res, L = keys["resolution"], keys["tile_m"]
    gx, gy = surface_gradient(keys)
    if oversample > 1:                        # entry points between the grid nodes: periodic upsampling
        gx, gy = (np.real(np.fft.ifft2(np.fft.fft2(g), s=(res * oversample,) * 2)) * oversample ** 2 for g in (gx, gy))
    n = gx.shape[0]
    xs = (np.arange(n) + 0.5) / n * L
    X, Y = np.meshgrid(xs, xs, indexing="xy")
    tilt = 1.0 - 1.0 / refractive_index
    k = 2 * np.pi * np.fft.fftfreq(res, d=L / res)
    K2 = k[None, :] ** 2 + k[:, None] ** 2
    out = np.empty((len(DEPTHS_M), res, res))
    for i, d in enumerate(DEPTHS_M):
        u = (X + d * tilt * gx) / L * res
        v = (Y + d * tilt * gy) / L * res
        hist = np.zeros((res, res))
        np.add.at(hist, (np.floor(v).astype(np.int64) % res, np.floor(u).astype(np.int64) % res), 1.0)
        sigma = max(d * np.tan(SUN_ANGULAR_RADIUS_RAD) / 2, 0.5 * L / res)
        hist = np.real(np.fft.ifft2(np.fft.fft2(hist) * np.exp(-0.5 * K2 * sigma ** 2)))
        out[i] = np.maximum(hist, 0.0) / max(hist.mean(), 1e-12)
    t = np.asarray(sun_travel_direction, dtype=float)
    # A ray entering at u reaches depth d at u + d (t_x, t_y) / (-t_z): the lookup undoes that.
    offset = t[:2] / max(-t[2], 1e-6)
    return CausticPattern(out, float(L), offset)


def check_integrator(spec: dict) -> None:
    """A scene with caustics on must use an integrator that applies them (one-line InputError)."""
    integ = spec["render"]["integrator"]
    if spec.get("caustics", {}).get("enabled") and integ not in SUPPORTED:
        raise InputError(f"caustics.enabled = true needs render.integrator = {' or '.join(repr(s) for s in SUPPORTED)}, "
                         f"not {integ!r} (its sun has no spatial pattern)")
