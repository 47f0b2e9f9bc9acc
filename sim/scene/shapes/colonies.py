"""A field of coral colonies: many small colonies of several growth forms, set down on a surface.

A reef face or bed is covered by colonies of every size, most of them small. How much of it is
covered varies: coral cover on 390 Indo-Pacific reefs surveyed in 2003 averaged 22.1 %, and 7 of
them exceeded 60 % (J. F. Bruno and E. R. Selig, 'Regional decline of coral cover in the
Indo-Pacific', PLoS ONE 2(8), e711 (2007), DOI 10.1371/journal.pone.0000711). :func:`colonies` scatters ``count`` of them without overlap
over a rectangle ``area_m`` (the plane z = 0 of the local frame, placed like every solid by
``base_m``, ``tilt_deg``, ``yaw_deg``; tilt 90 is a wall facing the camera).

* **Sizes.** Diameters are log-normal, the shape colony size-frequency distributions of
  coral populations take (P. Bak and E. H. Meesters, 'Coral population structure: the hidden
  information of colony size-frequency distributions', Mar. Ecol. Prog. Ser. 162, 301-306 (1998),
  DOI 10.3354/meps162301): ln d ~ N(ln ``median_diameter_m``, ``diameter_sigma``), redrawn
  outside ``diameter_range_m``. The median and spread are scene choices, not fitted data.
* **Forms.** Each colony is one of ``kinds`` (massive, encrusting or plate coral, chosen
  uniformly), built by its own generator with its default proportions and scaled to its
  diameter, turned by a random yaw. Placement is largest first; a colony that finds no room
  after 50 tries is left out.
* **On a surface.** With ``on`` naming an earlier object, each colony is moved along its growth
  direction until its foot rests on the highest point of that object's vertices under the
  central half of its footprint (so a colony never sinks into relief taller than itself; its
  rim may overhang lower ground, as massive and plate corals do). A colony with none of the
  surface under it is left out rather than left floating.

Every colony is a closed mesh; ``max_faces`` is shared among them in proportion to their areas
(at least :data:`MIN_COLONY_FACES` each). The field is a watertight set of pieces, deterministic
by ``seed``. With ``mix_pattern = "whole"`` each colony
takes one material of ``material_mix`` (colonies are one species, one colour).
"""

from __future__ import annotations

import numpy as np
import trimesh

from colorshift.errors import InputError
from colorshift.sim.scene.shapes.base import place, placement_rotation

#: The growth forms a field may hold (their generators take a radius and nothing else required).
KINDS = ("massive-coral", "encrusting-coral", "plate-coral")
#: Triangles every colony gets at least (an icosphere of 2 subdivisions, or a plate's stalk and disc);
#: the rest of max_faces is shared in proportion to the colonies' areas.
MIN_COLONY_FACES = 400
_TRIES = 50


def _diameters(rng, obj: dict) -> np.ndarray:
    lo, hi = obj["diameter_range_m"]
    if not 0 < lo <= hi:
        raise InputError(f"colonies: diameter_range_m = {[lo, hi]!r} must be [smallest, largest] diameter, "
                         "0 < smallest <= largest")
    median = obj["median_diameter_m"]
    out = np.empty(obj["count"])
    for i in range(len(out)):
        for _ in range(100):
            d = median * np.exp(obj["diameter_sigma"] * rng.normal())
            if lo <= d <= hi:
                break
        out[i] = np.clip(d, lo, hi)
    return np.sort(out)[::-1]


def _colony(kind: str, diameter_m: float, max_faces: int, rng) -> trimesh.Trimesh:
    """One colony in the field's local frame at the origin, growing along +z."""
    from colorshift.sim.scene.shapes import build_local, default_keys

    obj = default_keys(kind)
    obj["max_faces"] = max_faces
    try:
        mesh = build_local(kind, obj, rng)
    except InputError as exc:
        raise InputError(f"colonies: {exc} (max_faces is shared by the count colonies)") from None
    scale = 0.5 * diameter_m / obj["radius_m"]
    yaw = trimesh.transformations.rotation_matrix(rng.uniform(0, 2 * np.pi), [0, 0, 1])[:3, :3]
    return trimesh.Trimesh(scale * np.asarray(mesh.vertices) @ yaw.T, np.asarray(mesh.faces), process=False)


def colonies(obj: dict, rng, *, surface: np.ndarray | None = None) -> list[trimesh.Trimesh]:
    """The colonies of ``obj`` (keys in :data:`colorshift.sim.scene.shapes.SCHEMAS`), one closed
    mesh each, in world coordinates; ``surface``: the (n, 3) vertices of the object named by
    ``on`` (module docstring)."""
    kinds = obj["kinds"]
    bad = [k for k in kinds if k not in KINDS]
    if not kinds or bad:
        raise InputError(f"colonies: kinds = {kinds!r} must list growth forms among {', '.join(KINDS)}")
    n = obj["count"]
    if obj["max_faces"] < n * MIN_COLONY_FACES:
        raise InputError(f"colonies: max_faces = {obj['max_faces']} is too small for count = {n}; it needs at least "
                         f"{MIN_COLONY_FACES} per colony ({n * MIN_COLONY_FACES})")
    sx, sy = obj["area_m"]
    if not (sx > 0 and sy > 0):
        raise InputError(f"colonies: area_m = {[sx, sy]!r} must be two positive extents, m")
    centres, radii = np.empty((n, 2)), np.empty(n)       # of the colonies placed so far (the first len(local))
    local = []
    diameters = _diameters(rng, obj)
    budgets = MIN_COLONY_FACES + ((obj["max_faces"] - n * MIN_COLONY_FACES) * diameters**2
                                  / np.sum(diameters**2)).astype(int)
    for d, budget in zip(diameters, budgets):
        r = 0.5 * d
        k = len(local)
        for _ in range(_TRIES):
            x, y = rng.uniform(-sx / 2, sx / 2), rng.uniform(-sy / 2, sy / 2)
            if np.all(np.hypot(centres[:k, 0] - x, centres[:k, 1] - y) > radii[:k] + r):
                break
        else:
            continue
        centres[k], radii[k] = (x, y), r
        kind = kinds[int(rng.integers(len(kinds)))]
        local.append(_colony(kind, d, int(budget), rng))
    rot = placement_rotation(obj["tilt_deg"], obj["yaw_deg"])
    x0, y0, depth = obj["base_m"]
    origin = np.array([x0, y0, -depth], dtype=float)
    growth = rot[:, 2]
    pieces = []
    if surface is not None:
        from scipy.spatial import cKDTree

        rel = np.asarray(surface, dtype=float) - origin
        tree = cKDTree(np.stack([rel @ rot[:, 0], rel @ rot[:, 1]], -1))
        height = rel @ growth
    for (x, y), r, mesh in zip(centres, radii, local):
        lift = 0.0
        if surface is not None:
            # The central half of the footprint, or (on a mesh coarser than the colony) the whole.
            under = tree.query_ball_point([x, y], 0.5 * r) or tree.query_ball_point([x, y], r)
            if not under:
                continue            # no surface under it: left out rather than floating
            lift = float(height[under].max())
        pieces.append(place(trimesh.Trimesh(np.asarray(mesh.vertices) + [x, y, lift], np.asarray(mesh.faces),
                                            process=False),
                            base_m=obj["base_m"], tilt_deg=obj["tilt_deg"], yaw_deg=obj["yaw_deg"]))
    if not pieces:
        raise InputError("colonies: no colony could be placed (none found room, or none lies over the surface "
                         "named by on): widen area_m or move base_m")
    return pieces
