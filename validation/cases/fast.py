"""Fast cases: photo pairs with ground truth from the analytic model, without Mitsuba.

A *fast case* is the scene of the thesis's dives reduced to what a ray-plane and a ray-sphere
intersection can trace in numpy, imaged with :func:`colorshift.sim.analytic.linear_images` (exact for b = 0;
with scattering, directly transmitted light only: no backscatter, no blur) and processed with
:func:`colorshift.sim.camera.isp.process_pair`.

Coordinates: z up, the flat sea surface at z = 0, the camera at (0, 0, -depth_m) looking along
azimuth 0 (+y) and pitched up by ``pitch_deg``. Sun azimuth is in the same frame (clockwise from
+y towards +x, :func:`colorshift.sim.light.surface.sun_direction_above`), so ``sun_azimuth_deg = 180``
puts the sun behind the camera and lights the wall's face.

Scene:

* **Wall**: a vertical plane through the point ``range_m`` along the optical axis, facing the
  camera, turned by ``wall_yaw_deg`` about the vertical (so range varies across the image). It
  stands on the bottom and reaches up to the surface. Its face is a patchwork of 0.5 m squares
  of ``grey``, ``dark-grey`` and ``rock``.
* **Relief** (``relief = true``): hemispheres (coral heads) on the wall in a jittered 1 m grid,
  half the cells occupied, radius 0.15-0.40 m, of ``coral`` or ``grey``.
* **Bottom** (``bottom = true``): a flat ``sand`` plane ``camera_height_m`` below the camera
  (the thesis's tripod on a sandy floor).

Rays that meet nothing before the surface see open water, black in this model, and are
invalid in the ground truth. No cast shadows (the sun is taken as visible everywhere its cosine
is positive), and no sky light blocked by the scene. ``texture_seed`` fixes the patch and relief
layout: keep it constant across a sweep so that every case images the same scene.

Reflectances (Lambertian, on the 1 nm grid) are **modelled** spectral shapes with plausible
magnitudes, not measurements:

``grey``       0.25, flat (concrete, grey rock)
``dark-grey``  0.08, flat
``rock``       0.06 + 0.14 (l - 360) / 470, a dull brownish rock rising to the red
``coral``      0.04 + 0.36 / (1 + exp(-(l - 600) / 15)), pigmented coral or red algae: dark in
               the blue-green, bright in the red
``sand``       0.45 - 0.30 exp(-(l - 360) / 120), bright carbonate sand, rising towards the red

Ground truth (maps H x W; NaN where invalid): ``range`` (m, camera centre to the point along
the ray), ``z`` (m, camera-space depth along the optical axis), ``depth`` (m below the surface),
``sun_path`` (m, depth / cos theta_w: the refracted sun beam's path from the surface to the
point), ``path`` (= sun_path + range, the total path of direct sunlight through water),
``normal`` (H x W x 3, unit, z up), ``object_id`` (0 none, 1 wall, 2 bottom, 3 relief),
``material`` (index into :data:`MATERIALS`, -1 none) and ``valid`` (bool).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from functools import lru_cache

import numpy as np

from colorshift.sim.analytic import PixelGeometry, linear_images
from colorshift.sim.camera.isp import ISPSettings, ProcessedImage, process_pair
from colorshift.sim.camera.response import image_responses
from colorshift.sim.camera.sensitivities import DEFAULT_CAMERA, camera
from colorshift.errors import InputError, check_range
from colorshift.sim.light import daylight
from colorshift.sim.light.illumination import illumination
from colorshift.sim.spectral import GRID_NM
from colorshift.sim.water import water_body

MATERIALS = ("grey", "dark-grey", "rock", "coral", "sand")
WALL_MATERIALS = (0, 1, 2)
RELIEF_MATERIALS = (3, 3, 0)
SAND = 4
OBJECT_IDS = {"none": 0, "wall": 1, "bottom": 2, "relief": 3}
PATCH_SIZE_M = 0.5
RELIEF_CELL_M = 1.0
RELIEF_RADIUS_M = (0.15, 0.40)
RELIEF_FILL = 0.5


#: The scene materials by the names the renderer's material registry gives them
#: (:mod:`colorshift.sim.scene.materials`, where the spectra are defined and documented).
MATERIAL_NAMES = {"grey": "grey25", "dark-grey": "grey08", "rock": "dull-rock", "coral": "red-coral",
                  "sand": "bright-sand"}


def reflectance_spectra() -> np.ndarray:
    """(len(MATERIALS), len(GRID_NM)) reflectances of the modelled materials (module docstring)."""
    from colorshift.sim.scene.materials import reflectance

    out = np.stack([reflectance(MATERIAL_NAMES[m]) for m in MATERIALS])
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class FastCaseParams:
    """Everything that defines one fast case. Units in the names; keyword construction."""

    depth_m: float = 8.3
    range_m: float = 2.0
    pitch_deg: float = 0.0
    fov_deg: float = 70.0
    width: int = 32
    height: int = 18
    camera_height_m: float = 1.0
    wall_yaw_deg: float = 25.0
    relief: bool = True
    bottom: bool = True
    texture_seed: int = 0
    water: str = "IB"
    temperature_c: float = 27.55
    salinity_psu: float = 34.6
    water_source: str = "auto"
    scattering: bool = True
    water_constituents: dict = field(default_factory=dict)
    sun_zenith_deg: float = 30.0
    sun_azimuth_deg: float = 180.0
    sun_enabled: bool = True
    sky_enabled: bool = True
    sky_radiance_560_w_m2_sr_nm: float = daylight.DEFAULT_SKY_RADIANCE_560_W_M2_SR_NM
    filters: tuple = ("flip4-dive",)
    camera: str = DEFAULT_CAMERA
    isp: ISPSettings = field(default_factory=ISPSettings)

    def __post_init__(self):
        check_range(self.depth_m, 0.0, 200.0, name="depth_m", unit="m")
        check_range(self.range_m, 0.1, 100.0, name="range_m", unit="m")
        check_range(self.pitch_deg, -80.0, 80.0, name="pitch_deg", unit="deg")
        check_range(self.fov_deg, 1.0, 160.0, name="fov_deg", unit="deg")
        for name in ("width", "height"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 2 <= v <= 8192:
                raise InputError(f"{name} must be a whole number of pixels from 2 to 8192, not {v!r}")
        check_range(self.camera_height_m, 0.05, 100.0, name="camera_height_m", unit="m")
        check_range(self.wall_yaw_deg, -75.0, 75.0, name="wall_yaw_deg", unit="deg")
        for name in ("relief", "bottom", "scattering", "sun_enabled", "sky_enabled"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(f"{name} must be true or false, not {getattr(self, name)!r}")
        if not isinstance(self.texture_seed, (int, np.integer)) or isinstance(self.texture_seed, bool) \
                or self.texture_seed < 0:
            raise InputError(f"texture_seed must be a whole number >= 0, not {self.texture_seed!r}")
        if not isinstance(self.filters, tuple) or not self.filters or \
                not all(isinstance(f, str) for f in self.filters):
            raise InputError("filters must be a non-empty tuple of filter names")
        if "none" in self.filters:
            raise InputError("'none' is the unfiltered image, always made; list only real filters")
        if not isinstance(self.isp, ISPSettings):
            raise InputError("isp must be an ISPSettings")
        if not self.sun_enabled and not self.sky_enabled:
            raise InputError("with both sun and sky disabled the scene is black")

    def describe(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["filters"] = list(self.filters)
        d["water_constituents"] = dict(self.water_constituents)
        d["isp"] = self.isp.describe()
        return d


@dataclass(frozen=True, eq=False)
class ProcessedPair:
    """One noise realisation: the unfiltered image and each filtered one after the ISP."""

    seed: int
    unfiltered: ProcessedImage
    filtered: dict


@dataclass(frozen=True, eq=False)
class FastCase:
    params: FastCaseParams
    linear: dict            # "none" and each filter: H x W x 3 linear camera RGB (read-only)
    realisations: tuple     # of ProcessedPair, one per ISP seed
    truth: dict             # ground-truth maps (module docstring), read-only
    water_description: dict
    camera_description: dict

    def pair(self, *, realisation: int = 0, filter: str | None = None):
        """(unfiltered, filtered) ProcessedImage of one realisation and filter."""
        rp = self.realisations[realisation]
        name = self._filter(filter)
        return rp.unfiltered, rp.filtered[name]

    def _filter(self, name):
        if name is None:
            return self.params.filters[0]
        if name not in self.params.filters:
            raise InputError(f"filter {name!r} is not in this case; it has {', '.join(self.params.filters)}")
        return name

    def meta(self, *, realisation: int = 0, filter: str | None = None) -> dict:
        """``meta.json`` content (the renderer's keys) for one realisation and filter."""
        from colorshift.sim.pair_metadata import pair_metadata

        p = self.params
        name = self._filter(filter)
        u, f = self.pair(realisation=realisation, filter=name)
        water = _water(p.water, float(p.temperature_c), float(p.salinity_psu), p.water_source, p.scattering,
                       tuple(sorted(p.water_constituents.items())))          # cached: the case's own
        illum = _illumination(float(p.sun_zenith_deg), float(p.sun_azimuth_deg), p.sun_enabled,
                              p.sky_enabled, float(p.sky_radiance_560_w_m2_sr_nm))
        return pair_metadata(
            generator="colorshift.validation.cases.fast (analytic model, no Mitsuba)",
            sensitivity=p.camera, filters=[name], water=water, illumination=illum, depth_m=p.depth_m,
            range_m=p.range_m, fov_deg=p.fov_deg, width=p.width, height=p.height, pitch_deg=p.pitch_deg,
            isp=p.isp, isp_seed=self.realisations[realisation].seed, images={"unfiltered": u, "filtered": f},
            seed=self.realisations[realisation].seed,
            scene={"wall_yaw_deg": p.wall_yaw_deg, "relief": p.relief, "bottom": p.bottom,
                   "camera_height_m": p.camera_height_m, "texture_seed": p.texture_seed,
                   "materials": list(MATERIALS)}).to_json()


# --- geometry -------------------------------------------------------------------------------

def camera_frame(pitch_deg: float):
    """Forward, right and up unit vectors of a camera looking along +y, pitched up."""
    a = np.radians(pitch_deg)
    forward = np.array([0.0, np.cos(a), np.sin(a)])
    right = np.array([1.0, 0.0, 0.0])
    up = np.array([0.0, -np.sin(a), np.cos(a)])
    return forward, right, up


def camera_rays(*, width: int, height: int, fov_deg: float, pitch_deg: float) -> np.ndarray:
    """Unit ray directions (H x W x 3) of a pinhole camera; ``fov_deg`` is horizontal; row 0 is the top."""
    forward, right, up = camera_frame(pitch_deg)
    half = np.tan(np.radians(fov_deg) / 2)
    x = ((np.arange(width) + 0.5) / width * 2 - 1) * half
    y = (1 - (np.arange(height) + 0.5) / height * 2) * half * height / width
    d = forward + x[None, :, None] * right + y[:, None, None] * up
    return d / np.linalg.norm(d, axis=2, keepdims=True)


_MASK64 = np.uint64(0xFFFFFFFFFFFFFFFF)


def _hash_uniform(seed: int, i: np.ndarray, j: np.ndarray, stream: int) -> np.ndarray:
    """Deterministic uniform [0, 1) per integer cell (i, j): splitmix64 of a mixed key."""
    with np.errstate(over="ignore"):
        key = (np.uint64(seed) * np.uint64(0x9E3779B97F4A7C15)
               ^ (i.astype(np.int64).astype(np.uint64) * np.uint64(0xBF58476D1CE4E5B9))
               ^ (j.astype(np.int64).astype(np.uint64) * np.uint64(0x94D049BB133111EB))
               ^ np.uint64(stream) * np.uint64(0xD6E8FEB86659FD93))
        z = key + np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        z = z ^ (z >> np.uint64(31))
    return (z >> np.uint64(11)).astype(np.float64) * 2.0**-53


def _relief_cell(seed, iu, iv):
    """Occupancy, centre offset (u, v) and radius of the hemisphere in cell (iu, iv)."""
    s = RELIEF_CELL_M
    lo, hi = RELIEF_RADIUS_M
    occupied = _hash_uniform(seed, iu, iv, 1) < RELIEF_FILL
    radius = lo + (hi - lo) * _hash_uniform(seed, iu, iv, 2)
    slack = s / 2 - radius
    cu = (iu + 0.5) * s + (2 * _hash_uniform(seed, iu, iv, 3) - 1) * slack
    cv = (iv + 0.5) * s + (2 * _hash_uniform(seed, iu, iv, 4) - 1) * slack
    mat = np.asarray(RELIEF_MATERIALS)[(_hash_uniform(seed, iu, iv, 5) * len(RELIEF_MATERIALS)).astype(int)]
    return occupied, cu, cv, radius, mat


def trace(params: FastCaseParams, sun_water_angle_rad: float) -> dict:
    """Ground truth of the fast scene (module docstring) by ray-plane and ray-sphere tests."""
    p = params
    d = camera_rays(width=p.width, height=p.height, fov_deg=p.fov_deg, pitch_deg=p.pitch_deg)
    shape = d.shape[:2]
    cam = np.array([0.0, 0.0, -p.depth_m])
    forward, _, _ = camera_frame(p.pitch_deg)
    yaw = np.radians(p.wall_yaw_deg)
    n_wall = np.array([-np.sin(yaw), -np.cos(yaw), 0.0])       # faces the camera
    u_axis = np.array([np.cos(yaw), -np.sin(yaw), 0.0])
    w0 = cam + p.range_m * forward
    z_bottom = -(p.depth_m + p.camera_height_m)
    if w0[2] >= 0:
        raise InputError(f"the wall point {p.range_m:g} m along the view is above the surface; "
                         "lower the pitch or the range")

    inf = np.full(shape, np.inf)
    t_best = inf.copy()
    obj = np.zeros(shape, dtype=int)
    mat = np.full(shape, -1, dtype=int)
    normal = np.zeros(shape + (3,))

    def take(t, hit, oid, m, nrm):
        nonlocal t_best
        better = hit & (t < t_best)
        t_best = np.where(better, t, t_best)
        obj[better] = oid
        mat[better] = m[better] if np.ndim(m) else m
        normal[better] = nrm[better] if np.ndim(nrm) == 3 else nrm

    # Wall plane, above the bottom.
    dn = d @ n_wall
    with np.errstate(divide="ignore", invalid="ignore"):
        t_wall = np.where(dn < -1e-12, ((w0 - cam) @ n_wall) / dn, np.inf)
    x_wall = cam + t_wall[..., None] * d
    hit_wall = np.isfinite(t_wall) & (t_wall > 0) & ((not p.bottom) | (x_wall[..., 2] >= z_bottom))
    xw = np.where(hit_wall[..., None], x_wall - w0, 0.0)
    u_w, v_w = xw @ u_axis, xw[..., 2]
    wall_mat = np.asarray(WALL_MATERIALS)[(
        _hash_uniform(p.texture_seed, np.floor(u_w / PATCH_SIZE_M), np.floor(v_w / PATCH_SIZE_M), 0)
        * len(WALL_MATERIALS)).astype(int)]
    take(t_wall, hit_wall, OBJECT_IDS["wall"], wall_mat, n_wall)

    # Relief hemispheres on the wall: candidate cells are those the ray crosses between the
    # wall plane and the plane one maximum radius in front of it.
    if p.relief:
        r_max = RELIEF_RADIUS_M[1]
        with np.errstate(divide="ignore", invalid="ignore"):
            t_front = np.where(dn < -1e-12, ((w0 + r_max * n_wall - cam) @ n_wall) / dn, np.inf)
        ok = hit_wall & (t_front > 0)
        if ok.any():
            xf = np.where(ok[..., None], cam + t_front[..., None] * d - w0, 0.0)
            u_f, v_f = xf @ u_axis, xf[..., 2]
            s = RELIEF_CELL_M
            iu0 = np.floor(np.minimum(u_f, u_w) / s).astype(int)
            iu1 = np.floor(np.maximum(u_f, u_w) / s).astype(int)
            iv0 = np.floor(np.minimum(v_f, v_w) / s).astype(int)
            iv1 = np.floor(np.maximum(v_f, v_w) / s).astype(int)
            span_u = int((iu1 - iu0)[ok].max())
            span_v = int((iv1 - iv0)[ok].max())
            oc = cam - w0
            for du in range(span_u + 1):
                for dv in range(span_v + 1):
                    iu, iv = iu0 + du, iv0 + dv
                    cand = ok & (iu <= iu1) & (iv <= iv1)
                    occ, cu, cv, rad, rmat = _relief_cell(p.texture_seed, iu, iv)
                    cand &= occ
                    if not cand.any():
                        continue
                    centre = cu[..., None] * u_axis + cv[..., None] * np.array([0.0, 0.0, 1.0])
                    oc_c = oc - centre                                  # camera - centre
                    b = np.einsum("ijk,ijk->ij", d, oc_c)
                    c = np.einsum("ijk,ijk->ij", oc_c, oc_c) - rad**2
                    disc = b * b - c
                    with np.errstate(invalid="ignore"):
                        t_s = -b - np.sqrt(np.where(disc >= 0, disc, np.nan))
                    hit = cand & (disc >= 0) & (t_s > 0)
                    xs = cam + np.where(hit, t_s, 0.0)[..., None] * d
                    front = (xs - w0) @ n_wall >= -1e-9
                    hit &= front
                    nrm = xs - (w0 + centre)
                    nrm /= np.maximum(np.linalg.norm(nrm, axis=2, keepdims=True), 1e-12)
                    take(np.where(hit, t_s, np.inf), hit, OBJECT_IDS["relief"], rmat, nrm)

    # Bottom plane, in front of the wall.
    if p.bottom:
        with np.errstate(divide="ignore", invalid="ignore"):
            t_bot = np.where(d[..., 2] < -1e-12, (z_bottom - cam[2]) / d[..., 2], np.inf)
        take(t_bot, np.isfinite(t_bot) & (t_bot > 0), OBJECT_IDS["bottom"], SAND,
             np.array([0.0, 0.0, 1.0]))

    # Anything beyond the surface is not seen: the ray leaves the water first.
    with np.errstate(divide="ignore", invalid="ignore"):
        t_surf = np.where(d[..., 2] > 1e-12, -cam[2] / d[..., 2], np.inf)
    valid = np.isfinite(t_best) & (t_best < t_surf)
    x = cam + np.where(valid, t_best, 0.0)[..., None] * d
    depth = np.where(valid, -x[..., 2], np.nan)
    rng_m = np.where(valid, t_best, np.nan)
    sun_path = depth / np.cos(sun_water_angle_rad)
    truth = {
        "range": rng_m,
        "z": np.where(valid, t_best * (d @ forward), np.nan),
        "depth": depth,
        "sun_path": sun_path,
        "path": sun_path + rng_m,
        "normal": np.where(valid[..., None], normal, np.nan),
        "object_id": np.where(valid, obj, 0),
        "material": np.where(valid, mat, -1),
        "valid": valid,
    }
    for v in truth.values():
        v.setflags(write=False)
    return truth


# --- optics (cached: the same water/camera/filters serve many cases) -------------------------

@lru_cache(maxsize=64)
def _water(water: str, temperature_c: float, salinity_psu: float, source: str, scattering: bool,
           constituents: tuple):
    return water_body(water, temperature_c=temperature_c, salinity_psu=salinity_psu, source=source,
                      scattering=scattering, **dict(constituents))


@lru_cache(maxsize=16)
def _camera(name: str):
    return camera(name)


@lru_cache(maxsize=64)
def _responses(camera_name: str, filters: tuple):
    return image_responses(_camera(camera_name), list(filters))


@lru_cache(maxsize=64)
def _illumination(zenith, azimuth, sun_enabled, sky_enabled, sky_560):
    return illumination(sun_zenith_deg=zenith, sun_azimuth_deg=azimuth, sun_enabled=sun_enabled,
                        sky_enabled=sky_enabled, sky_radiance_560_w_m2_sr_nm=sky_560)


def realisation_seeds(seed: int, n: int) -> list[int]:
    """``n`` independent ISP seeds from one case seed (numpy SeedSequence)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be a whole number >= 0, not {seed!r}")
    return [int(s) for s in np.random.SeedSequence(int(seed)).generate_state(n, dtype=np.uint64)]


def fast_case(params: FastCaseParams, *, seed: int, realisations: int = 1) -> FastCase:
    """Trace, image and process one fast case; ``realisations`` ISP noise seeds from ``seed``."""
    if not isinstance(params, FastCaseParams):
        raise InputError("fast_case takes a FastCaseParams")
    if isinstance(realisations, bool) or not isinstance(realisations, (int, np.integer)) \
            or not 1 <= realisations <= 256:
        raise InputError(f"realisations must be a whole number from 1 to 256, not {realisations!r}")
    p = params
    water = _water(p.water, float(p.temperature_c), float(p.salinity_psu), p.water_source,
                   p.scattering, tuple(sorted(p.water_constituents.items())))
    illum = _illumination(float(p.sun_zenith_deg), float(p.sun_azimuth_deg), p.sun_enabled,
                          p.sky_enabled, float(p.sky_radiance_560_w_m2_sr_nm))
    responses = _responses(p.camera, tuple(p.filters))
    truth = trace(p, illum.sun_water_angle_rad)
    valid = truth["valid"]
    if not valid.any():
        raise InputError("no pixel of the fast case sees the scene; check pitch, range and fov")
    geom = PixelGeometry(range_m=np.where(valid, truth["range"], 0.0),
                         depth_m=np.where(valid, truth["depth"], 0.0),
                         normal=np.where(valid[..., None], truth["normal"], 0.0),
                         material=np.where(valid, truth["material"], 0), valid=valid)
    linear = linear_images(geom, reflectance_spectra(), water, illum, responses)
    for v in linear.values():
        v.setflags(write=False)
    pairs = []
    for s in realisation_seeds(seed, int(realisations)):
        u, f = process_pair(linear["none"], {k: linear[k] for k in p.filters}, p.isp, seed=s)
        pairs.append(ProcessedPair(seed=s, unfiltered=u, filtered=f))
    return FastCase(params=p, linear=linear, realisations=tuple(pairs), truth=truth,
                    water_description=water.describe(), camera_description=_camera(p.camera).describe())


def isp_settings(options: dict | None = None) -> ISPSettings:
    """ISPSettings from a plain mapping (a sweep's ``[isp.NAME]`` table), unknown keys named."""
    opts = dict(options or {})
    allowed = [f.name for f in fields(ISPSettings)]
    unknown = [k for k in opts if k not in allowed]
    if unknown:
        import difflib
        close = difflib.get_close_matches(unknown[0], allowed, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise InputError(f"unknown ISP key {unknown[0]!r}{hint}; allowed: {', '.join(allowed)}")
    if isinstance(opts.get("white_balance"), list):
        opts["white_balance"] = tuple(opts["white_balance"])
    return ISPSettings(**opts)


def params_fields() -> tuple[str, ...]:
    return tuple(f.name for f in fields(FastCaseParams))


__all__ = ["FastCase", "FastCaseParams", "MATERIALS", "ProcessedPair", "camera_rays", "fast_case",
           "isp_settings", "params_fields", "realisation_seeds", "reflectance_spectra", "trace"]
