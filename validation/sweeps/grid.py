"""The grid of a sweep: its cases in a fixed order, each with its resolved values, id and seed."""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from colorshift.errors import InputError, check_choice

from colorshift.validation.sweeps.spec import CASE_KEYS, DEFAULT_ISP, SCENE_CASE_KEYS, SweepSpec


@dataclass(frozen=True)
class Case:
    """One point of the grid: its index, its id and its resolved parameters."""

    index: int
    case_id: str
    seed: int
    values: dict            # the case keys (CASE_KEYS), as given in the spec
    resolved: dict          # values plus the water and ISP definitions they name




def _resolve_water(spec: SweepSpec, value) -> dict:
    from colorshift.sim.water.body import WATER_TYPES

    if not isinstance(value, str):
        raise InputError(f"water must be a name, not {value!r}")
    if value in spec.waters:
        wdef = dict(spec.waters[value])
        return {"type": wdef.pop("type"), "source": wdef.pop("source", None), "constituents": wdef}
    if value in WATER_TYPES and value != "custom":
        return {"type": value, "source": None, "constituents": {}}
    choices = [w for w in WATER_TYPES if w != "custom"] + list(spec.waters)
    check_choice(value, choices, name="water (a type, or a [waters.NAME] table)")
    raise AssertionError  # pragma: no cover


def _resolve_isp(spec: SweepSpec, value) -> dict:
    if not isinstance(value, str):
        raise InputError(f"isp must be the name of an [isp.NAME] table, not {value!r}")
    if value in spec.isp:
        return dict(spec.isp[value])
    if value == DEFAULT_ISP:
        return {}
    check_choice(value, [DEFAULT_ISP] + list(spec.isp), name="isp (an [isp.NAME] table)")
    raise AssertionError  # pragma: no cover


def case_params(resolved: Mapping):
    """FastCaseParams of a resolved case (refusing bad values with one clear line)."""
    from colorshift.validation.cases.fast import FastCaseParams, isp_settings

    v = dict(resolved)
    v.pop("scene", None)
    water = v.pop("water_definition")
    isp = v.pop("isp_definition")
    v.pop("water")
    v.pop("isp")
    filt = v.pop("filter")
    if not isinstance(filt, str):
        raise InputError(f"filter must be a filter name, not {filt!r}")
    source = water["source"] or v.pop("water_source", "auto")
    v.pop("water_source", None)
    for key in ("width", "height", "texture_seed"):
        if key in v and isinstance(v[key], float) and v[key].is_integer():
            v[key] = int(v[key])
    return FastCaseParams(**v, water=water["type"], water_source=source,
                          water_constituents=dict(water["constituents"]), filters=(filt,),
                          isp=isp_settings(isp))


def _case_defaults(spec: SweepSpec) -> dict:
    from colorshift.validation.cases.fast import FastCaseParams

    d = FastCaseParams()
    out = {k: getattr(d, k) for k in CASE_KEYS if hasattr(d, k)}
    out.update({"filter": d.filters[0], "isp": DEFAULT_ISP, "texture_seed": spec.seed, "scene": ""})
    return out


def _scene_path(spec: SweepSpec, name: str) -> Path:
    path = Path(str(name))
    if not path.is_absolute() and not path.exists() and spec.path is not None:
        path = spec.path.parent / path
    return path


def _scene_case(spec: SweepSpec, values: dict) -> dict:
    """Check a ``scene`` case: a rendered sweep, only SCENE_CASE_KEYS beside it. The case's
    other values (what results.csv shows, what the path axes mean) come from the file."""
    from colorshift.sim.scene.spec import load_scene

    if spec.fast:
        raise InputError("scene cases are rendered: set fast = false")
    given = set(spec.case) | set(spec.grid)
    extra = sorted(given - set(SCENE_CASE_KEYS))
    if extra:
        raise InputError(f"{extra[0]} cannot be combined with scene (the scene file defines it); "
                         f"with scene only {', '.join(SCENE_CASE_KEYS[1:])} may be set")
    scene = load_scene(_scene_path(spec, values["scene"]))
    cam, w, sun, sky = scene["camera"], scene["water"], scene["sun"], scene["sky"]
    from_file = {"depth_m": cam["depth_m"], "range_m": cam["range_m"], "pitch_deg": cam["pitch_deg"],
                 "fov_deg": cam["fov_deg"], "width": cam["width"], "height": cam["height"],
                 "water": w["type"], "temperature_c": w["temperature_c"], "salinity_psu": w["salinity_psu"],
                 "water_source": w["source"], "scattering": w["scattering"],
                 "sun_zenith_deg": sun["zenith_deg"], "sun_azimuth_deg": sun["azimuth_deg"],
                 "sun_enabled": sun["enabled"], "sky_enabled": sky["enabled"],
                 "sky_radiance_560_w_m2_sr_nm": sky["radiance_560_w_m2_sr_nm"],
                 "filter": cam["filters"][0], "camera": cam["sensitivity"]}
    if w["type"] == "custom":
        raise InputError(f"scene {values['scene']}: custom water is not supported in scene cases")
    out = {**values, **from_file}
    for key in ("width", "height", "isp"):
        if key in given:
            out[key] = values[key]
    for key in ("camera_height_m", "wall_yaw_deg", "relief", "bottom", "texture_seed"):
        out[key] = None  # the fast scene's geometry keys mean nothing for a scene file
    return out


def expand(spec: SweepSpec) -> list[Case]:
    """The grid's cases in a fixed order (axes in spec order, last axis fastest)."""
    axes = list(spec.grid)
    defaults = _case_defaults(spec)
    cases = []
    for i, combo in enumerate(itertools.product(*(spec.grid[a] for a in axes))):
        values = {**defaults, **spec.case, **dict(zip(axes, combo))}
        try:
            if values.get("scene"):
                values = _scene_case(spec, values)
            resolved = {**values, "water_definition": _resolve_water(spec, values["water"]),
                        "isp_definition": _resolve_isp(spec, values["isp"])}
            if values.get("scene"):
                resolved["scene_path"] = str(_scene_path(spec, values["scene"]).resolve())
                # The file's contents are part of the case's identity (edit the file, rerun).
                resolved["scene_sha256"] = hashlib.sha256(Path(resolved["scene_path"]).read_bytes()).hexdigest()
            else:
                case_params(resolved)
        except (InputError, TypeError) as exc:
            where = ", ".join(f"{a} = {json.dumps(c)}" for a, c in zip(axes, combo))
            raise InputError(f"case {i} ({where}): {exc}") from None
        # A scene case is known by its file's name and contents, not by where the checkout lies
        # or how the spec spells the path: the demo, `validate` and a fresh clone draw the same seeds.
        identity = {k: v for k, v in resolved.items() if k != "scene_path"}
        if values.get("scene"):
            identity["scene"] = Path(str(values["scene"])).name
        ident = {"case": identity, "runner": "fast" if spec.fast else "render",
                 "render": None if spec.fast else [spec.render_spp, spec.render_integrator],
                 "noise_realisations": spec.noise_realisations, "seed": spec.seed,
                 "resolution_block_px": spec.resolution_block_px,
                 "methods": list(spec.methods), "estimator": spec.estimator_options,
                 "estimator_input": spec.estimator_input, "relative_truth": spec.relative_truth,
                 "align": spec.align, "min_valid_pixels": spec.min_valid_pixels}
        digest = hashlib.sha256(json.dumps(ident, sort_keys=True, default=str).encode()).digest()
        case_seed = int.from_bytes(hashlib.sha256(
            json.dumps([spec.seed, identity], sort_keys=True, default=str).encode()).digest()[:8], "little")
        cases.append(Case(index=i, case_id=digest.hex()[:16], seed=case_seed >> 1, values=values,
                          resolved=resolved))
    ids = [c.case_id for c in cases]
    if len(set(ids)) != len(ids):
        raise InputError("two cases of the grid are identical")
    return cases

