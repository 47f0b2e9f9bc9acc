"""Procedural, seeded reef geometry: the object kinds of :data:`SCHEMAS` (keys in scenes/README.md).

=================== ==========================================================================
kind                what (module)
=================== ==========================================================================
massive-coral       knobby dome with fractal relief, flat foot (:mod:`.coral`)
branching-coral     recursive tapered branches, each a closed tube (:mod:`.coral`)
plate-coral         thin cupped plate with a wavy rim on a stalk (table coral) (:mod:`.coral`)
encrusting-coral    thin lumpy crust on a flat host (:mod:`.coral`)
fractal-rock        rock with multi-octave relief, partly buried (:mod:`.terrain`)
rubble              many small fractal rocks scattered without overlap (:mod:`.terrain`)
ripples             sand ripples on fractal relief, a height field (:mod:`.terrain`)
colonies            a field of small massive, encrusting and plate colonies, log-normal sizes,
                    optionally set down on an earlier object's surface (:mod:`.colonies`)
nursery-tree        a mid-water coral nursery: a pipe trunk and arms with branching coral
                    fragments hung on lines, each piece its own material (:mod:`.nursery`)
=================== ==========================================================================

Every kind is deterministic by ``seed`` (the same seed gives the same vertices, bit for bit), its
face count is at most ``max_faces`` (the detail key: the generator picks the finest mesh that
fits, or refuses a budget too small for it), and every solid is a closed (watertight) mesh
(:mod:`colorshift.sim.scene.shapes.base`); ``ripples`` is an open height field. Solids are built
growing along +z from their base and placed by ``base_m``, ``tilt_deg`` and ``yaw_deg``.
"""

from __future__ import annotations

from colorshift.limits import POINT_DEPTH_M
from colorshift.sim.scene.keys import REQUIRED, Key
from colorshift.sim.scene.shapes import colonies, coral, nursery, terrain
from colorshift.sim.scene.shapes.base import place

MAX_FACES = 4_000_000


def _faces(default: int) -> Key:
    return Key("int", default, "Detail: the most triangles the mesh may have (the generator uses the finest "
               "mesh that fits).", 20, MAX_FACES)


_PLACED = {
    "base_m": Key("vec3", REQUIRED, "Where the base centre sits: [x, y, depth], m.", required=True),
    "tilt_deg": Key("float", 0.0, "Growth direction: 0 grows upwards (on a sea bed), 90 towards the camera "
                    "(out of a wall that faces it), degrees.", -180.0, 180.0),
    "yaw_deg": Key("float", 0.0, "Rotation about the vertical, degrees.", -360.0, 360.0),
}
_OCTAVES = Key("int", 4, "Octaves of the fractal relief (each half the wavelength and amplitude of the last).", 1, 8)

SCHEMAS: dict[str, dict[str, Key]] = {
    "massive-coral": {
        **_PLACED,
        "radius_m": Key("float", 0.3, "Mean radius of the dome, m.", 0.01, 20.0),
        "height_ratio": Key("float", 0.8, "Height / width of the dome.", 0.1, 2.0),
        "knobs": Key("int", 40, "Number of knobs on the surface.", 0, 2000),
        "knob_height": Key("float", 0.08, "Knob height relative to the radius.", 0.0, 0.5),
        "knob_width": Key("float", 0.15, "Knob width (angular, radians).", 0.02, 1.0),
        "roughness": Key("float", 0.03, "RMS fractal relief relative to the radius.", 0.0, 0.3),
        "octaves": _OCTAVES,
        "max_faces": _faces(20480),
    },
    "branching-coral": {
        **_PLACED,
        "height_m": Key("float", 0.35, "Approximate height of the colony, m.", 0.02, 10.0),
        "branch_radius_m": Key("float", 0.02, "Radius of the trunk at its base, m.", 0.001, 1.0),
        "levels": Key("int", 4, "Levels of branching (1: a single branch).", 1, 6),
        "children": Key("int", 2, "Branches each branch spawns.", 1, 4),
        "spread_deg": Key("float", 35.0, "Angle between a branch and its parent, degrees.", 0.0, 90.0),
        "max_faces": _faces(30000),
    },
    "plate-coral": {
        **_PLACED,
        "radius_m": Key("float", 0.35, "Mean radius of the plate, m.", 0.02, 20.0),
        "thickness_m": Key("float", 0.03, "Thickness of the plate, m.", 0.002, 2.0),
        "stalk_height_m": Key("float", 0.12, "Height of the plate's underside above the base, m.", 0.0, 10.0),
        "stalk_radius_m": Key("float", 0.04, "Radius of the stalk, m.", 0.002, 2.0),
        "cup": Key("float", 0.15, "Rise of the rim above the centre, relative to the radius.", -0.5, 1.0),
        "waviness": Key("float", 0.12, "Relative amplitude of the rim's lobes.", 0.0, 0.5),
        "octaves": _OCTAVES,
        "max_faces": _faces(20480),
    },
    "encrusting-coral": {
        **_PLACED,
        "radius_m": Key("float", 0.25, "Mean radius of the crust's outline, m.", 0.01, 20.0),
        "thickness_m": Key("float", 0.02, "Mean thickness, m.", 0.001, 1.0),
        "lump_m": Key("float", 0.05, "Wavelength of the lumps, m.", 0.002, 10.0),
        "octaves": _OCTAVES,
        "max_faces": _faces(5120),
    },
    "fractal-rock": {
        **_PLACED,
        "radius_m": Key("float", 0.4, "Mean radius, m.", 0.01, 50.0),
        "height_ratio": Key("float", 0.6, "Height / width.", 0.1, 2.0),
        "roughness": Key("float", 0.15, "RMS fractal relief relative to the radius.", 0.0, 0.5),
        "octaves": Key("int", 5, _OCTAVES.doc, 1, 8),
        "max_faces": _faces(20480),
    },
    "rubble": {
        "center_m": Key("vec2", REQUIRED, "Centre [x, y] of the rubble field, m.", required=True),
        "depth_m": Key("float", REQUIRED, "Depth of the sea bed under it, m.", POINT_DEPTH_M[0], POINT_DEPTH_M[1],
                       required=True),
        "area_m": Key("vec2", [2.0, 2.0], "Extent [x, y] of the field, m."),
        "count": Key("int", 40, "Number of pieces (fewer where they do not fit without overlapping).", 1, 5000),
        "radius_range_m": Key("vec2", [0.03, 0.12], "Smallest and largest piece radius, m (log-uniform)."),
        "roughness": Key("float", 0.2, "RMS fractal relief of a piece relative to its radius.", 0.0, 0.5),
        "max_faces": _faces(40960),
    },
    "ripples": {
        "depth_m": Key("float", REQUIRED, "Depth of the mean sea bed at center_m, m.", POINT_DEPTH_M[0],
                       POINT_DEPTH_M[1], required=True),
        "center_m": Key("vec2", [0.0, 4.5], "Centre [x, y] of the patch, m."),
        "size_m": Key("vec2", [10.0, 10.0], "Extent [x, y], m."),
        "ripple_wavelength_m": Key("float", 0.15, "Ripple wavelength (crest to crest), m.", 0.01, 100.0),
        "ripple_height_m": Key("float", 0.015, "Ripple amplitude, m.", 0.0, 10.0),
        "relief_m": Key("float", 0.04, "RMS of the fractal relief under the ripples, m.", 0.0, 10.0),
        "octaves": _OCTAVES,
        "slope_deg": Key("float", 0.0, "Slope of the bed, degrees (positive: deeper further away).", -60.0, 60.0),
        "max_faces": _faces(250000),
    },
    "colonies": {
        **_PLACED,
        "area_m": Key("vec2", [2.0, 2.0], "Extent of the field in its plane ([x, y] before tilt and yaw; on a "
                      "wall, tilt_deg = 90: [width, height]), m."),
        "count": Key("int", 40, "Number of colonies (fewer where they do not fit without overlapping).", 1, 5000),
        "median_diameter_m": Key("float", 0.15, "Median colony diameter (log-normal sizes), m.", 0.002, 20.0),
        "diameter_sigma": Key("float", 0.6, "Standard deviation of ln(diameter).", 0.0, 3.0),
        "diameter_range_m": Key("vec2", [0.03, 0.8], "Smallest and largest diameter, m (sizes outside are "
                                "redrawn)."),
        "kinds": Key("list", list(colonies.KINDS), "Growth forms to draw from (uniformly): "
                     + ", ".join(colonies.KINDS) + "."),
        "on": Key("str", "", "Name of an earlier object whose surface the colonies sit on (each moved along its "
                  "growth direction onto it; those with no surface under them are left out). Empty: on the "
                  "plane of base_m."),
        "max_faces": _faces(100000),
    },
    "nursery-tree": {
        **_PLACED,
        "height_m": Key("float", 3.0, "Length of the trunk from its foot (base_m) upwards, m.", 0.2, 30.0),
        "trunk_radius_m": Key("float", 0.025, "Radius of the trunk pipe, m.", 0.002, 0.5),
        "arms": Key("int", 5, "Number of arms (levels), evenly spaced from 15 % to 90 % of the trunk's height.",
                    1, 20),
        "arm_length_m": Key("float", 1.6, "Length of an arm, end to end through the trunk, m.", 0.05, 20.0),
        "arm_radius_m": Key("float", 0.012, "Radius of an arm's pipe, m.", 0.001, 0.5),
        "fragments_per_arm": Key("int", 10, "Coral fragments hung from each arm, evenly spaced.", 1, 100),
        "fragment_height_range_m": Key("vec2", [0.15, 0.3], "Smallest and largest fragment height, m (uniform)."),
        "fragment_materials": Key("list", ["coral-acropora-pulchra", "coral-acropora-muricata",
                                           "coral-acropora-dark"],
                                  "Materials the fragments take, one each, drawn uniformly (names as for "
                                  "material)."),
        "line_length_range_m": Key("vec2", [0.08, 0.16], "Shortest and longest line from an arm to its fragment, "
                                   "m (uniform)."),
        "line_radius_m": Key("float", 0.0015, "Radius of the lines, m.", 0.0002, 0.05),
        "line_material": Key("str", "webbing-olive", "Material of the lines (a name as for material)."),
        "max_faces": _faces(400000),
    },
}

_GENERATORS = {"massive-coral": coral.massive, "branching-coral": coral.branching, "plate-coral": coral.plate,
               "encrusting-coral": coral.encrusting, "fractal-rock": terrain.rock, "rubble": terrain.rubble,
               "ripples": terrain.ripples}


def default_keys(kind: str) -> dict:
    """A kind's keys at their defaults, the required ones left out: what a generator called from
    another (a colony of a field, a nursery tree's fragment) starts from."""
    return {k: key.default for k, key in SCHEMAS[kind].items() if not key.required}


def build_local(kind: str, obj: dict, rng):
    """The mesh of a solid kind in its local frame (growing along +z from the origin)."""
    return _GENERATORS[kind](obj, rng)


def build_pieces(obj: dict, rng, *, surface=None) -> list:
    """The world-frame meshes of one checked object of a kind in :data:`SCHEMAS`, each with its
    material (None: the object's ``material``): one per colony for ``colonies`` (``surface``: with
    ``on``, the vertices of the object it names), one per pipe, line and fragment for
    ``nursery-tree``, else one."""
    if obj["kind"] == "colonies":
        pieces = [(p, None) for p in colonies.colonies(obj, rng, surface=surface)]
    elif obj["kind"] == "nursery-tree":
        pieces = nursery.nursery_tree(obj, rng)
    else:
        return [(build_mesh(obj, rng), None)]
    faces = sum(len(p.faces) for p, _ in pieces)
    if faces > obj["max_faces"]:   # a generator bug, not bad input
        raise AssertionError(f"{obj['kind']}: {faces} faces exceed max_faces = {obj['max_faces']}")
    return pieces


def build_mesh(obj: dict, rng):
    """The world-frame mesh of one checked object of a kind in :data:`SCHEMAS` other than
    ``colonies`` and ``nursery-tree`` (whose pieces :func:`build_pieces` builds)."""
    from colorshift.errors import InputError

    kind = obj["kind"]
    mesh = _GENERATORS[kind](obj, rng)
    if kind == "rubble":
        x, y = obj["center_m"]
        mesh = place(mesh, base_m=[x, y, obj["depth_m"]])
    elif kind != "ripples":
        mesh = place(mesh, base_m=obj["base_m"], tilt_deg=obj["tilt_deg"], yaw_deg=obj["yaw_deg"])
    if kind == "ripples":
        cell = (obj["size_m"][0] * obj["size_m"][1] / (len(mesh.faces) / 2)) ** 0.5
        if cell > obj["ripple_wavelength_m"] / 4:
            raise InputError(f"ripples: cells of about {cell:.3g} m cannot draw ripples of "
                             f"{obj['ripple_wavelength_m']:g} m (at most a quarter wavelength); raise max_faces "
                             "or shrink size_m")
    if len(mesh.faces) > obj["max_faces"]:   # a generator bug, not bad input
        raise AssertionError(f"{kind}: {len(mesh.faces)} faces exceed max_faces = {obj['max_faces']}")
    return mesh
