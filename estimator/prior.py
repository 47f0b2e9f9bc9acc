"""What an estimator assumes about the world, as data: :class:`OpticsPrior`.

The ``beer-lambert`` and ``absolute`` methods invert a spectral model of the light that reached
the camera. Everything that model needs from outside the pixels is one frozen
:class:`OpticsPrior`: spectra on one wavelength grid, the daylight's geometry below the surface,
the camera's pose and field of view, and each image's exposure and calibration. The estimators
never see the simulator's objects and never read ``meta.json``: whoever calls them builds a
prior, exactly like the optics that made the image or deliberately different
(:mod:`colorshift.validation.priors` does both from a pair's metadata), or loads one saved with
:func:`save` and edited by hand.

Fields (units in the names; N wavelengths, Q sky nodes):

``wavelength_nm`` (N,)                strictly increasing grid, nm; every spectrum is sampled on it
``attenuation_per_m`` (N,)            beam attenuation c = a + b of the water, 1/m
``absorption_per_m`` (N,)             absorption a, 1/m (0 <= a <= c); used with
                                      ``attenuation="absorption"`` and by the thesis's
                                      ``coefficients="corrected"`` (a at 620, 510, 440 nm)
``transmittance`` (2, N)              lens transmittance in [0, 1] of the unfiltered image (row 0,
                                      1 = no filter) and of the filtered image (row 1)
``sensitivity`` (3, N)                camera spectral sensitivities, red, green, blue (relative,
                                      >= 0; the simulator's peak at 1)
``sun_irradiance_w_m2_nm`` (N,)       the refracted sun just below the surface, on a plane normal
                                      to the beam, W m^-2 nm^-1 (zeros: no sun)
``sun_direction`` (3,)                unit vector towards the refracted sun, z up (z > 0)
``sun_water_angle_rad``               the refracted beam's angle from the vertical, rad
                                      (= arccos of ``sun_direction[2]``)
``sky_radiance_w_m2_sr_nm`` (N,)      the uniform sky above the water, W m^-2 sr^-1 nm^-1
                                      (zeros: no sky)
``sky_theta_rad`` (Q,)                quadrature nodes over Snell's window, rad from the zenith
``sky_weights`` (Q,)                  their weights, rad: node weight x sin(theta) x T(theta) n^2,
                                      so that the sky's irradiance on a surface of tilt t is
                                      sum_q A(t, theta_q) w_q L_sky (A: the azimuthal integral of
                                      the clamped cosine, :func:`colorshift.radiometry.azimuthal_cosine_integral`)
``camera_depth_m``                    camera depth below the surface, m, or None (unknown)
``fov_deg``, ``fov_axis``             field of view, degrees, across image axis "x" or "y"
                                      (None: unknown)
``width_px``, ``height_px``           image size the geometry is for, pixels (None: the image's)
``pitch_deg``, ``azimuth_deg``        optical-axis elevation (positive up) and azimuth (clockwise
                                      from +y towards +x), degrees (None: unknown)
``exposure_scales``                   (unfiltered, filtered): linear signal per unit camera value
                                      as the ISP applied it, or None where unknown (results
                                      become relative)
``white_balance_gains`` (2, 3)        per image, the gains the ISP applied to r, g, b
``encodings``                         per image, "srgb" or "linear"
``bit_depths``                        per image, 8, 10, 12, 14 or 16, or None (from the dtype)
``jpeg``                              per image, whether it went through JPEG
``noise``                             whether the ISP added shot and read noise (bool)
``full_well_electrons``, ``read_noise_electrons``   the noise model, electrons
``description``                       free-form dict: what the prior was built from

Every field is checked when a prior is made; a bad one raises
:class:`colorshift.errors.InputError` naming the field and what is allowed. :func:`save` writes
JSON (floats written exactly, so :func:`load` gives back the same bits).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field, fields
from functools import cached_property
from pathlib import Path

import numpy as np

from colorshift.errors import InputError
from colorshift.limits import CAMERA_DEPTH_M

FORMAT = "colorshift.optics-prior/1"
IMAGES = ("unfiltered", "filtered")
ENCODINGS = ("srgb", "linear")
BIT_DEPTHS = (8, 10, 12, 14, 16)

# The spectral fields: name -> leading shape (N appended) and the allowed range
_SPECTRA = {
    "attenuation_per_m": ((), 0.0, None),
    "absorption_per_m": ((), 0.0, None),
    "transmittance": ((2,), 0.0, 1.0),
    "sensitivity": ((3,), 0.0, None),
    "sun_irradiance_w_m2_nm": ((), 0.0, None),
    "sky_radiance_w_m2_sr_nm": ((), 0.0, None),
}
_ARRAYS = ("wavelength_nm", *_SPECTRA, "sun_direction", "sky_theta_rad", "sky_weights",
           "white_balance_gains")


def _bad(name: str, what: str) -> InputError:
    return InputError(f"prior field {name} {what}")


def _array(name: str, value, shape: tuple | None = None) -> np.ndarray:
    try:
        a = np.array(value, dtype=float)          # a copy: the prior owns its arrays
    except (TypeError, ValueError):
        raise _bad(name, "must be numbers") from None
    if shape is not None and a.shape != shape:
        raise _bad(name, f"must have shape {shape}, not {a.shape}")
    n_bad = int(np.count_nonzero(~np.isfinite(a)))
    if n_bad:
        raise _bad(name, f"has {n_bad} NaN or infinite values; all must be finite")
    a.setflags(write=False)
    return a


def _optional_number(name: str, value, lo: float, hi: float, *, integer: bool = False):
    if value is None:
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise _bad(name, f"must be a number or null (unknown), not {value!r}") from None
    if not (np.isfinite(v) and lo <= v <= hi):
        raise _bad(name, f"= {value!r} is outside {lo:g} to {hi:g}")
    if integer:
        if v != int(v):
            raise _bad(name, f"= {value!r} must be a whole number")
        return int(v)
    return v


def _pair(name: str, value) -> tuple:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise _bad(name, f"must be a pair (unfiltered, filtered), not {value!r}")
    return tuple(value)


@dataclass(frozen=True, eq=False)
class OpticsPrior:
    """Everything ``beer-lambert`` and ``absolute`` assume about the world (module docstring)."""

    wavelength_nm: np.ndarray
    attenuation_per_m: np.ndarray
    absorption_per_m: np.ndarray
    transmittance: np.ndarray
    sensitivity: np.ndarray
    sun_irradiance_w_m2_nm: np.ndarray
    sun_direction: np.ndarray
    sun_water_angle_rad: float
    sky_radiance_w_m2_sr_nm: np.ndarray
    sky_theta_rad: np.ndarray
    sky_weights: np.ndarray
    camera_depth_m: float | None = None
    fov_deg: float | None = None
    fov_axis: str = "x"
    width_px: int | None = None
    height_px: int | None = None
    pitch_deg: float | None = None
    azimuth_deg: float | None = None
    exposure_scales: tuple = (None, None)
    white_balance_gains: np.ndarray = ((1.0, 1.0, 1.0), (1.0, 1.0, 1.0))
    encodings: tuple = ("srgb", "srgb")
    bit_depths: tuple = (None, None)
    jpeg: tuple = (False, False)
    noise: bool = True
    full_well_electrons: float = 10000.0
    read_noise_electrons: float = 3.0
    description: dict = field(default_factory=dict)

    def __post_init__(self):
        put = lambda k, v: object.__setattr__(self, k, v)        # noqa: E731 (frozen)
        wl = _array("wavelength_nm", self.wavelength_nm)
        if wl.ndim != 1 or wl.size < 2:
            raise _bad("wavelength_nm", f"must be a 1-D grid of at least 2 values, not shape {wl.shape}")
        if np.any(wl <= 0) or np.any(np.diff(wl) <= 0):
            raise _bad("wavelength_nm", "must be positive and strictly increasing (nm)")
        put("wavelength_nm", wl)
        n = wl.size
        for name, (lead, lo, hi) in _SPECTRA.items():
            a = _array(name, getattr(self, name), lead + (n,))
            if np.any(a < lo) or (hi is not None and np.any(a > hi)):
                rng = f"in [{lo:g}, {hi:g}]" if hi is not None else f">= {lo:g}"
                raise _bad(name, f"must be {rng} at every wavelength")
            put(name, a)
        if np.any(self.absorption_per_m > self.attenuation_per_m * (1 + 1e-12) + 1e-15):
            raise _bad("absorption_per_m", "exceeds attenuation_per_m somewhere; a <= c = a + b")
        if not np.any(self.sensitivity > 0):
            raise _bad("sensitivity", "is zero everywhere; the camera would see nothing")
        d = _array("sun_direction", self.sun_direction, (3,))
        if abs(float(np.linalg.norm(d)) - 1.0) > 1e-9 or d[2] <= 0:
            raise _bad("sun_direction", f"must be a unit vector pointing up (z > 0), not {d.tolist()}")
        put("sun_direction", d)
        angle = _optional_number("sun_water_angle_rad", self.sun_water_angle_rad, 0.0, np.pi / 2)
        if angle is None or abs(angle - float(np.arccos(np.clip(d[2], -1, 1)))) > 1e-6:
            raise _bad("sun_water_angle_rad", f"= {self.sun_water_angle_rad!r} must be the angle of "
                       f"sun_direction from the vertical, {np.arccos(d[2]):.9g} rad")
        put("sun_water_angle_rad", angle)
        theta = _array("sky_theta_rad", self.sky_theta_rad)
        if theta.ndim != 1 or np.any(theta < 0) or np.any(theta >= np.pi / 2):
            raise _bad("sky_theta_rad", "must be a 1-D list of angles in [0, pi/2) rad")
        put("sky_theta_rad", theta)
        w = _array("sky_weights", self.sky_weights, theta.shape)
        if np.any(w < 0):
            raise _bad("sky_weights", "must be >= 0")
        put("sky_weights", w)
        put("camera_depth_m", _optional_number("camera_depth_m", self.camera_depth_m, 0.0, CAMERA_DEPTH_M[1]))
        put("fov_deg", _optional_number("fov_deg", self.fov_deg, 0.1, 179.0))
        if self.fov_axis not in ("x", "y"):
            raise _bad("fov_axis", f"= {self.fov_axis!r} is unknown; choose x or y")
        for name in ("width_px", "height_px"):
            put(name, _optional_number(name, getattr(self, name), 1, 1e6, integer=True))
        put("pitch_deg", _optional_number("pitch_deg", self.pitch_deg, -90.0, 90.0))
        put("azimuth_deg", _optional_number("azimuth_deg", self.azimuth_deg, -360.0, 360.0))
        scales = tuple(_optional_number(f"exposure_scales[{i}]", s, 1e-300, 1e300)
                       for i, s in enumerate(_pair("exposure_scales", self.exposure_scales)))
        put("exposure_scales", scales)
        g = _array("white_balance_gains", self.white_balance_gains, (2, 3))
        if np.any(g <= 0):
            raise _bad("white_balance_gains", "must be positive")
        put("white_balance_gains", g)
        enc = tuple(_pair("encodings", self.encodings))
        for i, e in enumerate(enc):
            if e not in ENCODINGS:
                raise _bad(f"encodings[{i}]", f"= {e!r} is unknown; choose srgb or linear")
        put("encodings", enc)
        bits = tuple(_optional_number(f"bit_depths[{i}]", b, 1, 64, integer=True)
                     for i, b in enumerate(_pair("bit_depths", self.bit_depths)))
        for i, b in enumerate(bits):
            if b is not None and b not in BIT_DEPTHS:
                raise _bad(f"bit_depths[{i}]", f"= {b} is unknown; choose 8, 10, 12, 14, 16 or null")
        put("bit_depths", bits)
        jp = _pair("jpeg", self.jpeg)
        if not all(isinstance(x, (bool, np.bool_)) for x in jp):
            raise _bad("jpeg", f"must be two booleans, not {list(jp)!r}")
        put("jpeg", tuple(bool(x) for x in jp))
        if not isinstance(self.noise, (bool, np.bool_)):
            raise _bad("noise", f"must be true or false, not {self.noise!r}")
        put("noise", bool(self.noise))
        put("full_well_electrons", _optional_number("full_well_electrons", self.full_well_electrons,
                                                    1e-9, 1e12))
        put("read_noise_electrons", _optional_number("read_noise_electrons",
                                                     self.read_noise_electrons, 0.0, 1e9))
        for name in ("full_well_electrons", "read_noise_electrons"):
            if getattr(self, name) is None:
                raise _bad(name, "must be a number, not null")
        if not isinstance(self.description, dict):
            raise _bad("description", f"must be a table (dict), not {type(self.description).__name__}")
        try:
            put("description", json.loads(json.dumps(self.description)))
        except (TypeError, ValueError):
            raise _bad("description", "must be JSON-serialisable (names, numbers, lists, tables)") from None

    # --- derived ----------------------------------------------------------------------------

    @property
    def has_sun(self) -> bool:
        return bool(np.any(self.sun_irradiance_w_m2_nm > 0))

    @property
    def has_sky(self) -> bool:
        return bool(np.any(self.sky_radiance_w_m2_sr_nm > 0) and np.any(self.sky_weights > 0))

    @property
    def exposure_known(self) -> bool:
        return all(s is not None for s in self.exposure_scales)

    @cached_property
    def digest(self) -> str:
        """SHA-1 of every field: the key the estimators cache their tables on."""
        h = hashlib.sha1()
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray):
                h.update(f.name.encode() + np.ascontiguousarray(v).tobytes())
            else:
                h.update(json.dumps([f.name, v], sort_keys=True).encode())
        return h.hexdigest()

    def summary(self) -> str:
        """One line for notes: camera, filter and water as the description names them."""
        d = self.description
        water = d.get("water", "?")
        if d.get("temperature_c") is not None and d.get("salinity_psu") is not None:
            water = f"{water} ({d['temperature_c']:g} C, {d['salinity_psu']:g} PSU)"
        return f"{d.get('camera', 'camera ?')}, filter {d.get('filter', '?')}, water {water}"

    def replace(self, **changes) -> "OpticsPrior":
        """A copy with some fields changed (checked again)."""
        kw = {f.name: getattr(self, f.name) for f in fields(self)}
        unknown = sorted(set(changes) - set(kw))
        if unknown:
            from colorshift.errors import suggest
            raise InputError(f"OpticsPrior has no field {unknown[0]!r}{suggest(unknown[0], kw)}; "
                             "fields: " + ", ".join(kw))
        kw.update(changes)
        return OpticsPrior(**kw)

    # --- as data ----------------------------------------------------------------------------

    def to_dict(self) -> dict:
        """JSON-ready: arrays as lists of floats (exact: Python writes the shortest repr that
        reads back as the same double)."""
        out = {"format": FORMAT}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = v.tolist() if isinstance(v, np.ndarray) else (
                list(v) if isinstance(v, tuple) else v)
        return out

    @classmethod
    def from_dict(cls, data) -> "OpticsPrior":
        if not isinstance(data, dict):
            raise InputError(f"an optics prior must be a table (dict), not {type(data).__name__}")
        fmt = data.get("format", FORMAT)
        if fmt != FORMAT:
            raise _bad("format", f"= {fmt!r} is not {FORMAT!r}")
        names = [f.name for f in fields(cls)]
        unknown = sorted(set(data) - set(names) - {"format"})
        if unknown:
            from colorshift.errors import suggest
            raise InputError(f"prior field {unknown[0]} is unknown{suggest(unknown[0], names)}; "
                             "fields: " + ", ".join(names))
        missing = [n for n in _required_fields() if n not in data]
        if missing:
            raise _bad(missing[0], "is missing")
        return cls(**{k: v for k, v in data.items() if k != "format"})


def _required_fields() -> list[str]:
    from dataclasses import MISSING

    return [f.name for f in fields(OpticsPrior) if f.default is MISSING and f.default_factory is MISSING]


def save(prior: OpticsPrior, path) -> Path:
    """Write ``prior`` as JSON (atomically); returns the path."""
    from colorshift.files import atomic_write_text

    if not isinstance(prior, OpticsPrior):
        raise InputError(f"save() needs an OpticsPrior, not {type(prior).__name__}")
    p = Path(path)
    atomic_write_text(p, json.dumps(prior.to_dict(), indent=1) + "\n")
    return p


def load(path) -> OpticsPrior:
    """Read a prior written by :func:`save` (or by hand); every problem is one clear line."""
    from colorshift.files import read_input_json

    p = Path(path)
    data = read_input_json(p, what="prior file")
    try:
        return OpticsPrior.from_dict(data)
    except InputError as exc:
        raise InputError(f"prior file {p}: {exc}") from None


def require(prior, *, method: str) -> OpticsPrior:
    """``prior``, or one line saying that ``method`` needs one."""
    if prior is None:
        raise InputError(f"method {method!r} needs an optics prior (prior=OpticsPrior: water, "
                         "filter, camera, daylight, exposures); none was given - build one with "
                         "colorshift.validation.priors.prior_from_meta(meta) or load a saved one")
    if not isinstance(prior, OpticsPrior):
        raise InputError(f"prior must be a colorshift.estimator.prior.OpticsPrior, not "
                         f"{type(prior).__name__}")
    return prior


def known(prior: OpticsPrior, name: str, *, method: str, what: str):
    """The field ``name`` of ``prior``, or one line saying ``method`` needs it and it is unknown."""
    value = getattr(prior, name)
    if value is None:
        raise InputError(f"method {method!r} needs the prior's {name} ({what}); it is unknown")
    return value
