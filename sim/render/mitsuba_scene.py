"""Building the Mitsuba scene from a :class:`colorshift.sim.scene.resolve.ResolvedScene`.

* Objects: in-memory triangle meshes with two-sided diffuse BSDFs whose reflectance is the
  material's spectrum (1 nm, 360-830 nm).
* Camera: a pinhole ``perspective`` sensor at the camera pose; ``hdrfilm`` with a box filter,
  one luminance channel (unused) plus the integrator's AOVs; the sampler is ``render.sampler``
  (``multijitter`` by default: stratified in every dimension, each sample still uniform).
* ``beer-lambert`` and ``full-transport``: nothing else. The water, sun and sky live in the integrator's tables.
* ``volpath``/``volpathmis`` (docs/design.md section 4): the water is a ``homogeneous`` medium with
  sigma_t = c(l) and albedo = b(l)/c(l) over 360-830 nm and the per-wavelength phase function
  ``colorshift_water_phase`` (:mod:`colorshift.sim.render.phase_tables`), inside
  a large box with a ``null`` BSDF whose top face is the flat surface z = 0; the camera sits in
  it. The sun is a ``directional`` emitter along the *refracted* direction with the refracted
  beam's irradiance (a delta light behind a specular interface could not be reached); the sky
  is an ``envmap`` holding Snell's window, T n^2 L_sky inside, 0 outside. A grey environment
  map in a spectral variant radiates Mitsuba's D65, which is why the sky spectrum is D65.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from colorshift.sim.scene.resolve import ResolvedScene
from colorshift.sim.spectral import GRID_NM
from colorshift.sim.render.integrators.common import SceneConstants
from colorshift.sim.render.light_tables import light_tables
from colorshift.sim.render.phase_tables import water_phase

BOX_HALF_WIDTH_M = 1000.0
BOX_DEPTH_M = 1000.0
ENVMAP_ROWS = 2048


def _spectrum(values: np.ndarray, step: int = 1) -> dict:
    wl = GRID_NM[::step]
    v = np.asarray(values, dtype=float)[::step]
    return {"type": "irregular", "wavelengths": ", ".join(f"{x:g}" for x in wl),
            "values": ", ".join(f"{x:.9g}" for x in v)}


def _mesh(name: str, tm, bsdf: dict) -> "mi.Mesh":
    """An in-memory Mitsuba mesh (vertex normals for smooth shading) carrying its BSDF."""
    v = np.asarray(tm.vertices, dtype=np.float32)
    f = np.asarray(tm.faces, dtype=np.uint32)
    n = np.asarray(tm.vertex_normals, dtype=np.float32)
    props = mi.Properties()
    props["bsdf"] = mi.load_dict(bsdf)
    m = mi.Mesh(name, len(v), len(f), props, has_vertex_normals=True)
    params = mi.traverse(m)
    params["vertex_positions"] = dr.ravel(mi.TensorXf(v))
    params["faces"] = dr.ravel(mi.TensorXu(f))
    params["vertex_normals"] = dr.ravel(mi.TensorXf(n))
    params.update()
    return m


def mesh_name(index: int, object_id: int) -> str:
    return f"obj{object_id:05d}_part{index:05d}"


def _sky_bitmap(resolved: ResolvedScene, scale: float) -> "mi.Bitmap":
    theta = (np.arange(ENVMAP_ROWS) + 0.5) / ENVMAP_ROWS * np.pi
    row = resolved.illumination.sky_factor(theta) * scale
    img = np.repeat(row[:, None, None], 8, axis=1).repeat(3, axis=2).astype(np.float32)
    return mi.Bitmap(img)


def _envmap_white_560() -> float:
    """Radiance Mitsuba's envmap gives at 560 nm for a white (1, 1, 1) pixel."""
    em = mi.load_dict({"type": "envmap", "bitmap": mi.Bitmap(np.ones((4, 8, 3), np.float32))})
    si = dr.zeros(mi.SurfaceInteraction3f)
    si.wi = mi.Vector3f(0, 0, -1)
    si.wavelengths = mi.Spectrum(560.0, 560.0, 560.0, 560.0)
    return float(em.eval(si)[0][0])


def build(resolved: ResolvedScene, *, integrator: str, spp: int, seed: int,
          width: int | None = None, height: int | None = None):
    """Load the Mitsuba scene; returns ``(scene, n_channels)``: the loaded scene and the number of
    sensor channels (3 per image: the unfiltered one and each filter's)."""
    r = resolved
    spec = r.spec
    pose = r.pose
    n_channels = len(r.responses.image_names) * 3
    width = width or pose.width
    height = height or pose.height
    to_world = mi.ScalarTransform4f().look_at(origin=pose.origin.tolist(),
                                              target=(pose.origin + pose.forward).tolist(),
                                              up=pose.up.tolist())
    sensor = {"type": "perspective", "fov": pose.fov_deg, "fov_axis": "x", "to_world": to_world,
              "near_clip": 1e-3, "far_clip": 1e5,
              "film": {"type": "hdrfilm", "width": int(width), "height": int(height),
                       "pixel_format": "luminance", "rfilter": {"type": "box"}, "sample_border": False},
              "sampler": {"type": r.spec["render"]["sampler"], "sample_count": int(spp), "seed": int(seed)}}
    scene_dict: dict = {"type": "scene"}
    volumetric = integrator in ("volpath", "volpathmis")
    if integrator == "beer-lambert":
        scene_dict["integrator"] = {"type": "colorshift_beer_lambert", "channel_count": n_channels,
                                    "sky_samples": int(spec["render"]["sky_samples"]),
                                    "object_scattering": float(spec["render"]["object_scattering"]),
                                    "interreflection": bool(spec["render"]["interreflection"]),
                                    "sun_lobe": float(spec["render"]["sun_lobe"])}
    elif integrator == "full-transport":
        scene_dict["integrator"] = {"type": "colorshift_full_transport", "channel_count": n_channels,
                                    "max_depth": int(spec["render"]["max_depth"]),
                                    "sun_lobe": float(spec["render"]["sun_lobe"])}
    elif volumetric:
        scene_dict["integrator"] = {"type": "colorshift_channels", "channel_count": n_channels,
                                    "inner": {"type": integrator, "max_depth": int(spec["render"]["max_depth"])}}
    else:
        raise ValueError(f"unknown integrator {integrator!r}")

    bsdfs = [{"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": _spectrum(rho)}}
             for rho in r.reflectance]
    for i, sm in enumerate(r.meshes):
        name = mesh_name(i, sm.object_id)
        scene_dict[name] = _mesh(name, sm.part.mesh, bsdfs[sm.material_index])
    if volumetric:
        w = r.water
        c = w.attenuation_per_m
        albedo = np.clip(w.scattering_per_m / c, 0.0, 1.0)
        from colorshift.sim.render.phase_tables import mitsuba_phase_dict

        phase = mitsuba_phase_dict(water_phase(w), r.responses.weights.reshape(n_channels, -1).sum(axis=0))
        # An all-zero spectrum cannot be tabulated (Mitsuba wants probability mass): use 0.0.
        scene_dict["water"] = {"type": "homogeneous", "sigma_t": _spectrum(c),
                               "albedo": _spectrum(albedo) if np.any(albedo > 0) else 0.0,
                               "scale": 1.0, "phase": phase}
        sensor["medium"] = {"type": "ref", "id": "water"}
        box = (mi.ScalarTransform4f().translate([0.0, 0.0, -BOX_DEPTH_M / 2])
               .scale([BOX_HALF_WIDTH_M, BOX_HALF_WIDTH_M, BOX_DEPTH_M / 2]))
        scene_dict["water_boundary"] = {"type": "cube", "to_world": box, "bsdf": {"type": "null"},
                                        "interior": {"type": "ref", "id": "water"}}
        illum = r.illumination
        if illum.has_sun:
            scene_dict["sun"] = {"type": "directional", "direction": illum.sun_travel_direction.tolist(),
                                 "irradiance": _spectrum(illum.sun_underwater_irradiance_w_m2_nm)}
        if illum.has_sky:
            l560 = float(np.interp(560.0, GRID_NM, illum.sky_radiance_w_m2_sr_nm))
            scale = l560 / _envmap_white_560()
            scene_dict["sky"] = {"type": "envmap", "bitmap": _sky_bitmap(r, scale),
                                 "to_world": mi.ScalarTransform4f().rotate([1, 0, 0], 90)}
    scene_dict["sensor"] = sensor
    scene = mi.load_dict(scene_dict)
    consts = scene_constants(scene, r)
    tables = None
    if integrator == "beer-lambert":
        tables = light_tables(r)
        scene.integrator().configure(consts, tables, sun=r.illumination.has_sun, sky=r.illumination.has_sky,
                                      caustics=r.caustics)
    elif integrator == "full-transport":
        from colorshift.sim.render import quadrature

        phase = water_phase(r.water)
        scene.integrator().configure(consts, quadrature=quadrature.for_scene(r),
                                     attenuation_per_m=r.water.attenuation_per_m,
                                     scattering_per_m=r.water.scattering_per_m if r.water.scatters else
                                     np.zeros_like(r.water.attenuation_per_m),
                                     reflectance=r.reflectance, water_phase=phase,
                                     phase_sampling=phase.sampling_weights(
                                         r.responses.weights.reshape(n_channels, -1).sum(axis=0)),
                                     sun=r.illumination.has_sun, sky=r.illumination.has_sky)
    else:
        from colorshift.sim.spectral import trapezoid_weights

        weights = r.responses.weights.reshape(n_channels, -1)
        scene.integrator().configure(consts, weights / trapezoid_weights(GRID_NM)[None, :])
    return scene, n_channels


def scene_constants(scene, r: ResolvedScene) -> SceneConstants:
    shapes = scene.shapes()
    ids, mats, objs = [], [], []
    boundary = None
    names = {mesh_name(i, sm.object_id): sm for i, sm in enumerate(r.meshes)}
    for shape in shapes:
        sid = int(dr.reinterpret_array(mi.UInt32, mi.ShapePtr(shape))[0])
        sm = names.get(shape.id())
        if sm is None:
            boundary = sid
            continue
        ids.append(sid)
        mats.append(sm.material_index)
        objs.append(sm.object_id)
    illum = r.illumination
    return SceneConstants(shape_ids=ids, material_of_shape=mats, object_of_shape=objs,
                          origin=r.pose.origin, forward=r.pose.forward, to_sun=-illum.sun_travel_direction,
                          sun_travel=illum.sun_travel_direction, sun_sec=1.0 / np.cos(illum.sun_water_angle_rad),
                          refractive_index=illum.refractive_index,
                          window_half_angle=illum.snell_window_half_angle_rad, surface_shape_id=boundary,
                          sun_angular_radius_deg=float(r.spec["sun"].get("angular_radius_deg", 0.0))
                          if illum.has_sun else 0.0)
