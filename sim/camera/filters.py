"""Lens filters: spectral transmittance in [0, 1] on the 1 nm grid.

No transmittance curve of the thesis's Flip4 'Dive' and 'Deep' red filters is published, so they
are *modelled*: a logistic step from a blue-green floor to a red plateau,

    T(l) = T_short + (T_long - T_short) / (1 + exp(-(l - l_50) / w)),

the shape of a red colour-correction filter (which passes red and attenuates blue and green to
rebalance colour at depth). 'Deep' is the stronger filter, for greater depths, so its step is
later and its floor lower. The parameters are ours, not the manufacturer's; a measured curve
can be supplied as a CSV (``wavelength_nm,transmittance``, values in [0, 1]).

``none`` is the unfiltered image (T = 1).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from colorshift.errors import InputError, check_range, suggest
from colorshift.sim.spectral import GRID_NM
from colorshift.sim.camera.sensitivities import read_rgb_csv


@dataclass(frozen=True)
class LogisticFilterModel:
    short_transmittance: float
    long_transmittance: float
    midpoint_nm: float
    width_nm: float

    def transmittance(self, wavelength_nm) -> np.ndarray:
        wl = np.asarray(wavelength_nm, dtype=float)
        step = 1.0 / (1.0 + np.exp(-(wl - self.midpoint_nm) / self.width_nm))
        return self.short_transmittance + (self.long_transmittance - self.short_transmittance) * step


MODELS = {
    "flip4-dive": LogisticFilterModel(0.30, 0.92, 575.0, 18.0),
    "flip4-deep": LogisticFilterModel(0.15, 0.90, 595.0, 18.0),
}
FILTERS = ("none",) + tuple(MODELS)


@dataclass(frozen=True, eq=False)
class Filter:
    name: str
    transmittance: np.ndarray  # on GRID_NM
    source: str

    def describe(self) -> dict:
        return {"name": self.name, "source": self.source}


def lens_filter(name: str) -> Filter:
    """A filter by registry name, or from a CSV path."""
    if name == "none":
        t = np.ones_like(GRID_NM)
        t.setflags(write=False)
        return Filter("none", t, "no filter")
    if name in MODELS:
        m = MODELS[name]
        t = m.transmittance(GRID_NM)
        t.setflags(write=False)
        return Filter(name, t, f"modelled logistic red filter {m} (no published curve)")
    path = Path(str(name))
    if path.suffix.lower() == ".csv":
        wl, values = read_rgb_csv(path, what="filter transmittance", columns=("transmittance",),
                                  lo=0.0, hi=1.0)
        # Outside the file's range we refuse to guess: the curve must cover the camera's band.
        t = np.interp(GRID_NM, wl, values[:, 0], left=np.nan, right=np.nan)
        t.setflags(write=False)
        return Filter(path.stem, t, f"user CSV {path}")
    raise InputError(f"unknown filter {name!r}{suggest(name, FILTERS)}; choose one of: {', '.join(FILTERS)}, "
                     "or a CSV file with columns wavelength_nm,transmittance")


def custom_logistic_filter(name: str, *, short_transmittance: float, long_transmittance: float,
                           midpoint_nm: float, width_nm: float) -> Filter:
    """A filter from the logistic model with the caller's parameters (all checked)."""
    m = LogisticFilterModel(
        check_range(short_transmittance, 0.0, 1.0, name="short_transmittance"),
        check_range(long_transmittance, 0.0, 1.0, name="long_transmittance"),
        check_range(midpoint_nm, 360.0, 830.0, name="midpoint_nm", unit="nm"),
        check_range(width_nm, 0.1, 200.0, name="width_nm", unit="nm"))
    t = m.transmittance(GRID_NM)
    t.setflags(write=False)
    return Filter(name, t, f"logistic filter {m}")
