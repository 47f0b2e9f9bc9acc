"""Camera spectral sensitivities (relative, peak 1 per channel) on the 1 nm grid.

Registry (colour-science's ``MSDS_CAMERA_SENSITIVITIES``, measured by the UK National Physical
Laboratory; C. Darrodi et al., 'Reference data set for camera spectral sensitivity estimation',
J. Opt. Soc. Am. A 32(3), 381-391 (2015), DOI 10.1364/JOSAA.32.000381):

``Nikon 5100 (NPL)``    380-780 nm, 5 nm. The default: a stand-in for the thesis's GoPro Hero 4,
                        whose sensitivities are not published.
``Sigma SDMerill (NPL)`` 400-680 nm, 10 nm (a Foveon stacked sensor).

A user CSV (columns ``wavelength_nm,red,green,blue``, any wavelength spacing inside 360-830 nm,
values >= 0) is accepted by passing its path. Outside the tabulated range the sensitivity is 0,
which is the measurement (the sensor's IR and UV cut), not an extrapolation.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from colorshift.errors import InputError, suggest
from colorshift.sim.spectral import GRID_NM, WAVELENGTH_MAX_NM, WAVELENGTH_MIN_NM

CAMERAS = ("Nikon 5100 (NPL)", "Sigma SDMerill (NPL)")
DEFAULT_CAMERA = "Nikon 5100 (NPL)"
CHANNELS = ("red", "green", "blue")


@dataclass(frozen=True, eq=False)
class Camera:
    name: str
    sensitivity: np.ndarray  # (len(GRID_NM), 3), channels red, green, blue
    source: str

    def describe(self) -> dict:
        support = GRID_NM[np.any(self.sensitivity > 0, axis=1)]
        return {"name": self.name, "source": self.source,
                "support_nm": [float(support.min()), float(support.max())]}


def _on_grid(wl, values) -> np.ndarray:
    out = np.stack([np.interp(GRID_NM, wl, values[:, k], left=0.0, right=0.0) for k in range(3)], axis=1)
    out.setflags(write=False)
    return out


def read_rgb_csv(path: Path, *, what: str, columns=CHANNELS, lo=0.0, hi=None) -> tuple[np.ndarray, np.ndarray]:
    """Read ``wavelength_nm`` plus ``columns`` from a CSV; every problem is one clear error."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(line for line in f if not line.startswith("#")))   # provenance lines
    except OSError as exc:
        raise InputError(f"cannot read {what} file {path}: {exc.strerror or exc}") from None
    need = ("wavelength_nm",) + tuple(columns)
    if not rows or any(c not in rows[0] for c in need):
        raise InputError(f"{what} file {path} needs the columns {', '.join(need)}")
    try:
        data = np.array([[float(r[c]) for c in need] for r in rows])
    except (TypeError, ValueError):
        raise InputError(f"{what} file {path} has a value that is not a number") from None
    wl = data[:, 0]
    if np.any(np.diff(wl) <= 0):
        raise InputError(f"{what} file {path}: wavelength_nm must increase strictly")
    if wl[0] < WAVELENGTH_MIN_NM or wl[-1] > WAVELENGTH_MAX_NM:
        raise InputError(f"{what} file {path}: wavelengths must lie in "
                         f"{WAVELENGTH_MIN_NM:g}-{WAVELENGTH_MAX_NM:g} nm")
    vals = data[:, 1:]
    if not np.all(np.isfinite(vals)) or np.any(vals < lo) or (hi is not None and np.any(vals > hi)):
        allowed = f"[{lo:g}, {hi:g}]" if hi is not None else f">= {lo:g}"
        raise InputError(f"{what} file {path}: values must be finite and {allowed}")
    return wl, vals


def camera(name: str = DEFAULT_CAMERA) -> Camera:
    """A camera by registry name, or from a CSV path."""
    if name in CAMERAS:
        import colour

        msds = colour.MSDS_CAMERA_SENSITIVITIES[name]
        values = np.asarray(msds.values, dtype=float)
        values = values / values.max(axis=0)
        return Camera(name, _on_grid(np.asarray(msds.wavelengths, dtype=float), values),
                      "colour-science MSDS_CAMERA_SENSITIVITIES (NPL; Darrodi et al. 2015, "
                      "DOI 10.1364/JOSAA.32.000381)")
    path = Path(str(name))
    if path.suffix.lower() == ".csv":
        wl, values = read_rgb_csv(path, what="camera sensitivity")
        peak = values.max(axis=0)
        if np.any(peak <= 0):
            raise InputError(f"camera sensitivity file {path}: every channel needs a value > 0")
        return Camera(path.stem, _on_grid(wl, values / peak), f"user CSV {path}")
    raise InputError(f"unknown camera {name!r}{suggest(name, CAMERAS)}; choose one of: {', '.join(CAMERAS)}, "
                     "or a CSV file with columns wavelength_nm,red,green,blue")
