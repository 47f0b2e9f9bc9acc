"""Reading the render metadata (``meta.json``) that the estimators need.

The keys, as the renderer and the analytic pipeline write them::

    camera:  depth_m, sensitivity, fov_deg, width, height, pitch_deg  (+ optional azimuth_deg,
             fov_axis "x"|"y")
    filters: [name, ...]            the first is the one in filtered.*
    water:   type, temperature_c, salinity_psu, source, parameters
    sun:     zenith_deg, azimuth_deg, enabled  (+ optional cct_k, irradiance_560_w_m2_nm)
    sky:     enabled, radiance_560_w_m2_sr_nm
    isp:     the ISPSettings fields (exposure, noise, full_well_electrons, ...)
    images:  unfiltered / filtered: exposure_scale, white_balance_gains, bit_depth, encoding

Only what a method needs is read; a missing key is an :class:`InputError` naming it. Every
producer writes this structure through :func:`colorshift.sim.pair_metadata.pair_metadata`
(schema: :mod:`colorshift.metadata`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from colorshift.errors import InputError

from colorshift.estimator.inputs import Calibration

_WHAT = {
    ("camera", "depth_m"): "camera depth below the surface, m",
    ("camera", "sensitivity"): "camera name or sensitivity CSV",
    ("camera", "fov_deg"): "field of view, degrees",
    ("camera", "pitch_deg"): "optical-axis elevation, degrees",
    ("filters",): "list of filter names, first = the filtered image's",
    ("water",): "the water body",
    ("water", "type"): "water type",
    ("sun",): "sun position",
    ("sun", "zenith_deg"): "sun zenith angle, degrees",
}


def _fmt(keys) -> str:
    return "meta" + "".join(f"[{k!r}]" for k in keys)


def require(meta, *keys, method: str):
    """``meta[k0][k1]...``, or an InputError that names the missing key and who needs it."""
    if meta is None:
        raise InputError(f"method {method!r} needs the render metadata (meta.json); "
                         f"{_fmt(keys)} is missing because no meta was given")
    node = meta
    for i, k in enumerate(keys):
        if not isinstance(node, dict) or k not in node or node[k] is None:
            what = _WHAT.get(tuple(keys[: i + 1]))
            extra = f" ({what})" if what else ""
            raise InputError(f"method {method!r} needs {_fmt(keys[: i + 1])}{extra}; it is missing")
        node = node[k]
    return node


def optional(meta, *keys, default=None):
    node = meta
    for k in keys:
        if not isinstance(node, dict) or k not in node or node[k] is None:
            return default
        node = node[k]
    return node


def load(path) -> dict:
    """Read ``meta.json``; every problem is one clear error."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise InputError(f"cannot read meta file {p}: {exc.strerror or exc}") from None
    try:
        meta = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"meta file {p} is not valid JSON: {exc.msg} at line {exc.lineno}") from None
    if not isinstance(meta, dict):
        raise InputError(f"meta file {p} must hold a JSON object, not {type(meta).__name__}")
    return meta


# ---------------------------------------------------------------------------------------------
# The optics a method needs, from meta


def camera_from_meta(meta, *, method: str):
    from colorshift.sim.camera.sensitivities import camera

    return camera(str(require(meta, "camera", "sensitivity", method=method)))


def filter_from_meta(meta, *, method: str):
    from colorshift.sim.camera.filters import lens_filter

    filters = require(meta, "filters", method=method)
    if isinstance(filters, str):
        filters = [filters]
    if not isinstance(filters, (list, tuple)) or not filters:
        raise InputError("meta['filters'] must be a non-empty list of filter names")
    return lens_filter(str(filters[0]))


def water_from_meta(meta, *, method: str):
    """The :class:`colorshift.sim.water.body.WaterBody` that meta['water'] describes."""
    from colorshift.sim.water import water_body
    from colorshift.sim.water.body import CUSTOM_DEFAULTS

    w = require(meta, "water", method=method)
    if not isinstance(w, dict):
        raise InputError("meta['water'] must be a table with type, temperature_c, salinity_psu")
    wtype = str(require(meta, "water", "type", method=method))
    params = dict(w.get("parameters") or {})
    source = str(w.get("source", "auto"))
    if source not in ("auto", "williamson2022", "solonenko2015"):
        source = "auto"
    custom = {k: v for k, v in params.items() if k in CUSTOM_DEFAULTS} if wtype == "custom" else {}
    kwargs = {}
    for key, arg in (("temperature_c", "temperature_c"), ("salinity_psu", "salinity_psu")):
        if w.get(key) is not None:
            kwargs[arg] = float(w[key])
    scattering = bool(params.get("scattering", w.get("scattering", True)))
    return water_body(wtype, source=source, scattering=scattering, **kwargs, **custom)


def illumination_from_meta(meta, *, method: str):
    """Sun and sky from meta['sun'] and meta['sky'] (defaults of :mod:`colorshift.sim.light` elsewhere)."""
    from colorshift.sim.light import daylight
    from colorshift.sim.light.illumination import illumination
    from colorshift.sim.light.surface import WATER_REFRACTIVE_INDEX

    sun = require(meta, "sun", method=method)
    enabled = bool(sun.get("enabled", True))
    zenith = float(sun["zenith_deg"]) if sun.get("zenith_deg") is not None else (
        require(meta, "sun", "zenith_deg", method=method) if enabled else 0.0)
    sky = optional(meta, "sky", default={}) or {}
    return illumination(
        sun_zenith_deg=zenith, sun_azimuth_deg=_num(sun, "azimuth_deg", 0.0),
        sun_enabled=enabled,
        sun_cct_k=_num(sun, "cct_k", daylight.DEFAULT_SUN_CCT_K),
        sun_irradiance_560_w_m2_nm=_num(sun, "irradiance_560_w_m2_nm",
                                        daylight.DEFAULT_SUN_IRRADIANCE_560_W_M2_NM),
        sky_enabled=bool(sky.get("enabled", True)),
        sky_radiance_560_w_m2_sr_nm=_num(sky, "radiance_560_w_m2_sr_nm",
                                         daylight.DEFAULT_SKY_RADIANCE_560_W_M2_SR_NM),
        refractive_index=_num(optional(meta, "illumination", default={}) or {}, "refractive_index",
                              WATER_REFRACTIVE_INDEX))


def _num(table: dict, key: str, default: float) -> float:
    value = table.get(key)
    if value is None:
        return float(default)
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InputError(f"meta value {key} = {value!r} is not a number") from None


def calibrations(meta, *, dtype, kind: str | None = None, encoding: str | None = None,
                 bit_depth: int | None = None, exposure_scales=None,
                 white_balance_gains=None) -> tuple[Calibration, Calibration]:
    """(unfiltered, filtered) :class:`Calibration` from meta['isp'] / meta['images'] and the
    explicit options, which win. ``kind`` defaults to ``processed`` for integer images and
    ``radiance`` for floats; exposure scales absent everywhere stay unknown (None)."""
    dtype = np.dtype(dtype)
    if kind is None:
        kind = "processed" if dtype.kind == "u" else "radiance"
    isp = optional(meta, "isp", default={}) or {}
    out = []
    for i, name in enumerate(("unfiltered", "filtered")):
        im = optional(meta, "images", name, default={}) or {}
        enc = encoding or im.get("encoding") or isp.get("encoding") or "srgb"
        bits = bit_depth or im.get("bit_depth") or isp.get("bit_depth")
        if bits is None and dtype.kind == "u":
            bits = 8 if dtype == np.uint8 else 16
        scale = None
        if exposure_scales is not None:
            scale = None if exposure_scales[i] is None else float(exposure_scales[i])
        elif im.get("exposure_scale") is not None:
            scale = float(im["exposure_scale"])
        gains = (white_balance_gains[i] if white_balance_gains is not None
                 else im.get("white_balance_gains") or (1.0, 1.0, 1.0))
        cal = Calibration(
            kind=kind, encoding=str(enc), bit_depth=None if bits is None else int(bits),
            exposure_scale=scale, white_balance_gains=tuple(gains),
            noise=bool(isp.get("noise", True)),
            full_well_electrons=float(isp.get("full_well_electrons", 10000.0)),
            read_noise_electrons=float(isp.get("read_noise_electrons", 3.0)),
            jpeg=bool(im.get("jpeg", isp.get("jpeg_quality") is not None)))
        out.append(cal.with_dtype(dtype))
    return out[0], out[1]
