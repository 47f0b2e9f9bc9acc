"""Rock with fractal relief, rubble, and sand ripples (a height field).

Rock relief is multi-octave noise (fractional Brownian surfaces, the usual model of natural
rock and terrain roughness: B. B. Mandelbrot, *The Fractal Geometry of Nature*, 1982); ripples
are the asymmetric wave ripples of a sandy bed (steeper lee side), wavelength and height keys.
"""

from __future__ import annotations

import numpy as np
import trimesh

from colorshift.errors import InputError
from colorshift.sim.scene.shapes.base import (clamp_base, fractal_noise_2d, fractal_noise_3d, icosphere_for_budget,
                                              merge, outward, star_solid)


def _rock(rng, *, radius_m, height_ratio, roughness, octaves, sphere, embed=0.3):
    """One fractal rock of mean radius ``radius_m`` with its lower ``embed`` fraction below z = 0,
    cut flat there (the part under the sea bed)."""
    elong = np.exp(rng.normal(scale=0.2, size=2))
    noise_rng = np.random.Generator(np.random.PCG64(rng.integers(2**63)))

    def radius(dirs):
        shape = 1.0 / np.sqrt((dirs[:, 0] / elong[0]) ** 2 + (dirs[:, 1] / elong[1]) ** 2 + dirs[:, 2] ** 2)
        rough = fractal_noise_3d(noise_rng, dirs * radius_m, wavelength_m=1.2 * radius_m, octaves=octaves, gain=0.5)
        return radius_m * shape * (1 + roughness * rough)

    mesh = star_solid(sphere=sphere, radius=radius, squash=height_ratio)
    h = radius_m * height_ratio                # half-height: the rock spans about [-h, h]
    mesh.vertices[:, 2] += h * (1 - 2 * embed)  # ``embed`` of its height below the bed at z = 0
    return outward(clamp_base(mesh, -embed * h))


def rock(obj: dict, rng):
    sphere = icosphere_for_budget(obj["max_faces"], kind="fractal-rock")
    return _rock(rng, radius_m=obj["radius_m"], height_ratio=obj["height_ratio"], roughness=obj["roughness"],
                 octaves=obj["octaves"], sphere=sphere)


def rubble(obj: dict, rng):
    """``count`` small fractal rocks scattered over ``area_m`` without overlapping (rejection
    sampling of their footprints; those that find no room after 50 tries are left out)."""
    n = obj["count"]
    sphere = icosphere_for_budget(obj["max_faces"], kind="rubble", pieces=n, max_subdivisions=3)
    lo, hi = obj["radius_range_m"]
    if not 0 < lo <= hi:
        raise InputError(f"rubble: radius_range_m = {[lo, hi]!r} must be [smallest, largest] radius, "
                         "0 < smallest <= largest")
    sx, sy = obj["area_m"]
    placed: list[tuple[float, float, float]] = []
    pieces = []
    for _ in range(n):
        r = float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
        for _try in range(50):
            x, y = rng.uniform(-sx / 2, sx / 2), rng.uniform(-sy / 2, sy / 2)
            if all(np.hypot(x - px, y - py) > 1.3 * (r + pr) for px, py, pr in placed):
                break
        else:
            continue
        placed.append((x, y, r))
        piece = _rock(rng, radius_m=r, height_ratio=rng.uniform(0.45, 0.8), roughness=obj["roughness"],
                      octaves=3, sphere=sphere)
        yaw = trimesh.transformations.rotation_matrix(rng.uniform(0, 2 * np.pi), [0, 0, 1])[:3, :3]
        v = np.asarray(piece.vertices) @ yaw.T + np.array([x, y, 0.0])
        pieces.append(trimesh.Trimesh(v, np.array(piece.faces), process=False))
    return merge(pieces)


def ripples(obj: dict, rng) -> trimesh.Trimesh:
    """A sea bed height field: asymmetric ripples (crests along x, wavelength and height keys)
    whose crest lines wander, on multi-octave relief, tilted by ``slope_deg`` (deeper further away);
    an open surface (not a solid), ``size_m`` in x and y from ``center_m``."""
    sx, sy = obj["size_m"]
    faces_per_cell = 2
    cells = obj["max_faces"] // faces_per_cell
    # Cells as square as the extent allows, at least 2 x 2 vertices.
    nx = max(1, int(np.sqrt(cells * sx / sy)))
    ny = max(1, cells // nx)
    xs = np.linspace(-sx / 2, sx / 2, nx + 1) + obj["center_m"][0]
    ys = np.linspace(-sy / 2, sy / 2, ny + 1) + obj["center_m"][1]
    X, Y = np.meshgrid(xs, ys, indexing="xy")
    lam, amp = obj["ripple_wavelength_m"], obj["ripple_height_m"]
    wander = fractal_noise_2d(rng, X, Y, wavelength_m=8 * lam, octaves=2)
    phase = 2 * np.pi * Y / lam + 1.2 * wander
    # Asymmetric profile: a sine with its second harmonic (steeper lee side), zero mean.
    profile = (np.sin(phase) + 0.25 * np.sin(2 * phase + np.pi / 2)) / 1.1
    relief = obj["relief_m"] * fractal_noise_2d(rng, X, Y, wavelength_m=3.0, octaves=obj["octaves"], gain=0.5)
    slope = np.tan(np.radians(obj["slope_deg"]))
    Z = -obj["depth_m"] - slope * (Y - obj["center_m"][1]) + amp * profile + relief
    v = np.stack([X, Y, Z], -1).reshape(-1, 3)
    idx = np.arange(v.shape[0]).reshape(ny + 1, nx + 1)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, 1:], idx[1:, :-1]
    f = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    mesh = trimesh.Trimesh(v, f, process=False)
    if np.mean(mesh.face_normals[:, 2]) < 0:
        mesh.invert()
    return mesh
