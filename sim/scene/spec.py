"""Scene files: TOML in, a complete and checked scene description out.

A scene is a TOML file with the sections of :data:`SCHEMA` plus a list of ``[[objects]]``, each
of a kind in :data:`OBJECT_SCHEMAS`. :func:`load_scene` reads one, applies ``--set``-style
overrides (``camera.depth_m=5``, ``objects.0.material="grey50"``), fills in every default, and
checks every value; an unknown key is named with the closest valid one. The result is a plain
nested dict (JSON-ready, recorded in meta.json) that :mod:`colorshift.sim.scene.resolve` turns into
physics and geometry. ``scenes/README.md`` is generated from these tables
(``python -m colorshift.sim.scene.docs``), so the documentation cannot drift from the code.
"""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path
from typing import Any, Callable

from colorshift.errors import InputError, suggest
from colorshift.limits import CAMERA_DEPTH_M, POINT_DEPTH_M, RANGE_M, SIZE_M
from colorshift.sim.light.caustics import KEYS as CAUSTICS_KEYS
from colorshift.sim.scene.keys import REQUIRED, Key  # noqa: F401 (re-exported: docs, datasets)
from colorshift.sim.scene.shapes import SCHEMAS as SHAPE_SCHEMAS
from colorshift.sim.scene.texture import PATTERNS as MIX_PATTERNS
from colorshift.sim.water.constituents import CUSTOM_DEFAULTS


#: render.integrator: the Monte-Carlo integrators, then the closed-form one.
INTEGRATORS = ("full-transport", "beer-lambert", "volpath", "volpathmis", "analytic")
#: render.sampler: Mitsuba's sampler plugins the renderer supports (colorshift.sim.render.render.pass_plan).
SAMPLERS = ("multijitter", "independent")

SCHEMA: dict[str, dict[str, Key]] = {
    "scene": {
        "name": Key("str", "", "Free-text name of the scene."),
        "description": Key("str", "", "Free-text description."),
        "file": Key("str", "", "Set by the loader: the scene file read."),
        "base_dir": Key("str", "", "Set by the loader: the folder relative paths are resolved against."),
    },
    "water": {
        "type": Key("str", "pure", "Water type: pure, a Jerlov type I, IA, IB, II, III, 1C, 3C, 5C, 7C, 9C, or custom.",
                    choices=("pure", "I", "IA", "IB", "II", "III", "1C", "3C", "5C", "7C", "9C", "custom")),
        "temperature_c": Key("float", 20.0, "Water temperature, C.", -2.0, 40.0),
        "salinity_psu": Key("float", 35.0, "Practical salinity, PSU (0 = fresh pure water).", 0.0, 42.0),
        "source": Key("str", "auto", "Jerlov data set: auto, williamson2022, solonenko2015.",
                      choices=("auto", "williamson2022", "solonenko2015")),
        "kd_calibration": Key("str", "jerlov1976", "Jerlov types with source auto: jerlov1976 adds the fitted "
                              "absorption correction that makes Kd by radiative transfer Jerlov's (1976) "
                              "Table XXVII; none keeps the source's IOPs as published. Ignored for pure/custom.",
                              choices=("jerlov1976", "none")),
        "scattering": Key("bool", True, "false switches scattering off (b = 0): the analytic model's exact case."),
        "phase": Key("str", "fournier-forand", "Particle phase function: fournier-forand, henyey-greenstein, petzold.",
                     choices=("fournier-forand", "henyey-greenstein", "petzold")),
        "phase_g": Key("float", None, "Henyey-Greenstein asymmetry g (default 0.924).", -0.999, 0.999),
        "backscatter_fraction": Key("float", None, "Fournier-Forand bb/b (default 0.0183, Petzold).", 1e-4, 0.49),
        # The custom keys' defaults are the water model's own (CUSTOM_DEFAULTS, the one place).
        "chlorophyll_mg_m3": Key("float", CUSTOM_DEFAULTS["chlorophyll_mg_m3"], "custom: chlorophyll a, mg/m3.",
                                 0.0, 100.0),
        "cdom_a440_per_m": Key("float", CUSTOM_DEFAULTS["cdom_a440_per_m"], "custom: CDOM absorption at 440 nm, "
                               "1/m.", 0.0, 50.0),
        "cdom_slope_per_nm": Key("float", CUSTOM_DEFAULTS["cdom_slope_per_nm"], "custom: CDOM spectral slope, "
                                 "1/nm (Bricaud, Morel & Prieur 1981).", 0.005, 0.03),
        "particle_scattering_550_per_m": Key("float", CUSTOM_DEFAULTS["particle_scattering_550_per_m"],
                                             "custom: particle scattering at 550 nm, 1/m "
                                             "(default from chlorophyll, Gordon & Morel 1983).", 0.0, 50.0),
        "particle_scattering_exponent": Key("float", CUSTOM_DEFAULTS["particle_scattering_exponent"],
                                            "custom: spectral exponent n of (550/l)^n.", 0.0, 3.0),
    },
    "sun": {
        "enabled": Key("bool", True, "Direct sunlight on or off."),
        "zenith_deg": Key("float", 30.0, "Sun zenith angle above the water, degrees.", 0.0, 89.9),
        "azimuth_deg": Key("float", 0.0, "Sun azimuth, degrees clockwise from +y (the camera's "
                           "forward direction at yaw 0) towards +x.", -360.0, 360.0),
        "cct_k": Key("float", 5500.0, "Correlated colour temperature of the CIE daylight spectrum, K.", 4000.0, 25000.0),
        "irradiance_560_w_m2_nm": Key("float", 1.4, "Direct-normal spectral irradiance at 560 nm above water, W/m2/nm.", 0.0, 10.0),
        "angular_radius_deg": Key("float", 0.2666, "Angular radius of the sun's disk in air, degrees (0 = a point "
                                  "sun). beer-lambert and full-transport: shadow rays go to points on the refracted "
                                  "disk (soft shadows) and a ray that meets the disk sees the sun (full-transport "
                                  "also after scattering, with multiple importance sampling).", 0.0, 5.0),
    },
    "sky": {
        "enabled": Key("bool", True, "Diffuse sky light (through Snell's window) on or off."),
        "radiance_560_w_m2_sr_nm": Key("float", 0.06, "Uniform sky radiance at 560 nm above water, W/m2/sr/nm (D65 shape).", 0.0, 10.0),
    },
    "caustics": CAUSTICS_KEYS,
    "surface": {
        "refractive_index": Key("float", 1.34, "Refractive index of the water for refraction and Fresnel.", 1.0, 2.0),
    },
    "camera": {
        "depth_m": Key("float", REQUIRED, "Camera depth below the surface, m (colorshift.limits).",
                       None, CAMERA_DEPTH_M[1], required=True),
        "range_m": Key("float", REQUIRED, "Distance from the camera to the target (the wall or board base "
                       "plane) along the horizontal forward axis, m (colorshift.limits).",
                       None, RANGE_M[1], required=True),
        "pitch_deg": Key("float", 0.0, "Elevation of the optical axis, degrees (positive looks up).", -89.0, 89.0),
        "yaw_deg": Key("float", 0.0, "Rotation of the optical axis about the vertical, degrees "
                       "(positive turns towards +x).", -89.0, 89.0),
        "width": Key("int", 320, "Image width, pixels.", 1, 8192),
        "height": Key("int", 180, "Image height, pixels.", 1, 8192),
        "fov_deg": Key("float", 75.0, "Horizontal field of view in water, degrees (a GoPro behind a flat port "
                       "is about 75).", 1.0, 170.0),
        "sensitivity": Key("str", "Nikon 5100 (NPL)", "Camera spectral sensitivity: Nikon 5100 (NPL), "
                           "Sigma SDMerill (NPL), or a CSV path (wavelength_nm,red,green,blue)."),
        "filters": Key("list", ["flip4-dive"], "Filters, each giving one filtered image: flip4-dive, "
                       "flip4-deep, or CSV paths. The first is the one in filtered.exr/png."),
    },
    "isp": {
        "exposure": Key("ev", "auto", "auto (per image, as the GoPro), locked (the unfiltered image's auto "
                        "exposure for all), or an EV number (scale 2^EV)."),
        "auto_key": Key("float", 0.18, "Auto-exposure target for the mean green value (fraction of full well).", 1e-4, 1.0),
        "white_balance": Key("wb", "none", "none, grey-world, or three gains [r, g, b]."),
        "noise": Key("bool", True, "Photon shot noise and read noise."),
        "full_well_electrons": Key("float", 10000.0, "Electrons at full scale (sets shot noise).", 1.0, 1e7),
        "read_noise_electrons": Key("float", 3.0, "Read noise, electrons rms.", 0.0, 1e4),
        "bit_depth": Key("int", 8, "Bits per channel of the processed images: 8, 10, 12, 14, 16.",
                         choices=(8, 10, 12, 14, 16)),
        "encoding": Key("str", "srgb", "srgb (display-referred) or linear (RAW-like).", choices=("srgb", "linear")),
        "jpeg_quality": Key("int", 0, "JPEG quality 1-95 (0 = PNG, lossless).", 0, 95),
        "seed": Key("int", None, "Seed of the sensor noise (default: render.seed).", 0, 2**63 - 1),
    },
    "render": {
        "spp": Key("int", 16, "Samples per pixel.", 1, 1 << 20),
        "seed": Key("int", 0, "Seed of the Monte-Carlo sampler: same seed, same images.", 0, 2**31 - 1),
        "integrator": Key("str", "full-transport", "full-transport (the default: every light path, any number of "
                          "scattering events and reflections, path-traced with the spectrum on a fixed wavelength "
                          "quadrature, no wavelength sampled), beer-lambert (analytic transmittance, at most one "
                          "scattering event and one interreflection: faster, darker in turbid water), "
                          "volpath or volpathmis (Mitsuba's multiple scattering, wavelengths sampled), or analytic (the closed-form "
                          "model of colorshift.sim.analytic at one ray per pixel centre through the same meshes: "
                          "direct sun and sky light only, no shadows, no scattered light, no anti-aliasing; "
                          "deterministic, spp and seed unused; what sweeps with fast = true use).",
                          choices=INTEGRATORS),
        "variant": Key("str", "auto", "Mitsuba variant: auto, llvm_ad_spectral, cuda_ad_spectral (scalar_spectral is refused: "
                       "the integrators need a vectorised backend).",
                       choices=("auto", "llvm_ad_spectral", "cuda_ad_spectral", "scalar_spectral")),
        "max_depth": Key("int", 64, "full-transport, volpath, volpathmis: longest path in segments (Mitsuba's "
                         "count: 2 = direct light only, 3 = one more bounce or scattering event).", 1, 4096),
        "sky_samples": Key("int", 1, "beer-lambert: sky directions per sample.", 1, 64),
        "object_scattering": Key("float", 0.25, "beer-lambert: fraction of samples (Russian roulette) that "
                                 "estimate light scattered once on its way to or from an object; 0 leaves it "
                                 "out (direct light and scattering along the camera ray only: volpath with "
                                 "max_depth = 2).", 0.0, 1.0),
        "sun_lobe": Key("float", 0.5, "beer-lambert and full-transport: share of the directions leaving an object "
                        "(full-transport: also a scattering event) drawn from the phase function around the refracted "
                        "sun instead of cosine-weighted (or from the phase function around the path), combined with "
                        "the other density as one mixture (unbiased for any value): light scattered near the sun "
                        "is weighted by the forward peak of the phase function, and without this it comes as rare, "
                        "huge samples (fireflies). 0 turns it off. full-transport in clear water (particle "
                        "scattering optical depth tau_p above the camera below 0.05) takes at most 2 sqrt(tau_p) "
                        "(0 in pure water): there the peak holds little light.", 0.0, 0.95),
        "interreflection": Key("bool", True, "beer-lambert: one bounce of light between objects (sand lighting "
                               "a wall from below)."),
        "passes": Key("int", 0, "Render in about this many passes (progress bar; full-transport's and beer-lambert's "
                      "passes are bands of image rows at all of a pixel's samples, volpath's and volpathmis's "
                      "whole-film passes at part of them); 0 = automatic.", 0, 1 << 16),
        "sampler": Key("str", "multijitter", "Mitsuba's sampler of the render's random numbers: multijitter "
                       "(stratified: the samples of a pixel are spread over strata in every dimension, each "
                       "sample still uniform, so estimates stay unbiased; Chiu, Shirley and Wang, Graphics Gems IV, 1994; docs/design.md) or "
                       "independent (plain random numbers). multijitter takes only some counts per pass "
                       "(a x ceil(n / a), a = floor(sqrt(n)): 32 is not one), so the passes are sized to one "
                       "it takes; the image always holds exactly spp samples.",
                       choices=SAMPLERS),
    },
}

_OBJECT_COMMON = {
    "kind": Key("str", REQUIRED, "Object kind.", required=True),
    "name": Key("str", "", "Free-text name (meta.json and the object_id legend)."),
    "material": Key("any", "rock", "Material: a name from colorshift.sim.scene.materials, a number in [0, 1] or a CSV path."),
    "material_mix": Key("mix", None, "Spatially varying material: a table {name = weight, ...} of materials "
                        "(as for material) and area fractions; each face takes one of them in seeded patches "
                        "(mix_pattern), replacing material on the parts that would have it "
                        "(docs/materials.md).", ),
    "patch_m": Key("float", 0.3, "material_mix: typical patch size, m (kind = colorchecker has its own patch_m, "
                   "the board's pitch, which then sizes a mix too).", 0.001, 1000.0),
    "mix_pattern": Key("str", "noise", "material_mix: how patches are laid out: noise (argmax of seeded "
                       "multi-scale noise fields, patches of about patch_m, fractions exact to 1 %), "
                       "dead-leaves (occluding discs of radius patch_min_m to patch_m with density r^-3, "
                       "scale invariant like natural images; fractions in expectation) or whole (each part one "
                       "material, drawn with the fractions: one per colony of kind = colonies).",
                       choices=MIX_PATTERNS),
    "patch_min_m": Key("float", 0.01, "material_mix with mix_pattern = dead-leaves: the smallest leaf radius, m "
                       "(below the mesh's face size it changes nothing; it must be below patch_m).", 0.0005, 100.0),
    "seed": Key("int", 0, "Seed of the procedural geometry (and of the material_mix patches).", 0, 2**31 - 1),
    "object_id": Key("int", None, "Ground-truth object id (default: the object's 1-based position in the "
                     "file); objects that share an id are one object (a wall made of patches).", 1, 65535),
    "anchor_m": Key("vec2", None, "[range, depth] of the camera this object's positions were written for: when "
                    "camera.range_m / camera.depth_m differ (a sweep, --set), the object moves with the camera "
                    "(forward by the range difference, down by the depth difference). Default: positions are "
                    "absolute."),
}

OBJECT_SCHEMAS: dict[str, dict[str, Key]] = {
    "wall": {
        "distance_m": Key("float", None, "Forward distance of the wall's base plane from the camera (default camera.range_m).", 0.01, 1e4),
        "width_m": Key("float", 8.0, "Width, m.", 0.01, 1e4),
        "top_depth_m": Key("float", None, "Depth of the top edge, m (default camera depth - 2 m, at least 0.5 m).", 0.0, 1e4),
        "bottom_depth_m": Key("float", None, "Depth of the bottom edge, m (default camera depth + 3 m).", 0.0, 1e4),
        "relief_m": Key("float", 0.05, "Amplitude of the smooth procedural relief, m.", 0.0, 10.0),
        "ridges": Key("int", 0, "Number of raised horizontal ridges (the thesis's 'raised iron' lines).", 0, 100),
        "ridge_height_m": Key("float", 0.08, "How far a ridge stands out towards the camera, m.", 0.0, 10.0),
        "ridge_width_m": Key("float", 0.06, "Ridge width (Gaussian sigma), m.", 0.001, 10.0),
        "cell_m": Key("float", 0.05, "Mesh cell size, m.", 0.001, 10.0),
        "fine_relief_m": Key("float", 0.0, "RMS of a multi-octave (fractal) relief on top, m (0: none).", 0.0, 10.0),
        "fine_wavelength_m": Key("float", 0.8, "Longest wavelength of the fractal relief, m.", 0.01, 100.0),
        "fine_octaves": Key("int", 4, "Octaves of the fractal relief (each half the wavelength and amplitude).", 1, 8),
    },
    "coral": {
        "center_m": Key("vec2", REQUIRED, "Horizontal position [x, y] of the centre, m (y forward from the camera).", required=True),
        "depth_m": Key("float", REQUIRED, "Depth of the centre below the surface, m.", POINT_DEPTH_M[0],
                       POINT_DEPTH_M[1], required=True),
        "radius_m": Key("float", 0.3, "Mean radius, m.", 0.01, 100.0),
        "bumpiness": Key("float", 0.25, "Relative amplitude of the lobes.", 0.0, 0.9),
    },
    "rock": {
        "center_m": Key("vec2", REQUIRED, "Horizontal position [x, y] of the centre, m.", required=True),
        "depth_m": Key("float", REQUIRED, "Depth of the centre below the surface, m.", POINT_DEPTH_M[0],
                       POINT_DEPTH_M[1], required=True),
        "radius_m": Key("float", 0.4, "Mean radius, m.", 0.01, 100.0),
        "bumpiness": Key("float", 0.15, "Relative amplitude of the relief.", 0.0, 0.9),
    },
    "sphere": {
        "center_m": Key("vec3", REQUIRED, "Centre [x, y, depth], m.", required=True),
        "radius_m": Key("float", 0.3, "Radius, m.", 0.001, 100.0),
    },
    "sand": {
        "depth_m": Key("float", REQUIRED, "Depth of the mean sea bed, m.", POINT_DEPTH_M[0], POINT_DEPTH_M[1],
                       required=True),
        "size_m": Key("vec2", [30.0, 30.0], "Extent [x, y], m, starting 0.5 m behind the camera."),
        "ripple_height_m": Key("float", 0.03, "Ripple amplitude, m.", 0.0, 10.0),
        "ripple_wavelength_m": Key("float", 0.15, "Ripple wavelength, m.", 0.01, 100.0),
        "slope_deg": Key("float", 0.0, "Slope of the bed, degrees (positive: deeper further away).", -60.0, 60.0),
        "cell_m": Key("float", 0.1, "Mesh cell size, m.", 0.001, 10.0),
    },
    "line": {
        "start_m": Key("vec3", REQUIRED, "Start [x, y, depth], m.", required=True),
        "end_m": Key("vec3", REQUIRED, "End [x, y, depth], m.", required=True),
        "radius_m": Key("float", 0.01, "Radius, m.", 0.0005, 1.0),
    },
    "colorchecker": {
        "center_m": Key("vec2", None, "Horizontal position [x, y] of the board centre, m (default [0, camera.range_m]).", ),
        "depth_m": Key("float", None, "Depth of the board centre, m (default the camera depth).", 0.0, 1e4),
        "patch_m": Key("float", 0.1, "Patch pitch, m (a 6 x 4 grid).", 0.005, 10.0),
        "yaw_deg": Key("float", 0.0, "Rotation of the board about the vertical, degrees.", -89.0, 89.0),
    },
    "plane": {
        "center_m": Key("vec3", None, "Centre [x, y, depth], m (default [0, camera.range_m, camera depth]).", ),
        "size_m": Key("vec2", [4.0, 4.0], "Width and height, m."),
        "yaw_deg": Key("float", 0.0, "Rotation about the vertical, degrees (a slanted plane: range changes "
                       "linearly across the image).", -89.0, 89.0),
        "tilt_deg": Key("float", 0.0, "Rotation about the horizontal axis, degrees (positive leans the top away).", -89.0, 89.0),
    },
    "mesh": {
        "file": Key("str", REQUIRED, "Mesh file (OBJ, PLY, STL, glTF/GLB), relative to the scene file.", required=True),
        "position_m": Key("vec3", REQUIRED, "Where the mesh origin goes: [x, y, depth], m.", required=True),
        "scale": Key("float", 1.0, "Uniform scale.", 1e-6, 1e6),
        "rotation_deg": Key("vec3", [0.0, 0.0, 0.0], "Rotations about x, y, z (applied in that order), degrees."),
    },
}
#: Object keys added after sweeps' case ids were first recorded, with the value that means what the
#: key's absence meant: a sweep leaves them out of a case's identity at that value, so adding them
#: changed no case id, seed or committed reference (colorshift.validation.sweeps.grid.scene_identity).
IDENTITY_NEUTRAL = {"anchor_m": None, "fine_relief_m": 0.0, "fine_wavelength_m": 0.8, "fine_octaves": 4,
                    "mix_pattern": "noise", "patch_min_m": 0.01}
#: The same for section keys, (section, key): value. sun.angular_radius_deg, render.sun_lobe and
#: render.sampler at their defaults are the integrator's model of the sun (a disk) and its
#: sampling, like any change of integrator code, not a new case.
IDENTITY_NEUTRAL_SECTIONS = {("sun", "angular_radius_deg"): 0.2666, ("render", "sun_lobe"): 0.5,
                             ("render", "sampler"): "multijitter"}
OBJECT_SCHEMAS.update(SHAPE_SCHEMAS)   # the reef generators' kinds (colorshift.sim.scene.shapes)
OBJECT_KINDS = tuple(OBJECT_SCHEMAS)


def _check_value(where: str, key: Key, value):
    if value is None:
        return None
    raw = value
    k = key.kind
    if k == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{where} must be a number, not {value!r}")
        value = float(value)
    elif k == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise InputError(f"{where} must be an integer, not {value!r}")
    elif k == "bool":
        if not isinstance(value, bool):
            raise InputError(f"{where} must be true or false, not {value!r}")
    elif k == "str":
        if not isinstance(value, str):
            raise InputError(f"{where} must be a string, not {value!r}")
    elif k == "list":
        if isinstance(value, str):
            value = [value]
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise InputError(f"{where} must be a list of strings, not {value!r}")
    elif k in ("vec2", "vec3"):
        n = int(k[-1])
        if (not isinstance(value, list) or len(value) != n
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
            raise InputError(f"{where} must be a list of {n} numbers, not {value!r}")
        value = [float(v) for v in value]
        if not all(math.isfinite(v) for v in value):
            raise InputError(f"{where} must be finite numbers, not {raw!r}")
    elif k == "ev":
        if isinstance(value, str):
            if value not in ("auto", "locked"):
                raise InputError(f"{where} must be 'auto', 'locked' or an EV number, not {value!r}")
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{where} must be 'auto', 'locked' or an EV number, not {value!r}")
        else:
            value = float(value)
            if not -30.0 <= value <= 30.0:
                raise InputError(f"{where} = {raw!r} EV is outside the allowed range -30 to 30")
    elif k == "wb":
        if isinstance(value, str):
            if value not in ("none", "grey-world"):
                raise InputError(f"{where} must be 'none', 'grey-world' or [r, g, b] gains, not {value!r}")
        elif not (isinstance(value, list) and len(value) == 3
                  and all(isinstance(v, (int, float)) and not isinstance(v, bool) and 0 < v < 1e6 for v in value)):
            raise InputError(f"{where} must be 'none', 'grey-world' or three positive gains, not {value!r}")
    elif k == "mix":
        from colorshift.sim.scene.texture import check_palette

        value = check_palette(where, value)
    if key.choices is not None and value not in key.choices:
        raise InputError(f"{where} = {value!r} is not allowed{suggest(value, key.choices)}; choose one of: "
                         + ", ".join(str(c) for c in key.choices))
    if isinstance(value, (int, float)) and not isinstance(value, bool) and k in ("float", "int"):
        if (key.lo is not None and value < key.lo) or (key.hi is not None and value > key.hi) or value != value \
                or (k == "float" and math.isinf(value)):
            raise InputError(f"{where} = {_show(raw)} is outside the allowed range {_bounds(key)}")
    return value


def _show(value) -> str:
    """A value for a message: repr, shortened (a 300-digit integer is not read by anyone)."""
    text = repr(value)
    return text if len(text) <= 40 else text[:20] + "..." + f" ({len(text)} characters)"


def _bounds(key: Key) -> str:
    if key.lo is None and key.hi is None:
        return "of finite numbers"
    if key.lo is None:
        return f"of finite numbers up to {key.hi:g}"
    if key.hi is None:
        return f"of finite numbers from {key.lo:g}"
    return f"{key.lo:g} to {key.hi:g}"


def _fill(where: str, table: dict, schema: dict[str, Key]) -> dict:
    if not isinstance(table, dict):
        raise InputError(f"[{where}] must be a table of keys")
    unknown = [k for k in table if k not in schema]
    if unknown:
        k = unknown[0]
        raise InputError(f"unknown key {where}.{k}{suggest(k, schema)}; valid keys in [{where}]: "
                         + ", ".join(schema))
    out = {}
    for name, key in schema.items():
        if name in table:
            out[name] = _check_value(f"{where}.{name}", key, table[name])
        elif key.required:
            raise InputError(f"missing required key {where}.{name}: {key.doc}")
        else:
            out[name] = copy.deepcopy(key.default)
    return out


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"camera.depth_m=5"`` -> (["camera", "depth_m"], 5.0); values are TOML, else strings."""
    if "=" not in text:
        raise InputError(f"--set takes KEY.PATH=VALUE (e.g. camera.depth_m=5), not {text!r}")
    path, _, raw = text.partition("=")
    parts = [p for p in path.strip().split(".") if p]
    if not parts:
        raise InputError(f"--set {text!r}: empty key")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return parts, value


def apply_override(raw: dict, parts: list[str], value) -> None:
    node = raw
    for i, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            try:
                node = node[int(part)]
            except (ValueError, IndexError):
                raise InputError(f"--set {'.'.join(parts)}: no object {part!r} "
                                 f"(the scene has {len(node)} objects)") from None
        elif isinstance(node, dict):
            node = node.setdefault(part, [] if part == "objects" else {})
        else:
            raise InputError(f"--set {'.'.join(parts)}: {'.'.join(parts[:i])} is a value, not a table; "
                             "it has no keys to set")
    last = parts[-1]
    if isinstance(node, list):
        raise InputError(f"--set {'.'.join(parts)}: name a key of object {last}")
    if not isinstance(node, dict):
        raise InputError(f"--set {'.'.join(parts)}: {'.'.join(parts[:-1])} is a value, not a table; "
                         "it has no keys to set")
    node[last] = value


def check_scene_dict(raw: dict) -> dict:
    """Defaults filled in, every key checked, cross-key geometry checked."""
    if not isinstance(raw, dict):
        raise InputError("a scene must be a TOML table")
    unknown = [k for k in raw if k not in SCHEMA and k != "objects"]
    if unknown:
        k = unknown[0]
        raise InputError(f"unknown section [{k}]{suggest(k, list(SCHEMA) + ['objects'])}; valid sections: "
                         + ", ".join(list(SCHEMA) + ["objects"]))
    if "camera" not in raw:
        raise InputError("missing required section [camera] (needs depth_m and range_m)")
    spec = {name: _fill(name, raw.get(name, {}), schema) for name, schema in SCHEMA.items()}
    objects = raw.get("objects", [])
    if not isinstance(objects, list):
        raise InputError("objects must be an array of tables ([[objects]])")
    spec["objects"] = []
    for i, obj in enumerate(objects):
        if not isinstance(obj, dict) or "kind" not in obj:
            raise InputError(f"objects.{i} needs a kind: one of {', '.join(OBJECT_KINDS)}")
        kind = obj["kind"]
        if not isinstance(kind, str) or kind not in OBJECT_SCHEMAS:
            raise InputError(f"objects.{i}.kind = {kind!r} is not a kind{suggest(kind, OBJECT_KINDS)}; "
                             f"choose one of: {', '.join(OBJECT_KINDS)}")
        spec["objects"].append(_fill(f"objects.{i}", obj, {**_OBJECT_COMMON, **OBJECT_SCHEMAS[kind]}))
    for i, obj in enumerate(spec["objects"]):
        on = obj.get("on")
        if on and on not in [o["name"] for o in spec["objects"][:i]]:
            earlier = ", ".join(repr(o["name"]) for o in spec["objects"][:i] if o["name"]) or "none with a name"
            raise InputError(f"objects.{i}.on = {on!r} names no earlier object; named objects before it: {earlier}")
        size = obj.get("size_m")
        if size is not None and not all(SIZE_M[0] < v <= SIZE_M[1] for v in size):
            raise InputError(f"objects.{i}.size_m = {size!r}: both extents must be > {SIZE_M[0]:g} and "
                             f"<= {SIZE_M[1]:g} m")
    cam = spec["camera"]
    if cam["depth_m"] <= 0:
        raise InputError(f"camera.depth_m = {cam['depth_m']:g}: the camera must be below the surface (depth > 0 m)")
    if cam["range_m"] <= 0:
        raise InputError(f"camera.range_m = {cam['range_m']:g}: the range to the target must be > 0 m")
    if not cam["filters"]:
        raise InputError("camera.filters must name at least one filter (e.g. [\"flip4-dive\"])")
    if "none" in cam["filters"]:
        raise InputError("camera.filters lists 'none': the unfiltered image is always rendered; list only filters")
    if spec["isp"]["jpeg_quality"] and (spec["isp"]["bit_depth"] != 8 or spec["isp"]["encoding"] != "srgb"):
        raise InputError("isp.jpeg_quality needs isp.bit_depth = 8 and isp.encoding = 'srgb'")
    return spec


def load_scene(path: str | Path, overrides: list[str] = ()) -> dict:
    """Read a scene file, apply ``overrides`` (``KEY.PATH=VALUE``), and check it."""
    from colorshift.files import read_input_toml

    path = Path(path)
    raw = read_input_toml(path, what="scene file")
    for text in overrides:
        apply_override(raw, *parse_override(text))
    spec = check_scene_dict(raw)
    spec["scene"]["file"] = str(path)
    spec["scene"]["base_dir"] = str(path.resolve().parent)
    return spec
