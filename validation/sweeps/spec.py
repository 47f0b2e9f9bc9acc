"""A sweep spec: the keys of ``scenes/sweeps/README.md`` read, checked and given their defaults.

:func:`load_spec` reads a TOML file (with ``key.path=value`` overrides), :func:`parse_spec` checks a
parsed dict and returns a :class:`SweepSpec`; every case of the grid is expanded and checked
(:func:`colorshift.validation.sweeps.grid.expand`) before anything runs.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from colorshift.errors import InputError, check_choice, suggest
from colorshift.sim.scene.spec import SCHEMA as SCENE_SCHEMA

from colorshift.validation import dmax as dmax_mod
from colorshift.validation.cases.scene import CASE_KEYS, check_key, flatten

TOP_KEYS = ("name", "description", "fast", "seed", "methods", "noise_realisations",
            "resolution_block_px", "relative_truth",
            "align", "estimator_input", "min_valid_pixels", "grid", "case", "waters", "isp",
            "estimator", "dmax", "report", "render", "reference")
RENDER_KEYS = ("spp", "integrator")
WATER_KEYS = tuple(SCENE_SCHEMA["water"])     # a [waters.NAME] table takes the scene's [water] keys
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
            raise InputError(f"unknown key {k!r} in {where}{suggest(k, allowed)}; allowed: {', '.join(allowed)}")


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
    render_integrator: str = "full-transport"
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

    from colorshift.files import read_input_toml

    path = Path(path)
    raw = read_input_toml(path, what="sweep spec")
    if not raw:
        # An empty file once ran one default case, which looks like a result but sweeps nothing.
        raise InputError(f"sweep spec {path} is empty; it needs at least a [grid] table "
                         "(scenes/sweeps/README.md)")
    for text in overrides:
        apply_override(raw, *parse_override(text))
    return parse_spec(raw, name=path.stem, path=path)


def parse_spec(raw: Mapping, *, name: str = "sweep", path: Path | None = None) -> SweepSpec:
    """Check a parsed sweep spec (a dict, as from ``tomllib``) and fill in the defaults."""
    from colorshift.sim.scene.spec import SCHEMA, _fill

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

    grid = flatten(_expect(raw.get("grid", {}), dict, "[grid]"), "[grid]")
    for axis in grid:
        check_key(axis, "[grid]")
    for axis, values in grid.items():
        if not isinstance(values, list) or not values:
            raise InputError(f"[grid] {axis} must be a non-empty list of values, not {values!r}")
        if len({json.dumps(v, sort_keys=True) for v in values}) != len(values):
            raise InputError(f"[grid] {axis} lists a value twice")
    case = flatten(_expect(raw.get("case", {}), dict, "[case]"), "[case]")
    for key in case:
        check_key(key, "[case]")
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
        if "seed" in idef:
            raise InputError(f"[isp.{iname}] seed: the sweep derives every noise seed from its seed")
        try:
            _fill("isp", idef, SCHEMA["isp"])     # the scene's [isp] keys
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
        _unknown(setting, CASE_KEYS + tuple(a for a in grid if a not in CASE_KEYS) + ("method",),
                 "[dmax] setting")
        setting = tuple(setting)
    dpath = check_choice(dm.get("path", "depth_plus_range_m"), ("depth_plus_range_m", "true_path_median_m"),
                         name="[dmax] path")
    agg = check_choice(dm.get("aggregate", "median"), dmax_mod.AGGREGATES, name="[dmax] aggregate")
    dfit = check_choice(dm.get("fit", "isotonic"), dmax_mod.FITS, name="[dmax] fit")

    rend = _expect(raw.get("render", {}), dict, "[render]")
    _unknown(rend, RENDER_KEYS, "[render]")
    render_spp = _expect(rend.get("spp", 16), int, "[render] spp")
    if not 1 <= render_spp <= 65536:
        raise InputError(f"[render] spp must be from 1 to 65536, not {render_spp}")
    render_integrator = check_choice(rend.get("integrator", "full-transport"),
                                     ("full-transport", "beer-lambert", "volpath", "volpathmis"),
                                     name="[render] integrator")
    if fast and rend:
        raise InputError("[render] applies to rendered sweeps (fast = false), not to fast = true")

    rep = _expect(raw.get("report", {}), dict, "[report]")
    _unknown(rep, REPORT_KEYS, "[report]")
    rep_enabled = _expect(rep.get("enabled", True), bool, "[report] enabled")
    samples = rep.get("samples", [])
    _expect(samples, list, "[report] samples")
    for s in samples:
        _expect(s, dict, "each [report] sample")
        for key in flatten(s, "a [report] sample"):
            check_key(key, "a [report] sample")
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
                     report_samples=tuple(flatten(s, "") for s in samples), report_max_samples=max_samples,
                     render_spp=render_spp, render_integrator=render_integrator, reference=reference,
                     raw=raw)
    from colorshift.validation.sweeps.grid import expand

    expand(spec)       # every case checked before anything runs
    return spec


