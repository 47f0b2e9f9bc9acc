"""Image pairs with known ground truth from the analytic model, with their meta dict.

:func:`scene_pair` renders any per-pixel geometry through :func:`colorshift.sim.analytic.linear_images`
and, optionally, the ISP (:func:`colorshift.sim.camera.isp.process_pair`), and writes the meta dict the
renderer would (:func:`colorshift.sim.pair_metadata.pair_metadata`), so that tests and benchmarks go through the
same code path as real renders (the estimators get their prior from that dict: :mod:`colorshift.validation.priors`). :func:`plane_pair` is the common case: a Lambertian plane,
slanted or square to the camera, its range computed by ray-plane intersection.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from colorshift.errors import InputError

from colorshift.estimator.geometry import Camera, plane_ranges


@dataclass(frozen=True, eq=False)
class AnalyticPair:
    unfiltered: np.ndarray     # processed pixels, or linear camera RGB when isp is None
    filtered: np.ndarray
    linear: dict               # image name ("none", filter) -> linear camera RGB
    meta: dict
    truth: dict                # range_m, depth_m, sun_path_m, path_m (H x W), valid (bool)
    camera: Camera


def _reflectance_table(reflectance) -> np.ndarray:
    from colorshift.sim.spectral import GRID_NM

    rho = np.asarray(reflectance, dtype=float)
    if rho.ndim == 0:
        return np.full((1, len(GRID_NM)), float(rho))
    return np.atleast_2d(rho)


def _water(water, scattering: bool):
    from colorshift.sim.water import water_body

    if isinstance(water, str):
        body = water_body(water, temperature_c=27.55, salinity_psu=34.6)
    elif isinstance(water, tuple):
        body = water_body(water[0], temperature_c=water[1], salinity_psu=water[2])
    else:
        body = water
    return body if scattering else body.without_scattering()


def scene_pair(camera: Camera, *, range_m, normal, material=None, reflectance=0.3,
               water="I", scattering: bool = False, sun_zenith_deg: float = 30.0,
               sun_azimuth_deg: float = 180.0, sun: bool = True, sky: bool = True,
               camera_name: str = "Nikon 5100 (NPL)", filter_name: str = "flip4-dive",
               isp=None, seed: int = 0) -> AnalyticPair:
    """An analytic pair of the scene whose pixels see ``range_m`` (H x W, NaN = nothing) with
    unit ``normal`` (3 or H x W x 3) and ``material`` indices into ``reflectance`` (a number,
    one spectrum on the 1 nm grid, or a table of spectra)."""
    from colorshift.sim.analytic import PixelGeometry, linear_images
    from colorshift.sim.camera.isp import process_pair
    from colorshift.sim.camera.response import image_responses
    from colorshift.sim.camera.sensitivities import camera as sensor
    from colorshift.sim.light.illumination import illumination

    from colorshift.sim.pair_metadata import pair_metadata

    r = np.asarray(range_m, dtype=float)
    shape = (int(camera.height), int(camera.width))
    if r.shape != shape:
        raise InputError(f"range_m has shape {r.shape}, the camera {shape}")
    rays = camera.rays()
    valid = np.isfinite(r) & (r > 0)
    r0 = np.where(valid, r, 0.0)
    depth = float(camera.depth_m) - r0 * rays[..., 2]
    valid &= depth >= 0
    depth = np.where(valid, depth, 0.0)
    n = np.broadcast_to(np.asarray(normal, dtype=float), shape + (3,))
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    mat = np.zeros(shape, int) if material is None else np.asarray(material, int)
    body = _water(water, scattering)
    il = illumination(sun_zenith_deg=sun_zenith_deg, sun_azimuth_deg=sun_azimuth_deg,
                      sun_enabled=sun, sky_enabled=sky)
    cam = sensor(camera_name)
    resp = image_responses(cam, [filter_name])
    geo = PixelGeometry(range_m=r0, depth_m=depth, normal=np.ascontiguousarray(n), material=mat,
                        valid=valid)
    lin = linear_images(geo, _reflectance_table(reflectance), body, il, resp)
    fname = resp.image_names[1]
    processed = None
    if isp is not None:
        pu, pf = process_pair(lin["none"], {fname: lin[fname]}, isp, seed=seed)
        processed = {"unfiltered": pu, "filtered": pf[fname]}
        u_img, f_img = pu.pixels, pf[fname].pixels
    else:
        u_img, f_img = lin["none"], lin[fname]
    meta = pair_metadata(sensitivity=camera_name, filters=[filter_name], water=body, illumination=il,
                         depth_m=camera.depth_m, fov_deg=camera.fov_deg, width=camera.width,
                         height=camera.height, pitch_deg=camera.pitch_deg, azimuth_deg=camera.azimuth_deg,
                         isp=isp, isp_seed=None if isp is None else seed, images=processed,
                         generator="colorshift.validation.cases.synthetic (analytic model)").to_json()
    sun_path = depth / np.cos(il.sun_water_angle_rad)
    nan = np.where(valid, 0.0, np.nan)
    truth = {"range_m": r0 + nan, "depth_m": depth + nan, "sun_path_m": sun_path + nan,
             "path_m": sun_path + r0 + nan, "valid": valid}
    return AnalyticPair(u_img, f_img, lin, meta, truth, camera)


def plane_pair(*, camera_depth_m: float = 5.0, width: int = 48, height: int = 32,
               fov_deg: float = 50.0, pitch_deg: float = 0.0, azimuth_deg: float = 0.0,
               distance_m: float = 3.0, yaw_deg: float = 0.0, tilt_deg: float = 0.0,
               **kwargs) -> AnalyticPair:
    """A plane ``distance_m`` ahead of the camera along its optical axis, facing it, then
    turned by ``yaw_deg`` about the vertical and ``tilt_deg`` about the camera's right axis
    (a slanted plane). Other keywords go to :func:`scene_pair`."""
    camera = Camera(depth_m=camera_depth_m, width=width, height=height, fov_deg=fov_deg,
                    pitch_deg=pitch_deg, azimuth_deg=azimuth_deg)
    forward, right, up = camera.frame()
    yaw, tilt = np.radians(yaw_deg), np.radians(tilt_deg)
    n = -forward
    # turn about the world vertical, then about the camera's right axis
    cz, sz = np.cos(yaw), np.sin(yaw)
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1.0]])
    n = rz @ n
    k = right
    n = n * np.cos(tilt) + np.cross(k, n) * np.sin(tilt) + k * (k @ n) * (1 - np.cos(tilt))
    point = camera.position + distance_m * forward
    r = plane_ranges(camera, point_m=point, normal=n)
    # the side of the plane the camera sees
    n_seen = n if float(n @ (camera.position - point)) > 0 else -n
    return scene_pair(camera, range_m=r, normal=n_seen, **kwargs)
