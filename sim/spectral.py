"""The wavelength range and grid the simulator works on.

Mitsuba's spectral variants sample wavelengths over 360-830 nm, so every medium spectrum must
have real values there (docs/design.md section 4: zero extinction at a sampled wavelength makes
volpath return NaN). Everything in ``sim`` is defined on this range and refuses wavelengths
outside it.
"""

from __future__ import annotations

import numpy as np

from colorshift.errors import InputError
from colorshift.radiometry import trapezoid_weights  # noqa: F401 (shared with the estimators)

WAVELENGTH_MIN_NM = 360.0
WAVELENGTH_MAX_NM = 830.0

#: The 1 nm grid that spectra are resampled to for integration and for Mitsuba.
GRID_NM = np.arange(WAVELENGTH_MIN_NM, WAVELENGTH_MAX_NM + 0.5, 1.0)
GRID_NM.setflags(write=False)


def as_wavelengths_nm(wavelength_nm, *, lo: float = WAVELENGTH_MIN_NM,
                      hi: float = WAVELENGTH_MAX_NM, what: str = "wavelength") -> np.ndarray:
    """Return ``wavelength_nm`` as a float array after checking it lies in ``[lo, hi]`` nm."""
    try:
        wl = np.asarray(wavelength_nm, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be numbers in nm, not {wavelength_nm!r}") from None
    bad = ~np.isfinite(wl) | (wl < lo) | (wl > hi)
    if np.any(bad):
        first = np.atleast_1d(wl)[np.atleast_1d(bad)][0]
        raise InputError(f"{what} {first:g} nm is outside the data, which cover {lo:g}-{hi:g} nm")
    return wl


def parse_wavelength_list(text: str) -> np.ndarray:
    """Parse ``"440,510,620"`` into an array of nm, checked against the supported range."""
    try:
        values = [float(t) for t in str(text).replace(" ", "").split(",") if t]
    except ValueError:
        raise InputError(f"wavelengths must be a comma-separated list of numbers in nm, "
                         f"not {text!r}") from None
    if not values:
        raise InputError("give at least one wavelength, e.g. --wavelengths 440,510,620")
    return as_wavelengths_nm(values)
