"""Radiometric arithmetic that the simulator and the estimators share (numpy only).

Pure functions, no data: the simulator (:mod:`colorshift.sim`) uses them to make images and the
estimators (:mod:`colorshift.estimator`) to invert them, so both integrate in exactly the same way
without the estimators importing the simulator.
"""

from __future__ import annotations

import numpy as np


def trapezoid_weights(wavelength_nm) -> np.ndarray:
    """Weights w (nm) such that ``sum(w * f)`` is the trapezoidal integral of f over the grid (nm)."""
    wl = np.asarray(wavelength_nm, dtype=float)
    w = np.zeros_like(wl)
    d = np.diff(wl)
    w[:-1] += d / 2
    w[1:] += d / 2
    return w


def image_weights(sensitivity, transmittance, wavelength_nm) -> np.ndarray:
    """W_ik(l) = S_k(l) T_i(l) dl: the spectral weights of channel k of image i.

    ``sensitivity``: (3, N) camera sensitivities (red, green, blue; peak 1 by convention);
    ``transmittance``: (n_images, N) lens-filter transmittances in [0, 1] (1 = no filter);
    ``wavelength_nm``: the grid (N,). Returns (n_images, 3, N), in nm (the trapezoid weights).
    A value is then ``sum_l W_ik(l) L(l)`` for spectral radiance L.
    """
    s = np.asarray(sensitivity, dtype=float)
    t = np.atleast_2d(np.asarray(transmittance, dtype=float))
    dl = trapezoid_weights(wavelength_nm)
    return (s[None, :, :] * t[:, None, :]) * dl[None, None, :]


def azimuthal_cosine_integral(tilt_rad, theta_rad):
    """A(t, theta) = integral over azimuth of max(0, N . w) for a normal N at tilt t from the
    zenith and directions w at theta from the zenith (closed form; shape (..., n_theta))."""
    t = np.asarray(tilt_rad, dtype=float)[..., None]
    th = np.asarray(theta_rad, dtype=float)
    a = np.cos(t) * np.cos(th)
    b = np.sin(t) * np.sin(th)
    with np.errstate(invalid="ignore", divide="ignore"):
        phi0 = np.arccos(np.clip(-a / np.where(b > 0, b, 1.0), -1.0, 1.0))
    partial = 2.0 * (a * phi0 + b * np.sin(phi0))
    full = 2.0 * np.pi * np.clip(a, 0.0, None)
    return np.where(b <= 1e-12, full, np.where(a >= b, 2 * np.pi * a, np.where(a <= -b, 0.0, partial)))
