"""A fixed wavelength quadrature for the ``full-transport`` integrator (no wavelength sampled).

A path's spectral radiance at the camera is L(l) = A(l) exp(-c(l) P): A is the product of its
source spectrum (refracted sun E_w or sky L_sky), one b(l) per scattering event and one
rho_m(l) per reflection, P its total length in water. A sensor channel k (camera channel x
filter) is the integral sum_l W_k(l) L(l) over the 1 nm grid (W: :mod:`colorshift.sim.camera.response`
weights, quadrature weights included). The integrator evaluates L only at N nodes l_i and forms

    value_k = sum_i Q_ki L(l_i),      Q_ki = sum_l W_k(l) phi_i(l)

with phi_i the hat functions of the nodes (piecewise-linear interpolation of L between nodes),
so every channel is a fixed linear combination of N per-node radiances and the noise is only
geometric. The source spectrum is not interpolated: every path has exactly one source, so the
integrator keeps one set of node radiances per source (sun, sky) and the source's spectrum is
folded into that source's weights, Q_ski = sum_l W_k(l) E_s(l) phi_i(l), exactly on the 1 nm grid
(daylight spectra have the most structure of all the factors). exp(-c P) varies fastest where c(l) does (590-620 nm and the red tail), so the nodes
are not uniform: starting from ``START_NODES`` uniform nodes over the band, the interval with the
largest interpolation error is split (at its midpoint on the 1 nm grid) until the relative error
of every test integral is below ``tolerance`` or ``max_nodes`` is reached. The test integrals
are the path types the integrator meets: source in {sun, sky} x b^m (m = 0, 1, 2) x
{1, rho_m} for every material, at path lengths 0..P_max (P_max = min(6.9 / min c,
``MAX_PATH_M``), where light has fallen to 1e-3), counted where the exact integral is at least
``FLOOR`` of its value at P = 0. :class:`Quadrature` reports the error it reached
(``max_relative_error``); ``tests/sim/test_full_transport.py`` checks it independently on other
path lengths: below 0.5 % for paths with one reflection, below 1 % for paths that meet two
objects (the product of two measured spectra, which the node search does not test: adding the
pairs to it cost ~20 s per scene before the search was made incremental on 2026-12-24, not
re-measured since, and still ends at the node cap). The search takes 0.1-0.25 s per scene
(0.7-1.4 s before it was incremental; same nodes and weights on ten scenes and waters).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from colorshift.sim.spectral import GRID_NM

START_NODES = 12
MAX_NODES = 64
TOLERANCE = 1e-3
MAX_PATH_M = 40.0
FLOOR = 1e-3
PATH_SAMPLES = 21


@dataclass(frozen=True, eq=False)
class Quadrature:
    wavelength_nm: np.ndarray        # (N,) node wavelengths, on the 1 nm grid
    index: np.ndarray                # (N,) indices of the nodes into GRID_NM
    weights: np.ndarray              # (n_sources, C, N) Q_ski
    max_relative_error: float        # over the test integrals (module docstring)
    max_path_m: float                # P_max of the test integrals

    @property
    def n_nodes(self) -> int:
        return len(self.index)

    def at_nodes(self, spectrum: np.ndarray) -> np.ndarray:
        """A spectrum on GRID_NM (last axis) sampled at the nodes."""
        return np.asarray(spectrum, dtype=float)[..., self.index]


def hat_matrix(index: np.ndarray, n_grid: int) -> np.ndarray:
    """(n_grid, N): phi_i at every grid point (0 outside the nodes' span)."""
    index = np.sort(np.asarray(index))
    phi = np.zeros((n_grid, len(index)))
    grid = np.arange(n_grid, dtype=float)
    for i, x in enumerate(index):
        y = np.zeros(len(index))
        y[i] = 1.0
        inside = (grid >= index[0]) & (grid <= index[-1])
        phi[inside, i] = np.interp(grid[inside], index.astype(float), y)
    return phi


def _test_spectra(scattering, reflectance):
    out = []
    for m in range(3):
        base = scattering ** m
        out.append(base)
        out.extend(base * rho for rho in reflectance)
    return np.array(out)


class _NodeSearch:
    """The test integrals of :func:`build` and the interpolation error of the current nodes.

    What does not depend on the nodes (the integrands, their exact integrals, which of them count)
    is computed once. A split changes the interpolant only between the split interval's two
    nodes, so :meth:`split` recomputes the difference and the per-grid-point indicator there
    alone (the indicator was 90 % of the search's time when it was recomputed everywhere, 53
    times for 64 nodes); the relative errors are summed over the whole band each time."""

    def __init__(self, weights, spectra, attenuation, paths):
        self.weights = weights                                                    # (k, l)
        decay = np.exp(-np.outer(paths, attenuation))                             # (P, l)
        self.integrand = spectra[:, None, :] * decay[None, :, :]                 # (S, P, l)
        exact = np.einsum("kl,spl->ksp", weights, self.integrand)
        self.scale = np.maximum(exact, 1e-300)
        self.counted = exact >= FLOOR * exact[..., :1]
        self.inv = np.where(self.counted, 1.0 / self.scale, 0.0)                  # (k, S, P)
        # Outside the nodes' span the interpolant is 0.
        self.diff = -self.integrand.copy()
        self.local = np.zeros(self.integrand.shape[-1])

    def set_nodes(self, nodes):
        """Interpolate between every pair of neighbouring nodes."""
        for a, b in zip(nodes[:-1], nodes[1:]):
            self._interpolate(a, b)

    def split(self, a: int, m: int, b: int):
        """Node m is added between the neighbours a < m < b."""
        self._interpolate(a, m)
        self._interpolate(m, b)

    def _interpolate(self, a: int, b: int):
        """The linear interpolant between nodes a and b (the hat functions phi_a, phi_b there)."""
        cols = slice(a, b + 1)
        t = (np.arange(a, b + 1, dtype=float) - a) / (b - a)
        f = self.integrand
        approx = f[..., a, None] * (1.0 - t) + f[..., b, None] * t
        diff = approx - f[..., cols]
        self.diff[..., cols] = diff
        # Indicator per grid point: worst |W diff| / exact over channels, spectra and paths.
        size = np.abs(diff)
        local = np.zeros(b - a + 1)
        for k in range(self.weights.shape[0]):
            local = np.maximum(local, (size * self.inv[k][..., None]).max(axis=(0, 1)) * self.weights[k, cols])
        self.local[cols] = local

    def relative_errors(self) -> np.ndarray:
        """Relative error (C, S, P) of the node quadrature of every test integral (0 where the
        integral is below FLOOR of its value at P = 0)."""
        err = np.moveaxis(self.diff @ self.weights.T, -1, 0)                     # (k, S, P), by BLAS
        return np.where(self.counted, np.abs(err) / self.scale, 0.0)


def build(weights: np.ndarray, attenuation_per_m: np.ndarray, scattering_per_m: np.ndarray,
          reflectance: np.ndarray, sources: np.ndarray, *, tolerance: float = TOLERANCE,
          max_nodes: int = MAX_NODES, start_nodes: int = START_NODES) -> Quadrature:
    """The quadrature for channel weights ``weights`` (C, len(GRID_NM)) in this water.

    ``reflectance``: (M, n_l) materials; ``sources``: (n_s, n_l) source spectra (sun, sky), each
    folded into its own weights (module docstring)."""
    W0 = np.asarray(weights, dtype=float).reshape(-1, len(GRID_NM))
    sources = np.asarray(sources, dtype=float).reshape(-1, len(GRID_NM))
    if len(sources) == 0:
        sources = np.ones((1, len(GRID_NM)))
    n_src, n_ch = len(sources), W0.shape[0]
    W = (sources[:, None, :] * W0[None]).reshape(n_src * n_ch, -1)
    used = np.flatnonzero(np.any(W != 0, axis=0))
    lo, hi = int(used[0]), int(used[-1])
    c = np.asarray(attenuation_per_m, dtype=float)
    # Work on the used band only.
    sl = slice(lo, hi + 1)
    Wb, cb = W[:, sl], c[sl]
    spectra = _test_spectra(np.asarray(scattering_per_m, float)[sl], np.asarray(reflectance, float)[:, sl])
    c_min = float(np.min(cb[np.any(Wb > 0, axis=0)]))
    p_max = float(min(6.9 / max(c_min, 1e-9), MAX_PATH_M))
    paths = np.linspace(0.0, p_max, PATH_SAMPLES)
    n_band = hi - lo + 1
    nodes = sorted(set(np.round(np.linspace(0, n_band - 1, min(start_nodes, n_band))).astype(int).tolist()))
    search = _NodeSearch(Wb, spectra, cb, paths)
    search.set_nodes(nodes)
    while True:
        worst = float(search.relative_errors().max())
        if worst <= tolerance or len(nodes) >= max_nodes:
            break
        # Split the interval that holds the largest local error.
        gaps = [(search.local[a:b + 1].sum(), a, b) for a, b in zip(nodes[:-1], nodes[1:]) if b - a > 1]
        if not gaps:
            break
        _, a, b = max(gaps)
        m = (a + b) // 2
        nodes = sorted(set(nodes + [m]))
        search.split(a, m, b)
    idx = np.array(nodes)
    q = (Wb @ hat_matrix(idx, n_band)).reshape(n_src, n_ch, len(idx))
    return Quadrature(wavelength_nm=GRID_NM[lo + idx].astype(float), index=lo + idx, weights=q,
                      max_relative_error=worst, max_path_m=p_max)


def for_scene(resolved, **kwargs) -> Quadrature:
    """The quadrature of a resolved scene (its channels, water, materials, sun and sky)."""
    r = resolved
    illum = r.illumination
    sources = []
    if illum.has_sun:
        sources.append(illum.sun_underwater_irradiance_w_m2_nm)
    if illum.has_sky:
        sources.append(illum.sky_radiance_w_m2_sr_nm)
    return build(r.responses.weights, r.water.attenuation_per_m, r.water.scattering_per_m, r.reflectance,
                 np.array(sources) if sources else np.zeros((0, len(GRID_NM))), **kwargs)
