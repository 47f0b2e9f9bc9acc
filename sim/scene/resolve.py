"""From a checked scene dict to everything the renderer and the analytic model need."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from colorshift import pinhole, seeds
from colorshift.sim.camera.isp import ISPSettings
from colorshift.sim.camera.response import ImageResponses, image_responses
from colorshift.sim.camera.sensitivities import Camera, camera as camera_by_name
from colorshift.errors import InputError
from colorshift.sim.light.illumination import Illumination, illumination
from colorshift.sim.water.body import CUSTOM_DEFAULTS, WaterBody, water_body
from colorshift.sim.scene import geometry
from colorshift.sim.scene import materials, texture


@dataclass(frozen=True, eq=False)
class CameraPose:
    origin: np.ndarray      # m, world
    forward: np.ndarray     # unit
    up: np.ndarray          # unit
    fov_deg: float          # horizontal
    width: int
    height: int

    def ray_directions(self, *, jitter=None) -> np.ndarray:
        """Unit ray directions through pixel centres (H x W x 3), :func:`colorshift.pinhole.ray_directions`."""
        return pinhole.ray_directions(width=self.width, height=self.height, fov_deg=self.fov_deg,
                                      forward=self.forward, up=self.up, fov_axis="x", jitter=jitter)


@dataclass(frozen=True, eq=False)
class SceneMesh:
    part: geometry.Part
    material_index: int
    object_id: int          # 1-based index into spec["objects"]


@dataclass(frozen=True, eq=False)
class ResolvedScene:
    spec: dict
    water: WaterBody
    illumination: Illumination
    camera: Camera
    responses: ImageResponses
    isp: ISPSettings
    pose: CameraPose
    meshes: tuple[SceneMesh, ...]
    material_names: tuple[str, ...]
    reflectance: np.ndarray  # (n_materials, len(GRID_NM))
    caustics: object = None  # colorshift.sim.light.caustics.CausticPattern, or None when [caustics] is off

    @property
    def filters(self) -> list[str]:
        return list(self.spec["camera"]["filters"])


def camera_pose(cam: dict) -> CameraPose:
    forward = pinhole.forward_from_angles(cam["yaw_deg"], cam["pitch_deg"])
    up = pinhole.up_from_angles(cam["yaw_deg"], cam["pitch_deg"])
    return CameraPose(np.array([0.0, 0.0, -cam["depth_m"]]), forward, up, cam["fov_deg"],
                      cam["width"], cam["height"])


def _water(spec_water: dict) -> WaterBody:
    w = dict(spec_water)
    # The schema fills the custom keys with CUSTOM_DEFAULTS; a value other than its default asks for
    # custom water, which the other types refuse.
    changed = [k for k in CUSTOM_DEFAULTS if w.get(k) != CUSTOM_DEFAULTS[k]]
    if changed and w["type"] != "custom":
        raise InputError(f"water.{changed[0]} applies only to water.type = 'custom', not {w['type']!r}")
    custom = {k: w[k] for k in CUSTOM_DEFAULTS} if w["type"] == "custom" else {}
    phase_kw = {}
    if w["phase"] == "henyey-greenstein" and w["phase_g"] is not None:
        phase_kw["phase_g"] = w["phase_g"]
    if w["phase"] == "fournier-forand" and w["backscatter_fraction"] is not None:
        phase_kw["backscatter_fraction"] = w["backscatter_fraction"]
    return water_body(w["type"], temperature_c=w["temperature_c"], salinity_psu=w["salinity_psu"],
                      source=w["source"], phase=w["phase"], scattering=w["scattering"],
                      kd_calibration=w["kd_calibration"], **phase_kw, **custom)


def _relative_to(base_dir: str, name):
    """A CSV named in a scene file is found next to the file when it is not where we run."""
    from pathlib import Path

    if isinstance(name, str) and name.lower().endswith(".csv"):
        p = Path(name)
        if not p.is_absolute() and not p.exists() and base_dir:
            return str(Path(base_dir) / p)
    return name


def _textured(parts, obj: dict, base_dir: str, *, where: str) -> list:
    """Parts with a :class:`texture.Mix` (from ``material_mix`` or from the geometry) split into
    one part per material; ``material_mix`` replaces ``material`` on the parts that have it."""
    own = _relative_to(base_dir, obj["material"])
    out = []
    for j, part in enumerate(parts):
        m = part.material
        if obj.get("material_mix") and str(m) == str(own):
            m = texture.mix({_relative_to(base_dir, n): w for n, w in obj["material_mix"].items()},
                            patch_m=obj["patch_m"], seed=seeds.derive(obj["seed"], "part", j),
                            where=f"{where}.material_mix", pattern=obj["mix_pattern"],
                            patch_min_m=obj["patch_min_m"])
        if isinstance(m, texture.Mix):
            out.extend(geometry.Part(sub, name) for sub, name, _ in texture.split(part.mesh, m))
        else:
            out.append(part)
    return out


def resolve(spec: dict) -> ResolvedScene:
    """Build water, light, camera, ISP and meshes for a spec from :func:`colorshift.sim.scene.spec.load_scene`."""
    base_dir = spec["scene"].get("base_dir") or ""
    cam = dict(spec["camera"])
    cam["sensitivity"] = _relative_to(base_dir, cam["sensitivity"])
    cam["filters"] = [_relative_to(base_dir, f) for f in cam["filters"]]
    water = _water(spec["water"])
    sun, sky = spec["sun"], spec["sky"]
    illum = illumination(sun_zenith_deg=sun["zenith_deg"], sun_azimuth_deg=sun["azimuth_deg"],
                         sun_enabled=sun["enabled"], sun_cct_k=sun["cct_k"],
                         sun_irradiance_560_w_m2_nm=sun["irradiance_560_w_m2_nm"],
                         sky_enabled=sky["enabled"], sky_radiance_560_w_m2_sr_nm=sky["radiance_560_w_m2_sr_nm"],
                         refractive_index=spec["surface"]["refractive_index"])
    if not (illum.has_sun or illum.has_sky):
        raise InputError("both sun and sky are off: the scene would be black")
    cam_sens = camera_by_name(cam["sensitivity"])
    responses = image_responses(cam_sens, cam["filters"])
    isp_spec = spec["isp"]
    wb = isp_spec["white_balance"]
    isp = ISPSettings(exposure=isp_spec["exposure"], auto_key=isp_spec["auto_key"],
                      white_balance=tuple(wb) if isinstance(wb, list) else wb, noise=isp_spec["noise"],
                      full_well_electrons=isp_spec["full_well_electrons"],
                      read_noise_electrons=isp_spec["read_noise_electrons"], bit_depth=isp_spec["bit_depth"],
                      encoding=isp_spec["encoding"], jpeg_quality=isp_spec["jpeg_quality"] or None)
    pose = camera_pose(cam)
    if pose.forward[1] <= 0:
        raise InputError("the target is behind the camera: camera.yaw_deg must lie strictly between -90 and 90")

    names: list[str] = []
    spectra: list[np.ndarray] = []
    meshes: list[SceneMesh] = []
    # The vertices of the objects a later object's "on" names (only those: a wall is a million).
    wanted = {obj["on"] for obj in spec["objects"] if obj.get("on")}
    surfaces: dict[str, np.ndarray] = {}
    for i, obj in enumerate(spec["objects"]):
        built = geometry.build({**obj, "material": _relative_to(base_dir, obj["material"])}, cam,
                               base_dir=base_dir or ".", surfaces=surfaces)
        if obj["name"] in wanted and obj["name"] not in surfaces:
            surfaces[obj["name"]] = np.concatenate([np.asarray(p.mesh.vertices) for p in built])
        for part in _textured(built, obj, base_dir, where=f"objects.{i}"):
            key = str(part.material)
            if key not in names:
                names.append(key)
                spectra.append(materials.reflectance(part.material))
            top = float(part.mesh.vertices[:, 2].max())
            if top > 0:
                raise InputError(f"objects.{i} ({obj['kind']}) reaches {top:.2f} m above the surface; "
                                 "everything must stay below z = 0 (depth > 0)")
            oid = obj["object_id"] if obj["object_id"] is not None else i + 1
            meshes.append(SceneMesh(part, names.index(key), oid))
    if not meshes:
        raise InputError("the scene has no [[objects]]: add at least one (e.g. a wall)")
    from colorshift.sim.light import caustics

    pattern = None
    if spec.get("caustics", {}).get("enabled"):
        caustics.check_integrator(spec)
        if illum.has_sun:
            pattern = caustics.pattern(spec["caustics"], refractive_index=illum.refractive_index,
                                       sun_travel_direction=illum.sun_travel_direction)
    return ResolvedScene(spec, water, illum, cam_sens, responses, isp, pose, tuple(meshes), tuple(names),
                         np.stack(spectra), pattern)
