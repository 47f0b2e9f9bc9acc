"""Dataset specs: a base scene plus distributions over its keys, one reproducible scene per sample.

A spec is a TOML file (every key documented in ``scenes/datasets/README.md``)::

    name = "smoke"
    scene = "../smoke.toml"            # the base scene, relative to this file
    seed = 2017                        # the root seed
    samples_per_point = 4              # samples per grid point (no [grid]: the dataset size)

    [set]                              # the same for every sample
    "camera.width" = 64

    [grid]                             # Cartesian product, in the order written, last fastest
    "water.type" = ["I", "III"]

    [random]                           # drawn per sample, from the sample's own seed
    "camera.range_m" = { uniform = [2.0, 4.0] }

Keys are the scene keys of ``scenes/README.md`` written as in ``colorshift render --set``
(``camera.depth_m``, ``objects.0.material``, or ``objects`` for the whole list), and they are
applied with the same machinery (:func:`colorshift.sim.scene.spec.apply_override`), then every sample's scene
is checked by :func:`colorshift.sim.scene.spec.check_scene_dict`. Unknown keys are refused with the closest
valid one.

Why the seeding is what it is: sample ``i`` must depend only on (root seed, ``i``), never on how
many samples there are or which worker renders it. Its seed is
``SeedSequence(root, spawn_key=(i,))``, which is exactly ``SeedSequence(root).spawn(n)[i]`` for
every ``n > i``. Its children are ``(i, 0)`` for the render and sensor-noise seeds and
``(i, 1, crc32(key))`` for the draw of each random key, so adding a random key to a spec leaves
the draws of the others unchanged.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import tomllib
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from colorshift.errors import InputError, suggest
from colorshift.sim.scene.spec import _OBJECT_COMMON, OBJECT_SCHEMAS, SCHEMA, Key, apply_override, check_scene_dict

TOP_KEYS = ("name", "description", "scene", "seed", "samples_per_point", "split", "set", "grid", "random")
#: Split fractions when the spec has no [split] table.
DEFAULT_SPLIT = (("train", 0.8), ("val", 0.1), ("test", 0.1))
DISTRIBUTIONS = ("uniform", "log_uniform", "integers", "choice")
#: Keys a dataset derives per sample unless the spec names them itself.
SEED_KEYS = ("render.seed", "isp.seed")
#: Keys the scene loader owns.
LOADER_KEYS = ("scene.file", "scene.base_dir")
MAX_SAMPLES = 10_000_000
MAX_ROOT_SEED = 2**63 - 1          # the manifest stores it as int64
STREAM_SEEDS, STREAM_DRAWS = 0, 1  # children of a sample's SeedSequence

_OBJECTS = Key("any", None, "the whole [[objects]] list")


@dataclass(frozen=True)
class RandomKey:
    """One ``[random]`` entry: a distribution over one scene key."""

    key: str
    kind: str                   # one of DISTRIBUTIONS
    args: tuple                 # (lo, hi) or the choice values
    weights: tuple | None = None

    def draw(self, rng: np.random.Generator):
        if self.kind == "uniform":
            return float(rng.uniform(self.args[0], self.args[1]))
        if self.kind == "log_uniform":
            return float(math.exp(rng.uniform(math.log(self.args[0]), math.log(self.args[1]))))
        if self.kind == "integers":
            return int(rng.integers(self.args[0], self.args[1], endpoint=True))
        p = None if self.weights is None else np.asarray(self.weights, float) / sum(self.weights)
        return copy.deepcopy(self.args[int(rng.choice(len(self.args), p=p))])


@dataclass(frozen=True)
class DatasetSpec:
    name: str
    description: str
    path: Path                  # the spec file, absolute
    scene_ref: str              # the base scene as written in the spec (relative to it)
    scene_path: Path            # the base scene, absolute
    scene_text: str             # the base scene file, as read (recorded in dataset.json)
    base_raw: dict = field(repr=False)   # the base scene, parsed, before any change
    root_seed: int = 0
    samples_per_point: int = 1
    set: dict = field(default_factory=dict)      # key -> value
    grid: dict = field(default_factory=dict)     # key -> list of values, spec order
    random: tuple = ()                           # RandomKey, spec order
    split: tuple = DEFAULT_SPLIT                 # (name, fraction), spec order, fractions sum to 1
    raw: dict = field(default_factory=dict, repr=False)  # the spec file, parsed

    @property
    def grid_points(self) -> int:
        return math.prod(len(v) for v in self.grid.values())

    @property
    def n_samples(self) -> int:
        return self.grid_points * self.samples_per_point

    @property
    def id_width(self) -> int:
        return max(6, len(str(self.n_samples - 1)))

    def sample_id(self, index: int) -> str:
        return f"s{index:0{self.id_width}d}"

    @property
    def varied_keys(self) -> tuple[str, ...]:
        return tuple(self.grid) + tuple(r.key for r in self.random)

    @property
    def spec_sha256(self) -> str:
        """What makes two datasets the same: the spec, the base scene's bytes and the root seed."""
        doc = {"spec": self.raw, "scene_sha256": hashlib.sha256(self.scene_text.encode()).hexdigest(),
               "root_seed": self.root_seed}
        return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


@dataclass(frozen=True)
class SamplePlan:
    """Everything about sample ``index`` that is known before it is rendered."""

    index: int
    sample_id: str
    grid_point: int
    repeat: int
    params: dict                # the grid and random keys' values, spec order
    render_seed: int
    isp_seed: int
    root_seed: int
    scene: dict                 # the checked scene; scene.file and scene.base_dir portable
    base_dir: str               # absolute folder of the base scene (mesh files are relative to it)
    split: str = ""             # train / val / test (split_of(sample_id, spec.split))

    @property
    def seeds(self) -> dict:
        return {"root": self.root_seed, "spawn_key": [self.index], "render": self.render_seed,
                "isp": self.isp_seed}


# --- reading and checking -----------------------------------------------------------------------

def _flatten(table: dict, where: str, *, is_leaf=lambda v: False) -> dict:
    """``{"camera": {"depth_m": 5}}`` and ``{"camera.depth_m": 5}`` both -> ``{"camera.depth_m": 5}``."""
    out: dict = {}

    def walk(prefix: str, node: dict):
        for k, v in node.items():
            path = f"{prefix}.{k}" if prefix else str(k)
            if isinstance(v, dict) and not is_leaf(v):
                walk(path, v)
                continue
            path = ".".join(p.strip() for p in path.split("."))
            if path in out:
                raise InputError(f"dataset spec [{where}] names {path} twice")
            out[path] = v

    if not isinstance(table, dict):
        raise InputError(f"dataset spec [{where}] must be a table of KEY = VALUE lines")
    walk("", table)
    return out


def _all_keys(base_raw: dict) -> list[str]:
    keys = [f"{s}.{k}" for s, t in SCHEMA.items() for k in t if f"{s}.{k}" not in LOADER_KEYS]
    for i, obj in enumerate(base_raw.get("objects", []) or []):
        kind = obj.get("kind") if isinstance(obj, dict) else None
        keys += [f"objects.{i}.{k}" for k in {**_OBJECT_COMMON, **OBJECT_SCHEMAS.get(kind, {})}]
    return keys + ["objects"]


def scene_key(path: str, base_raw: dict, where: str) -> Key:
    """The schema entry of a scene key path, or a one-line error naming the closest valid key."""
    parts = path.split(".")
    see = "; every key is listed in scenes/README.md"
    if path in LOADER_KEYS:
        raise InputError(f"dataset spec [{where}] {path}: set by the scene loader, not a key to vary")
    if parts[0] == "objects":
        objs = base_raw.get("objects", []) or []
        if len(parts) == 1:
            return _OBJECTS
        if len(parts) != 3 or not parts[1].isdigit():
            raise InputError(f"dataset spec [{where}] {path}: object keys are objects.N.KEY "
                             f"(N from 0 to {len(objs) - 1}) or objects for the whole list")
        n = int(parts[1])
        if n >= len(objs):
            raise InputError(f"dataset spec [{where}] {path}: no object {n}; the base scene has {len(objs)} "
                             f"(objects.0 to objects.{len(objs) - 1})")
        kind = objs[n].get("kind")
        schema = {**_OBJECT_COMMON, **OBJECT_SCHEMAS.get(kind, {})}
        if parts[2] not in schema:
            raise InputError(f"dataset spec [{where}]: unknown key {path}{suggest(parts[2], schema)}; "
                             f"keys of a {kind}: {', '.join(schema)}")
        return schema[parts[2]]
    if len(parts) == 2 and parts[0] in SCHEMA and parts[1] in SCHEMA[parts[0]]:
        return SCHEMA[parts[0]][parts[1]]
    raise InputError(f"dataset spec [{where}]: unknown key {path}{suggest(path, _all_keys(base_raw))}{see}")


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _check_bounds(key: Key, path: str, lo, hi, what: str):
    if (key.lo is not None and lo < key.lo) or (key.hi is not None and hi > key.hi):
        allowed = " to ".join("any" if b is None else f"{b:g}" for b in (key.lo, key.hi))
        raise InputError(f"dataset spec [random] {path} = {{ {what} = [{lo:g}, {hi:g}] }} reaches outside "
                         f"{path}'s allowed range {allowed}")


def _random_key(path: str, table: dict, key: Key) -> RandomKey:
    names = [k for k in table if k in DISTRIBUTIONS]
    extra = [k for k in table if k not in DISTRIBUTIONS and k != "weights"]
    if extra:
        raise InputError(f"dataset spec [random] {path}: unknown entry {extra[0]!r}{suggest(extra[0], DISTRIBUTIONS)}; "
                         f"a distribution is one of {', '.join(DISTRIBUTIONS)} (choice may add weights)")
    if len(names) != 1:
        raise InputError(f"dataset spec [random] {path} must name exactly one distribution of "
                         f"{', '.join(DISTRIBUTIONS)}, e.g. {{ uniform = [1.0, 5.0] }}")
    kind = names[0]
    args = table[kind]
    if "weights" in table and kind != "choice":
        raise InputError(f"dataset spec [random] {path}: weights go only with choice")
    if kind == "choice":
        if not isinstance(args, list) or not args:
            raise InputError(f"dataset spec [random] {path}: choice needs a non-empty list of values")
        weights = table.get("weights")
        if weights is not None:
            if (not isinstance(weights, list) or len(weights) != len(args)
                    or not all(_number(w) and w >= 0 for w in weights) or sum(weights) <= 0):
                raise InputError(f"dataset spec [random] {path}: weights must be {len(args)} numbers >= 0 "
                                 "with a positive sum, one per choice")
            weights = tuple(float(w) for w in weights)
        return RandomKey(path, kind, tuple(args), weights)
    if not (isinstance(args, list) and len(args) == 2 and all(_number(a) for a in args)):
        raise InputError(f"dataset spec [random] {path}: {kind} takes [low, high], two numbers, not {args!r}")
    lo, hi = args
    if kind == "integers":
        if key.kind not in ("int", "float") or not all(isinstance(a, int) for a in args):
            raise InputError(f"dataset spec [random] {path}: integers takes two whole numbers and a numeric key "
                             f"({path} is {key.kind})")
        if lo > hi:
            raise InputError(f"dataset spec [random] {path}: integers needs low <= high, not [{lo}, {hi}]")
    else:
        if key.kind != "float":
            raise InputError(f"dataset spec [random] {path}: {kind} draws real numbers and {path} is "
                             f"{'an integer: use integers' if key.kind == 'int' else key.kind + ': use choice'}")
        if not lo < hi:
            raise InputError(f"dataset spec [random] {path}: {kind} needs low < high, not [{lo:g}, {hi:g}] "
                             "(a fixed value goes in [set])")
        if kind == "log_uniform" and lo <= 0:
            raise InputError(f"dataset spec [random] {path}: log_uniform needs low > 0, not {lo:g}")
    _check_bounds(key, path, lo, hi, kind)
    return RandomKey(path, kind, (lo, hi))


def _read_toml(path: Path, what: str) -> tuple[str, dict]:
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise InputError(f"{what} {path} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read {what} {path}: {getattr(exc, 'strerror', None) or exc}") from None
    try:
        return text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{what} {path} is not valid TOML: {exc}") from None


def load_dataset_spec(path, *, seed: int | None = None) -> DatasetSpec:
    """Read and check a dataset spec; ``seed`` replaces its root seed."""
    path = Path(path).resolve()
    _, raw = _read_toml(path, "dataset spec")
    return parse_dataset_spec(raw, path=path, seed=seed)


def parse_dataset_spec(raw: dict, *, path: Path, seed: int | None = None) -> DatasetSpec:
    """Check a parsed spec (``path`` locates the base scene); every sample is planned by :func:`plan_sample`."""
    raw = json.loads(json.dumps(raw, default=str))      # a private plain copy (TOML dates become strings)
    unknown = [k for k in raw if k not in TOP_KEYS]
    if unknown:
        raise InputError(f"unknown key {unknown[0]!r} in the dataset spec{suggest(unknown[0], TOP_KEYS)}; "
                         f"allowed: {', '.join(TOP_KEYS)}")
    for k in ("scene", "seed"):
        if k not in raw:
            raise InputError(f"the dataset spec needs {k} = ..." + (
                " (the base scene file, relative to the spec)" if k == "scene" else
                " (the root seed, a whole number >= 0: same spec and seed, same dataset)"))
    scene_ref = raw["scene"]
    if not isinstance(scene_ref, str) or not scene_ref:
        raise InputError(f"scene must be the path of a scene file, not {scene_ref!r}")
    root = raw["seed"] if seed is None else seed
    if isinstance(root, bool) or not isinstance(root, int) or not 0 <= root <= MAX_ROOT_SEED:
        raise InputError(f"seed must be a whole number from 0 to 2^63 - 1, not {root!r}")
    spp = raw.get("samples_per_point", 1)
    if isinstance(spp, bool) or not isinstance(spp, int) or not 1 <= spp <= MAX_SAMPLES:
        raise InputError(f"samples_per_point must be a whole number from 1 to {MAX_SAMPLES}, not {spp!r}")
    for k in ("name", "description"):
        if k in raw and not isinstance(raw[k], str):
            raise InputError(f"{k} must be a string, not {raw[k]!r}")

    scene_path = (path.parent / scene_ref).resolve()
    scene_text, base_raw = _read_toml(scene_path, "base scene")

    sets = _flatten(raw.get("set", {}), "set")
    grid = _flatten(raw.get("grid", {}), "grid")
    # A table is a distribution (a leaf) if it names one or holds anything but tables.
    rand = _flatten(raw.get("random", {}), "random",
                    is_leaf=lambda v: any(k in DISTRIBUTIONS or not isinstance(x, dict) for k, x in v.items()))
    seen: dict[str, str] = {}
    for where, table in (("set", sets), ("grid", grid), ("random", rand)):
        for k in table:
            if k in seen:
                raise InputError(f"dataset spec: {k} is in both [{seen[k]}] and [{where}]; give it in one")
            seen[k] = where
    for k, v in sets.items():
        scene_key(k, base_raw, "set")
    # [grid] and [random] object keys refer to the object list as [set] leaves it
    effective = {**base_raw, "objects": sets["objects"]} if isinstance(sets.get("objects"), list) else base_raw
    for k, values in grid.items():
        scene_key(k, effective, "grid")
        if not isinstance(values, list) or not values:
            raise InputError(f"dataset spec [grid] {k} must be a non-empty list of values, not {values!r}")
    randoms = []
    for k, table in rand.items():
        key = scene_key(k, effective, "random")
        if not isinstance(table, dict):
            raise InputError(f"dataset spec [random] {k} must be a distribution such as "
                             f"{{ uniform = [1.0, 5.0] }} or {{ choice = [...] }}, not {table!r}")
        randoms.append(_random_key(k, table, key))

    spec = DatasetSpec(name=raw.get("name", path.stem), description=raw.get("description", ""), path=path,
                       scene_ref=scene_ref, scene_path=scene_path, scene_text=scene_text, base_raw=base_raw,
                       root_seed=root, samples_per_point=spp, set=sets, grid=grid, random=tuple(randoms),
                       split=_parse_split(raw.get("split")), raw=raw)
    if spec.n_samples > MAX_SAMPLES:
        raise InputError(f"the dataset spec makes {spec.n_samples} samples; at most {MAX_SAMPLES}")
    return spec


def _parse_split(table) -> tuple:
    if table is None:
        return DEFAULT_SPLIT
    if not isinstance(table, dict) or not table:
        raise InputError(f"[split] must be a table of fractions such as {{ train = 0.8, val = 0.1, test = 0.1 }}, "
                         f"not {table!r}")
    out = []
    for name, frac in table.items():
        if isinstance(frac, bool) or not isinstance(frac, (int, float)) or not 0 <= frac <= 1:
            raise InputError(f"[split] {name} must be a fraction from 0 to 1, not {frac!r}")
        out.append((str(name), float(frac)))
    total = sum(f for _, f in out)
    if abs(total - 1.0) > 1e-9:
        raise InputError(f"[split] fractions must sum to 1, not {total:g} ({', '.join(f'{n} = {f:g}' for n, f in out)})")
    return tuple(out)


def split_of(sample_id: str, split) -> str:
    """The split of a sample: u = the first 8 bytes of sha256(sample_id) / 2^64 in [0, 1), then the
    first split whose cumulative fraction exceeds u. It depends on the id alone: stable under resume,
    under other seeds, and under adding samples (a new id never moves an old one)."""
    u = int.from_bytes(hashlib.sha256(sample_id.encode()).digest()[:8], "big") / 2.0**64
    acc = 0.0
    for name, frac in split:
        acc += frac
        if u < acc:
            return name
    return split[-1][0]


def spec_difference(old: dict, new: dict) -> str:
    """The top-level keys in which two parsed dataset specs differ, in words (for refusals)."""
    keys = [k for k in dict.fromkeys([*old, *new]) if old.get(k) != new.get(k)]
    shown = []
    for k in keys[:3]:
        a, b = json.dumps(old.get(k), sort_keys=True, default=str), json.dumps(new.get(k), sort_keys=True, default=str)
        shown.append(f"{k}: {a[:60]} -> {b[:60]}")
    return "; ".join(shown) + (f" and {len(keys) - 3} more" if len(keys) > 3 else "")


# --- one sample ---------------------------------------------------------------------------------

def sample_seed_sequence(root_seed: int, index: int, *stream: int) -> np.random.SeedSequence:
    """Sample ``index``'s SeedSequence (no ``stream``) or one of its children."""
    return np.random.SeedSequence(root_seed, spawn_key=(index, *stream))


def sample_seeds(root_seed: int, index: int) -> tuple[int, int]:
    """(render.seed, isp.seed) of sample ``index``: 31 and 63 bits, the ranges those keys allow."""
    w = sample_seed_sequence(root_seed, index, STREAM_SEEDS).generate_state(3, np.uint32).astype(np.uint64)
    render = int(w[0] >> np.uint64(1))
    isp = int(((w[1] << np.uint64(32)) | w[2]) >> np.uint64(1))
    return render, isp


def draw(spec: DatasetSpec, index: int, rkey: RandomKey):
    """Sample ``index``'s value of one random key, from its own stream (independent of the others)."""
    stream = zlib.crc32(rkey.key.encode())
    rng = np.random.default_rng(sample_seed_sequence(spec.root_seed, index, STREAM_DRAWS, stream))
    return rkey.draw(rng)


def _grid_values(spec: DatasetSpec, point: int) -> dict:
    """The grid point's values: the last axis varies fastest (like itertools.product)."""
    sizes = [len(v) for v in spec.grid.values()]
    out = {}
    for (k, values), stride in zip(spec.grid.items(), [math.prod(sizes[j + 1:]) for j in range(len(sizes))]):
        out[k] = values[(point // stride) % len(values)]
    return out


def describe_sample(index: int, params: dict) -> str:
    """``dataset sample 3 (water.type="I", camera.depth_m=4.2)``: for error messages."""
    shown = ", ".join(f"{k}={json.dumps(v)}" for k, v in params.items())
    return f"dataset sample {index}" + (f" ({shown})" if shown else "")


def plan_sample(spec: DatasetSpec, index: int) -> SamplePlan:
    """Sample ``index``'s scene: base scene, [set], its grid point, its draws, its seeds; checked."""
    if not 0 <= index < spec.n_samples:
        raise InputError(f"sample index {index} is outside 0 to {spec.n_samples - 1}")
    point, repeat = divmod(index, spec.samples_per_point)
    params = {**copy.deepcopy(_grid_values(spec, point)), **{r.key: draw(spec, index, r) for r in spec.random}}
    render_seed, isp_seed = sample_seeds(spec.root_seed, index)
    raw = copy.deepcopy(spec.base_raw)
    for k, v in itertools.chain(spec.set.items(), params.items()):
        apply_override(raw, k.split("."), copy.deepcopy(v))
    named = set(spec.set) | set(params)
    if "render.seed" not in named:
        apply_override(raw, ["render", "seed"], render_seed)
    if "isp.seed" not in named:
        apply_override(raw, ["isp", "seed"], isp_seed)
    try:
        scene = check_scene_dict(raw)
    except InputError as exc:
        raise InputError(f"{describe_sample(index, params)}: {exc}") from None
    scene["scene"]["file"] = spec.scene_ref
    scene["scene"]["base_dir"] = os.path.relpath(spec.scene_path.parent, spec.path.parent)
    return SamplePlan(index=index, sample_id=spec.sample_id(index), grid_point=point, repeat=repeat,
                      params=params, render_seed=scene["render"]["seed"],
                      isp_seed=scene["isp"]["seed"] if scene["isp"]["seed"] is not None else scene["render"]["seed"],
                      root_seed=spec.root_seed, scene=scene, base_dir=str(spec.scene_path.parent),
                      split=split_of(spec.sample_id(index), spec.split))
