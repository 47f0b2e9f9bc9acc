"""Kd measured by rendering: the irradiance probe.

A detector for downwelling planar irradiance E_d(z) that every integrator can render through the
ordinary scene pipeline: a small Lambertian sphere (radius ``PROBE_RADIUS_M``, reflectance
``PROBE_REFLECTANCE``) whose top is at depth z, seen from ``PROBE_RANGE_M`` above by a camera
looking down (pitch -89 deg, field of view ``PROBE_FOV_DEG``, so the pixels see the top cap,
normals within 1 deg of vertical). A Lambertian surface facing up has radiance
rho / pi * E_d(z), so per camera channel k::

    value_k(z) = sum_l W_k(l) rho(l) / pi * E_d(l, z) * exp(-c(l) r)       (+ path radiance over r)

and with the same r at two depths, Kd_k(z1, z2) = ln(value_k(z1) / value_k(z2)) / (z2 - z1) is
the band-weighted Kd of the water between z1 and z2 (the exp(-c r) factor and rho cancel; the
path radiance over r = 2 cm is about b r / 2 of the signal, 0.5 % in 3C, and falls with depth
nearly as E_d does). The sphere is small, so it hardly shades the water below it: E_d is that of
the open water. Light is what the base spec has; with the sun on, ``volpath``/``volpathmis``
are very noisy here (next-event estimation of a directional light through a forward-peaked
phase function), so the tests light the probe with the sky alone. Narrow camera bands
(:func:`write_narrowband_sensitivity`) make the Kd nearly monochromatic and remove most of the
spectral-sampling noise of volpath/volpathmis.

:func:`probe_spec` builds such a scene from a base spec (water, sun, camera responses, render
settings kept); :func:`kd_by_rendering` renders it at two depths with K seeds and returns Kd
per channel with its standard error (spread of the K per-seed estimates / sqrt(K)).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

PROBE_RADIUS_M = 0.05
PROBE_RANGE_M = 0.02
PROBE_FOV_DEG = 3.0
PROBE_PIXELS = 4
PROBE_REFLECTANCE = 0.5
PROBE_BAND_HALF_WIDTH_NM = 3.0


@dataclass(frozen=True)
class RenderedKd:
    integrator: str
    depths_m: tuple[float, float]
    kd_per_m: np.ndarray        # (channels,) of the unfiltered image
    sigma_per_m: np.ndarray
    per_seed: np.ndarray        # (K, channels)


def probe_spec(base: dict, depth_m: float) -> dict:
    """A scene dict with the irradiance probe's top at ``depth_m`` (see the module docstring)."""
    spec = copy.deepcopy(base)
    cam = spec.setdefault("camera", {})
    cam_depth = float(depth_m) - PROBE_RANGE_M
    if cam_depth <= 0:
        raise ValueError("the probe needs depth_m > PROBE_RANGE_M")
    cam.update({"depth_m": cam_depth, "range_m": PROBE_RANGE_M, "pitch_deg": -89.0, "yaw_deg": 0.0,
                "fov_deg": PROBE_FOV_DEG, "width": PROBE_PIXELS, "height": PROBE_PIXELS})
    spec["objects"] = [{"kind": "sphere", "material": PROBE_REFLECTANCE,
                        "center_m": [0.0, 0.0, float(depth_m) + PROBE_RADIUS_M], "radius_m": PROBE_RADIUS_M}]
    return spec


def write_narrowband_sensitivity(path, bands_nm, *, half_width_nm: float = PROBE_BAND_HALF_WIDTH_NM) -> None:
    """A camera sensitivity CSV (wavelength_nm, red, green, blue) with one triangular band of
    ``half_width_nm`` per channel at ``bands_nm`` (3 centres), for ``camera.sensitivity``."""
    from colorshift.files import atomic_write_text
    from colorshift.sim.spectral import GRID_NM

    if len(bands_nm) != 3:
        raise ValueError("three band centres, one per channel")
    rows = ["wavelength_nm,red,green,blue"]
    for wl in GRID_NM:
        v = [max(0.0, 1.0 - abs(wl - c) / half_width_nm) for c in bands_nm]
        rows.append(f"{wl:g}," + ",".join(f"{x:.6g}" for x in v))
    atomic_write_text(path, "\n".join(rows) + "\n")


def _values(result) -> np.ndarray:
    return np.asarray(result.linear["none"], dtype=np.float64).mean(axis=(0, 1))


def kd_by_rendering(base: dict, *, integrator: str, depths_m=(2.0, 6.0), spp: int = 256, seeds: int = 4,
                    root_seed: int = 0) -> RenderedKd:
    """Kd per channel of the unfiltered image between two depths, rendered with ``integrator``."""
    from colorshift.seeds import derive
    from colorshift.sim.render.render import render
    from colorshift.sim.scene.resolve import resolve
    from colorshift.sim.scene.spec import check_scene_dict

    z1, z2 = (float(d) for d in depths_m)
    resolved = [resolve(check_scene_dict(probe_spec(base, z))) for z in (z1, z2)]
    est = []
    for k in range(seeds):
        s = derive(root_seed, "kd-probe", integrator, k) % (2**31 - 1)
        v1, v2 = (_values(render(r, integrator=integrator, spp=spp, seed=s, progress=False)) for r in resolved)
        est.append(np.log(v1 / v2) / (z2 - z1))
    est = np.array(est)
    return RenderedKd(integrator, (z1, z2), est.mean(axis=0), est.std(axis=0, ddof=1) / np.sqrt(seeds), est)
