"""Camera rays and the paths light takes to them (z up, the surface at z = 0).

The rays are :mod:`colorshift.pinhole`'s, the one model the simulator uses too: azimuths are
measured clockwise from +y towards +x; a camera at azimuth a and pitch p (optical-axis elevation,
positive up) looks along ``(sin a cos p, cos a cos p, sin p)``, with no roll. The field of view
``fov_deg`` spans the image's x axis (``fov_axis="x"``, Mitsuba's default) or y axis; pixel
(row, col) looks through its centre, row 0 at the top.

For a point at range r along a unit ray d from a camera at depth z_c, the point's depth is
``z = z_c - r d_z`` and the sunlight that reaches it crossed ``z / cos(theta_w)`` of water
(theta_w: the refracted sun's angle from the vertical), so the total path is::

    P = z_c / cos(theta_w) + r (1 - d_z / cos(theta_w))

which :func:`range_from_path` inverts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from colorshift import pinhole
from colorshift.errors import InputError, check_range
from colorshift.limits import CAMERA_DEPTH_M


@dataclass(frozen=True, eq=False)
class Camera:
    """Pinhole camera pose and intrinsics."""

    depth_m: float
    width: int
    height: int
    fov_deg: float
    pitch_deg: float = 0.0
    azimuth_deg: float = 0.0
    fov_axis: str = "x"

    def __post_init__(self):
        check_range(self.depth_m, 0.0, CAMERA_DEPTH_M[1], name="camera depth", unit="m")
        check_range(self.fov_deg, 0.1, 179.0, name="field of view", unit="deg")
        check_range(self.pitch_deg, -90.0, 90.0, name="camera pitch", unit="deg")
        check_range(self.azimuth_deg, -360.0, 360.0, name="camera azimuth", unit="deg")
        if int(self.width) < 1 or int(self.height) < 1:
            raise InputError(f"camera size {self.width}x{self.height} must be at least 1x1 pixels")
        if self.fov_axis not in ("x", "y"):
            raise InputError(f"fov_axis {self.fov_axis!r} unknown; choose x or y")

    @property
    def position(self) -> np.ndarray:
        return np.array([0.0, 0.0, -float(self.depth_m)])

    def frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(forward, right, up) unit vectors in the world."""
        return pinhole.frame(pinhole.forward_from_angles(self.azimuth_deg, self.pitch_deg),
                             pinhole.up_from_angles(self.azimuth_deg, self.pitch_deg))

    def rays(self) -> np.ndarray:
        """H x W x 3 unit ray directions through the pixel centres."""
        return pinhole.ray_directions(
            width=int(self.width), height=int(self.height), fov_deg=self.fov_deg,
            forward=pinhole.forward_from_angles(self.azimuth_deg, self.pitch_deg),
            up=pinhole.up_from_angles(self.azimuth_deg, self.pitch_deg), fov_axis=self.fov_axis)


_WHAT = {"camera_depth_m": "camera depth below the surface, m", "fov_deg": "field of view, deg",
         "pitch_deg": "optical-axis elevation, deg"}


def camera_from_prior(prior, *, method: str, shape=None) -> Camera:
    """The camera geometry of ``prior`` (:class:`~colorshift.estimator.prior.OpticsPrior`); width
    and height default to the image ``shape``. An unknown field is one line naming it."""
    from colorshift.estimator.prior import known, require

    prior = require(prior, method=method)
    width = prior.width_px or (shape[1] if shape is not None else None)
    height = prior.height_px or (shape[0] if shape is not None else None)
    if width is None or height is None:
        known(prior, "width_px", method=method, what="image width, pixels")
    c = Camera(depth_m=known(prior, "camera_depth_m", method=method, what=_WHAT["camera_depth_m"]),
               width=int(width), height=int(height),
               fov_deg=known(prior, "fov_deg", method=method, what=_WHAT["fov_deg"]),
               pitch_deg=known(prior, "pitch_deg", method=method, what=_WHAT["pitch_deg"]),
               azimuth_deg=prior.azimuth_deg or 0.0, fov_axis=prior.fov_axis)
    if shape is not None and (c.height, c.width) != tuple(shape[:2]):
        raise InputError(f"the prior's camera is {c.width}x{c.height} pixels but the images are "
                         f"{shape[1]}x{shape[0]}")
    return c


def plane_ranges(camera: Camera, *, point_m, normal) -> np.ndarray:
    """Range (m) along each pixel's ray to the plane through ``point_m`` (world, m) with
    ``normal``; NaN where the ray misses it (parallel, or the plane is behind the camera)."""
    d = camera.rays()
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    num = float(n @ (np.asarray(point_m, dtype=float) - camera.position))
    den = d @ n
    with np.errstate(divide="ignore", invalid="ignore"):
        r = num / den
    return np.where((np.abs(den) > 1e-12) & (r > 0), r, np.nan)


def point_depth_m(camera: Camera, range_m, rays=None) -> np.ndarray:
    """Depth below the surface of the point at ``range_m`` along each ray."""
    d = camera.rays() if rays is None else rays
    return float(camera.depth_m) - np.asarray(range_m) * d[..., 2]


def path_from_range(camera: Camera, range_m, sun_water_angle_rad: float, rays=None) -> np.ndarray:
    """Total path P = sun path (surface -> point) + range (point -> camera), m."""
    sec = 1.0 / np.cos(sun_water_angle_rad)
    return point_depth_m(camera, range_m, rays) * sec + np.asarray(range_m)


def range_from_path(camera: Camera, path_m, sun_water_angle_rad: float, rays=None) -> np.ndarray:
    """Inverse of :func:`path_from_range` (NaN where the ray direction makes it singular)."""
    d = camera.rays() if rays is None else rays
    sec = 1.0 / np.cos(sun_water_angle_rad)
    k = 1.0 - d[..., 2] * sec
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (np.asarray(path_m) - float(camera.depth_m) * sec) / k
    return np.where(np.abs(k) > 1e-9, r, np.nan)
