"""Per-channel effective attenuation for a real camera, filter, water and daylight.

A camera channel k integrates radiance over a band, so its value does not decay with one
wavelength's coefficient. For a grey Lambertian point lit by the refracted sun and by the sky
through Snell's window, the unfiltered (i = 0) and filtered (i = 1) values are::

    V_ik = sum_l W_ik(l) rho/pi [ cos_s E_w(l) e^{-c(l) P_s} + sum_q A_q L_q(l) e^{-c(l) P_q} ]

where W_ik are the image weights (sensitivity x filter x dl,
:func:`colorshift.radiometry.image_weights`, as the simulator's), c = a + b the beam attenuation
(or a alone, ``attenuation="absorption"``), E_w the refracted beam's irradiance, cos_s the
cosine between the surface normal and the sun, L_q the sky radiance seen through the window at
angle theta_q and A_q its quadrature weight for the surface's tilt (the same closed form as the
simulator's analytic model), and P_s, P_q the total paths surface -> point -> camera of the
sun's and the sky's light. With the point at depth z and range r, P_s = z sec(theta_w) + r and
P_q = z sec(theta_q) + r.

Every one of these spectra and angles comes from the :class:`~colorshift.estimator.prior.OpticsPrior`
the caller gives: the model is as right as the prior is.

The effective (wide-band) attenuation of channel k is then a function of path, not a constant
(Akkaynak & Treibitz, 'A revised underwater image formation model', CVPR 2018, 6723-6732,
DOI 10.1109/CVPR.2018.00703)::

    beta_ik(P) = - d ln V_ik / dP

and the quantity colour-shift ranging measures, the log ratio of unfiltered to filtered value
in one channel, changes with path as g_k'(P) = beta_1k(P) - beta_0k(P): it is the *difference*
of two wide-band attenuations, and zero for a monochromatic channel. The reflectance cancels
from g_k when it is constant across the band (grey within a channel); a coloured surface biases
it, which is the model's main approximation.

:func:`spectral_tables` computes the sun and sky integrals once on a 1 cm grid of path (exact
quadrature on the prior's wavelength grid); :func:`path_model` builds g_k(P), its slope and
the wide-band attenuations for one orientation, and inverts g_k on its monotone branch.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

import numpy as np

from colorshift.errors import InputError, check_choice
from colorshift.radiometry import azimuthal_cosine_integral, image_weights

from colorshift.estimator.inputs import CHANNELS
from colorshift.estimator.prior import OpticsPrior

PATH_MIN_M = -5.0          # negative paths: the model continued, for offsets of relative input
PATH_MAX_M = 100.0
PATH_STEP_M = 0.01
ATTENUATIONS = ("beam", "absorption")


@dataclass(frozen=True, eq=False)
class SpectralTables:
    """Sun and sky channel integrals as functions of path, for unit grey reflectance.

    ``sun[i, k, n]`` = sum_l W_ik rho/pi E_w e^{-c P_n}; ``sky[i, k, n]`` the same with the
    above-water sky radiance L_sky in place of E_w (the window's angular weights are applied by
    the caller). Images i: 0 unfiltered, 1 filtered; channels k: red, green, blue.
    """

    path_m: np.ndarray
    sun: np.ndarray
    sky: np.ndarray
    to_sun: np.ndarray              # unit vector towards the refracted sun (z up)
    sun_water_angle_rad: float
    sky_theta_rad: np.ndarray       # window quadrature nodes, from the zenith
    sky_weights: np.ndarray         # their weights (w sin(theta) T n^2)
    has_sun: bool
    has_sky: bool
    description: dict

    @property
    def step_m(self) -> float:
        return float(self.path_m[1] - self.path_m[0])

    def lookup(self, table: np.ndarray, path_m) -> np.ndarray:
        """``table[..., P]`` linearly interpolated at ``path_m`` (any shape): (..., *shape);
        NaN outside the grid."""
        p = np.asarray(path_m, dtype=float)
        x = (p - self.path_m[0]) / self.step_m
        inside = (x >= 0) & (x <= len(self.path_m) - 1)
        xi = np.where(inside, x, 0.0)
        i = np.minimum(np.floor(xi).astype(np.intp), len(self.path_m) - 2)
        f = xi - i
        v = table[..., i] * (1 - f) + table[..., i + 1] * f
        return np.where(inside, v, np.nan)

    def light_weights(self, normal) -> tuple[float, np.ndarray]:
        """(cos_s, A_q * sky weight) for a surface with unit ``normal`` (z up)."""
        n = np.asarray(normal, dtype=float)
        n = n / np.linalg.norm(n)
        cos_s = max(0.0, float(n @ self.to_sun)) if self.has_sun else 0.0
        tilt = np.arccos(np.clip(n[2], -1.0, 1.0))
        a_q = (azimuthal_cosine_integral(tilt, self.sky_theta_rad) * self.sky_weights
               if self.has_sky else np.zeros_like(self.sky_weights))
        return cos_s, np.asarray(a_q, dtype=float).ravel()


def _digest(arr) -> str:
    return hashlib.sha1(np.ascontiguousarray(arr, dtype=float).tobytes()).hexdigest()


_TABLE_CACHE: dict = {}
_TABLE_FIELDS = ("wavelength_nm", "attenuation_per_m", "absorption_per_m", "transmittance",
                 "sensitivity", "sun_irradiance_w_m2_nm", "sun_direction", "sky_radiance_w_m2_sr_nm",
                 "sky_theta_rad", "sky_weights")


def _spectral_digest(prior: OpticsPrior) -> str:
    """SHA-1 of the prior's fields the tables are made of (and its description, which they copy)."""
    h = hashlib.sha1()
    for name in _TABLE_FIELDS:
        h.update(name.encode() + np.ascontiguousarray(getattr(prior, name), dtype=float).tobytes())
    h.update(json.dumps([prior.sun_water_angle_rad, prior.description], sort_keys=True).encode())
    return h.hexdigest()


def spectral_tables(prior: OpticsPrior, *, reflectance=None, attenuation: str = "beam",
                    path_max_m: float = PATH_MAX_M, step_m: float = PATH_STEP_M) -> SpectralTables:
    """Tables for the camera, filter, water and daylight of ``prior``
    (:class:`~colorshift.estimator.prior.OpticsPrior`). ``reflectance``: optional spectrum on the
    prior's wavelength grid (default grey). Cached on their contents."""
    check_choice(attenuation, ATTENUATIONS, name="attenuation")
    if not isinstance(prior, OpticsPrior):
        raise InputError(f"spectral_tables needs an OpticsPrior, not {type(prior).__name__}")
    if np.array_equal(prior.transmittance[0], prior.transmittance[1]):
        raise InputError("the prior's two transmittances are equal: the filtered image needs a "
                         "real filter (transmittance[1]), not 'none'")
    grid = prior.wavelength_nm
    rho = (np.ones(len(grid)) if reflectance is None else np.asarray(reflectance, dtype=float))
    if rho.shape != (len(grid),) or np.any(~np.isfinite(rho)) or np.any(rho < 0):
        raise InputError(f"reflectance must be {len(grid)} values >= 0 on the prior's grid "
                         f"({grid[0]:g}-{grid[-1]:g} nm)")
    # Keyed on what the tables read, not on the whole prior: priors that differ only in camera
    # geometry or exposure (every case of a sweep in one water) share them.
    key = json.dumps([_spectral_digest(prior), attenuation, _digest(rho), path_max_m, step_m])
    hit = _TABLE_CACHE.get(key)
    if hit is not None:
        return hit
    c = prior.absorption_per_m if attenuation == "absorption" else prior.attenuation_per_m
    n = int(round((path_max_m - PATH_MIN_M) / step_m)) + 1
    path = PATH_MIN_M + step_m * np.arange(n)
    w = image_weights(prior.sensitivity, prior.transmittance, grid)     # (2, 3, n_l)
    used = np.any(w.reshape(-1, w.shape[-1]) > 0, axis=0)
    wu = w[..., used].reshape(6, -1)
    decay = np.exp(-np.outer(np.asarray(c)[used], path))      # (n_l, n_P)
    e_w = prior.sun_irradiance_w_m2_nm[used]
    l_sky = prior.sky_radiance_w_m2_sr_nm[used]
    sun = ((wu * (rho[used] * e_w / np.pi)) @ decay).reshape(2, 3, n)
    sky = ((wu * (rho[used] * l_sky / np.pi)) @ decay).reshape(2, 3, n)
    for arr in (path, sun, sky):
        arr.setflags(write=False)
    desc = dict(prior.description, attenuation=attenuation,
                reflectance="grey" if reflectance is None else "given")
    tables = SpectralTables(path, sun, sky, prior.sun_direction, prior.sun_water_angle_rad,
                            prior.sky_theta_rad, prior.sky_weights, prior.has_sun, prior.has_sky,
                            desc)
    if len(_TABLE_CACHE) > 32:
        _TABLE_CACHE.clear()
    _TABLE_CACHE[key] = tables
    return tables


@dataclass(frozen=True, eq=False)
class PathModel:
    """g_k(P) = ln(U_k / F_k) against the total path P (m) for one surface orientation.

    ``unfiltered``/``filtered`` (3, n): channel values for unit grey reflectance;
    ``log_ratio`` (3, n) g_k; ``slope_per_m`` dg_k/dP; ``attenuation_unfiltered_per_m`` and
    ``attenuation_filtered_per_m`` the wide-band beta_ik(P) = -d ln V_ik/dP; ``branch`` per
    channel the (first, last) grid index of the monotone stretch of g_k that contains P = 0,
    where it can be inverted.
    """

    path_m: np.ndarray
    unfiltered: np.ndarray
    filtered: np.ndarray
    log_ratio: np.ndarray
    slope_per_m: np.ndarray
    attenuation_unfiltered_per_m: np.ndarray
    attenuation_filtered_per_m: np.ndarray
    branch: tuple
    description: dict

    def _branch(self, k: int):
        lo, hi = self.branch[k]
        g = self.log_ratio[k, lo: hi + 1]
        p = self.path_m[lo: hi + 1]
        if g[-1] < g[0]:
            g, p = g[::-1], p[::-1]
        return g, p

    def invert(self, channel, log_ratio) -> np.ndarray:
        """Path (m) whose model log ratio is ``log_ratio``; NaN off the monotone branch."""
        k = CHANNELS.index(channel) if isinstance(channel, str) else int(channel)
        g, p = self._branch(k)
        m = np.asarray(log_ratio, dtype=float)
        out = np.interp(m, g, p)
        return np.where((m >= g[0]) & (m <= g[-1]), out, np.nan)

    def slope_at(self, channel, path_m) -> np.ndarray:
        k = CHANNELS.index(channel) if isinstance(channel, str) else int(channel)
        return np.interp(np.asarray(path_m, dtype=float), self.path_m, self.slope_per_m[k])

    def range_of_log_ratio(self, channel) -> tuple[float, float]:
        g, _ = self._branch(CHANNELS.index(channel) if isinstance(channel, str) else channel)
        return float(g[0]), float(g[-1])

    def at(self, path_m) -> dict:
        """Everything at the given paths, per channel (for reports and tests)."""
        out = {}
        for k, c in enumerate(CHANNELS):
            out[c] = {name: np.interp(path_m, self.path_m, arr[k]) for name, arr in (
                ("log_ratio", self.log_ratio), ("slope_per_m", self.slope_per_m),
                ("attenuation_unfiltered_per_m", self.attenuation_unfiltered_per_m),
                ("attenuation_filtered_per_m", self.attenuation_filtered_per_m))}
        return out


def _monotone_branch(slope: np.ndarray, i0: int, *, min_slope: float) -> tuple[int, int]:
    """Largest index interval around i0 where the slope keeps its sign and |slope| > min_slope."""
    s0 = np.sign(slope[i0])
    good = (np.sign(slope) == s0) & (np.abs(slope) > min_slope)
    if s0 == 0 or not good[i0]:
        return i0, i0
    bad = np.flatnonzero(~good)
    left = bad[bad < i0]
    right = bad[bad > i0]
    lo = int(left[-1] + 1) if left.size else 0
    hi = int(right[0] - 1) if right.size else len(slope) - 1
    return lo, hi


def path_model(tables: SpectralTables, *, normal=(0.0, 0.0, 1.0), depth_hint_m: float = 0.0,
               min_slope_per_m: float = 1e-6) -> PathModel:
    """Single-path model: everything the point receives is attenuated along P = P_s, except
    that sky light at theta_q has crossed ``depth_hint_m`` (sec theta_q - sec theta_w) more
    water than the sun's (exact when the point is at that depth).

    ``normal``: the surface orientation that weights sun against sky (unit vector, z up).
    """
    cos_s, a_q = tables.light_weights(normal)
    sec_w = 1.0 / np.cos(tables.sun_water_angle_rad)
    extra = float(depth_hint_m) * (1.0 / np.cos(tables.sky_theta_rad) - sec_w)   # (q,)
    p = tables.path_m
    v = cos_s * tables.sun
    if np.any(a_q > 0):
        shifted = tables.lookup(tables.sky, p[None, :] + extra[:, None])          # (2,3,q,n)
        shifted = np.nan_to_num(shifted, nan=0.0)
        v = v + np.einsum("ikqn,q->ikn", shifted, a_q)
    if not np.any(v > 0):
        raise InputError("no light reaches this surface: the sun is behind it and there is no "
                         "sky; check the prior's sun_irradiance_w_m2_nm and sky_radiance_w_m2_sr_nm")
    u, f = v[0], v[1]
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.log(u / f)
        beta_u = -np.gradient(np.log(u), p, axis=1)
        beta_f = -np.gradient(np.log(f), p, axis=1)
    slope = np.gradient(g, p, axis=1)
    i0 = int(np.argmin(np.abs(p)))
    branch = tuple(_monotone_branch(np.nan_to_num(slope[k]), i0, min_slope=min_slope_per_m)
                   for k in range(3))
    desc = dict(tables.description, normal=[float(x) for x in np.asarray(normal, float)],
                depth_hint_m=float(depth_hint_m), cos_sun=cos_s,
                sky_fraction_at_0m=[float(x) for x in
                                    (1 - cos_s * tables.sun[0, :, i0] / np.maximum(u[:, i0], 1e-300))],
                branch_m=[[float(p[a]), float(p[b])] for a, b in branch])
    for arr in (u, f, g, slope, beta_u, beta_f):
        arr.setflags(write=False)
    return PathModel(p, u, f, g, slope, beta_u, beta_f, branch, desc)
