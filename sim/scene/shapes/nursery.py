"""A coral nursery tree: a mid-water frame of pipes with coral fragments hung from it on lines.

Reef restoration grows coral fragments in mid-water nurseries before planting them out. In the
*coral tree* design a vertical pipe trunk, held up by a buoy and anchored to the bed, carries
horizontal arms at several levels, and fragments of branching coral (Acropora) hang from the arms
on monofilament lines (K. Nedimyer, K. Gaines and S. Roach, 'Coral Tree Nursery: an innovative
approach to growing corals in an ocean-based field nursery', AACL Bioflux 4(4), 442-446 (2011);
no DOI). Trees, and the biofouling that gathers on them between cleanings, are compared with
other nursery structures by P. Maneval, C. A. Jacoby, H. E. Harris et al., 'Genotype,
nursery design, and depth influence the growth of Acropora cervicornis fragments', Front. Mar.
Sci. 8, 670474 (2021), DOI 10.3389/fmars.2021.670474. It is the object a diver meets in open
water with nothing behind it: thin structure at every scale from the trunk to the lines, over
the blue.

:func:`nursery_tree` builds one, growing along +z from ``base_m`` (placed like every solid by
``base_m``, ``tilt_deg``, ``yaw_deg``):

* the **trunk**, a tube of ``trunk_radius_m`` and length ``height_m``;
* ``arms`` **arms** of ``arm_length_m`` through the trunk, evenly spaced between 15 % and 90 % of
  its height, each turned by a random yaw (so that some reach towards the camera and away);
* ``fragments_per_arm`` **lines** hanging from each arm at even spacing, each
  ``line_length_range_m`` long (uniform), with a **fragment** of branching coral
  (:func:`colorshift.sim.scene.shapes.coral.branching`, 4 levels) hanging from its end, growing
  downwards within 30 degrees of the vertical, its height drawn uniformly from
  ``fragment_height_range_m`` and its trunk radius a thirtieth of that (branches about 1 cm across).

The proportions are scene choices, not measured data. The trunk and arms take the object's
``material`` (and ``material_mix``: fouling on the pipes), the lines ``line_material``, and each
fragment one of ``fragment_materials`` (uniformly). Every piece is a closed mesh; pieces overlap
where they join, as the branches of a branching coral do (:mod:`.base`). The fragments share what
``max_faces`` leaves after the frame and the lines. Deterministic by ``seed``.
"""

from __future__ import annotations

import numpy as np
import trimesh

from colorshift.errors import InputError
from colorshift.sim.scene.shapes.base import place, tube

#: Sections around the trunk, an arm or a line (a line of 1.5 mm is a few pixels wide at most).
PIPE_SECTIONS, LINE_SECTIONS = 16, 6
#: A fragment's growth: levels and children of its branching (15 branches).
FRAGMENT_LEVELS, FRAGMENT_CHILDREN = 4, 2
#: Triangles a fragment needs at least (branching coral's five sections per branch).
MIN_FRAGMENT_FACES = 5 * (2 ** FRAGMENT_LEVELS - 1) * 14


def _faces(sections: int) -> int:
    """Faces of a two-ring closed tube of ``sections`` (its side and its two caps)."""
    return 2 * sections + 2 * sections


def _straight(a, b, radius: float, sections: int) -> trimesh.Trimesh:
    return tube(np.stack([a, b]), np.full(2, radius), sections=sections)


def _fragment(height_m: float, max_faces: int, rng) -> trimesh.Trimesh:
    from colorshift.sim.scene.shapes import build_local, default_keys

    obj = default_keys("branching-coral")
    obj.update(height_m=height_m, branch_radius_m=height_m / 30, levels=FRAGMENT_LEVELS,
               children=FRAGMENT_CHILDREN, max_faces=max_faces)
    return build_local("branching-coral", obj, rng)


def nursery_tree(obj: dict, rng) -> list[tuple[trimesh.Trimesh, str | None]]:
    """The pieces of one tree in world coordinates, each with its material (None: the object's
    ``material``), keys in :data:`colorshift.sim.scene.shapes.SCHEMAS` (module docstring)."""
    h, arms, per_arm = obj["height_m"], obj["arms"], obj["fragments_per_arm"]
    lo_line, hi_line = obj["line_length_range_m"]
    lo_frag, hi_frag = obj["fragment_height_range_m"]
    if not 0 < lo_line <= hi_line:
        raise InputError(f"nursery-tree: line_length_range_m = {[lo_line, hi_line]!r} must be [shortest, longest], "
                         "0 < shortest <= longest, m")
    if not 0 < lo_frag <= hi_frag:
        raise InputError(f"nursery-tree: fragment_height_range_m = {[lo_frag, hi_frag]!r} must be [smallest, "
                         "largest], 0 < smallest <= largest, m")
    if not obj["fragment_materials"]:
        raise InputError("nursery-tree: fragment_materials must name at least one material")
    count = arms * per_arm
    frame_faces = _faces(PIPE_SECTIONS) * (1 + arms) + _faces(LINE_SECTIONS) * count
    share = (obj["max_faces"] - frame_faces) // count
    if share < MIN_FRAGMENT_FACES:
        raise InputError(f"nursery-tree: max_faces = {obj['max_faces']} is too small for {arms} arms of "
                         f"{per_arm} fragments; it needs at least {frame_faces + count * MIN_FRAGMENT_FACES}")
    local: list[tuple[trimesh.Trimesh, str | None]] = [
        (_straight([0.0, 0.0, 0.0], [0.0, 0.0, h], obj["trunk_radius_m"], PIPE_SECTIONS), None)]
    half = obj["arm_length_m"] / 2
    for z in np.linspace(0.15 * h, 0.9 * h, arms):
        yaw = rng.uniform(0.0, np.pi)
        along = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        local.append((_straight(-half * along + [0, 0, z], half * along + [0, 0, z], obj["arm_radius_m"],
                                PIPE_SECTIONS), None))
        for t in np.linspace(-0.9, 0.9, per_arm):
            top = t * half * along + [0.0, 0.0, z]
            length = rng.uniform(lo_line, hi_line)
            end = top - [0.0, 0.0, length]
            local.append((_straight(top, end, obj["line_radius_m"], LINE_SECTIONS), obj["line_material"]))
            frag = _fragment(rng.uniform(lo_frag, hi_frag), int(share), rng)
            # Hung from the line's end, growing downwards within 30 degrees of the vertical.
            frag = place(frag, base_m=[end[0], end[1], -end[2]], tilt_deg=180.0 + rng.uniform(-30.0, 30.0),
                         yaw_deg=rng.uniform(0.0, 360.0))
            mats = obj["fragment_materials"]
            local.append((frag, mats[int(rng.integers(len(mats)))]))
    # Into the world: the foot (the local origin) to base_m, tilted and yawed.
    return [(place(mesh, base_m=obj["base_m"], tilt_deg=obj["tilt_deg"], yaw_deg=obj["yaw_deg"]), material)
            for mesh, material in local]
