"""What the estimator assumes versus what the water is: a sweep's named priors (``[priors.NAME]``).

A sweep without ``[priors]`` hands every method the exact prior of the pair
(:func:`colorshift.validation.priors.prior_from_meta`). With it, every method runs once per named
prior on the *same* images (a prior changes what the estimator assumes, never the scene), and
every row of ``results.csv`` and ``dmax.csv`` carries the name in a ``prior`` column. The keys of
a ``[priors.NAME]`` table (:data:`PRIOR_KEYS`, documented in scenes/sweeps/README.md) are taken
relative to the case where they say so, so one name means the same mismatch in every water:

``water_step``            the Jerlov type this many classes along
                          :data:`JERLOV_LADDER` (I, IA, IB, II, III, 1C, 3C, 5C, 7C, 9C; +1 = one
                          class more turbid, -1 one class clearer). Beam attenuation rises
                          monotonically along the ladder at 450, 500, 550, 600 and 650 nm.
``water_type``            another water type outright
``temperature_offset_c``  the case's temperature plus this (C); ``temperature_c`` outright
``salinity_offset_psu``   the case's salinity plus this (PSU); ``salinity_psu`` outright
``filter_shift_nm``       the filter curve moved this many nm to the red (negative: the blue)
``filter``, ``camera``    another filter (name or CSV) or camera (name or CSV)
``exposure_known``        false: the exposure scales are withheld (the result becomes relative)
``calibrate``             ``"rangefinder"``: the water is *fitted*
                          (:func:`colorshift.estimator.calibrate.calibrate_water`) from the first
                          realisation's pair plus one known range, the true median range of a
                          ``calibrate_block_px`` square at the image centre (a rangefinder
                          reading or a board at a measured distance), starting from the prior the
                          other keys give (what the user assumed). The fit reads only the images,
                          that one range and the Jerlov ladder as spectra at the *assumed*
                          temperature and salinity; never the case's water.
``calibrate_block_px``    side of that square, pixels (default 6)

An empty table (``[priors.exact]``) is the exact prior.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from colorshift.errors import InputError, suggest

#: The Jerlov types in order of turbidity (c rises along it at 450, 500, 550, 600 and 650 nm).
JERLOV_LADDER = ("I", "IA", "IB", "II", "III", "1C", "3C", "5C", "7C", "9C")
PRIOR_KEYS = ("water_step", "water_type", "temperature_offset_c", "temperature_c",
              "salinity_offset_psu", "salinity_psu", "filter_shift_nm", "filter", "camera",
              "exposure_known", "calibrate", "calibrate_block_px")
CALIBRATIONS = ("rangefinder",)
_NUMBERS = {"temperature_offset_c": 20.0, "temperature_c": None, "salinity_offset_psu": 20.0,
            "salinity_psu": None, "filter_shift_nm": 200.0}


@dataclass(frozen=True)
class NamedPrior:
    """One ``[priors.NAME]`` table, checked."""

    name: str
    keys: dict

    @property
    def calibrated(self) -> bool:
        return "calibrate" in self.keys

    @property
    def exact(self) -> bool:
        return not self.keys


def parse_priors(raw) -> dict:
    """The ``[priors]`` table of a sweep spec: name -> :class:`NamedPrior` (spec order)."""
    if raw is None:
        return {}
    if not isinstance(raw, Mapping):
        raise InputError(f"[priors] must be a table of named priors, not {raw!r}")
    out = {}
    for name, table in raw.items():
        where = f"[priors.{name}]"
        if not isinstance(table, Mapping):
            raise InputError(f"{where} must be a table (an empty one is the exact prior), not {table!r}")
        for k in table:
            if k not in PRIOR_KEYS:
                raise InputError(f"unknown key {k!r} in {where}{suggest(k, PRIOR_KEYS)}; allowed: "
                                 + ", ".join(PRIOR_KEYS))
        keys = dict(table)
        step = keys.get("water_step")
        if step is not None and (isinstance(step, bool) or not isinstance(step, int) or step == 0
                                 or abs(step) >= len(JERLOV_LADDER)):
            raise InputError(f"{where} water_step must be a non-zero whole number of Jerlov classes, "
                             f"not {step!r}")
        if step is not None and "water_type" in keys:
            raise InputError(f"{where} gives water_step and water_type; give one of them")
        for k, limit in _NUMBERS.items():
            v = keys.get(k)
            if v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
                raise InputError(f"{where} {k} must be a number, not {v!r}")
            if limit is not None and abs(v) > limit:
                raise InputError(f"{where} {k} = {v!r} must be within -{limit:g} to {limit:g}")
        for a, b in (("temperature_offset_c", "temperature_c"), ("salinity_offset_psu", "salinity_psu")):
            if a in keys and b in keys:
                raise InputError(f"{where} gives {a} and {b}; give one of them")
        for k in ("water_type", "filter", "camera"):
            if k in keys and not isinstance(keys[k], str):
                raise InputError(f"{where} {k} must be a name (string), not {keys[k]!r}")
        if "exposure_known" in keys and not isinstance(keys["exposure_known"], bool):
            raise InputError(f"{where} exposure_known must be true or false, not {keys['exposure_known']!r}")
        if "calibrate" in keys and keys["calibrate"] not in CALIBRATIONS:
            raise InputError(f"{where} calibrate = {keys['calibrate']!r} is unknown; choose "
                             + ", ".join(CALIBRATIONS))
        if "calibrate_block_px" in keys:
            b = keys["calibrate_block_px"]
            if "calibrate" not in keys:
                raise InputError(f"{where} calibrate_block_px needs calibrate = \"rangefinder\"")
            if isinstance(b, bool) or not isinstance(b, int) or not 1 <= b <= 256:
                raise InputError(f"{where} calibrate_block_px must be a whole number 1-256, not {b!r}")
        out[str(name)] = NamedPrior(str(name), keys)
    return out


def step_water_type(water_type: str, step: int) -> str:
    """The Jerlov type ``step`` classes along :data:`JERLOV_LADDER`; an InputError where none is."""
    if water_type not in JERLOV_LADDER:
        raise InputError(f"water_step needs a Jerlov water type ({', '.join(JERLOV_LADDER)}), "
                         f"not {water_type!r}")
    i = JERLOV_LADDER.index(water_type) + int(step)
    if not 0 <= i < len(JERLOV_LADDER):
        way = "more turbid" if step > 0 else "clearer"
        raise InputError(f"no Jerlov type {abs(step)} class(es) {way} than {water_type} "
                         f"(the ladder is {', '.join(JERLOV_LADDER)}); drop this water or this prior")
    return JERLOV_LADDER[i]


def overrides_for(named: NamedPrior, meta) -> dict:
    """The :func:`colorshift.validation.priors.prior_from_meta` keywords of ``named`` for a pair
    whose metadata is ``meta`` (relative keys resolved against meta['water'])."""
    k = named.keys
    water = (meta or {}).get("water") or {}
    out = {}
    if "water_step" in k:
        out["water_type"] = step_water_type(str(water.get("type")), k["water_step"])
    elif "water_type" in k:
        out["water_type"] = k["water_type"]
    for off, absolute in (("temperature_offset_c", "temperature_c"), ("salinity_offset_psu", "salinity_psu")):
        if off in k:
            if water.get(absolute) is None:
                raise InputError(f"prior {named.name}: {off} needs the pair's water {absolute}")
            out[absolute] = float(water[absolute]) + float(k[off])
        elif absolute in k:
            out[absolute] = float(k[absolute])
    if out.get("salinity_psu") is not None and out["salinity_psu"] < 0:
        out["salinity_psu"] = 0.0          # fresh water is the floor of a -5 PSU step
    for key in ("filter", "camera", "filter_shift_nm", "exposure_known"):
        if key in k:
            out[key] = k[key]
    return out


def check_against_waters(priors: dict, water_types) -> None:
    """Refuse a spec whose ``water_step`` has no neighbour for one of its waters."""
    for named in priors.values():
        if "water_step" in named.keys:
            for wt in water_types:
                try:
                    step_water_type(str(wt), named.keys["water_step"])
                except InputError as exc:
                    raise InputError(f"[priors.{named.name}]: {exc}") from None


def ladder_family(meta, *, temperature_c=None, salinity_psu=None):
    """(labels, attenuation (M, N), absorption (M, N)): the Jerlov ladder as spectra on the
    simulator's grid, at the temperature and salinity the prior *assumes* (the calibration's
    search space; not the case's water)."""
    from colorshift.validation.priors import water_from_meta

    c, a = [], []
    for wt in JERLOV_LADDER:
        w = water_from_meta({**meta, "water": {**(meta.get("water") or {}), "type": "ladder"}},
                            water_type=wt, temperature_c=temperature_c, salinity_psu=salinity_psu)
        c.append(np.asarray(w.attenuation_per_m, float))
        a.append(np.asarray(w.absorption_per_m, float))
    return JERLOV_LADDER, np.stack(c), np.stack(a)


def ladder_index(water_type) -> float | None:
    """The position of a Jerlov type on :data:`JERLOV_LADDER` (None if it is not on it)."""
    return float(JERLOV_LADDER.index(water_type)) if water_type in JERLOV_LADDER else None


def centre_block(shape, block_px: int) -> tuple[slice, slice]:
    """The ``block_px`` square at the centre of an H x W image (clipped to it)."""
    h, w = shape[:2]
    b = min(int(block_px), h, w)
    y0, x0 = (h - b) // 2, (w - b) // 2
    return slice(y0, y0 + b), slice(x0, x0 + b)


def build_prior(named: NamedPrior, meta, *, unfiltered=None, filtered=None, truth=None,
                method_options=None):
    """The :class:`~colorshift.estimator.prior.OpticsPrior` of ``named`` for one pair, and a dict
    of what was done (``prior_water``, and for a calibrated prior the fit). ``unfiltered``,
    ``filtered`` and ``truth`` (the ground-truth maps) are read only by a calibrated prior, and of
    the truth only the known range of the centre block."""
    from colorshift.validation.priors import prior_from_meta

    ov = overrides_for(named, meta)
    prior = prior_from_meta(meta, **ov)
    info = {"prior_water": prior.description.get("water", "")}
    if not named.calibrated:
        return prior, info
    from colorshift.estimator.calibrate import calibrate_water

    if unfiltered is None or truth is None:
        raise InputError(f"prior {named.name}: a calibrated prior needs the pair and the known range")
    rows, cols = centre_block(np.shape(truth["range"]), named.keys.get("calibrate_block_px", 6))
    region = np.zeros(np.shape(truth["range"]), bool)
    region[rows, cols] = True
    valid = region & np.asarray(truth["valid"], bool)
    if not valid.any():
        raise InputError(f"prior {named.name}: the calibration block at the image centre sees no surface")
    known_range_m = float(np.median(np.asarray(truth["range"], float)[valid]))
    labels, att, absn = ladder_family(meta, temperature_c=prior.description.get("temperature_c"),
                                      salinity_psu=prior.description.get("salinity_psu"))
    fit = calibrate_water(unfiltered, filtered, prior=prior, known_range_m=known_range_m,
                          region=valid, family_attenuation_per_m=att, family_absorption_per_m=absn,
                          family_labels=labels, start_index=ladder_index(prior.description.get("water")),
                          **(method_options or {}))
    info.update(prior_water=f"calibrated ~{fit.nearest_label}", calibration_index=fit.index,
                calibration_known_range_m=known_range_m, calibration_residual_m=fit.residual_m)
    return fit.prior, info


def describe(priors: dict) -> dict:
    """The ``[priors]`` tables as plain data (for case identities and sweep.json)."""
    return json.loads(json.dumps({n: p.keys for n, p in priors.items()}, sort_keys=True))
