"""Procedural, seeded geometry with trimesh, and user meshes.

World frame: x to the right of the camera's default view, y forward, z up; the surface is z = 0
and a depth d is z = -d. Every builder returns :class:`Part` objects (a triangle mesh and its
material); the same seed gives the same mesh, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from colorshift.errors import InputError


@dataclass(frozen=True, eq=False)
class Part:
    mesh: trimesh.Trimesh
    material: object


def _grid_mesh(xs: np.ndarray, zs: np.ndarray, point) -> trimesh.Trimesh:
    """A regular grid surface; ``point(X, Z)`` returns vertex positions (..., 3)."""
    X, Z = np.meshgrid(xs, zs, indexing="xy")
    v = point(X, Z).reshape(-1, 3)
    nx, nz = len(xs), len(zs)
    idx = np.arange(nx * nz).reshape(nz, nx)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, 1:], idx[1:, :-1]
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return trimesh.Trimesh(v, faces, process=False)


def _fourier_noise(rng, x, z, *, amplitude, wavelengths=(0.6, 3.0), modes=24):
    """Smooth band-limited noise: a sum of random plane waves, RMS about ``amplitude``."""
    out = np.zeros_like(x)
    for _ in range(modes):
        lam = np.exp(rng.uniform(np.log(wavelengths[0]), np.log(wavelengths[1])))
        ang = rng.uniform(0, np.pi)
        phase = rng.uniform(0, 2 * np.pi)
        k = 2 * np.pi / lam
        out += np.cos(k * (np.cos(ang) * x + np.sin(ang) * z) + phase)
    return amplitude * out * np.sqrt(2.0 / modes)


def _face(mesh: trimesh.Trimesh, towards: np.ndarray) -> trimesh.Trimesh:
    """Orient faces so that the mean normal points along ``towards`` (for consistent shading)."""
    if np.mean(mesh.face_normals @ towards) < 0:
        mesh.invert()
    return mesh


def wall(obj: dict, camera: dict, rng) -> list[Part]:
    dist = obj["distance_m"] if obj["distance_m"] is not None else camera["range_m"]
    top = obj["top_depth_m"] if obj["top_depth_m"] is not None else max(0.5, camera["depth_m"] - 2.0)
    bottom = obj["bottom_depth_m"] if obj["bottom_depth_m"] is not None else camera["depth_m"] + 3.0
    if bottom <= top:
        raise InputError(f"wall: bottom_depth_m ({bottom:g}) must be deeper than top_depth_m ({top:g})")
    w, cell = obj["width_m"], obj["cell_m"]
    xs = np.linspace(-w / 2, w / 2, max(2, int(round(w / cell)) + 1))
    zs = np.linspace(-bottom, -top, max(2, int(round((bottom - top) / cell)) + 1))
    centres = np.linspace(-bottom, -top, obj["ridges"] + 2)[1:-1]

    def point(X, Z):
        y = dist - _fourier_noise(rng, X, Z, amplitude=obj["relief_m"]) if obj["relief_m"] > 0 else np.full_like(X, dist)
        for zc in centres:
            y = y - obj["ridge_height_m"] * np.exp(-0.5 * ((Z - zc) / obj["ridge_width_m"]) ** 2)
        if obj.get("fine_relief_m", 0.0) > 0:    # drawn after the smooth relief: old walls keep their shape
            from colorshift.sim.scene.shapes.base import fractal_noise_2d

            fine = np.random.Generator(np.random.PCG64(rng.integers(2**63)))
            y = y - obj["fine_relief_m"] * fractal_noise_2d(fine, X, Z, wavelength_m=obj["fine_wavelength_m"],
                                                             octaves=obj["fine_octaves"], gain=0.5)
        return np.stack([X, y, Z], -1)

    return [Part(_face(_grid_mesh(xs, zs, point), np.array([0.0, -1.0, 0.0])), obj["material"])]


def _blob(obj: dict, rng, *, lobes: int, lobe_width: float, squash: float) -> trimesh.Trimesh:
    sphere = trimesh.creation.icosphere(subdivisions=4)
    dirs = sphere.vertices / np.linalg.norm(sphere.vertices, axis=1, keepdims=True)
    centres = rng.normal(size=(lobes, 3))
    centres /= np.linalg.norm(centres, axis=1, keepdims=True)
    heights = rng.uniform(-1, 1, lobes)
    bump = (heights[None, :] * np.exp((dirs @ centres.T - 1) / lobe_width**2)).sum(axis=1)
    bump /= max(1e-9, np.abs(bump).max())
    r = obj["radius_m"] * (1 + obj["bumpiness"] * bump)
    v = dirs * r[:, None]
    v[:, 2] *= squash
    x, y = obj["center_m"]
    v += np.array([x, y, -obj["depth_m"]])
    return trimesh.Trimesh(v, sphere.faces, process=False)


def coral(obj: dict, camera: dict, rng) -> list[Part]:
    return [Part(_blob(obj, rng, lobes=14, lobe_width=0.35, squash=0.9), obj["material"])]


def rock(obj: dict, camera: dict, rng) -> list[Part]:
    return [Part(_blob(obj, rng, lobes=6, lobe_width=0.8, squash=0.7), obj["material"])]


def sphere(obj: dict, camera: dict, rng) -> list[Part]:
    x, y, d = obj["center_m"]
    m = trimesh.creation.icosphere(subdivisions=4, radius=obj["radius_m"])
    m.apply_translation([x, y, -d])
    return [Part(m, obj["material"])]


def sand(obj: dict, camera: dict, rng) -> list[Part]:
    sx, sy = obj["size_m"]
    cell = obj["cell_m"]
    xs = np.linspace(-sx / 2, sx / 2, max(2, int(round(sx / cell)) + 1))
    ys = np.linspace(-0.5, sy - 0.5, max(2, int(round(sy / cell)) + 1))
    lam, amp = obj["ripple_wavelength_m"], obj["ripple_height_m"]
    slope = np.tan(np.radians(obj["slope_deg"]))
    wobble = rng.uniform(0, 2 * np.pi)

    def point(X, Y):
        z = (-obj["depth_m"] - slope * Y
             + amp * np.sin(2 * np.pi * Y / lam + 0.8 * np.sin(2 * np.pi * X / (4 * lam) + wobble))
             + _fourier_noise(rng, X, Y, amplitude=amp * 0.3, wavelengths=(0.5, 3.0), modes=12))
        return np.stack([X, Y, z], -1)

    return [Part(_face(_grid_mesh(xs, ys, point), np.array([0.0, 0.0, 1.0])), obj["material"])]


def line(obj: dict, camera: dict, rng) -> list[Part]:
    (x0, y0, d0), (x1, y1, d1) = obj["start_m"], obj["end_m"]
    seg = np.array([[x0, y0, -d0], [x1, y1, -d1]])
    if np.linalg.norm(seg[1] - seg[0]) < 1e-6:
        raise InputError("line: start_m and end_m are the same point")
    return [Part(trimesh.creation.cylinder(radius=obj["radius_m"], segment=seg, sections=16), obj["material"])]


def _rect(width, height) -> trimesh.Trimesh:
    """A rectangle in the x-z plane facing -y, centred at the origin."""
    v = np.array([[-width / 2, 0, -height / 2], [width / 2, 0, -height / 2],
                  [width / 2, 0, height / 2], [-width / 2, 0, height / 2]])
    return _face(trimesh.Trimesh(v, np.array([[0, 1, 2], [0, 2, 3]]), process=False), np.array([0.0, -1.0, 0.0]))


def _place(mesh, *, yaw_deg=0.0, tilt_deg=0.0, centre=(0, 0, 0)):
    """A copy of ``mesh`` tilted about x, then yawed about z, then moved to ``centre`` (one
    matrix product on the vertices: a sweep's wall has hundreds of patches)."""
    tilt = trimesh.transformations.rotation_matrix(-np.radians(tilt_deg), [1, 0, 0])[:3, :3]
    yaw = trimesh.transformations.rotation_matrix(-np.radians(yaw_deg), [0, 0, 1])[:3, :3]
    v = np.asarray(mesh.vertices) @ (yaw @ tilt).T + np.asarray(centre, dtype=float)
    return trimesh.Trimesh(v, np.array(mesh.faces), process=False)


def colorchecker(obj: dict, camera: dict, rng) -> list[Part]:
    from colorshift.sim.scene.materials import COLORCHECKER_PATCHES

    x, y = obj["center_m"] if obj["center_m"] is not None else (0.0, camera["range_m"])
    depth = obj["depth_m"] if obj["depth_m"] is not None else camera["depth_m"]
    pitch = obj["patch_m"]
    centre = np.array([x, y, -depth])
    parts = [Part(_place(_rect(6.4 * pitch, 4.4 * pitch), yaw_deg=obj["yaw_deg"],
                         centre=centre + _yawed([0, 0.002, 0], obj["yaw_deg"])), 0.03)]
    for i, name in enumerate(COLORCHECKER_PATCHES):
        row, col = divmod(i, 6)
        offset = np.array([(col - 2.5) * pitch, 0.0, (1.5 - row) * pitch])
        patch = _place(_rect(0.85 * pitch, 0.85 * pitch), centre=offset)
        parts.append(Part(_place(patch, yaw_deg=obj["yaw_deg"], centre=centre), f"colorchecker:{name}"))
    return parts


def _yawed(v, yaw_deg):
    r = trimesh.transformations.rotation_matrix(-np.radians(yaw_deg), [0, 0, 1])[:3, :3]
    return r @ np.asarray(v, dtype=float)


def plane(obj: dict, camera: dict, rng) -> list[Part]:
    c = obj["center_m"] if obj["center_m"] is not None else [0.0, camera["range_m"], camera["depth_m"]]
    w, h = obj["size_m"]
    if w <= 0 or h <= 0:
        raise InputError("plane: size_m must be two positive numbers")
    m = _place(_rect(w, h), yaw_deg=obj["yaw_deg"], tilt_deg=obj["tilt_deg"], centre=[c[0], c[1], -c[2]])
    return [Part(m, obj["material"])]


def user_mesh(obj: dict, camera: dict, rng, *, base_dir: str = ".") -> list[Part]:
    path = Path(obj["file"])
    if not path.is_absolute():
        path = Path(base_dir) / path
    try:
        m = trimesh.load(str(path), force="mesh")
    except Exception as exc:  # trimesh raises many types for bad files
        raise InputError(f"cannot read mesh {path}: {exc}") from None
    if not isinstance(m, trimesh.Trimesh) or len(m.faces) == 0:
        raise InputError(f"cannot read mesh {path}: no triangles in it")
    m = m.copy()
    m.apply_scale(obj["scale"])
    for axis, angle in zip(np.eye(3), obj["rotation_deg"]):
        m.apply_transform(trimesh.transformations.rotation_matrix(np.radians(angle), axis))
    x, y, d = obj["position_m"]
    m.apply_translation([x, y, -d])
    return [Part(m, obj["material"])]


def reef(obj: dict, camera: dict, rng, *, surface=None) -> list[Part]:
    """A kind of :mod:`colorshift.sim.scene.shapes` (reef corals, rock, rubble, ripples, colonies,
    nursery trees); a colony field is one part per colony, so that ``mix_pattern = "whole"``
    colours each alike, and a nursery tree one per piece, each with its own material."""
    from colorshift.sim.scene.shapes import build_pieces

    return [Part(piece, obj["material"] if material is None else material)
            for piece, material in build_pieces(obj, rng, surface=surface)]


BUILDERS = {"wall": wall, "coral": coral, "rock": rock, "sphere": sphere, "sand": sand, "line": line,
            "colorchecker": colorchecker, "plane": plane}


def build(obj: dict, camera: dict, *, base_dir: str = ".", surfaces=None) -> list[Part]:
    """Meshes of one ``[[objects]]`` entry (already checked by :mod:`colorshift.sim.scene.spec`);
    ``surfaces``: ``{name: (n, 3) world vertices}`` of the objects built before it (for ``on``)."""
    from colorshift.sim.scene.shapes import SCHEMAS

    rng = np.random.Generator(np.random.PCG64(obj["seed"]))
    anchor = obj.get("anchor_m")
    shift = np.zeros(3)
    if anchor is not None:
        # Built for the camera the object was written for, then moved with the actual one.
        shift = np.array([0.0, camera["range_m"] - anchor[0], -(camera["depth_m"] - anchor[1])])
        camera = {**camera, "range_m": float(anchor[0]), "depth_m": float(anchor[1])}
    if obj["kind"] == "mesh":
        parts = user_mesh(obj, camera, rng, base_dir=base_dir)
    elif obj["kind"] in SCHEMAS:
        surface = None
        if obj.get("on"):
            if not surfaces or obj["on"] not in surfaces:
                raise InputError(f"{obj['kind']}: on = {obj['on']!r} names no earlier object; objects before it: "
                                 + (", ".join(repr(n) for n in surfaces) if surfaces else "none"))
            surface = np.asarray(surfaces[obj["on"]]) - shift     # into the frame the field is built in
        parts = reef(obj, camera, rng, surface=surface)
    else:
        parts = BUILDERS[obj["kind"]](obj, camera, rng)
    if anchor is not None:
        parts = [Part(trimesh.Trimesh(np.asarray(p.mesh.vertices) + shift, np.asarray(p.mesh.faces), process=False),
                      p.material) for p in parts]
    for p in parts:
        if not np.all(np.isfinite(p.mesh.vertices)):
            raise InputError(f"{obj['kind']}: geometry has non-finite vertices")
    return parts
