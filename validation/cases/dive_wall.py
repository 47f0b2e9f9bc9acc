"""The sweep's default scene: the thesis's dive wall as ``[[objects]]`` of a scene file.

A sweep case without a ``scene`` file is this scene (``scenes/sweeps/README.md``): the keys
``camera_height_m``, ``wall_yaw_deg``, ``relief``, ``bottom`` and ``texture_seed`` choose its layout,
:func:`objects` writes it as scene objects (kinds of :mod:`colorshift.sim.scene.spec`), and from there
on it is a scene like any other: resolved into meshes once, then imaged by the analytic model
(``fast = true``) or rendered by Mitsuba (``fast = false``).

Coordinates are the scene files': z up, the flat sea surface at z = 0, the camera at (0, 0, -depth)
looking along +y (yaw 0), pitched up by ``camera.pitch_deg``.

* **Wall**: a vertical plane through the point ``range_m`` along the optical axis, facing the
  camera, turned by ``wall_yaw_deg`` about the vertical (so range varies across the image), from
  the bottom (or 50 m below the camera without one) up to 1 mm below the surface, wide enough to
  fill the view plus :data:`WALL_MARGIN_M` each side. Its face is a patchwork of
  :data:`PATCH_SIZE_M` squares (``plane`` objects) of ``grey25``, ``grey08`` and ``dull-rock``.
* **Relief** (``relief = true``): ``sphere`` objects centred on the wall plane (so hemispheres
  stand out of it: coral heads) in a jittered :data:`RELIEF_CELL_M` grid, a fraction
  :data:`RELIEF_FILL` of the cells occupied, radius :data:`RELIEF_RADIUS_M`, of ``red-coral`` or
  ``grey25``.
* **Bottom** (``bottom = true``): a flat ``sand`` object of ``bright-sand`` ``camera_height_m``
  below the camera (the thesis's tripod on a sandy floor).

``texture_seed`` fixes the patch and relief layout through :func:`colorshift.seeds.derive` (one
draw per cell and stream, so a cell's draw does not depend on which cells are in view): keep it
constant across a sweep so that every case images the same wall. The materials' spectra are in
:mod:`colorshift.sim.scene.materials` (modelled shapes, not measurements).
"""

from __future__ import annotations

import numpy as np

from colorshift import pinhole, seeds
from colorshift.errors import InputError, check_range

#: Object ids of the ground truth's ``object_id`` map.
OBJECT_IDS = {"wall": 1, "bottom": 2, "relief": 3}
WALL_MATERIALS = ("grey25", "grey08", "dull-rock")
RELIEF_MATERIALS = ("red-coral", "red-coral", "grey25")
SAND = "bright-sand"
PATCH_SIZE_M = 0.5
RELIEF_CELL_M = 1.0
RELIEF_RADIUS_M = (0.15, 0.40)
RELIEF_FILL = 0.5
#: Wall drawn beyond the camera's view each side, m.
WALL_MARGIN_M = 1.0
#: Depth of the wall's foot below the camera when there is no bottom, m.
NO_BOTTOM_DEPTH_M = 50.0
#: Layout keys and their defaults (``texture_seed`` defaults to the sweep's seed).
LAYOUT_DEFAULTS = {"camera_height_m": 1.0, "wall_yaw_deg": 25.0, "relief": True, "bottom": True,
                   "texture_seed": 0}
_TWO_53 = float(2**53)


def _uniform(seed: int, stream: str, iu: int, iv: int) -> float:
    """A uniform draw in [0, 1) for cell (iu, iv) of ``stream``: :func:`colorshift.seeds.derive`."""
    return (seeds.derive(seed, "dive-wall", stream, int(iu), int(iv)) >> 10) / _TWO_53


def check_layout(layout: dict) -> dict:
    """The layout keys checked (one-line InputError per bad value), defaults filled in."""
    out = {**LAYOUT_DEFAULTS, **layout}
    check_range(out["camera_height_m"], 0.05, 100.0, name="camera_height_m", unit="m")
    check_range(out["wall_yaw_deg"], -75.0, 75.0, name="wall_yaw_deg", unit="deg")
    for name in ("relief", "bottom"):
        if not isinstance(out[name], bool):
            raise InputError(f"{name} must be true or false, not {out[name]!r}")
    ts = out["texture_seed"]
    if isinstance(ts, float) and ts.is_integer():
        ts = int(ts)
    if isinstance(ts, bool) or not isinstance(ts, int) or not 0 <= ts <= seeds.MAX_SEED:
        raise InputError(f"texture_seed must be a whole number >= 0, not {ts!r}")
    out["texture_seed"] = ts
    return out


def _frame(camera: dict, wall_yaw_deg: float):
    forward = pinhole.forward_from_angles(camera.get("yaw_deg", 0.0), camera["pitch_deg"])
    cam = np.array([0.0, 0.0, -camera["depth_m"]])
    yaw = np.radians(wall_yaw_deg)
    n_wall = np.array([-np.sin(yaw), -np.cos(yaw), 0.0])       # faces the camera
    u_axis = np.array([np.cos(yaw), -np.sin(yaw), 0.0])
    return cam, forward, cam + camera["range_m"] * forward, n_wall, u_axis


def _visible_u_range(camera: dict, cam, forward, w0, n_wall, u_axis) -> tuple[float, float]:
    """u-extent (m along the wall) that the camera's edge rays see, plus the margin."""
    rays = pinhole.ray_directions(width=camera["width"], height=camera["height"], fov_deg=camera["fov_deg"],
                                  forward=forward, up=pinhole.up_from_angles(camera.get("yaw_deg", 0.0),
                                                                             camera["pitch_deg"]))
    edge = np.concatenate([rays[0], rays[-1], rays[:, 0], rays[:, -1]])
    dn = edge @ n_wall
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(dn < -1e-9, ((w0 - cam) @ n_wall) / dn, np.nan)
    t = np.where((t > 0) & (t < 200.0), t, np.nan)
    u = ((cam + t[:, None] * edge) - w0) @ u_axis
    if not np.any(np.isfinite(u)):
        raise InputError("the wall is not in view: lower wall_yaw_deg or the pitch")
    return float(np.nanmin(u)) - WALL_MARGIN_M, float(np.nanmax(u)) + WALL_MARGIN_M


def _scene_point(p) -> list[float]:
    """World (x, y, z) as a scene file's [x, y, depth]."""
    return [float(p[0]), float(p[1]), float(-p[2])]


def objects(camera: dict, layout: dict) -> list[dict]:
    """The dive wall's ``[[objects]]`` for a checked scene ``camera`` table and layout keys."""
    lay = check_layout(layout)
    cam, forward, w0, n_wall, u_axis = _frame(camera, lay["wall_yaw_deg"])
    if w0[2] >= 0:
        raise InputError(f"the wall point {camera['range_m']:g} m along the view is above the surface; "
                         "lower the pitch or the range")
    z_bottom = -(camera["depth_m"] + (lay["camera_height_m"] if lay["bottom"] else NO_BOTTOM_DEPTH_M))
    u0, u1 = _visible_u_range(camera, cam, forward, w0, n_wall, u_axis)
    seed = lay["texture_seed"]
    out = []
    s = PATCH_SIZE_M
    for a in range(int(np.floor(u0 / s)), int(np.floor(u1 / s)) + 1):
        for b in range(int(np.floor((z_bottom - w0[2]) / s)), int(np.ceil(-w0[2] / s))):
            v_lo, v_hi = max(b * s, z_bottom - w0[2]), min((b + 1) * s, -w0[2] - 1e-3)
            if v_hi <= v_lo:
                continue
            mat = WALL_MATERIALS[int(_uniform(seed, "patch", a, b) * len(WALL_MATERIALS))]
            centre = w0 + (a + 0.5) * s * u_axis + np.array([0.0, 0.0, 0.5 * (v_lo + v_hi)])
            out.append({"kind": "plane", "name": "wall", "object_id": OBJECT_IDS["wall"], "material": mat,
                        "center_m": _scene_point(centre), "size_m": [s, float(v_hi - v_lo)],
                        "yaw_deg": float(lay["wall_yaw_deg"])})
    if lay["relief"]:
        c = RELIEF_CELL_M
        lo, hi = RELIEF_RADIUS_M
        for a in range(int(np.floor(u0 / c)), int(np.floor(u1 / c)) + 1):
            for b in range(int(np.floor((z_bottom - w0[2]) / c)), int(np.ceil(-w0[2] / c))):
                if _uniform(seed, "relief-occupied", a, b) >= RELIEF_FILL:
                    continue
                r = lo + (hi - lo) * _uniform(seed, "relief-radius", a, b)
                slack = c / 2 - r
                cu = (a + 0.5) * c + (2 * _uniform(seed, "relief-u", a, b) - 1) * slack
                cv = (b + 0.5) * c + (2 * _uniform(seed, "relief-v", a, b) - 1) * slack
                centre = w0 + cu * u_axis + np.array([0.0, 0.0, cv])
                if centre[2] + r >= 0 or centre[2] < z_bottom:
                    continue        # would break the surface, or sits below the wall's foot
                mat = RELIEF_MATERIALS[int(_uniform(seed, "relief-material", a, b) * len(RELIEF_MATERIALS))]
                out.append({"kind": "sphere", "name": "relief", "object_id": OBJECT_IDS["relief"],
                            "material": mat, "center_m": _scene_point(centre), "radius_m": float(r)})
    if lay["bottom"]:
        out.append({"kind": "sand", "name": "bottom", "object_id": OBJECT_IDS["bottom"], "material": SAND,
                    "depth_m": camera["depth_m"] + lay["camera_height_m"], "size_m": [80.0, 80.0],
                    "ripple_height_m": 0.0, "cell_m": 4.0})
    return out
