"""Coral generators: massive (knobby domes), branching, plate/table and encrusting coral.

Shapes after the growth forms of reef-building corals (massive, branching, tabular/plate,
encrusting: e.g. J. E. N. Veron, *Corals of the World*, 2000); proportions are keys, not data.
Each returns one closed mesh in a local frame growing along +z from its base at the origin (the
caller places it, :func:`colorshift.sim.scene.shapes.base.place`); see
:mod:`colorshift.sim.scene.shapes.base` for why every mesh is watertight.
"""

from __future__ import annotations

import numpy as np

from colorshift.errors import InputError
from colorshift.sim.scene.shapes.base import (clamp_base, fractal_noise_2d, fractal_noise_3d, icosphere_for_budget,
                                              merge, outward, star_solid, tube)


def massive(obj: dict, rng):
    """A dome (brain / boulder coral): a star-shaped solid of mean radius ``radius_m`` whose surface
    carries ``knobs`` Gaussian knobs and fractal relief, squashed to ``height_ratio`` and cut flat
    at its foot."""
    sphere = icosphere_for_budget(obj["max_faces"], kind="massive-coral")
    R = obj["radius_m"]
    centres = rng.normal(size=(obj["knobs"], 3))
    centres /= np.linalg.norm(centres, axis=1, keepdims=True)
    centres[:, 2] = np.abs(centres[:, 2])           # knobs on the upper part
    heights = rng.uniform(0.5, 1.0, obj["knobs"])
    width = obj["knob_width"]
    noise_rng = np.random.Generator(np.random.PCG64(rng.integers(2**63)))

    def radius(dirs):
        knob = (heights[None, :] * np.exp((dirs @ centres.T - 1) / width ** 2)).sum(axis=1) if len(centres) else 0
        rough = fractal_noise_3d(noise_rng, dirs * R, wavelength_m=0.6 * R, octaves=obj["octaves"], gain=0.55)
        return R * (1 + obj["knob_height"] * np.minimum(knob, 1.5) + obj["roughness"] * rough)

    mesh = star_solid(sphere=sphere, radius=radius, squash=obj["height_ratio"])
    mesh.vertices[:, 2] += 0.25 * R * obj["height_ratio"]     # a quarter of the dome below its foot
    return outward(clamp_base(mesh, 0.0))


def _branch_paths(obj: dict, rng):
    """Branch polylines and radii by recursive splitting (an L-system-like rule): each branch bends
    a little per segment, and at ``levels`` - 1 levels spawns ``children`` branches at random points
    of its outer half, turned ``spread_deg`` from it and pulled towards the vertical."""
    seg = 6
    out = []
    up = np.array([0.0, 0.0, 1.0])

    def grow(start, direction, length, radius, level):
        pts = [start]
        d = direction / np.linalg.norm(direction)
        for _ in range(seg):
            d = d + rng.normal(scale=0.12, size=3)
            d = d / np.linalg.norm(d)
            pts.append(pts[-1] + d * length / seg)
        pts = np.array(pts)
        frac = np.linspace(0.0, 1.0, seg + 1)
        radii = radius * (1.0 - 0.3 * frac)
        out.append((pts, radii))
        if level + 1 >= obj["levels"]:
            return
        for _ in range(obj["children"]):
            k = int(rng.integers(seg // 2, seg + 1))
            axis = np.cross(d, rng.normal(size=3))
            axis /= np.linalg.norm(axis)
            ang = np.radians(obj["spread_deg"]) * rng.uniform(0.7, 1.3)
            tangent = pts[min(k, seg)] - pts[max(k - 1, 0)]
            tangent /= np.linalg.norm(tangent)
            new = tangent * np.cos(ang) + np.cross(axis, tangent) * np.sin(ang)
            new = new + 0.35 * up
            grow(pts[k], new, length * 0.7, radii[k] * 0.9, level + 1)

    grow(np.zeros(3), up, obj["height_m"] / 1.8, obj["branch_radius_m"], 0)
    return out, seg


def branching(obj: dict, rng):
    """Branching coral (Acropora / Pocillopora-like): every branch a closed tapered tube with
    rounded ends (:func:`colorshift.sim.scene.shapes.base.tube`), the tubes overlapping where a
    branch leaves its parent (module docstring of :mod:`colorshift.sim.scene.shapes.base`)."""
    paths, seg = _branch_paths(obj, rng)
    per_section = 2 * seg + 2            # faces per section of one tube: its sides and its caps
    sections = obj["max_faces"] // (len(paths) * per_section)
    if sections < 5:
        raise InputError(f"branching-coral: max_faces = {obj['max_faces']} is too small for {len(paths)} branches "
                         f"(levels = {obj['levels']}, children = {obj['children']}); it needs at least "
                         f"{5 * len(paths) * per_section}")
    sections = int(min(sections, 24))
    return merge(tube(p, r, sections=sections) for p, r in paths)


#: Faces of the plate coral's stalk: a 4-ring, 16-section tube with its two caps.
STALK_FACES = 3 * 2 * 16 + 2 * 16


def plate(obj: dict, rng):
    """Plate / table coral: a thin, slightly cupped disc with a wavy, fractal rim (a squashed
    star-shaped solid, sheared vertically) on a short stalk (a tube)."""
    R, t = obj["radius_m"], obj["thickness_m"]
    if obj["max_faces"] < 20 + STALK_FACES:
        raise InputError(f"plate-coral: max_faces = {obj['max_faces']} is too small; it needs at least "
                         f"{20 + STALK_FACES} (a stalk of {STALK_FACES} and a plate of 20)")
    sphere = icosphere_for_budget(obj["max_faces"] - STALK_FACES, kind="plate-coral")
    lobes = rng.uniform(0, 2 * np.pi, 3)
    noise_rng = np.random.Generator(np.random.PCG64(rng.integers(2**63)))

    def radius(dirs):
        az = np.arctan2(dirs[:, 1], dirs[:, 0])
        wave = sum(np.cos((k + 3) * az + lobes[k]) / (k + 1) for k in range(3))
        rim = fractal_noise_3d(noise_rng, dirs * R, wavelength_m=0.5 * R, octaves=obj["octaves"])
        return R * (1 + obj["waviness"] * wave / 1.8 + 0.04 * rim)

    disc = star_solid(sphere=sphere, radius=radius, squash=t / (2 * R))
    v = np.array(disc.vertices)
    rho = np.hypot(v[:, 0], v[:, 1]) / R
    lift = obj["stalk_height_m"] + obj["cup"] * R * rho ** 2
    lift += 0.3 * t * fractal_noise_2d(noise_rng, v[:, 0], v[:, 1], wavelength_m=0.4 * R, octaves=3)
    v[:, 2] += lift
    disc = outward(type(disc)(v, np.array(disc.faces), process=False))
    h = obj["stalk_height_m"] + t / 2
    z = np.linspace(-0.01, h, 4)
    stalk = tube(np.stack([np.zeros(4), np.zeros(4), z], -1), np.full(4, obj["stalk_radius_m"]), sections=16,
                 cap_m=1e-3)
    return merge([stalk, disc])


def encrusting(obj: dict, rng):
    """Encrusting coral (or a crust of coralline algae): a thin lumpy layer of ``thickness_m`` on a
    flat host (its base plane is z = 0, sunk 2 mm into the host), with an irregular outline of
    mean radius ``radius_m``. It conforms to a plane, not to curved hosts."""
    R, t = obj["radius_m"], obj["thickness_m"]
    sphere = icosphere_for_budget(obj["max_faces"], kind="encrusting-coral")
    noise_rng = np.random.Generator(np.random.PCG64(rng.integers(2**63)))

    def radius(dirs):
        outline = fractal_noise_3d(noise_rng, np.c_[dirs[:, :2], np.zeros(len(dirs))] * R,
                                   wavelength_m=0.8 * R, octaves=3)
        return R * (1 + 0.25 * outline)

    layer = star_solid(sphere=sphere, radius=radius, squash=t / R)
    v = np.array(layer.vertices)
    lumps = fractal_noise_2d(noise_rng, v[:, 0], v[:, 1], wavelength_m=obj["lump_m"], octaves=obj["octaves"])
    top = v[:, 2] > 0
    v[top, 2] *= np.maximum(0.2, 1 + 0.5 * lumps[top])   # > 0: a bijection of the upper half
    layer = type(layer)(v, np.array(layer.faces), process=False)
    return outward(clamp_base(layer, -0.002))
