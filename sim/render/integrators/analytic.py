"""``render.integrator = "analytic"``: the closed-form model over the scene's own meshes.

One ray per pixel, through the pixel centre (:func:`colorshift.pinhole.ray_directions`, the rays of
:meth:`colorshift.sim.scene.resolve.CameraPose.ray_directions`), is intersected with the resolved
meshes by Mitsuba's ``scene.ray_intersect`` (the same triangles, with the same smooth vertex
normals, that the Monte-Carlo integrators see). The hit gives the ground truth of
:data:`colorshift.sim.render.integrators.common.GROUND_TRUTH`, and :func:`colorshift.sim.analytic.linear_images`
images it: direct sun and sky light attenuated by c = a + b along the sun path and the range,
Lambertian surfaces. Not modelled: cast shadows, sky light blocked by the scene, interreflection,
in-scattered light (backscatter) and blur, and pixel footprints (no anti-aliasing: a pixel is its
centre). The images are deterministic: ``render.spp`` and ``render.seed`` do not change them.

So ``analytic`` and the Monte-Carlo integrators differ only in how light is computed, never in what
the scene is: every pixel that a render marks valid sees the object the analytic ray sees,
up to the pixel's footprint.
"""

from __future__ import annotations

import time

import numpy as np

from colorshift.sim.scene.resolve import ResolvedScene
from colorshift.sim.render.integrators.common import GROUND_TRUTH

NAME = "analytic"


def _groups(resolved: ResolvedScene) -> dict[tuple[int, int], list]:
    """Meshes by (material index, object id): what the ground truth tells apart. A dive wall of
    hundreds of patches is a handful of Mitsuba meshes, which is most of the speed of this integrator."""
    groups: dict[tuple[int, int], list] = {}
    for sm in resolved.meshes:
        groups.setdefault((sm.material_index, sm.object_id), []).append(sm.part.mesh)
    return groups


def _mitsuba_meshes(resolved: ResolvedScene):
    """A Mitsuba scene of the resolved meshes only (no sensor, no lights, no medium), and the
    lookup tables shape id -> material index and object id."""
    import drjit as dr
    import mitsuba as mi
    import trimesh

    from colorshift.sim.render.mitsuba_scene import _mesh, mesh_name

    scene_dict: dict = {"type": "scene"}
    keys = {}
    for i, ((mat, oid), parts) in enumerate(_groups(resolved).items()):
        name = mesh_name(i, oid)
        # Parts share no vertices, so the merged mesh's vertex normals are each part's own (those
        # of the renderer's meshes), computed here in one call instead of one per part.
        merged = trimesh.Trimesh(np.concatenate([p.vertices for p in parts]),
                                 np.concatenate(_offset_faces(parts)), process=False)
        scene_dict[name] = _mesh(name, merged, {"type": "diffuse"})
        keys[name] = (mat, oid)
    scene = mi.load_dict(scene_dict)
    pairs = [(int(dr.reinterpret_array(mi.UInt32, mi.ShapePtr(s))[0]), keys[s.id()]) for s in scene.shapes()]
    size = max(s for s, _ in pairs) + 1
    mat_of = np.zeros(size, np.int64)
    obj_of = np.zeros(size, np.int64)
    for sid, (mat, oid) in pairs:
        mat_of[sid], obj_of[sid] = mat, oid
    return scene, mat_of, obj_of


def _offset_faces(parts) -> list[np.ndarray]:
    out, base = [], 0
    for p in parts:
        out.append(np.asarray(p.faces) + base)
        base += len(p.vertices)
    return out


def trace(resolved: ResolvedScene) -> dict[str, np.ndarray]:
    """Ground truth at the pixel centres (H x W float64 maps, :data:`GROUND_TRUTH` names; 0 where
    nothing is hit, material -1 there), as the renderer's ``ground_truth.exr`` holds it."""
    import drjit as dr
    import mitsuba as mi

    from colorshift.sim.render.variants import use_variant

    if mi.variant() is None:     # called on its own (tests, tools), not through the Renderer
        use_variant(resolved.spec["render"]["variant"])
    pose = resolved.pose
    d = pose.ray_directions()
    shape = d.shape[:2]
    flat = d.reshape(-1, 3)
    n = len(flat)
    scene, mat_of, obj_of = _mitsuba_meshes(resolved)
    o = np.asarray(pose.origin, dtype=float)
    if mi.variant().startswith("scalar"):
        t = np.zeros(n)
        hit = np.zeros(n, bool)
        normal = np.zeros((n, 3))
        sid = np.zeros(n, np.int64)
        for k in range(n):  # the scalar variant traces one ray at a time
            si = scene.ray_intersect(mi.Ray3f(mi.Point3f(*o), mi.Vector3f(*flat[k])))
            if si.is_valid():
                hit[k], t[k] = True, float(si.t)
                normal[k] = np.array(si.sh_frame.n, dtype=float)
                sid[k] = int(dr.reinterpret_array(mi.UInt32, si.shape))
    else:
        f32 = flat.astype(np.float32)
        ray = mi.Ray3f(mi.Point3f(*[np.full(n, o[k], np.float32) for k in range(3)]),
                       mi.Vector3f(f32[:, 0], f32[:, 1], f32[:, 2]))
        si = scene.ray_intersect(ray)
        hit = np.array(si.is_valid(), dtype=bool)
        t = np.where(hit, np.array(si.t, dtype=float), 0.0)
        normal = np.array(si.sh_frame.n, dtype=float).T
        sid = np.where(hit, np.array(dr.reinterpret_array(mi.UInt32, si.shape), dtype=np.int64), 0)
    sid = np.clip(sid, 0, len(mat_of) - 1)
    normal = np.where((np.sum(normal * flat, axis=1) > 0)[:, None], -normal, normal)   # face the camera
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    p = o + t[:, None] * flat
    depth = np.where(hit, np.maximum(-p[:, 2], 0.0), 0.0)
    sun_path = depth / np.cos(resolved.illumination.sun_water_angle_rad)
    maps = {"range": t, "z": np.where(hit, t * (flat @ pose.forward), 0.0), "depth": depth,
            "sun_path": sun_path, "path": np.where(hit, sun_path + t, 0.0),
            "normal.X": np.where(hit, normal[:, 0], 0.0), "normal.Y": np.where(hit, normal[:, 1], 0.0),
            "normal.Z": np.where(hit, normal[:, 2], 0.0),
            "object_id": np.where(hit, obj_of[sid], 0).astype(float),
            "material": np.where(hit, mat_of[sid], -1).astype(float), "valid": hit.astype(float)}
    assert tuple(maps) == GROUND_TRUTH
    return {k: v.reshape(shape) for k, v in maps.items()}


def linear(resolved: ResolvedScene, gt: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Linear camera-RGB images (H x W x 3 float64) of the traced pixels, :mod:`colorshift.sim.analytic`."""
    from colorshift.sim.analytic import PixelGeometry, linear_images

    valid = gt["valid"] == 1.0
    normal = np.stack([gt["normal.X"], gt["normal.Y"], gt["normal.Z"]], axis=-1)
    sun = None
    if resolved.caustics is not None:     # the sun's irradiance pattern at each seen point
        p = resolved.pose.origin + gt["range"][..., None] * resolved.pose.ray_directions()
        sun = np.where(valid, resolved.caustics.factor(p.reshape(-1, 3)).reshape(valid.shape), 0.0)
    geom = PixelGeometry(range_m=gt["range"], depth_m=gt["depth"], normal=normal,
                         material=np.where(valid, gt["material"], 0).astype(int), valid=valid, sun_visible=sun)
    return linear_images(geom, resolved.reflectance, resolved.water, resolved.illumination, resolved.responses)


def render(resolved: ResolvedScene, *, variant: str, spp: int, seed: int):
    """A :class:`colorshift.sim.render.render.RenderResult` of the analytic model (module docstring);
    ``spp`` is accepted for the renderer's signature and unused (the result says 1)."""
    from colorshift.sim.render.render import RenderResult

    t0 = time.perf_counter()
    gt = trace(resolved)
    t1 = time.perf_counter()
    images = {name: v.astype(np.float32) for name, v in linear(resolved, gt).items()}
    t2 = time.perf_counter()
    gt = {k: v.astype(np.float32) for k, v in gt.items()}
    timings = {"build_s": t1 - t0, "render_s": t2 - t1, "total_s": t2 - t0}
    # One ray per pixel whatever render.spp says: the result records what was done.
    return RenderResult(resolved, images, gt, variant, NAME, 1, int(seed), 1, timings)
