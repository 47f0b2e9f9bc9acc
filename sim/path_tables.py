"""Spectral integrals as functions of path length: the trick that removes spectral noise.

For a Lambertian material m lit by a source of spectrum E(l) through water of attenuation c(l),
every image channel's value depends on the spectrum only through

    F_ikm(P) = sum_l W_ik(l) rho_m(l) E(l) exp(-c(l) P)

where P is the total path through water (surface -> object -> camera) and W_ik the image
weights (:mod:`colorshift.sim.camera.response`). F is computed once on a fine grid of P by exact 1 nm
quadrature and then only looked up, per pixel in the analytic model and per sample in the
``beer-lambert`` integrator, so neither ever samples wavelengths.

The grid is uniform in u = ln(1 + P / 1 m), 0-2000 m, 8192 nodes: about 1 cm steps near 10 m,
9 cm near 100 m. Linear interpolation then errs by at most (c dP)^2 / 8 relative, below 1e-4
wherever exp(-c P) is not already negligible (checked in the tests against direct quadrature).
"""

from __future__ import annotations

import numpy as np

PATH_MAX_M = 2000.0
PATH_SCALE_M = 1.0
PATH_NODES = 8192
U_MAX = float(np.log1p(PATH_MAX_M / PATH_SCALE_M))
U_GRID = np.linspace(0.0, U_MAX, PATH_NODES)
PATH_GRID_M = PATH_SCALE_M * np.expm1(U_GRID)
for _a in (U_GRID, PATH_GRID_M):
    _a.setflags(write=False)


def path_grid_m(nodes: int = PATH_NODES) -> np.ndarray:
    """The path grid with ``nodes`` nodes (same u-spacing rule, same 0-2000 m span)."""
    return PATH_SCALE_M * np.expm1(np.linspace(0.0, U_MAX, nodes))


def path_integrals(weights: np.ndarray, attenuation_per_m: np.ndarray,
                   spectra: np.ndarray, *, nodes: int = PATH_NODES) -> np.ndarray:
    """F[..., s, P] = sum_l weights[..., l] * spectra[s, l] * exp(-c(l) P) on the path grid.

    ``weights``: (..., n_l); ``spectra``: (n_s, n_l); returns (..., n_s, nodes).
    Only wavelengths where some weight is non-zero are integrated.
    """
    w = np.asarray(weights, dtype=float)
    used = np.any(w.reshape(-1, w.shape[-1]) != 0, axis=0)
    w = w[..., used]
    c = np.asarray(attenuation_per_m, dtype=float)[used]
    s = np.asarray(spectra, dtype=float)[:, used]
    decay = np.exp(-np.outer(c, path_grid_m(nodes)))      # (n_l, n_P)
    lead = w.shape[:-1]
    ws = (w.reshape(-1, 1, w.shape[-1]) * s[None, :, :])  # (n_w, n_s, n_l)
    out = ws @ decay                                      # (n_w, n_s, n_P)
    return out.reshape(lead + (s.shape[0], nodes))


def path_to_index(path_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower grid index and interpolation weight for each path (clamped to the grid)."""
    p = np.clip(np.asarray(path_m, dtype=float), 0.0, PATH_MAX_M)
    u = np.log1p(p / PATH_SCALE_M) / U_MAX * (PATH_NODES - 1)
    i = np.minimum(np.floor(u).astype(np.int64), PATH_NODES - 2)
    return i, u - i


def lookup(table: np.ndarray, path_m: np.ndarray) -> np.ndarray:
    """Interpolate ``table[..., P]`` at ``path_m`` (any shape); returns (..., *path_m.shape)."""
    i, f = path_to_index(path_m)
    return table[..., i] * (1.0 - f) + table[..., i + 1] * f
