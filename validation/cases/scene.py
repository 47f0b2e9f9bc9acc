"""A sweep case is a scene: its keys translated into a scene dict of ``scenes/README.md``.

A case is either the dive wall (:mod:`colorshift.validation.cases.dive_wall`, the default) or a
scene file (``scene``); on top of either go the case's keys:

* the short names of :data:`SCENE_KEYS`, each one scene key (``depth_m`` is ``camera.depth_m``);
* ``filter`` (``camera.filters = [filter]``), ``water`` (a water type, or a sweep's
  ``[waters.NAME]`` table: the ``[water]`` keys of the scene) and ``isp`` (a sweep's
  ``[isp.NAME]`` table: the ``[isp]`` keys of the scene, or ``"default"``);
* any scene key by its path, ``"camera.yaw_deg"`` or ``"objects.0.material"`` (TOML tables
  ``[case.camera]`` / ``[grid.camera]`` are the same keys);
* the dive wall's layout keys (:data:`colorshift.validation.cases.dive_wall.LAYOUT_DEFAULTS`), which
  mean nothing beside a scene file.

Dive-wall cases take :data:`CASE_DEFAULTS` for every key not given (the thesis's first dive);
scene-file cases keep the file's value of every key not given. :func:`case_values` reads the
short names back from the checked scene, so results.csv shows what the case *is* either way.
"""

from __future__ import annotations

import copy

from colorshift.errors import InputError, suggest
from colorshift.sim.scene.spec import SCHEMA, apply_override, check_scene_dict
from colorshift.validation.cases import dive_wall

#: Short case key -> scene key path.
SCENE_KEYS = {
    "depth_m": "camera.depth_m", "range_m": "camera.range_m", "pitch_deg": "camera.pitch_deg",
    "fov_deg": "camera.fov_deg", "width": "camera.width", "height": "camera.height",
    "camera": "camera.sensitivity", "temperature_c": "water.temperature_c",
    "salinity_psu": "water.salinity_psu", "water_source": "water.source", "scattering": "water.scattering",
    "sun_zenith_deg": "sun.zenith_deg", "sun_azimuth_deg": "sun.azimuth_deg", "sun_enabled": "sun.enabled",
    "sky_enabled": "sky.enabled", "sky_radiance_560_w_m2_sr_nm": "sky.radiance_560_w_m2_sr_nm",
}
NAMED_KEYS = ("filter", "water", "isp")
LAYOUT_KEYS = tuple(dive_wall.LAYOUT_DEFAULTS)
#: Every short case key, in results.csv's column order.
CASE_KEYS = ("depth_m", "range_m", "pitch_deg", "fov_deg", "width", "height", *LAYOUT_KEYS,
             "water", "temperature_c", "salinity_psu", "water_source", "scattering", "sun_zenith_deg",
             "sun_azimuth_deg", "sun_enabled", "sky_enabled", "sky_radiance_560_w_m2_sr_nm", "filter",
             "camera", "isp", "scene")
#: The dive-wall case's defaults: the thesis's first dive (8.3 m deep, 2 m from the wall, Jerlov IB
#: at the thesis's Table 2 temperature and salinity, sun 30 degrees from the zenith behind the camera).
CASE_DEFAULTS = {
    "depth_m": 8.3, "range_m": 2.0, "pitch_deg": 0.0, "fov_deg": 70.0, "width": 32, "height": 18,
    **dive_wall.LAYOUT_DEFAULTS, "water": "IB", "temperature_c": 27.55, "salinity_psu": 34.6,
    "water_source": "auto", "scattering": True, "sun_zenith_deg": 30.0, "sun_azimuth_deg": 180.0,
    "sun_enabled": True, "sky_enabled": True, "sky_radiance_560_w_m2_sr_nm": 0.06, "filter": "flip4-dive",
    "camera": "Nikon 5100 (NPL)", "isp": "default", "scene": "",
}
SCENE_SECTIONS = tuple(SCHEMA) + ("objects",)


def flatten(table: dict, where: str = "") -> dict:
    """Case keys with scene tables (``{"camera": {"yaw_deg": 5}}``) as paths (``"camera.yaw_deg"``);
    ``where`` names the table for messages of callers."""
    out = {}
    for key, value in table.items():
        if isinstance(value, dict) and key in SCENE_SECTIONS:
            for sub, v in flatten(value, where).items():
                out[f"{key}.{sub}"] = v
        else:
            out[key] = value
    return out


def check_key(key: str, where: str) -> None:
    """A case key must be a short name or a path into a scene section."""
    if key in CASE_KEYS:
        return
    head = key.split(".", 1)[0]
    if "." in key and head in SCENE_SECTIONS:
        return
    raise InputError(f"unknown key {key!r} in {where}{suggest(key, CASE_KEYS)}; allowed: "
                     f"{', '.join(CASE_KEYS)}, or a scene key path such as camera.yaw_deg")


def _set(raw: dict, path: str, value) -> None:
    apply_override(raw, path.split("."), copy.deepcopy(value))


def scene_dict(given: dict, *, base: dict | None, waters: dict, isps: dict, render: dict) -> dict:
    """The raw scene dict of a case (module docstring).

    ``given``: the case's keys as the spec gives them (flattened); ``base``: the scene file's raw
    TOML (None: the dive wall, with :data:`CASE_DEFAULTS` for keys not given); ``waters`` and
    ``isps``: the sweep's named tables; ``render``: the scene's ``[render]`` keys for this runner.
    """
    if base is None:
        values = {**CASE_DEFAULTS, **given}
        raw: dict = {"scene": {"name": "dive wall", "description": "colorshift.validation.cases.dive_wall"}}
    else:
        layout = [k for k in LAYOUT_KEYS if k in given]
        if layout:
            raise InputError(f"{layout[0]} cannot be combined with scene (the scene file's objects are its "
                             "geometry); give scene keys such as \"objects.0.material\" instead")
        values = dict(given)
        raw = copy.deepcopy(base)
    for short, path in SCENE_KEYS.items():
        if short in values:
            _set(raw, path, values[short])
    if "filter" in values:
        if not isinstance(values["filter"], str):
            raise InputError(f"filter must be a filter name, not {values['filter']!r}")
        _set(raw, "camera.filters", [values["filter"]])
    if "water" in values:
        # After water_source: a [waters.NAME] table's own source wins, as its type does.
        for k, v in water_table(values["water"], waters).items():
            _set(raw, f"water.{k}", v)
    if "isp" in values:
        for k, v in isp_table(values["isp"], isps).items():
            _set(raw, f"isp.{k}", v)
    raw["render"] = {**raw.get("render", {}), **render}
    paths = [k for k in given if "." in k]
    # Scene keys first (the wall is laid out for the camera they set), then keys of objects.
    for key in paths:
        if not key.startswith("objects."):
            _set(raw, key, given[key])
    if base is None:
        cam = check_scene_dict({**raw, "objects": []})["camera"]
        raw["objects"] = dive_wall.objects(cam, {k: values[k] for k in LAYOUT_KEYS})
    for key in paths:
        if key.startswith("objects."):
            _set(raw, key, given[key])
    return raw


def water_table(name, waters: dict) -> dict:
    """The ``[water]`` keys a case's ``water`` names: a ``[waters.NAME]`` table or a water type."""
    from colorshift.sim.water.body import WATER_TYPES

    if not isinstance(name, str):
        raise InputError(f"water must be a name, not {name!r}")
    if name in waters:
        return dict(waters[name])
    if name in WATER_TYPES and name != "custom":
        return {"type": name}
    choices = [w for w in WATER_TYPES if w != "custom"] + list(waters)
    raise InputError(f"unknown water {name!r}{suggest(name, choices)} (a type, or a [waters.NAME] table); "
                     f"choose one of: {', '.join(choices)}")


def isp_table(name, isps: dict) -> dict:
    """The ``[isp]`` keys a case's ``isp`` names: a sweep's ``[isp.NAME]`` table, or none for ``default``."""
    if not isinstance(name, str):
        raise InputError(f"isp must be the name of an [isp.NAME] table, not {name!r}")
    if name in isps:
        return dict(isps[name])
    if name == "default":
        return {}
    choices = ["default", *isps]
    raise InputError(f"unknown isp {name!r}{suggest(name, choices)} (an [isp.NAME] table); "
                     f"choose one of: {', '.join(choices)}")


def case_values(checked: dict, given: dict, *, from_file: bool) -> dict:
    """The short case keys of a checked scene (what results.csv shows), and the case's scene paths."""
    values = {}
    for short, path in SCENE_KEYS.items():
        section, key = path.split(".")
        values[short] = checked[section][key]
    values["filter"] = checked["camera"]["filters"][0]
    values["water"] = given.get("water", checked["water"]["type"])
    values["isp"] = given.get("isp", "default")
    for k in LAYOUT_KEYS:
        values[k] = None if from_file else given.get(k, CASE_DEFAULTS[k])
    values["scene"] = given.get("scene", "")
    values.update({k: v for k, v in given.items() if "." in k})
    return values
