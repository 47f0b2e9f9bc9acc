"""Spatially varying materials: one object, several measured spectra, in seeded patches.

A :class:`Mix` is a palette ``{material: area fraction}`` with a patch size. :func:`split` gives
every face of a mesh one material of the palette and returns one sub-mesh per material, so that
every integrator's per-shape material plumbing (beer-lambert's per-material tables, volpath's
per-shape BSDFs, the ground-truth ``material`` map) works unchanged and the material map stays
exact per face.

The assignment: for each material k a band-limited noise field F_k over 3-D space (a sum of
:data:`MODES` random plane waves with wavelengths log-uniform in ``patch_m`` x [0.25, 2], unit
RMS), evaluated at the face centroids; a face takes argmax_k (F_k + b_k), with the offsets b_k
found by bisection-like iteration so that the area fractions match the palette to within
:data:`FRACTION_TOLERANCE`. Multi-scale fields give patch edges at scales from a quarter of
``patch_m`` up, the texture natural reefs show between object and pixel scale. The fields are
drawn from ``colorshift.seeds.rng(seed, "material_mix", k)``: the same seed, the same faces.
Sub-meshes keep the parent's vertex normals, so shading is continuous across patch edges.

``pattern = "dead-leaves"`` (:func:`assign_dead_leaves`) instead covers the surface with
occluding discs ("leaves") whose radii follow p(r) ~ r^-3 between ``patch_min_m`` and
``patch_m``, each of one material drawn with the palette's fractions: G. Matheron's dead-leaves
model, which for that size law is scale invariant and gives images a 1/f^2 power spectrum (A. B.
Lee, D. Mumford and J. Huang, 'Occlusion models for natural images: a statistical study of a
scale-invariant dead leaves model', Int. J. Comput. Vision 41, 35-59 (2001), DOI
10.1023/A:1011109015675). It fills the scales between the object and the pixel, which the
noise-field pattern (wavelengths >= patch_m / 4) leaves smooth. The area fractions then match the
palette in expectation, not exactly (a few large leaves carry much of the area).

``pattern = "whole"`` gives every face of a part the same material, one draw from the palette's
fractions per part (seeded by the part): for objects made of many pieces, such as a field of
colonies (each colony one species, one colour), the fractions then hold over the pieces by count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from colorshift import seeds
from colorshift.errors import InputError

MODES = 48
FRACTION_TOLERANCE = 0.01
_ITERATIONS = 200
#: Choices of ``mix_pattern``.
PATTERNS = ("noise", "dead-leaves", "whole")
#: Dead leaves: leaves drawn uniformly over the surface, in expected coverings of it, before the
#: faces still bare get a leaf centred on them (exp(-COVERINGS) of the area is left to those).
COVERINGS = 6.0


@dataclass(frozen=True)
class Mix:
    """A palette of materials with area fractions (summing to 1) and a patch size, m."""

    materials: tuple
    fractions: tuple[float, ...]
    patch_m: float
    seed: int
    pattern: str = "noise"          # "noise", "dead-leaves" or "whole" (module docstring)
    patch_min_m: float = 0.01       # dead leaves: the smallest leaf radius, m

    def __str__(self) -> str:
        return "mix(" + ", ".join(f"{m}={f:.3g}" for m, f in zip(self.materials, self.fractions)) + ")"


def check_palette(where: str, value) -> dict:
    """A scene file's ``material_mix`` table, checked: ``{name: positive weight}``."""
    if not isinstance(value, dict) or not value or not all(
            isinstance(w, (int, float)) and not isinstance(w, bool) and np.isfinite(w) and w > 0
            for w in value.values()):
        raise InputError(f"{where} must be a table of material = positive weight "
                         f"(e.g. {{coral-inwater = 0.6, turf = 0.4}}), not {value!r}")
    return {str(n): float(w) for n, w in value.items()}


def mix(palette: dict, *, patch_m: float, seed: int, where: str = "material_mix", pattern: str = "noise",
        patch_min_m: float = 0.01) -> Mix:
    """A checked :class:`Mix` from ``{material: weight}`` (weights > 0, normalised to 1)."""
    if not isinstance(palette, dict) or not palette:
        raise InputError(f"{where} must be a table of material = weight, e.g. {{coral-inwater = 0.6, turf = 0.4}}")
    names, weights = [], []
    for name, w in palette.items():
        if isinstance(w, bool) or not isinstance(w, (int, float)) or not np.isfinite(w) or w <= 0:
            raise InputError(f"{where}.{name} = {w!r}: a weight must be a positive number")
        names.append(name)
        weights.append(float(w))
    if not (np.isfinite(patch_m) and patch_m > 0):
        raise InputError(f"patch_m = {patch_m!r}: the patch size must be a positive number of metres")
    obj = where.rsplit(".", 1)[0] + "." if "." in where else ""
    if pattern not in PATTERNS:
        raise InputError(f"{obj}mix_pattern = {pattern!r} is not allowed; choose one of: {', '.join(PATTERNS)}")
    if pattern == "dead-leaves" and not (np.isfinite(patch_min_m) and 0 < patch_min_m < patch_m):
        raise InputError(f"{obj}patch_min_m = {patch_min_m!r}: the smallest leaf radius must be positive and "
                         f"below patch_m = {patch_m!r}")
    total = sum(weights)
    return Mix(tuple(names), tuple(w / total for w in weights), float(patch_m), int(seed), pattern,
               float(patch_min_m))


def _field(points: np.ndarray, rng: np.random.Generator, patch_m: float) -> np.ndarray:
    lam = patch_m * np.exp(rng.uniform(np.log(0.25), np.log(2.0), MODES))
    d = rng.normal(size=(MODES, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    k = (2 * np.pi / lam)[:, None] * d
    phase = rng.uniform(0, 2 * np.pi, MODES)
    amp = lam / lam.max()    # larger patches weigh more: a red (1/f) spectrum, not white
    out = (np.cos(points @ k.T + phase) * amp).sum(axis=1)
    return out / max(np.sqrt(np.mean(out**2)), 1e-12)


def leaf_radii(rng: np.random.Generator, n: int, r_min: float, r_max: float) -> np.ndarray:
    """n radii with density proportional to r^-3 on [r_min, r_max] (inverse-CDF draw)."""
    u = rng.uniform(size=n)
    return (r_min ** -2 - u * (r_min ** -2 - r_max ** -2)) ** -0.5


def assign_dead_leaves(centroids: np.ndarray, areas: np.ndarray, m: Mix) -> np.ndarray:
    """The palette index of each face by the dead-leaves model (module docstring).

    Leaves are drawn from the top down: the first leaf drawn lies on top, and a face takes the
    material of the first leaf that covers its centroid (a ball of the leaf's radius around a
    centre on the surface, so a leaf follows the surface over a fold). Centres are drawn on the
    faces with probability proportional to area, until :data:`COVERINGS` expected coverings are
    spent; a face still bare then gets a leaf of its own (radius drawn the same way, centred on
    it), which is what the next leaf to land there would be up to its position."""
    from scipy.spatial import cKDTree

    rng = seeds.rng(m.seed, "material_mix", "dead-leaves")
    n_faces = len(centroids)
    out = np.full(n_faces, -1, dtype=int)
    r_min, r_max = m.patch_min_m, m.patch_m
    mean_area = 2 * np.pi * np.log(r_max / r_min) / (r_min ** -2 - r_max ** -2)   # E[pi r^2]
    total = float(areas.sum())
    n_leaves = int(min(COVERINGS * total / mean_area, 4_000_000))
    tree = cKDTree(centroids)
    p = areas / total
    batch = 20_000
    for start in range(0, n_leaves, batch):
        n = min(batch, n_leaves - start)
        centre = rng.choice(n_faces, size=n, p=p)
        radius = leaf_radii(rng, n, r_min, r_max)
        material = rng.choice(len(m.materials), size=n, p=m.fractions)
        for faces, mat in zip(tree.query_ball_point(centroids[centre], radius), material):
            if faces:
                faces = np.asarray(faces)
                faces = faces[out[faces] < 0]
                out[faces] = mat
        if np.all(out >= 0):
            return out
    bare = np.flatnonzero(out < 0)
    rng.shuffle(bare)
    for i in bare:       # leaves centred on the faces still bare (about exp(-COVERINGS) of them)
        if out[i] >= 0:
            continue
        faces = np.asarray(tree.query_ball_point(centroids[i], leaf_radii(rng, 1, r_min, r_max)[0]))
        faces = faces[out[faces] < 0]
        out[faces] = rng.choice(len(m.materials), p=m.fractions)
    return out


def assign(centroids: np.ndarray, areas: np.ndarray, m: Mix) -> np.ndarray:
    """The palette index of each face (centroids (F, 3) m, areas (F,) m^2)."""
    k = len(m.materials)
    if k == 1:
        return np.zeros(len(centroids), dtype=int)
    if m.pattern == "whole":
        pick = seeds.rng(m.seed, "material_mix", "whole").choice(k, p=np.asarray(m.fractions))
        return np.full(len(centroids), pick, dtype=int)
    if m.pattern == "dead-leaves":
        return assign_dead_leaves(np.asarray(centroids, dtype=np.float64), np.asarray(areas, dtype=np.float64), m)
    fields = np.stack([_field(centroids, seeds.rng(m.seed, "material_mix", i), m.patch_m) for i in range(k)], 1)
    target = np.asarray(m.fractions)
    bias = np.zeros(k)
    total = max(float(areas.sum()), 1e-30)
    step = 1.0
    for _ in range(_ITERATIONS):
        idx = np.argmax(fields + bias, axis=1)
        frac = np.bincount(idx, weights=areas, minlength=k) / total
        err = target - frac
        if np.max(np.abs(err)) <= FRACTION_TOLERANCE:
            break
        bias += step * err
        step *= 0.98
    return np.argmax(fields + bias, axis=1)


def sub_mesh(mesh: trimesh.Trimesh, faces: np.ndarray) -> trimesh.Trimesh:
    """The faces ``faces`` of ``mesh`` as a mesh of their own, with the parent's vertex normals."""
    f = np.asarray(mesh.faces)[faces]
    used, inverse = np.unique(f.ravel(), return_inverse=True)
    normals = np.asarray(mesh.vertex_normals)[used]
    return trimesh.Trimesh(np.asarray(mesh.vertices)[used], inverse.reshape(-1, 3), vertex_normals=normals,
                           process=False)


def split(mesh: trimesh.Trimesh, m: Mix) -> list[tuple[trimesh.Trimesh, object, np.ndarray]]:
    """One ``(sub-mesh, material, face indices in mesh)`` per palette material that got faces."""
    idx = assign(np.asarray(mesh.triangles_center), np.asarray(mesh.area_faces), m)
    out = []
    for i, name in enumerate(m.materials):
        faces = np.flatnonzero(idx == i)
        if len(faces):
            out.append((sub_mesh(mesh, faces), name, faces))
    return out
