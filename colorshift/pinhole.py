"""The one pinhole camera model: ray directions, intrinsics and pose (OpenCV convention).

Used by the scene resolver (ground truth and Mitsuba's sensor), the fast analytic cases and the
estimators' geometry, so that all three look along exactly the same rays.

Conventions: world z up, the sea surface at z = 0. The camera looks along the unit vector
``forward``; ``up`` fixes the roll (image row 0 is the top). The field of view ``fov_deg`` spans the
image's x axis (``fov_axis="x"``, Mitsuba's default) or its y axis. Pixel (row i, column j) looks
through its centre, (j + 0.5, i + 0.5) in pixel coordinates. Pixels are square.

:func:`intrinsics` gives the 3 x 3 matrix K and :func:`camera_to_world` the 4 x 4 pose in the
OpenCV convention (camera x right, y down, z forward), so that ``K^-1 [j + 0.5, i + 0.5, 1]`` scaled
to unit length is :func:`ray_directions` expressed in camera coordinates.
"""

from __future__ import annotations

import numpy as np

FOV_AXES = ("x", "y")


def frame(forward, up) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(forward, right, up) orthonormal unit vectors of a camera looking along ``forward``; ``up``
    need only not be parallel to ``forward`` (it is made orthogonal)."""
    f = np.asarray(forward, dtype=float)
    f = f / np.linalg.norm(f)
    right = np.cross(f, np.asarray(up, dtype=float))
    right /= np.linalg.norm(right)
    return f, right, np.cross(right, f)


def half_tangents(width: int, height: int, fov_deg: float, fov_axis: str = "x") -> tuple[float, float]:
    """tan of half the field of view across x and across y."""
    t = float(np.tan(np.radians(fov_deg) / 2))
    return (t, t * height / width) if fov_axis == "x" else (t * width / height, t)


def ray_directions(*, width: int, height: int, fov_deg: float, forward, up, fov_axis: str = "x",
                   jitter=None) -> np.ndarray:
    """Unit ray directions (H x W x 3, world) through the pixel centres, or through the centres
    shifted by ``jitter`` (H x W x 2, pixels, x then y) where given."""
    f, right, u = frame(forward, up)
    tx, ty = half_tangents(width, height, fov_deg, fov_axis)
    x = (np.arange(width) + 0.5)[None, :]
    y = (np.arange(height) + 0.5)[:, None]
    if jitter is not None:
        x = x + jitter[..., 0]
        y = y + jitter[..., 1]
    px = (x / width * 2 - 1) * tx
    py = (1 - y / height * 2) * ty
    px, py = np.broadcast_arrays(px, py)
    d = f + px[..., None] * right + py[..., None] * u
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def intrinsics(*, width: int, height: int, fov_deg: float, fov_axis: str = "x") -> np.ndarray:
    """The 3 x 3 camera matrix K (pixels; principal point at the image centre, square pixels)."""
    tx, ty = half_tangents(width, height, fov_deg, fov_axis)
    fx, fy = width / (2 * tx), height / (2 * ty)
    return np.array([[fx, 0.0, width / 2], [0.0, fy, height / 2], [0.0, 0.0, 1.0]])


def camera_to_world(*, origin, forward, up) -> np.ndarray:
    """The 4 x 4 camera-to-world pose, OpenCV axes (x right, y down, z forward), metres."""
    f, right, u = frame(forward, up)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = right, -u, f
    pose[:3, 3] = np.asarray(origin, dtype=float)
    return pose


def forward_from_angles(azimuth_deg: float, pitch_deg: float) -> np.ndarray:
    """Unit optical axis for an azimuth clockwise from +y (towards +x) and an elevation above the
    horizontal: ``(sin a cos p, cos a cos p, sin p)``."""
    a, p = np.radians(azimuth_deg), np.radians(pitch_deg)
    return np.array([np.sin(a) * np.cos(p), np.cos(a) * np.cos(p), np.sin(p)])


def up_from_angles(azimuth_deg: float, pitch_deg: float) -> np.ndarray:
    """The camera's up vector for :func:`forward_from_angles` with no roll."""
    a = np.radians(azimuth_deg)
    right = np.array([np.cos(a), -np.sin(a), 0.0])
    return np.cross(right, forward_from_angles(azimuth_deg, pitch_deg))
