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


@dataclass(frozen=True)
class Mix:
    """A palette of materials with area fractions (summing to 1) and a patch size, m."""

    materials: tuple
    fractions: tuple[float, ...]
    patch_m: float
    seed: int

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


def mix(palette: dict, *, patch_m: float, seed: int, where: str = "material_mix") -> Mix:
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
    total = sum(weights)
    return Mix(tuple(names), tuple(w / total for w in weights), float(patch_m), int(seed))


def _field(points: np.ndarray, rng: np.random.Generator, patch_m: float) -> np.ndarray:
    lam = patch_m * np.exp(rng.uniform(np.log(0.25), np.log(2.0), MODES))
    d = rng.normal(size=(MODES, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    k = (2 * np.pi / lam)[:, None] * d
    phase = rng.uniform(0, 2 * np.pi, MODES)
    amp = lam / lam.max()    # larger patches weigh more: a red (1/f) spectrum, not white
    out = (np.cos(points @ k.T + phase) * amp).sum(axis=1)
    return out / max(np.sqrt(np.mean(out**2)), 1e-12)


def assign(centroids: np.ndarray, areas: np.ndarray, m: Mix) -> np.ndarray:
    """The palette index of each face (centroids (F, 3) m, areas (F,) m^2)."""
    k = len(m.materials)
    if k == 1:
        return np.zeros(len(centroids), dtype=int)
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
