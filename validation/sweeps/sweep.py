"""Sweeps: a grid of cases, every estimator method on each, metrics against ground truth, D_max.

:func:`run_sweep` is the one entry point (``colorshift validate SWEEP.toml --out DIR`` calls it).
A sweep spec (TOML, documented key by key in ``scenes/sweeps/README.md``) names a grid over case
parameters (depth, range, water, filter, camera, ISP settings, ...), the estimator methods and
the D_max criteria. For each case the *runner* makes an image pair with ground truth (``fast =
true``: the analytic model, :mod:`colorshift.validation.cases.fast`; otherwise the Mitsuba renderer, not
wired in yet), then every method runs through ``colorshift.estimator.estimate`` and is judged:

* ``quantity = "relative"``: the primary map against the true ``relative_truth`` (range by
  default) after alignment (``align``, signed least-squares scale and shift by default);
* ``quantity = "path"``: against the true total path (sun path + range), unaligned;
* ``quantity = "range"``: against the true range, unaligned.

Metrics are those of :mod:`colorshift.validation.metrics` on the first noise realisation; with
``noise_realisations >= 2`` the range resolution (:mod:`colorshift.validation.resolution`) uses the
pixel-wise spread over realisations, with one intercept per material of the ground truth (the
slope of the estimate for the same surface moved in range). ``spearman_range`` and
``spearman_path`` report the rank correlation with both truths, so that 'measures path, not
range' is told apart from 'measures nothing'.

Output in DIR:

``cases/<case_id>.json``  one file per finished case (every method's row), written atomically;
                          the case id is a hash of the case's full definition, so a rerun skips
                          finished cases (resume) and never duplicates one
``samples/<case_id>.npz`` image pairs, truth and maps of a few cases, for the report
``results.csv``           rebuilt from ``cases/`` after every run: one row per case x method
``dmax.csv``              :mod:`colorshift.validation.dmax` per setting and criterion
``report.html``           :mod:`colorshift.validation.report`
``sweep.json``            the spec as parsed, with its hash

Results are a pure function of the spec: every noise seed derives from ``seed`` and the case's
definition. A resumed run reuses finished cases as they are; after changing code, rerun with
``resume=False`` (or delete ``cases/``).
"""

from __future__ import annotations

import difflib
import hashlib
import io
import itertools
import json
import math
import time
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from colorshift.errors import InputError, check_choice

from colorshift.validation import dmax as dmax_mod
from colorshift.validation.metrics import METRIC_KEYS, compute, spearman
from colorshift.files import (atomic_write_bytes, atomic_write_csv, atomic_write_json, read_json,
                        restore_value)
from colorshift.validation.resolution import block_mean, one_hot, range_resolution

# --- the spec ----------------------------------------------------------------------------------

TOP_KEYS = ("name", "description", "fast", "seed", "methods", "noise_realisations",
            "resolution_block_px", "relative_truth",
            "align", "estimator_input", "min_valid_pixels", "grid", "case", "waters", "isp",
            "estimator", "dmax", "report", "render", "reference")
CASE_KEYS = ("depth_m", "range_m", "pitch_deg", "fov_deg", "width", "height", "camera_height_m",
             "wall_yaw_deg", "relief", "bottom", "texture_seed", "water", "temperature_c",
             "salinity_psu", "water_source", "scattering", "sun_zenith_deg", "sun_azimuth_deg",
             "sun_enabled", "sky_enabled", "sky_radiance_560_w_m2_sr_nm", "filter", "camera", "isp",
             "scene")
#: With ``scene`` (a scene file, rendered as it is), only these case keys may be given too.
SCENE_CASE_KEYS = ("scene", "width", "height", "isp")
RENDER_KEYS = ("spp", "integrator")
WATER_KEYS = ("type", "source", "chlorophyll_mg_m3", "cdom_a440_per_m", "cdom_slope_per_nm",
              "particle_scattering_550_per_m", "particle_scattering_exponent")
DMAX_KEYS = ("criteria", "setting", "path", "aggregate", "fit")
CRITERION_KEYS = ("name", "threshold")
REPORT_KEYS = ("enabled", "samples", "max_samples")
RELATIVE_TRUTHS = ("range", "path")
ESTIMATOR_INPUTS = ("pixels", "normalised", "linear")
QUANTITIES = ("relative", "path", "range")
DEFAULT_ISP = "default"
DEFAULT_CRITERIA = (("spearman", 0.5), ("resolution", 0.5))
#: depth and range are what D_max is a function of; every other grid axis is a setting.
PATH_AXES = ("depth_m", "range_m")


def _unknown(keys, allowed, where: str):
    for k in keys:
        if k not in allowed:
            close = difflib.get_close_matches(str(k), list(allowed), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise InputError(f"unknown key {k!r} in {where}{hint}; allowed: {', '.join(allowed)}")


def _expect(value, types, what: str):
    if isinstance(value, bool) and bool not in (types if isinstance(types, tuple) else (types,)):
        raise InputError(f"{what} must be {_typename(types)}, not {value!r}")
    if not isinstance(value, types):
        raise InputError(f"{what} must be {_typename(types)}, not {value!r}")
    return value


def _typename(types) -> str:
    names = {bool: "true or false", int: "a whole number", float: "a number", str: "a string",
             list: "a list", dict: "a table"}
    ts = types if isinstance(types, tuple) else (types,)
    return " or ".join(dict.fromkeys(names.get(t, t.__name__) for t in ts))


@dataclass(frozen=True)
class Case:
    """One point of the grid: its index, its id and its resolved parameters."""

    index: int
    case_id: str
    seed: int
    values: dict            # the case keys (CASE_KEYS), as given in the spec
    resolved: dict          # values plus the water and ISP definitions they name


@dataclass(frozen=True)
class SweepSpec:
    name: str
    path: Path | None
    fast: bool
    seed: int
    methods: tuple
    noise_realisations: int
    resolution_block_px: int
    relative_truth: str
    align: str
    estimator_input: str
    min_valid_pixels: int
    grid: dict              # axis -> list of values (spec order)
    case: dict              # fixed case values
    waters: dict
    isp: dict
    estimator_options: dict
    dmax_criteria: tuple
    dmax_setting: tuple
    dmax_path: str
    dmax_aggregate: str
    dmax_fit: str
    report_enabled: bool
    report_samples: tuple
    report_max_samples: int
    render_spp: int = 16
    render_integrator: str = "beer-lambert"
    reference: str | None = None
    raw: dict = field(repr=False, default_factory=dict)

    @property
    def reference_path(self) -> Path | None:
        if self.reference is None:
            return None
        p = Path(self.reference)
        return p if p.is_absolute() or self.path is None else self.path.parent / p

    @property
    def spec_hash(self) -> str:
        return hashlib.sha256(json.dumps(self.raw, sort_keys=True, default=str).encode()).hexdigest()[:16]


def load_spec(path, overrides=()) -> SweepSpec:
    """Read and check a sweep spec file; ``overrides`` are ``key.path=value`` strings applied to the
    TOML before the checks, as ``colorshift render --set`` does for a scene (e.g. ``case.width=96``)."""
    from colorshift.sim.scene.spec import apply_override, parse_override

    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise InputError(f"cannot read sweep spec {path}: {exc.strerror or exc}") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"sweep spec {path} is not valid TOML: {exc}") from None
    for text in overrides:
        apply_override(raw, *parse_override(text))
    return parse_spec(raw, name=path.stem, path=path)


def parse_spec(raw: Mapping, *, name: str = "sweep", path: Path | None = None) -> SweepSpec:
    """Check a parsed sweep spec (a dict, as from ``tomllib``) and fill in the defaults."""
    from colorshift.validation.cases.fast import isp_settings

    raw = json.loads(json.dumps(raw, default=str))     # a private, plain copy
    _unknown(raw, TOP_KEYS, "the sweep spec")
    fast = _expect(raw.get("fast", False), bool, "fast")
    seed = _expect(raw.get("seed", 0), int, "seed")
    if seed < 0:
        raise InputError(f"seed must be >= 0, not {seed}")
    methods = raw.get("methods")
    if methods is not None:
        _expect(methods, list, "methods")
        if not methods or not all(isinstance(m, str) for m in methods):
            raise InputError("methods must be a non-empty list of method names, e.g. [\"thesis\"]")
        if len(set(methods)) != len(methods):
            raise InputError("methods lists a method twice")
    k = _expect(raw.get("noise_realisations", 1), int, "noise_realisations")
    if not 1 <= k <= 64:
        raise InputError(f"noise_realisations must be from 1 to 64, not {k}")
    block = _expect(raw.get("resolution_block_px", 1), int, "resolution_block_px")
    if not 1 <= block <= 256:
        raise InputError(f"resolution_block_px must be from 1 to 256, not {block}")
    rel = check_choice(raw.get("relative_truth", "range"), RELATIVE_TRUTHS, name="relative_truth")
    align = check_choice(raw.get("align", "scale_shift"), ("scale_shift", "median"), name="align")
    est_in = check_choice(raw.get("estimator_input", "pixels"), ESTIMATOR_INPUTS, name="estimator_input")
    min_valid = _expect(raw.get("min_valid_pixels", 16), int, "min_valid_pixels")
    if min_valid < 3:
        raise InputError("min_valid_pixels must be at least 3")

    grid = _expect(raw.get("grid", {}), dict, "[grid]")
    _unknown(grid, CASE_KEYS, "[grid]")
    for axis, values in grid.items():
        if not isinstance(values, list) or not values:
            raise InputError(f"[grid] {axis} must be a non-empty list of values, not {values!r}")
        if len({json.dumps(v, sort_keys=True) for v in values}) != len(values):
            raise InputError(f"[grid] {axis} lists a value twice")
    case = _expect(raw.get("case", {}), dict, "[case]")
    _unknown(case, CASE_KEYS, "[case]")
    both = sorted(set(grid) & set(case))
    if both:
        raise InputError(f"{both[0]} is in both [grid] and [case]; give it in one of them")

    waters = _expect(raw.get("waters", {}), dict, "[waters]")
    for wname, wdef in waters.items():
        _expect(wdef, dict, f"[waters.{wname}]")
        _unknown(wdef, WATER_KEYS, f"[waters.{wname}]")
        if "type" not in wdef:
            raise InputError(f"[waters.{wname}] needs a type (pure, a Jerlov type, or custom)")
    isp = _expect(raw.get("isp", {}), dict, "[isp]")
    for iname, idef in isp.items():
        _expect(idef, dict, f"[isp.{iname}]")
        try:
            isp_settings(idef)
        except InputError as exc:
            raise InputError(f"[isp.{iname}]: {exc}") from None
    est_opts = _expect(raw.get("estimator", {}), dict, "[estimator]")
    for mname, opts in est_opts.items():
        _expect(opts, dict, f"[estimator.{mname}]")
        if methods is not None and mname not in methods:
            raise InputError(f"[estimator.{mname}] gives options for a method not in methods "
                             f"({', '.join(methods)})")

    dm = _expect(raw.get("dmax", {}), dict, "[dmax]")
    _unknown(dm, DMAX_KEYS, "[dmax]")
    crit_raw = dm.get("criteria")
    if crit_raw is None:
        criteria = DEFAULT_CRITERIA
    else:
        _expect(crit_raw, list, "[dmax] criteria")
        if not crit_raw:
            raise InputError("[dmax] criteria must list at least one criterion")
        criteria = []
        for c in crit_raw:
            _expect(c, dict, "each [dmax] criterion")
            _unknown(c, CRITERION_KEYS, "a [dmax] criterion")
            if "name" not in c:
                raise InputError("a [dmax] criterion needs a name: " + ", ".join(dmax_mod.CRITERIA))
            crit = dmax_mod.criterion(c["name"])
            thr = c.get("threshold", crit.default_threshold)
            if isinstance(thr, bool) or not isinstance(thr, (int, float)) or not math.isfinite(thr):
                raise InputError(f"[dmax] threshold for {crit.name} must be a number, not {thr!r}")
            criteria.append((crit.name, float(thr)))
        criteria = tuple(criteria)
    setting = dm.get("setting")
    if setting is None:
        setting = tuple(a for a in grid if a not in PATH_AXES) + ("method",)
    else:
        _expect(setting, list, "[dmax] setting")
        _unknown(setting, CASE_KEYS + ("method",), "[dmax] setting")
        setting = tuple(setting)
    dpath = check_choice(dm.get("path", "path_m"), ("path_m", "true_path_median_m"), name="[dmax] path")
    agg = check_choice(dm.get("aggregate", "median"), dmax_mod.AGGREGATES, name="[dmax] aggregate")
    dfit = check_choice(dm.get("fit", "isotonic"), dmax_mod.FITS, name="[dmax] fit")

    rend = _expect(raw.get("render", {}), dict, "[render]")
    _unknown(rend, RENDER_KEYS, "[render]")
    render_spp = _expect(rend.get("spp", 16), int, "[render] spp")
    if not 1 <= render_spp <= 65536:
        raise InputError(f"[render] spp must be from 1 to 65536, not {render_spp}")
    render_integrator = check_choice(rend.get("integrator", "beer-lambert"),
                                     ("beer-lambert", "volpath", "volpathmis"), name="[render] integrator")
    if fast and rend:
        raise InputError("[render] applies to rendered sweeps (fast = false), not to fast = true")

    rep = _expect(raw.get("report", {}), dict, "[report]")
    _unknown(rep, REPORT_KEYS, "[report]")
    rep_enabled = _expect(rep.get("enabled", True), bool, "[report] enabled")
    samples = rep.get("samples", [])
    _expect(samples, list, "[report] samples")
    for s in samples:
        _expect(s, dict, "each [report] sample")
        _unknown(s, CASE_KEYS, "a [report] sample")
    max_samples = _expect(rep.get("max_samples", 6), int, "[report] max_samples")
    if not 0 <= max_samples <= 50:
        raise InputError("[report] max_samples must be from 0 to 50")

    reference = raw.get("reference")
    if reference is not None:
        _expect(reference, str, "reference")
        if not reference.endswith(".json"):
            raise InputError(f"reference must name a .json file, not {reference!r}")

    spec = SweepSpec(name=str(raw.get("name", name)), path=path, fast=fast, seed=seed,
                     methods=tuple(methods) if methods else (), noise_realisations=k,
                     resolution_block_px=block,
                     relative_truth=rel, align=align, estimator_input=est_in,
                     min_valid_pixels=min_valid, grid=grid, case=case, waters=waters, isp=isp,
                     estimator_options=est_opts, dmax_criteria=criteria, dmax_setting=setting,
                     dmax_path=dpath, dmax_aggregate=agg, dmax_fit=dfit, report_enabled=rep_enabled,
                     report_samples=tuple(samples), report_max_samples=max_samples,
                     render_spp=render_spp, render_integrator=render_integrator, reference=reference,
                     raw=raw)
    expand(spec)       # every case checked before anything runs
    return spec


def _resolve_water(spec: SweepSpec, value) -> dict:
    from colorshift.sim.water.body import WATER_TYPES

    if not isinstance(value, str):
        raise InputError(f"water must be a name, not {value!r}")
    if value in spec.waters:
        wdef = dict(spec.waters[value])
        return {"type": wdef.pop("type"), "source": wdef.pop("source", None), "constituents": wdef}
    if value in WATER_TYPES and value != "custom":
        return {"type": value, "source": None, "constituents": {}}
    choices = [w for w in WATER_TYPES if w != "custom"] + list(spec.waters)
    check_choice(value, choices, name="water (a type, or a [waters.NAME] table)")
    raise AssertionError  # pragma: no cover


def _resolve_isp(spec: SweepSpec, value) -> dict:
    if not isinstance(value, str):
        raise InputError(f"isp must be the name of an [isp.NAME] table, not {value!r}")
    if value in spec.isp:
        return dict(spec.isp[value])
    if value == DEFAULT_ISP:
        return {}
    check_choice(value, [DEFAULT_ISP] + list(spec.isp), name="isp (an [isp.NAME] table)")
    raise AssertionError  # pragma: no cover


def case_params(resolved: Mapping):
    """FastCaseParams of a resolved case (refusing bad values with one clear line)."""
    from colorshift.validation.cases.fast import FastCaseParams, isp_settings

    v = dict(resolved)
    v.pop("scene", None)
    water = v.pop("water_definition")
    isp = v.pop("isp_definition")
    v.pop("water")
    v.pop("isp")
    filt = v.pop("filter")
    if not isinstance(filt, str):
        raise InputError(f"filter must be a filter name, not {filt!r}")
    source = water["source"] or v.pop("water_source", "auto")
    v.pop("water_source", None)
    for key in ("width", "height", "texture_seed"):
        if key in v and isinstance(v[key], float) and v[key].is_integer():
            v[key] = int(v[key])
    return FastCaseParams(**v, water=water["type"], water_source=source,
                          water_constituents=dict(water["constituents"]), filters=(filt,),
                          isp=isp_settings(isp))


def _case_defaults(spec: SweepSpec) -> dict:
    from colorshift.validation.cases.fast import FastCaseParams

    d = FastCaseParams()
    out = {k: getattr(d, k) for k in CASE_KEYS if hasattr(d, k)}
    out.update({"filter": d.filters[0], "isp": DEFAULT_ISP, "texture_seed": spec.seed, "scene": ""})
    return out


def _scene_path(spec: SweepSpec, name: str) -> Path:
    path = Path(str(name))
    if not path.is_absolute() and not path.exists() and spec.path is not None:
        path = spec.path.parent / path
    return path


def _scene_case(spec: SweepSpec, values: dict) -> dict:
    """Check a ``scene`` case: a rendered sweep, only SCENE_CASE_KEYS beside it. The case's
    other values (what results.csv shows, what the path axes mean) come from the file."""
    from colorshift.sim.scene.spec import load_scene

    if spec.fast:
        raise InputError("scene cases are rendered: set fast = false")
    given = set(spec.case) | set(spec.grid)
    extra = sorted(given - set(SCENE_CASE_KEYS))
    if extra:
        raise InputError(f"{extra[0]} cannot be combined with scene (the scene file defines it); "
                         f"with scene only {', '.join(SCENE_CASE_KEYS[1:])} may be set")
    scene = load_scene(_scene_path(spec, values["scene"]))
    cam, w, sun, sky = scene["camera"], scene["water"], scene["sun"], scene["sky"]
    from_file = {"depth_m": cam["depth_m"], "range_m": cam["range_m"], "pitch_deg": cam["pitch_deg"],
                 "fov_deg": cam["fov_deg"], "width": cam["width"], "height": cam["height"],
                 "water": w["type"], "temperature_c": w["temperature_c"], "salinity_psu": w["salinity_psu"],
                 "water_source": w["source"], "scattering": w["scattering"],
                 "sun_zenith_deg": sun["zenith_deg"], "sun_azimuth_deg": sun["azimuth_deg"],
                 "sun_enabled": sun["enabled"], "sky_enabled": sky["enabled"],
                 "sky_radiance_560_w_m2_sr_nm": sky["radiance_560_w_m2_sr_nm"],
                 "filter": cam["filters"][0], "camera": cam["sensitivity"]}
    if w["type"] == "custom":
        raise InputError(f"scene {values['scene']}: custom water is not supported in scene cases")
    out = {**values, **from_file}
    for key in ("width", "height", "isp"):
        if key in given:
            out[key] = values[key]
    for key in ("camera_height_m", "wall_yaw_deg", "relief", "bottom", "texture_seed"):
        out[key] = None  # the fast scene's geometry keys mean nothing for a scene file
    return out


def expand(spec: SweepSpec) -> list[Case]:
    """The grid's cases in a fixed order (axes in spec order, last axis fastest)."""
    axes = list(spec.grid)
    defaults = _case_defaults(spec)
    cases = []
    for i, combo in enumerate(itertools.product(*(spec.grid[a] for a in axes))):
        values = {**defaults, **spec.case, **dict(zip(axes, combo))}
        try:
            if values.get("scene"):
                values = _scene_case(spec, values)
            resolved = {**values, "water_definition": _resolve_water(spec, values["water"]),
                        "isp_definition": _resolve_isp(spec, values["isp"])}
            if values.get("scene"):
                resolved["scene_path"] = str(_scene_path(spec, values["scene"]).resolve())
                # The file's contents are part of the case's identity (edit the file, rerun).
                resolved["scene_sha256"] = hashlib.sha256(Path(resolved["scene_path"]).read_bytes()).hexdigest()
            else:
                case_params(resolved)
        except (InputError, TypeError) as exc:
            where = ", ".join(f"{a} = {json.dumps(c)}" for a, c in zip(axes, combo))
            raise InputError(f"case {i} ({where}): {exc}") from None
        # A scene case is known by its file's name and contents, not by where the checkout lies
        # or how the spec spells the path: the demo, `validate` and a fresh clone draw the same seeds.
        identity = {k: v for k, v in resolved.items() if k != "scene_path"}
        if values.get("scene"):
            identity["scene"] = Path(str(values["scene"])).name
        ident = {"case": identity, "runner": "fast" if spec.fast else "render",
                 "render": None if spec.fast else [spec.render_spp, spec.render_integrator],
                 "noise_realisations": spec.noise_realisations, "seed": spec.seed,
                 "resolution_block_px": spec.resolution_block_px,
                 "methods": list(spec.methods), "estimator": spec.estimator_options,
                 "estimator_input": spec.estimator_input, "relative_truth": spec.relative_truth,
                 "align": spec.align, "min_valid_pixels": spec.min_valid_pixels}
        digest = hashlib.sha256(json.dumps(ident, sort_keys=True, default=str).encode()).digest()
        case_seed = int.from_bytes(hashlib.sha256(
            json.dumps([spec.seed, identity], sort_keys=True, default=str).encode()).digest()[:8], "little")
        cases.append(Case(index=i, case_id=digest.hex()[:16], seed=case_seed >> 1, values=values,
                          resolved=resolved))
    ids = [c.case_id for c in cases]
    if len(set(ids)) != len(ids):
        raise InputError("two cases of the grid are identical")
    return cases


# --- runners ---------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Realisation:
    """One noise realisation of a case's pair, in the forms an estimator may take."""

    unfiltered: object      # colorshift.sim.camera.isp.ProcessedImage
    filtered: object
    meta: dict


@dataclass(frozen=True, eq=False)
class CaseData:
    """What a runner returns for one case."""

    linear_unfiltered: np.ndarray
    linear_filtered: np.ndarray
    realisations: tuple     # of Realisation
    truth: dict             # range, path, depth, sun_path, valid, ... (H x W)
    meta: dict              # of realisation 0


class FastRunner:
    """The analytic model (:mod:`colorshift.validation.cases.fast`)."""

    name = "fast"

    def check(self):
        return None

    def run(self, case: Case, *, realisations: int) -> CaseData:
        from colorshift.validation.cases.fast import fast_case

        params = case_params(case.resolved)
        fc = fast_case(params, seed=case.seed, realisations=realisations)
        filt = params.filters[0]
        reals = tuple(Realisation(*fc.pair(realisation=i, filter=filt), fc.meta(realisation=i, filter=filt))
                      for i in range(realisations))
        return CaseData(linear_unfiltered=fc.linear["none"], linear_filtered=fc.linear[filt],
                        realisations=reals, truth=dict(fc.truth), meta=reals[0].meta)


class RenderRunner:
    """The Mitsuba renderer (:mod:`colorshift.validation.cases.render`): the fast scene with real geometry,
    or a scene file (case key ``scene``), at the spec's [render] spp and integrator."""

    name = "render"

    def __init__(self, spec: SweepSpec | None = None):
        self.spec = spec

    def check(self):
        from colorshift.sim.render.variants import use_variant

        use_variant("auto")

    def run(self, case: Case, *, realisations: int) -> CaseData:
        from colorshift.validation.cases.render import render_case

        spp = self.spec.render_spp if self.spec else 16
        integrator = self.spec.render_integrator if self.spec else "beer-lambert"
        isp = None
        if case.values.get("scene"):
            from colorshift.validation.cases.fast import isp_settings

            given = set(self.spec.case) | set(self.spec.grid) if self.spec else set()
            isp = isp_settings(case.resolved["isp_definition"]) if "isp" in given else None
            params = None
        else:
            params = case_params(case.resolved)
        out = render_case(case, params=params, spp=spp, integrator=integrator, realisations=realisations,
                          isp=isp)
        reals = tuple(Realisation(u, f, m) for u, f, m in out["realisations"])
        return CaseData(linear_unfiltered=out["linear_unfiltered"], linear_filtered=out["linear_filtered"],
                        realisations=reals, truth=out["truth"], meta=reals[0].meta)


RUNNERS: dict[str, Callable[[], object]] = {"fast": FastRunner, "render": RenderRunner}


def runner_for(spec: SweepSpec):
    if spec.fast:
        return RUNNERS["fast"]()
    factory = RUNNERS["render"]
    return factory(spec) if factory is RenderRunner else factory()


# --- estimators ------------------------------------------------------------------------------

@dataclass(frozen=True)
class EstimatorBackend:
    """``estimate(method, unfiltered, filtered, *, meta=None, **options) -> EstimateResult`` and
    the methods it knows."""

    estimate: Callable
    methods: tuple
    name: str = "estimator"


def default_backend() -> EstimatorBackend:
    """The project's ``estimator`` package, imported only now."""
    try:
        import colorshift.estimator
        from colorshift.validation.priors import estimate_pair as fn   # meta -> exact prior
        methods = tuple(colorshift.estimator.METHODS)
    except (ImportError, AttributeError) as exc:
        raise InputError(f"colorshift.estimator.estimate is not available ({exc}); the estimator branch is "
                         "not merged, or pass estimate=EstimatorBackend(...)") from None
    return EstimatorBackend(fn, methods, "estimator")


def _check_result(res, method: str, shape) -> None:
    for attr in ("maps", "primary", "sense", "valid", "quantity"):
        if not hasattr(res, attr):
            raise InputError(f"estimator method {method!r} returned a result without {attr!r}")
    if res.primary not in res.maps:
        raise InputError(f"estimator method {method!r}: primary map {res.primary!r} is not among "
                         f"its maps ({', '.join(res.maps)})")
    if res.quantity not in QUANTITIES:
        raise InputError(f"estimator method {method!r}: quantity {res.quantity!r} is not one of "
                         + ", ".join(QUANTITIES))
    if res.sense not in (1, -1):
        raise InputError(f"estimator method {method!r}: sense must be +1 or -1, not {res.sense!r}")
    for name, m in res.maps.items():
        if np.shape(m) != shape:
            raise InputError(f"estimator method {method!r}: map {name!r} has shape {np.shape(m)}, "
                             f"the image is {shape}")
    if np.shape(res.valid) != shape:
        raise InputError(f"estimator method {method!r}: valid has shape {np.shape(res.valid)}")


def _inputs(data: CaseData, real: Realisation, how: str):
    if how == "pixels":
        return real.unfiltered.pixels, real.filtered.pixels
    if how == "normalised":
        return real.unfiltered.normalised(), real.filtered.normalised()
    return data.linear_unfiltered, data.linear_filtered


def _is_distance_map(name: str) -> bool:
    return "sigma" not in name


# --- evaluation ------------------------------------------------------------------------------

NAN = float("nan")


def _nan_row(n_valid: int, status: str) -> dict:
    row = {k: NAN for k in METRIC_KEYS}
    row.update(scale=NAN, shift=NAN, n_valid=int(n_valid), n_truth_nonpositive=0, n_pred_nonpositive=0,
               abs_rel_constant=NAN, spearman_within=NAN, spearman_range=NAN, spearman_path=NAN,
               status=status)
    return row


def _spearman_within(ps: np.ndarray, g: np.ndarray, truth: dict, mask: np.ndarray, min_n: int) -> float:
    """Spearman within each material (the truth's ``material``, else ``object_id``), averaged
    with weights n_g: does the map rank distance *on one surface*, colour held fixed?"""
    key = next((k for k in ("material", "object_id") if k in truth), None)
    if key is None:
        return NAN
    labels = np.asarray(truth[key])[mask]
    total, weight = 0.0, 0
    for lab in np.unique(labels):
        sel = labels == lab
        if sel.sum() >= min_n:
            rho = spearman(ps[sel], g[sel])
            if math.isfinite(rho):
                total += rho * sel.sum()
                weight += int(sel.sum())
    return total / weight if weight else NAN


def evaluate_method(spec: SweepSpec, data: CaseData, backend: EstimatorBackend,
                    method: str) -> tuple[dict, list]:
    """One row of results, and the estimator's result for every realisation, for one method.

    An :class:`InputError` from the estimator (e.g. a black filtered image) is recorded in the
    row's ``status`` with NaN metrics, which D_max counts as a failure; a result that breaks the
    ``EstimateResult`` interface is an error that stops the sweep.
    """
    opts = spec.estimator_options.get(method, {})
    shape = np.shape(data.truth["range"])
    results = []
    for real in data.realisations:
        u, f = _inputs(data, real, spec.estimator_input)
        try:
            res = backend.estimate(method, u, f, meta=real.meta, **opts)
        except InputError as exc:
            return {"quantity": "", "primary": "", "truth": "", "align": "", "sense": "",
                    "coverage": 0.0, **_nan_row(0, f"estimator error: {exc}"),
                    **_resolution(spec, data, [], None)}, []
        _check_result(res, method, shape)
        results.append(res)
    res0 = results[0]
    truth_valid = np.asarray(data.truth["valid"], bool)
    truth_key = {"relative": spec.relative_truth, "path": "path", "range": "range"}[res0.quantity]
    align = spec.align if res0.quantity == "relative" else "none"
    g = np.asarray(data.truth[truth_key], float)
    pred = np.asarray(res0.maps[res0.primary], float)
    mask = truth_valid & np.asarray(res0.valid, bool)
    row = {"quantity": res0.quantity, "primary": res0.primary, "truth": truth_key, "align": align,
           "sense": int(res0.sense), "status": "ok",
           "coverage": float(mask.sum() / max(1, truth_valid.sum()))}
    if mask.sum() < spec.min_valid_pixels:
        row.update(_nan_row(mask.sum(), f"too few valid pixels ({int(mask.sum())} < "
                                        f"{spec.min_valid_pixels})"))
    else:
        try:
            m = compute(pred, g, mask=mask, align=align, sense=int(res0.sense))
        except InputError as exc:
            row.update(_nan_row(mask.sum(), f"metrics error: {exc}"))
        else:
            row.update({k: m[k] for k in (*METRIC_KEYS, "scale", "shift", "n_valid",
                                          "n_truth_nonpositive", "n_pred_nonpositive")})
            gm = g[mask]
            row["abs_rel_constant"] = (float(np.mean(np.abs(gm - gm.mean()) / gm))
                                       if np.all(gm > 0) else NAN)
            ps = res0.sense * pred[mask]
            row["spearman_range"] = spearman(ps, np.asarray(data.truth["range"], float)[mask])
            row["spearman_path"] = spearman(ps, np.asarray(data.truth["path"], float)[mask])
            row["spearman_within"] = _spearman_within(ps, g[mask], data.truth, mask,
                                                      spec.min_valid_pixels)
            for name, mp in res0.maps.items():
                if _is_distance_map(name):
                    mp = np.asarray(mp, float)
                    mm = mask & np.isfinite(mp)
                    row[f"spearman_map_{name}"] = (spearman(res0.sense * mp[mm], g[mm])
                                                   if mm.sum() >= spec.min_valid_pixels else NAN)
    row.update(_resolution(spec, data, results, truth_valid))
    return row, results


def _resolution(spec: SweepSpec, data: CaseData, results, truth_valid) -> dict:
    b = spec.resolution_block_px
    out = {"resolution_m": NAN, "resolution_total_m": NAN, "resolution_noise": "",
           "resolution_slope_per_m": NAN, "resolution_sigma": NAN, "resolution_fit": "",
           "resolution_block_px": b, "resolution_block_m": NAN, "resolution_block_fit": "",
           "n_realisations": len(results)}
    if not results:
        return out
    stack = np.stack([np.asarray(r.maps[r.primary], float) for r in results])
    mask = truth_valid.copy()
    for r in results:
        mask &= np.asarray(r.valid, bool)
    mask &= np.all(np.isfinite(stack), axis=0)
    stack = np.where(mask[None], stack, NAN)
    if mask.sum() < max(spec.min_valid_pixels, 4):
        out["resolution_fit"] = out["resolution_block_fit"] = "too-few-pixels"
        return out
    truth = {k: np.asarray(data.truth[k], float) for k in ("range", "path", "depth")}
    labels = next((np.asarray(data.truth[k]) for k in ("material", "object_id") if k in data.truth), None)
    kw = dict(range_m=truth["range"], path_m=truth["path"], depth_m=truth["depth"], mask=mask,
              groups=labels, min_pixels=max(4, spec.min_valid_pixels))
    try:
        total = range_resolution(stack[0], noise="residual", **kw)
        main = range_resolution(stack, noise="auto", **kw) if len(results) >= 2 else total
    except InputError as exc:
        out["resolution_fit"] = f"error: {exc}"
        return out
    out.update(resolution_m=float(main.resolution_m[0]), resolution_total_m=float(total.resolution_m[0]),
               resolution_noise=main.noise,
               resolution_slope_per_m=float(main.slope_per_m[0] * results[0].sense),
               resolution_sigma=float(main.noise_sigma[0]), resolution_fit=main.fit[0])
    if b > 1:
        try:
            bs, bm = block_mean(stack, mask, block_px=b)
            bt = {k: block_mean(v, mask, block_px=b)[0] for k, v in truth.items()}
            frac = None
            if labels is not None:
                frac = np.moveaxis(block_mean(np.moveaxis(one_hot(labels, mask), -1, 0), mask,
                                              block_px=b)[0], 0, -1)
            blk = range_resolution(bs if len(results) >= 2 else bs[0], range_m=bt["range"],
                                   path_m=bt["path"], depth_m=bt["depth"], mask=bm, groups=frac,
                                   min_pixels=8)
            out.update(resolution_block_m=float(blk.resolution_m[0]), resolution_block_fit=blk.fit[0])
        except InputError as exc:
            out["resolution_block_fit"] = f"error: {exc}"
    return out


def case_columns(data: CaseData) -> dict:
    t = data.truth
    v = np.asarray(t["valid"], bool)
    return {"true_path_median_m": float(np.median(np.asarray(t["path"])[v])) if v.any() else NAN,
            "true_range_median_m": float(np.median(np.asarray(t["range"])[v])) if v.any() else NAN,
            "true_range_min_m": float(np.min(np.asarray(t["range"])[v])) if v.any() else NAN,
            "true_range_max_m": float(np.max(np.asarray(t["range"])[v])) if v.any() else NAN,
            "truth_valid_fraction": float(v.mean()),
            "unfiltered_clipped_fraction": data.realisations[0].unfiltered.clipped_fraction,
            "filtered_clipped_fraction": data.realisations[0].filtered.clipped_fraction}


# --- running ---------------------------------------------------------------------------------

@dataclass(frozen=True)
class SweepResult:
    out_dir: Path
    results_csv: Path
    dmax_csv: Path
    report_html: Path | None
    n_cases: int
    n_computed: int
    n_resumed: int
    n_errors: int
    rows: tuple
    dmax_rows: tuple


FIXED_COLUMNS = ("case_index", "case_id", "method", "quantity", "primary", "truth", "align", "sense",
                 "status")


def result_columns(rows) -> list[str]:
    extra_keys = []
    for r in rows:
        for k in r:
            if k not in extra_keys:
                extra_keys.append(k)
    head = list(FIXED_COLUMNS) + list(CASE_KEYS) + ["path_m"]
    metrics = list(METRIC_KEYS) + ["scale", "shift", "n_valid", "n_truth_nonpositive",
                                   "n_pred_nonpositive", "coverage", "abs_rel_constant",
                                   "spearman_within", "spearman_range", "spearman_path",
                                   "resolution_m", "resolution_total_m", "resolution_noise",
                                   "resolution_slope_per_m", "resolution_sigma", "resolution_fit",
                                   "resolution_block_px", "resolution_block_m", "resolution_block_fit",
                                   "n_realisations"]
    known = set(head) | set(metrics)
    maps = sorted(k for k in extra_keys if k.startswith("spearman_map_"))
    rest = [k for k in extra_keys if k not in known and k not in maps]
    return head + metrics + maps + rest


def _choose_samples(spec: SweepSpec, cases: list[Case]) -> set[str]:
    if not spec.report_enabled or spec.report_max_samples == 0:
        return set()
    chosen: list[Case] = []
    if spec.report_samples:
        for want in spec.report_samples:
            for c in cases:
                if all(c.values.get(k) == v for k, v in want.items()):
                    chosen.append(c)
                    break
    else:
        # One per water: the case nearest the thesis's first dive (8.3 m deep, 2.0 m range),
        # first value of every other axis.
        others = [a for a in spec.grid if a not in PATH_AXES + ("water",)]
        first = {a: spec.grid[a][0] for a in others}
        waters = spec.grid.get("water", [None])
        for w in waters:
            pool = [c for c in cases if (w is None or c.values["water"] == w)
                    and all(c.values[a] == v for a, v in first.items())]
            if pool:
                chosen.append(min(pool, key=lambda c: (abs(float(c.values["depth_m"]) - 8.3)
                                                       + abs(float(c.values["range_m"]) - 2.0), c.index)))
    return {c.case_id for c in chosen[:spec.report_max_samples]}


def _write_sample(path: Path, case: Case, data: CaseData, method_results: dict) -> None:
    arrays = {
        "unfiltered": np.asarray(data.realisations[0].unfiltered.pixels),
        "filtered": np.asarray(data.realisations[0].filtered.pixels),
        "linear_unfiltered": np.asarray(data.linear_unfiltered, np.float32),
        "linear_filtered": np.asarray(data.linear_filtered, np.float32),
    }
    for k in ("range", "path", "depth", "sun_path", "z", "valid", "object_id"):
        if k in data.truth:
            arrays[f"truth__{k}"] = np.asarray(data.truth[k])
    info = {"case_id": case.case_id, "values": case.values, "meta": data.meta, "methods": {}}
    for method, res in method_results.items():
        info["methods"][method] = {"primary": res.primary, "sense": int(res.sense),
                                   "quantity": res.quantity, "maps": list(res.maps)}
        arrays[f"valid__{method}"] = np.asarray(res.valid, bool)
        for name, m in res.maps.items():
            arrays[f"map__{method}__{name}"] = np.asarray(m, np.float32)
    arrays["info_json"] = np.frombuffer(json.dumps(info, default=str).encode(), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def _load_case_file(path: Path, case: Case):
    try:
        doc = read_json(path)
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict) or doc.get("case_id") != case.case_id \
            or not isinstance(doc.get("rows"), list):
        return None
    return [{k: restore_value(v) for k, v in r.items()} for r in doc["rows"]]


def run_sweep(spec_path, out_dir, *, quiet: bool = False, resume: bool = True,
              estimate: EstimatorBackend | None = None, report: bool | None = None,
              max_cases: int | None = None) -> SweepResult:
    """Run (or resume) the sweep ``spec_path`` into ``out_dir``.

    ``quiet`` hides the progress bar; ``resume=False`` recomputes finished cases; ``estimate``
    replaces the ``estimator`` package (tests, other estimators); ``report`` overrides the
    spec's ``[report] enabled``; ``max_cases`` stops after computing that many new cases (the
    CSVs then hold what is finished, and a later call resumes).
    """
    spec = load_spec(spec_path) if not isinstance(spec_path, SweepSpec) else spec_path
    out = Path(out_dir)
    runner = runner_for(spec)
    runner.check()
    backend = estimate or default_backend()
    methods = spec.methods or backend.methods
    for m in methods:
        check_choice(m, backend.methods, name="estimator method")
    for m in spec.estimator_options:
        check_choice(m, methods, name="method of an [colorshift.estimator.METHOD] table")
    cases = expand(spec)
    (out / "cases").mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "sweep.json", {
        "name": spec.name, "description": spec.raw.get("description", ""), "spec_hash": spec.spec_hash,
        "spec": spec.raw, "n_cases": len(cases), "methods": list(methods), "backend": backend.name,
        "runner": runner.name, "grid_axes": list(spec.grid), "dmax_setting": list(spec.dmax_setting),
        "dmax_criteria": [list(c) for c in spec.dmax_criteria], "dmax_path": spec.dmax_path,
        "dmax_fit": spec.dmax_fit, "dmax_aggregate": spec.dmax_aggregate,
        "relative_truth": spec.relative_truth, "noise_realisations": spec.noise_realisations})
    samples = _choose_samples(spec, cases)
    done: dict[str, list] = {}
    if resume:
        for c in cases:
            rows = _load_case_file(out / "cases" / f"{c.case_id}.json", c)
            if rows is not None and (c.case_id not in samples
                                     or (out / "samples" / f"{c.case_id}.npz").exists()):
                done[c.case_id] = rows
    n_resumed = len(done)
    todo = [c for c in cases if c.case_id not in done]
    if max_cases is not None:
        todo = todo[:max(0, int(max_cases))]
    bar = None
    if not quiet:
        from tqdm import tqdm
        bar = tqdm(total=len(cases), initial=n_resumed, desc=spec.name, unit="case")
    try:
        for c in todo:
            t_start = time.perf_counter()
            data = runner.run(c, realisations=spec.noise_realisations)
            common = {"case_index": c.index, "case_id": c.case_id, **c.values,
                      "path_m": float(c.values["depth_m"]) + float(c.values["range_m"]),
                      **case_columns(data)}
            rows, per_method = [], {}
            for m in methods:
                row, results = evaluate_method(spec, data, backend, m)
                rows.append({**common, "method": m, **row})
                if results:
                    per_method[m] = results[0]
            if c.case_id in samples:
                _write_sample(out / "samples" / f"{c.case_id}.npz", c, data, per_method)
            t_case = time.perf_counter() - t_start
            path = atomic_write_json(out / "cases" / f"{c.case_id}.json",
                                     {"case_id": c.case_id, "rows": rows, "seconds": t_case})
            done[c.case_id] = _load_case_file(path, c)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        all_rows = [r for c in cases if c.case_id in done for r in done[c.case_id]]
        results_csv = atomic_write_csv(out / "results.csv", all_rows, result_columns(all_rows))
    dmax_rows = dmax_mod.dmax_table(all_rows, setting_keys=spec.dmax_setting, criteria=spec.dmax_criteria,
                                    path_key=spec.dmax_path, aggregate=spec.dmax_aggregate,
                                    fit=spec.dmax_fit) if all_rows else []
    dmax_csv = dmax_mod.write_dmax_csv(out / "dmax.csv", dmax_rows, setting_keys=spec.dmax_setting)
    report_html = None
    if (spec.report_enabled if report is None else report) and all_rows:
        from colorshift.validation.report import write_report
        report_html = write_report(out)
    n_errors = sum(1 for r in all_rows if r["status"] != "ok")
    if n_errors and not quiet:
        import sys
        print(f"colorshift validate: {n_errors} result row(s) have no metrics; see the status "
              f"column of {results_csv}", file=sys.stderr)
    return SweepResult(out_dir=out, results_csv=results_csv, dmax_csv=dmax_csv, report_html=report_html,
                       n_cases=len(cases), n_computed=len(done) - n_resumed, n_resumed=n_resumed,
                       n_errors=n_errors, rows=tuple(all_rows), dmax_rows=tuple(dmax_rows))
