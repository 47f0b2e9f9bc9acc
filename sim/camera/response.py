"""Spectral weights of the images a render produces: camera channel x filter.

An image ``i`` (the unfiltered one first, then each filter) and channel ``k`` record

    value_ik = sum_l W_ik(l) L(l),    W_ik(l) = S_k(l) T_i(l) dl

with S_k the camera sensitivity, T_i the filter transmittance (1 for "none") and dl the
trapezoid weight of the 1 nm grid. L is spectral radiance in W m^-2 sr^-1 nm^-1, so values are
in W m^-2 sr^-1, weighted by a sensitivity whose peak is 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from colorshift.errors import InputError
from colorshift.radiometry import image_weights
from colorshift.sim.spectral import GRID_NM
from colorshift.sim.camera.filters import Filter, lens_filter
from colorshift.sim.camera.sensitivities import CHANNELS, Camera


@dataclass(frozen=True, eq=False)
class ImageResponses:
    """The images of one render and their spectral weights."""

    image_names: tuple[str, ...]   # "none" first, then the filters in the order given
    weights: np.ndarray            # (n_images, 3, len(GRID_NM))

    @property
    def channel_names(self) -> list[str]:
        return [f"{image}.{ch}" for image in self.image_names for ch in CHANNELS]

    def support_nm(self) -> tuple[float, float]:
        used = GRID_NM[np.any(self.weights > 0, axis=(0, 1))]
        return float(used.min()), float(used.max())


def image_responses(camera: Camera, filters) -> ImageResponses:
    """Weights for the unfiltered image and each of ``filters`` (names or :class:`Filter`)."""
    resolved: list[Filter] = [lens_filter("none")]
    for f in filters:
        flt = f if isinstance(f, Filter) else lens_filter(f)
        if flt.name == "none":
            continue
        if flt.name in [r.name for r in resolved]:
            raise InputError(f"filter {flt.name!r} is listed twice")
        resolved.append(flt)
    weights = np.empty((len(resolved), 3, len(GRID_NM)))
    sensing = np.any(camera.sensitivity > 0, axis=1)
    for i, flt in enumerate(resolved):
        t = flt.transmittance
        if np.any(np.isnan(t[sensing])):
            band = GRID_NM[sensing]
            raise InputError(f"filter {flt.name!r} does not cover the camera's band "
                             f"{band.min():g}-{band.max():g} nm")
        t = np.nan_to_num(t, nan=0.0)
        weights[i] = image_weights(camera.sensitivity.T, t, GRID_NM)[0]
    weights.setflags(write=False)
    return ImageResponses(tuple(f.name for f in resolved), weights)
