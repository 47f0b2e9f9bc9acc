"""The sweep's case scene for the Mitsuba renderer: the fast scene, drawn with real geometry.

:func:`scene_for_case` turns :class:`colorshift.validation.cases.fast.FastCaseParams` into a scene dict for
:mod:`colorshift.sim.scene.spec`: the same wall (0.5 m patches of the same materials, the same seeded
layout), the same hemispherical coral heads (spheres centred on the wall plane) and the same
sandy bottom as :func:`colorshift.validation.cases.fast.trace`, so that a sweep gives comparable rows with
``fast = true`` (analytic, no shadows, no scattered light) and ``fast = false`` (rendered: cast
shadows, interreflection, in-scattered light; with ``volpathmis``, all orders of scattering).

:func:`render_case` renders a case and returns the pieces of the sweep's
:class:`colorshift.validation.sweeps.runners.CaseData` (as the fast runner does): the linear pair, K
noise realisations of the camera pipeline, ground truth from the render's own rays, and the
render's meta.
"""

from __future__ import annotations

import numpy as np

from colorshift.errors import InputError

from colorshift.validation.cases import fast as fc

#: Extra margin (m) of wall drawn beyond the camera's view.
WALL_MARGIN_M = 1.0


def _wall_frame(p: fc.FastCaseParams):
    cam = np.array([0.0, 0.0, -p.depth_m])
    forward, _, _ = fc.camera_frame(p.pitch_deg)
    yaw = np.radians(p.wall_yaw_deg)
    n_wall = np.array([-np.sin(yaw), -np.cos(yaw), 0.0])
    u_axis = np.array([np.cos(yaw), -np.sin(yaw), 0.0])
    w0 = cam + p.range_m * forward
    return cam, w0, n_wall, u_axis


def _visible_u_range(p: fc.FastCaseParams, cam, w0, n_wall, u_axis):
    """u-extent of the wall seen by the camera (corner rays, clipped where they miss)."""
    rays = fc.camera_rays(width=p.width, height=p.height, fov_deg=p.fov_deg, pitch_deg=p.pitch_deg)
    edge = np.concatenate([rays[0], rays[-1], rays[:, 0], rays[:, -1]])
    dn = edge @ n_wall
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(dn < -1e-9, ((w0 - cam) @ n_wall) / dn, np.nan)
    t = np.where((t > 0) & (t < 200.0), t, np.nan)
    u = ((cam + t[:, None] * edge) - w0) @ u_axis
    if not np.any(np.isfinite(u)):
        raise InputError("the wall is not in view: lower wall_yaw_deg or the pitch")
    return float(np.nanmin(u)) - WALL_MARGIN_M, float(np.nanmax(u)) + WALL_MARGIN_M


def scene_objects(p: fc.FastCaseParams) -> list[dict]:
    cam, w0, n_wall, u_axis = _wall_frame(p)
    z_bottom = -(p.depth_m + p.camera_height_m) if p.bottom else -(p.depth_m + 50.0)
    u0, u1 = _visible_u_range(p, cam, w0, n_wall, u_axis)
    s = fc.PATCH_SIZE_M
    objects = []
    iu = np.arange(int(np.floor(u0 / s)), int(np.floor(u1 / s)) + 1)
    iv = np.arange(int(np.floor((z_bottom - w0[2]) / s)), int(np.ceil(-w0[2] / s)))
    IU, IV = np.meshgrid(iu, iv, indexing="ij")
    mats = np.asarray(fc.WALL_MATERIALS)[(fc._hash_uniform(p.texture_seed, IU, IV, 0)
                                          * len(fc.WALL_MATERIALS)).astype(int)]
    for a, b, m in zip(IU.ravel(), IV.ravel(), mats.ravel()):
        v_lo, v_hi = max(b * s, z_bottom - w0[2]), min((b + 1) * s, -w0[2] - 1e-3)
        if v_hi <= v_lo:
            continue
        centre = w0 + (a + 0.5) * s * u_axis + np.array([0.0, 0.0, 0.5 * (v_lo + v_hi)])
        objects.append({"kind": "plane", "name": "wall", "object_id": fc.OBJECT_IDS["wall"],
                        "material": fc.MATERIAL_NAMES[fc.MATERIALS[m]],
                        "center_m": [float(centre[0]), float(centre[1]), float(-centre[2])],
                        "size_m": [s, float(v_hi - v_lo)], "yaw_deg": p.wall_yaw_deg})
    if p.relief:
        c = fc.RELIEF_CELL_M
        ju = np.arange(int(np.floor(u0 / c)), int(np.floor(u1 / c)) + 1)
        jv = np.arange(int(np.floor((z_bottom - w0[2]) / c)), int(np.ceil(-w0[2] / c)))
        JU, JV = np.meshgrid(ju, jv, indexing="ij")
        occ, cu, cv, rad, rmat = fc._relief_cell(p.texture_seed, JU, JV)
        for k in np.flatnonzero(occ.ravel()):
            centre = w0 + cu.ravel()[k] * u_axis + np.array([0.0, 0.0, cv.ravel()[k]])
            r = float(rad.ravel()[k])
            if centre[2] + r >= 0 or centre[2] - r < z_bottom - 10:
                continue
            objects.append({"kind": "sphere", "name": "relief", "object_id": fc.OBJECT_IDS["relief"],
                            "material": fc.MATERIAL_NAMES[fc.MATERIALS[int(rmat.ravel()[k])]],
                            "center_m": [float(centre[0]), float(centre[1]), float(-centre[2])],
                            "radius_m": r})
    if p.bottom:
        objects.append({"kind": "sand", "name": "bottom", "object_id": fc.OBJECT_IDS["bottom"],
                        "material": fc.MATERIAL_NAMES["sand"],
                        "depth_m": p.depth_m + p.camera_height_m, "size_m": [80.0, 80.0],
                        "ripple_height_m": 0.0, "cell_m": 4.0})
    return objects


def _isp_dict(isp) -> dict:
    d = isp.describe()
    out = {k: d[k] for k in ("exposure", "auto_key", "white_balance", "noise", "full_well_electrons",
                             "read_noise_electrons", "bit_depth", "encoding")}
    out["jpeg_quality"] = int(d["jpeg_quality"] or 0)
    return out


def scene_for_case(p: fc.FastCaseParams, *, spp: int, integrator: str, seed: int) -> dict:
    """A raw scene dict (for :func:`colorshift.sim.scene.spec.check_scene_dict`) of the fast case ``p``."""
    water = {"type": p.water, "temperature_c": p.temperature_c, "salinity_psu": p.salinity_psu,
             "source": p.water_source, "scattering": p.scattering, **p.water_constituents}
    return {
        "scene": {"name": "sweep case", "description": "colorshift.validation.cases.render"},
        "water": water,
        "sun": {"enabled": p.sun_enabled, "zenith_deg": p.sun_zenith_deg, "azimuth_deg": p.sun_azimuth_deg},
        "sky": {"enabled": p.sky_enabled, "radiance_560_w_m2_sr_nm": p.sky_radiance_560_w_m2_sr_nm},
        "camera": {"depth_m": p.depth_m, "range_m": p.range_m, "pitch_deg": p.pitch_deg, "width": p.width,
                   "height": p.height, "fov_deg": p.fov_deg, "sensitivity": p.camera,
                   "filters": list(p.filters)},
        "isp": _isp_dict(p.isp),
        "render": {"spp": int(spp), "seed": int(seed) % (2**31 - 1), "integrator": integrator},
        "objects": scene_objects(p),
    }


def render_case(case, *, params: fc.FastCaseParams | None, spp: int, integrator: str, realisations: int,
                isp=None) -> dict:
    """Render one sweep case; returns the pieces of the sweep's CaseData.

    ``params`` is the fast scene to draw, or None for a ``scene`` file case (``case.values``
    holds the path; ``width``/``height`` and, when ``isp`` is given, the camera pipeline are
    overridden). Noise realisation i uses seed SeedSequence([case.seed, i]).
    """
    from colorshift.sim.camera.isp import process_pair
    from colorshift.sim.render.output import build_meta
    from colorshift.sim.render.render import render
    from colorshift.sim.scene.resolve import resolve
    from colorshift.sim.scene.spec import check_scene_dict, load_scene

    seed = int(case.seed) % (2**31 - 1)
    if params is not None:
        spec = check_scene_dict(scene_for_case(params, spp=spp, integrator=integrator, seed=seed))
    else:
        over = [f"render.spp={int(spp)}", f'render.integrator="{integrator}"', f"render.seed={seed}"]
        for key in ("width", "height"):
            if key in case.values and case.values[key] is not None:
                over.append(f"camera.{key}={int(case.values[key])}")
        spec = load_scene(case.resolved["scene_path"], over)
    resolved = resolve(spec)
    if isp is not None:
        from dataclasses import replace

        resolved = replace(resolved, isp=isp)
    result = render(resolved, progress=False)
    filt = resolved.responses.image_names[1]
    reals = []
    for i in range(int(realisations)):
        s = int(np.random.SeedSequence([int(case.seed), i]).generate_state(1)[0])
        u, fs = process_pair(result.linear["none"], {filt: result.linear[filt]}, resolved.isp, seed=s)
        isp_meta = {"none": u.meta(), filt: fs[filt].meta()}
        for name in resolved.responses.image_names[2:]:
            isp_meta[name] = isp_meta[filt]  # only the first filter is processed for the sweep
        meta = build_meta(result, isp_meta, s)
        meta["filters"] = [filt]
        meta["images"] = {"unfiltered": {**meta["images"]["unfiltered"]},
                          "filtered": {**meta["images"]["filtered"]}}
        reals.append((u, fs[filt], meta))
    gt = result.ground_truth
    valid = gt["valid"] == 1.0
    truth = {k: np.where(valid, gt[k].astype(np.float64), np.nan) for k in ("range", "z", "depth", "sun_path", "path")}
    truth["normal"] = np.stack([gt["normal.X"], gt["normal.Y"], gt["normal.Z"]], -1).astype(np.float64)
    truth["object_id"] = gt["object_id"].astype(int)
    truth["material"] = gt["material"].astype(int)
    truth["valid"] = valid
    return {"linear_unfiltered": result.linear["none"], "linear_filtered": result.linear[filt],
            "realisations": reals, "truth": truth}
