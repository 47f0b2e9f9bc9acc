"""Building blocks of the reef generators: fractal noise, face budgets, closed meshes, placement.

Every generator draws from one ``numpy.random.Generator`` (PCG64 of the object's ``seed``) in a
fixed order, so the same seed gives the same vertices bit for bit. Solids are made only of
operations that keep a closed triangle mesh closed and free of self-intersections:

* a *star-shaped* solid: the unit icosphere's vertices moved along their own directions to a
  positive radius r(direction) (a sphere mapped radially stays an embedded closed surface);
* a *vertical shear and scale*: (x, y, z) -> (x, y, s z + f(x, y)) with s > 0, a bijection of
  space (so a closed, embedded surface stays one);
* a *squeeze* of what lies below a base plane into a thin layer under it (the flat foot of a
  coral head or a rock): a strictly increasing map of z, so again a bijection;
* a *tube*: a circle swept along a polyline with rotation-minimising frames, closed at both ends
  by a fan to an end point.

Several such solids that overlap (branches of a branching coral, the stalk and plate of a table
coral) are concatenated into one mesh: each piece is closed, so the mesh is watertight in
trimesh's sense (every edge shared by exactly two faces) and the surface the camera sees is the
union's outer surface; the parts inside other parts are never hit by a camera ray first.
"""

from __future__ import annotations

import numpy as np
import trimesh

from colorshift.errors import InputError


def fractal_noise_3d(rng, points: np.ndarray, *, wavelength_m: float, octaves: int, gain: float = 0.5,
                     modes: int = 12) -> np.ndarray:
    """Multi-octave (fractal) band-limited noise at ``points`` (n, 3), RMS about 1.

    Octave k is a sum of ``modes`` random plane waves of wavelength ``wavelength_m / 2**k`` and
    amplitude ``gain**k`` (gain 0.5: a 1/f^2 power spectrum per octave, fractal Brownian relief)."""
    p = np.asarray(points, dtype=float)
    out = np.zeros(len(p))
    total = 0.0
    for k in range(int(octaves)):
        amp = gain ** k
        lam = wavelength_m / 2.0 ** k
        dirs = rng.normal(size=(modes, 3))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        scale = np.exp(rng.uniform(-0.35, 0.35, modes))        # spread within the octave
        phase = rng.uniform(0, 2 * np.pi, modes)
        out += amp * np.cos(p @ (dirs.T * (2 * np.pi / lam * scale)) + phase).sum(axis=1) * np.sqrt(2.0 / modes)
        total += amp * amp
    return out / np.sqrt(max(total, 1e-12))


def fractal_noise_2d(rng, x: np.ndarray, y: np.ndarray, **kw) -> np.ndarray:
    """:func:`fractal_noise_3d` on the plane z = 0 (same arguments), shaped like ``x``."""
    pts = np.stack([np.ravel(x), np.ravel(y), np.zeros(np.size(x))], -1)
    return fractal_noise_3d(rng, pts, **kw).reshape(np.shape(x))


def icosphere_for_budget(max_faces: int, *, kind: str, pieces: int = 1, max_subdivisions: int = 6):
    """The finest unit icosphere (20 * 4**s faces) of which ``pieces`` fit in ``max_faces``."""
    for s in range(max_subdivisions, -1, -1):
        if pieces * 20 * 4 ** s <= max_faces:
            return trimesh.creation.icosphere(subdivisions=s)
    raise InputError(f"{kind}: max_faces = {max_faces} is too small; it needs at least {pieces * 20} faces "
                     f"({pieces} piece(s) of 20)")


def star_solid(*, sphere: trimesh.Trimesh, radius, squash: float = 1.0) -> trimesh.Trimesh:
    """A star-shaped closed mesh: unit-sphere vertex directions times ``radius`` (a function of the
    (n, 3) directions, or a number), z scaled by ``squash`` (> 0)."""
    dirs = np.asarray(sphere.vertices, dtype=float)
    dirs = dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
    r = radius(dirs) if callable(radius) else np.full(len(dirs), float(radius))
    v = dirs * np.maximum(r, 1e-4)[:, None]
    v[:, 2] *= squash
    return trimesh.Trimesh(v, np.array(sphere.faces), process=False)


def clamp_base(mesh: trimesh.Trimesh, z0: float, *, squeeze: float = 0.02) -> trimesh.Trimesh:
    """What lies below z = ``z0`` squeezed onto a thin layer under it (z - z0 scaled by ``squeeze``):
    a nearly flat foot. A strictly increasing map of z, so a bijection of space: unlike a clamp it
    cannot fold faces onto each other (which would leave vertices with no normal)."""
    v = np.array(mesh.vertices)
    below = v[:, 2] < z0
    v[below, 2] = z0 + squeeze * (v[below, 2] - z0)
    return trimesh.Trimesh(v, np.array(mesh.faces), process=False)


def _frames(points: np.ndarray):
    """Rotation-minimising frames (tangent, normal, binormal) along a polyline (double reflection)."""
    t = np.gradient(points, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    a = np.array([1.0, 0.0, 0.0]) if abs(t[0, 0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    n = [np.cross(t[0], a) / np.linalg.norm(np.cross(t[0], a))]
    for i in range(len(points) - 1):
        v1 = points[i + 1] - points[i]
        c1 = v1 @ v1
        r = n[-1] - (2 / c1) * (v1 @ n[-1]) * v1
        tl = t[i] - (2 / c1) * (v1 @ t[i]) * v1
        v2 = t[i + 1] - tl
        c2 = v2 @ v2
        nn = r - (2 / c2) * (v2 @ r) * v2 if c2 > 1e-18 else r
        n.append(nn / np.linalg.norm(nn))
    n = np.array(n)
    return t, n, np.cross(t, n)


def tube(points: np.ndarray, radii: np.ndarray, *, sections: int, cap_m: float | None = None) -> trimesh.Trimesh:
    """A closed tube: circles of ``radii`` around ``points`` (m, m >= 2), ``sections`` around, both
    ends closed by a fan to a point ``cap_m`` (default the end radius) beyond the end."""
    p = np.asarray(points, dtype=float)
    r = np.asarray(radii, dtype=float)
    t, n, b = _frames(p)
    ang = np.linspace(0, 2 * np.pi, sections, endpoint=False)
    ring = np.cos(ang)[None, :, None] * n[:, None, :] + np.sin(ang)[None, :, None] * b[:, None, :]
    v = (p[:, None, :] + r[:, None, None] * ring).reshape(-1, 3)
    m = len(p)
    start = p[0] - t[0] * (r[0] if cap_m is None else cap_m)
    end = p[-1] + t[-1] * (r[-1] if cap_m is None else cap_m)
    v = np.concatenate([v, [start, end]])
    i = np.arange(m - 1)[:, None] * sections
    j = np.arange(sections)[None, :]
    a, bb = i + j, i + (j + 1) % sections
    c, d = a + sections, bb + sections
    side = np.concatenate([np.stack([a, bb, c], -1).reshape(-1, 3), np.stack([bb, d, c], -1).reshape(-1, 3)])
    js = np.arange(sections)
    s0, s1 = m * sections, m * sections + 1
    cap0 = np.stack([np.full(sections, s0), (js + 1) % sections, js], -1)
    last = (m - 1) * sections
    cap1 = np.stack([np.full(sections, s1), last + js, last + (js + 1) % sections], -1)
    mesh = trimesh.Trimesh(v, np.concatenate([side, cap0, cap1]), process=False)
    return outward(mesh)


def outward(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Faces wound so that the normals point out of the closed mesh (positive signed volume)."""
    v = np.asarray(mesh.vertices)[np.asarray(mesh.faces)]
    vol = np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0
    if vol < 0:
        mesh = trimesh.Trimesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)[:, ::-1], process=False)
    return mesh


def merge(meshes) -> trimesh.Trimesh:
    """One mesh of closed pieces (vertices not shared between pieces: each keeps its own normals)."""
    vs, fs, base = [], [], 0
    for m in meshes:
        vs.append(np.asarray(m.vertices, dtype=float))
        fs.append(np.asarray(m.faces) + base)
        base += len(m.vertices)
    return trimesh.Trimesh(np.concatenate(vs), np.concatenate(fs), process=False)


def placement_rotation(tilt_deg: float = 0.0, yaw_deg: float = 0.0) -> np.ndarray:
    """The 3 x 3 rotation of :func:`place`: its columns are the local x, y and growth (+z) axes in
    the world."""
    tilt = trimesh.transformations.rotation_matrix(np.radians(tilt_deg), [1, 0, 0])[:3, :3]
    yaw = trimesh.transformations.rotation_matrix(-np.radians(yaw_deg), [0, 0, 1])[:3, :3]
    return yaw @ tilt


def place(mesh: trimesh.Trimesh, *, base_m, tilt_deg: float = 0.0, yaw_deg: float = 0.0) -> trimesh.Trimesh:
    """A solid built growing along +z from the origin, tilted by ``tilt_deg`` towards the camera
    (about x: 90 grows along -y, out of a wall that faces the camera), turned by ``yaw_deg`` about
    the vertical, and moved to ``base_m`` = [x, y, depth] (world z = -depth)."""
    x, y, d = base_m
    v = np.asarray(mesh.vertices) @ placement_rotation(tilt_deg, yaw_deg).T + np.array([x, y, -d], dtype=float)
    return trimesh.Trimesh(v, np.array(mesh.faces), process=False)
