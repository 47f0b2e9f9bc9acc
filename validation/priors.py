"""Optics priors for the estimators, built from a pair's metadata: exactly, or deliberately wrong.

The estimators (:mod:`colorshift.estimator`) never see the simulator; they are given an
:class:`~colorshift.estimator.prior.OpticsPrior`. This module builds one with the simulator's own
models (:mod:`colorshift.sim.water`, :mod:`colorshift.sim.light`, :mod:`colorshift.sim.camera`) from
the metadata a render writes (``meta.json``):

* :func:`prior_from_meta` with no overrides gives the *exact* prior: the same water body, filter,
  camera, daylight and ISP settings that made the image (an estimate with it is the best case,
  an "inverse crime": model error is then only what the method itself leaves out);
* its keyword overrides give a *mismatched* prior (another Jerlov type, temperature or salinity,
  another filter or the same one with its edge shifted, another camera, exposures unknown): the
  seam the D_max study sweeps to measure how wrong the optics may be;
* :func:`estimate_pair` builds the prior and runs a method in one call.

The metadata layout, as the renderer and the analytic pipeline write it::

    camera:  depth_m, sensitivity, fov_deg, width, height, pitch_deg  (+ optional azimuth_deg,
             fov_axis "x"|"y")
    filters: [name, ...]            the first is the one in filtered.*
    water:   type, temperature_c, salinity_psu, source, parameters (+ optional scattering)
    sun:     zenith_deg, azimuth_deg, enabled  (+ optional cct_k, irradiance_560_w_m2_nm)
    sky:     enabled, radiance_560_w_m2_sr_nm
    isp:     the ISPSettings fields (exposure, noise, full_well_electrons, ...)
    images:  unfiltered / filtered: exposure_scale, white_balance_gains, bit_depth, encoding, jpeg

``meta`` may be that dict (any Mapping) or an object with a ``to_json()`` method that returns it
(or its JSON text). A key the prior needs and the metadata lacks is an
:class:`~colorshift.errors.InputError` naming it; camera geometry and exposures may be absent
(the prior then says "unknown").
"""

from __future__ import annotations

import json
from collections.abc import Mapping

import numpy as np

from colorshift.errors import InputError

from colorshift.estimator.prior import OpticsPrior

_WHAT = {
    ("camera",): "the camera",
    ("camera", "sensitivity"): "camera name or sensitivity CSV",
    ("filters",): "list of filter names, first = the filtered image's",
    ("water",): "the water body",
    ("water", "type"): "water type",
    ("sun",): "sun position",
    ("sun", "zenith_deg"): "sun zenith angle, degrees",
}


def _fmt(keys) -> str:
    return "meta" + "".join(f"[{k!r}]" for k in keys)


def as_meta_dict(meta) -> dict:
    """``meta`` as a plain dict: a Mapping, or anything with ``to_json()`` (returning the dict or
    its JSON text), e.g. :class:`colorshift.metadata.PairMetadata`."""
    if meta is None:
        raise InputError("an optics prior needs the render metadata (meta.json); none was given")
    if not isinstance(meta, Mapping) and hasattr(meta, "to_json"):
        meta = meta.to_json()
        if isinstance(meta, (str, bytes)):
            meta = json.loads(meta)
    if not isinstance(meta, Mapping):
        raise InputError(f"meta must be a dict (the contents of meta.json) or have to_json(), "
                         f"not {type(meta).__name__}")
    return dict(meta)


def require(meta, *keys):
    """``meta[k0][k1]...``, or an InputError naming the missing key."""
    node = meta
    for i, k in enumerate(keys):
        if not isinstance(node, Mapping) or k not in node or node[k] is None:
            what = _WHAT.get(tuple(keys[: i + 1]))
            extra = f" ({what})" if what else ""
            raise InputError(f"an optics prior needs {_fmt(keys[: i + 1])}{extra}; it is missing")
        node = node[k]
    return node


def optional(meta, *keys, default=None):
    node = meta
    for k in keys:
        if not isinstance(node, Mapping) or k not in node or node[k] is None:
            return default
        node = node[k]
    return node


def _num(table, key: str, default):
    value = table.get(key) if isinstance(table, Mapping) else None
    if value is None:
        return None if default is None else float(default)
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InputError(f"meta value {key} = {value!r} is not a number") from None


def load_meta(path) -> dict:
    """Read and check ``meta.json`` against the pair-metadata schema (:func:`colorshift.metadata.read_metadata`);
    every problem is one clear error naming the file and the field. Returns the JSON layout as a dict."""
    from colorshift.metadata import read_metadata

    return read_metadata(path).to_json()


# ---------------------------------------------------------------------------------------------
# The simulator's objects that meta describes


def sensor_from_meta(meta):
    """The :class:`colorshift.sim.camera.sensitivities.Camera` of meta['camera']['sensitivity']."""
    from colorshift.sim.camera.sensitivities import camera

    return camera(str(require(meta, "camera", "sensitivity")))


def filter_from_meta(meta):
    """The :class:`colorshift.sim.camera.filters.Filter` of the filtered image (meta['filters'][0])."""
    from colorshift.sim.camera.filters import lens_filter

    filters = require(meta, "filters")
    if isinstance(filters, str):
        filters = [filters]
    if not isinstance(filters, (list, tuple)) or not filters:
        raise InputError("meta['filters'] must be a non-empty list of filter names")
    return lens_filter(str(filters[0]))


def water_from_meta(meta, *, water_type=None, temperature_c=None, salinity_psu=None):
    """The :class:`colorshift.sim.water.body.WaterBody` that meta['water'] describes, with any of
    its type, temperature (C) or salinity (PSU) replaced. A new type drops meta's custom
    constituent parameters (they belong to the old one)."""
    from colorshift.sim.water import water_body
    from colorshift.sim.water.body import CUSTOM_DEFAULTS

    w = require(meta, "water")
    if not isinstance(w, Mapping):
        raise InputError("meta['water'] must be a table with type, temperature_c, salinity_psu")
    wtype = str(require(meta, "water", "type"))
    params = dict(w.get("parameters") or {})
    source = str(w.get("source", "auto"))
    if source not in ("auto", "williamson2022", "solonenko2015"):
        source = "auto"
    if water_type is not None and str(water_type) != wtype:
        wtype, params = str(water_type), {k: v for k, v in params.items() if k in ("scattering", "kd_calibration")}
    custom = {k: v for k, v in params.items() if k in CUSTOM_DEFAULTS} if wtype == "custom" else {}
    kwargs = {}
    for key, given in (("temperature_c", temperature_c), ("salinity_psu", salinity_psu)):
        value = given if given is not None else w.get(key)
        if value is not None:
            kwargs[key] = float(value)
    scattering = bool(params.get("scattering", w.get("scattering", True)))
    # images made before the Jerlov Kd calibration carry no kd_calibration: they had none
    calibration = str(params.get("kd_calibration", "none"))
    if calibration not in ("jerlov1976", "none"):
        calibration = "none"
    if calibration == "jerlov1976":
        source = "auto"   # the calibration was fitted for the automatic source choice
    return water_body(wtype, source=source, scattering=scattering, kd_calibration=calibration, **kwargs, **custom)


def illumination_from_meta(meta):
    """Sun and sky from meta['sun'] and meta['sky'] (defaults of :mod:`colorshift.sim.light`
    elsewhere)."""
    from colorshift.sim.light import daylight
    from colorshift.sim.light.illumination import illumination
    from colorshift.sim.light.surface import WATER_REFRACTIVE_INDEX

    sun = require(meta, "sun")
    enabled = bool(sun.get("enabled", True))
    zenith = float(sun["zenith_deg"]) if sun.get("zenith_deg") is not None else (
        require(meta, "sun", "zenith_deg") if enabled else 0.0)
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


def shifted_transmittance(transmittance, shift_nm: float, grid_nm) -> np.ndarray:
    """T(l - shift): the curve moved ``shift_nm`` towards longer wavelengths (negative: shorter),
    resampled on ``grid_nm`` and held at its end values beyond the grid."""
    t = np.asarray(transmittance, dtype=float)
    if float(shift_nm) == 0.0:
        return t
    return np.interp(np.asarray(grid_nm, float) - float(shift_nm), grid_nm, t)


# ---------------------------------------------------------------------------------------------
# The prior


def prior_from_optics(*, camera, lens_filter, water, illumination, camera_geometry=None,
                      calibration=None, filter_shift_nm: float = 0.0,
                      description=None) -> OpticsPrior:
    """An :class:`OpticsPrior` from the simulator's objects: a sensor
    (:class:`colorshift.sim.camera.sensitivities.Camera`), a lens filter
    (:class:`colorshift.sim.camera.filters.Filter`, or a name), a water body
    (:class:`colorshift.sim.water.body.WaterBody`) and daylight
    (:class:`colorshift.sim.light.illumination.Illumination`), all on
    :data:`colorshift.sim.spectral.GRID_NM`. ``camera_geometry``: dict of the prior's geometry
    fields (``camera_depth_m``, ``fov_deg``, ...); ``calibration``: dict of its exposure and
    noise fields; both default to unknown / the prior's defaults."""
    from colorshift.sim.analytic import sky_quadrature
    from colorshift.sim.camera.filters import lens_filter as make_filter
    from colorshift.sim.spectral import GRID_NM

    flt = make_filter(lens_filter) if isinstance(lens_filter, str) else lens_filter
    t = np.nan_to_num(np.asarray(flt.transmittance, dtype=float), nan=0.0)
    sensing = np.any(camera.sensitivity > 0, axis=1)
    if np.any(np.isnan(np.asarray(flt.transmittance, float)[sensing])):
        band = GRID_NM[sensing]
        raise InputError(f"filter {flt.name!r} does not cover the camera's band "
                         f"{band.min():g}-{band.max():g} nm")
    t = shifted_transmittance(t, filter_shift_nm, GRID_NM)
    theta_q, w_q = sky_quadrature(illumination)
    desc = {"camera": camera.name, "filter": flt.name, "water": water.water_type,
            "temperature_c": water.temperature_c, "salinity_psu": water.salinity_psu,
            "sun_zenith_deg": illumination.sun_zenith_deg,
            "sun_azimuth_deg": illumination.sun_azimuth_deg,
            "refractive_index": illumination.refractive_index}
    if filter_shift_nm:
        desc["filter_shift_nm"] = float(filter_shift_nm)
    desc.update(description or {})
    return OpticsPrior(
        wavelength_nm=GRID_NM, attenuation_per_m=water.attenuation_per_m,
        absorption_per_m=water.absorption_per_m, transmittance=np.stack([np.ones_like(t), t]),
        sensitivity=np.asarray(camera.sensitivity, dtype=float).T,
        sun_irradiance_w_m2_nm=illumination.sun_underwater_irradiance_w_m2_nm,
        sun_direction=-np.asarray(illumination.sun_travel_direction, dtype=float),
        sun_water_angle_rad=float(illumination.sun_water_angle_rad),
        sky_radiance_w_m2_sr_nm=illumination.sky_radiance_w_m2_sr_nm,
        sky_theta_rad=theta_q, sky_weights=w_q, description=desc,
        **(camera_geometry or {}), **(calibration or {}))


def geometry_from_meta(meta) -> dict:
    """The prior's camera-geometry fields from meta['camera'] (None where absent)."""
    cam = optional(meta, "camera", default={}) or {}
    return {"camera_depth_m": _num(cam, "depth_m", None), "fov_deg": _num(cam, "fov_deg", None),
            "fov_axis": str(cam.get("fov_axis") or "x"),
            "width_px": cam.get("width") or None, "height_px": cam.get("height") or None,
            "pitch_deg": _num(cam, "pitch_deg", None), "azimuth_deg": _num(cam, "azimuth_deg", None)}


def calibration_from_meta(meta, *, exposure_known: bool = True) -> dict:
    """The prior's exposure, white-balance, encoding and noise fields from meta['isp'] and
    meta['images'] (per image, then the ISP's, then the defaults: sRGB, gains 1, noise on with a
    10 000 e- full well and 3 e- read noise). ``exposure_known=False`` drops the exposure scales."""
    isp = optional(meta, "isp", default={}) or {}
    scales, gains, encs, bits, jpeg = [], [], [], [], []
    for name in ("unfiltered", "filtered"):
        im = optional(meta, "images", name, default={}) or {}
        scale = im.get("exposure_scale")
        scales.append(float(scale) if (scale is not None and exposure_known) else None)
        gains.append(tuple(im.get("white_balance_gains") or (1.0, 1.0, 1.0)))
        encs.append(str(im.get("encoding") or isp.get("encoding") or "srgb"))
        b = im.get("bit_depth") or isp.get("bit_depth")
        bits.append(None if b is None else int(b))
        jpeg.append(bool(im.get("jpeg", isp.get("jpeg_quality") is not None)))
    return {"exposure_scales": tuple(scales), "white_balance_gains": tuple(gains),
            "encodings": tuple(encs), "bit_depths": tuple(bits), "jpeg": tuple(jpeg),
            "noise": bool(isp.get("noise", True)),
            "full_well_electrons": float(isp.get("full_well_electrons", 10000.0)),
            "read_noise_electrons": float(isp.get("read_noise_electrons", 3.0))}


_OPTICS_CACHE: dict = {}


def _optics_prior(meta, overrides: dict) -> OpticsPrior:
    """The prior's optics (sensor, filter, water, daylight; geometry and calibration left at
    their defaults), cached on the meta entries they come from and the overrides: a sweep builds
    the same optics for every noise realisation."""
    try:       # objects among the overrides (a Filter, a Camera): not cached
        key = json.dumps({"meta": {k: meta.get(k) for k in ("camera", "filters", "water", "sun",
                                                            "sky", "illumination")},
                          "overrides": overrides}, sort_keys=True)
    except (TypeError, ValueError):
        key = None
    hit = _OPTICS_CACHE.get(key) if key is not None else None
    if hit is not None:
        return hit
    from colorshift.sim.camera.filters import lens_filter as make_filter
    from colorshift.sim.camera.sensitivities import camera as make_camera

    cam, flt = overrides.get("camera"), overrides.get("filter")
    sensor = (make_camera(cam) if isinstance(cam, str) else cam) if cam is not None \
        else sensor_from_meta(meta)
    lens = (make_filter(flt) if isinstance(flt, str) else flt) if flt is not None \
        else filter_from_meta(meta)
    water = water_from_meta(meta, water_type=overrides.get("water_type"),
                            temperature_c=overrides.get("temperature_c"),
                            salinity_psu=overrides.get("salinity_psu"))
    out = prior_from_optics(camera=sensor, lens_filter=lens, water=water,
                            illumination=illumination_from_meta(meta),
                            filter_shift_nm=overrides.get("filter_shift_nm", 0.0))
    if key is not None:
        if len(_OPTICS_CACHE) > 32:
            _OPTICS_CACHE.clear()
        _OPTICS_CACHE[key] = out
    return out


PRIOR_OVERRIDES = ("water_type", "temperature_c", "salinity_psu", "filter", "filter_shift_nm",
                   "camera", "exposure_known")


def prior_from_meta(meta, *, water_type: str | None = None, temperature_c: float | None = None,
                    salinity_psu: float | None = None, filter=None, filter_shift_nm: float = 0.0,
                    camera=None, exposure_known: bool = True) -> OpticsPrior:
    """The :class:`OpticsPrior` of a pair's metadata: exact with no keywords, else mismatched.

    ``water_type`` (a :func:`colorshift.sim.water.water_body` type, e.g. a Jerlov class "IB"),
    ``temperature_c`` (C), ``salinity_psu`` (PSU): the water the estimator assumes instead of
    meta['water']'s. ``filter``: another lens filter (registry name, CSV path or
    :class:`~colorshift.sim.camera.filters.Filter`); ``filter_shift_nm``: the filter's curve moved
    this many nm towards the red (negative: the blue). ``camera``: another sensor (name, CSV or
    :class:`~colorshift.sim.camera.sensitivities.Camera`). ``exposure_known=False``: the
    exposure scales are withheld (the estimate becomes relative). The description records what
    was overridden (``"exact": true`` when nothing was).
    """
    meta = as_meta_dict(meta)
    try:
        shift = float(filter_shift_nm)
    except (TypeError, ValueError):
        raise InputError(f"filter_shift_nm must be a number (nm), not {filter_shift_nm!r}") from None
    if not (np.isfinite(shift) and abs(shift) <= 200.0):
        raise InputError(f"filter_shift_nm = {filter_shift_nm!r} must be within -200 to 200 nm")
    overrides = {k: v for k, v in (("water_type", water_type), ("temperature_c", temperature_c),
                                   ("salinity_psu", salinity_psu), ("filter", filter),
                                   ("camera", camera)) if v is not None}
    if shift:
        overrides["filter_shift_nm"] = shift
    base = _optics_prior(meta, overrides)
    changed = {k: (v if isinstance(v, (str, int, float)) else getattr(v, "name", str(v)))
               for k, v in overrides.items()}
    if not exposure_known:
        changed["exposure_known"] = False
    return base.replace(
        **geometry_from_meta(meta), **calibration_from_meta(meta, exposure_known=exposure_known),
        description=dict(base.description, built_from="meta", exact=not changed,
                         overrides=changed))


def estimate_pair(method: str, unfiltered, filtered, meta=None, *, prior_overrides=None,
                  **options):
    """``colorshift.estimator.estimate(method, U, F, prior=prior_from_meta(meta,
    **prior_overrides), **options)``. The prior is built only where the method reads one (every
    method but ``thesis``, and ``thesis`` with ``coefficients="corrected"``); without ``meta``
    the estimator decides (``thesis`` needs none, the others refuse)."""
    import colorshift.estimator

    overrides = dict(prior_overrides or {})
    unknown = sorted(set(overrides) - set(PRIOR_OVERRIDES))
    if unknown:
        from colorshift.errors import suggest
        raise InputError(f"unknown prior override {unknown[0]!r}{suggest(unknown[0], PRIOR_OVERRIDES)}; "
                         "allowed: " + ", ".join(PRIOR_OVERRIDES))
    needs = method != "thesis" or options.get("coefficients") == "corrected"
    prior = prior_from_meta(meta, **overrides) if (meta is not None and needs) else None
    return colorshift.estimator.estimate(method, unfiltered, filtered, prior=prior, **options)
