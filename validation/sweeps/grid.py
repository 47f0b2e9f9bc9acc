"""The grid of a sweep: its cases in a fixed order, each a checked scene with its id and seed.

Every case is a scene (:mod:`colorshift.validation.cases.scene`): the dive wall or a scene file, with
the case's keys on top, checked by :func:`colorshift.sim.scene.spec.check_scene_dict`. Its
``[render]`` table says how it is imaged: ``integrator = "analytic"`` for ``fast = true``, the
sweep's ``[render]`` integrator and spp otherwise; nothing else differs between the two.

Identity and seeds (:mod:`colorshift.seeds`): the case seed is ``derive(seed, "case",
content_label(scene))`` over the checked scene without its file paths and its ``[render]`` table
(so a case is known by what it is, not by where its file lies, how the spec spells it or how it
is imaged: a fast and a rendered case of one scene draw the same noise); the
scene's ``render.seed`` is ``derive(case seed, "render") mod 2^31``; the case id is the
``content_label`` of the scene and every sweep key that changes a result row.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass
from pathlib import Path

from colorshift import seeds
from colorshift.errors import InputError

from colorshift.validation.cases import scene as case_scene
from colorshift.validation.sweeps.spec import SweepSpec

#: render.seed must fit Mitsuba's 31-bit sampler seed (scenes/README.md).
RENDER_SEED_MODULUS = 2**31


@dataclass(frozen=True)
class Case:
    """One point of the grid: its index, id, seed, short keys and scene."""

    index: int
    case_id: str
    seed: int
    values: dict            # the short case keys (results.csv's columns), read back from the scene
    scene: dict             # the checked scene dict (scenes/README.md), render.seed set


def _canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)


def scene_path(spec: SweepSpec, name: str) -> Path:
    """A case's scene file, relative to the spec's folder unless it exists where we run."""
    path = Path(str(name))
    if not path.is_absolute() and not path.exists() and spec.path is not None:
        path = spec.path.parent / path
    return path


def _read_scene_file(path: Path) -> dict:
    from colorshift.files import read_input_toml

    return read_input_toml(path, what="scene file")


def _render_table(spec: SweepSpec) -> dict:
    if spec.fast:
        return {"integrator": "analytic", "spp": 1}
    return {"integrator": spec.render_integrator, "spp": spec.render_spp}


def scene_identity(scene: dict) -> dict:
    """The part of a checked scene that defines the case: no file paths, no render seed."""
    ident = json.loads(_canonical(scene))
    ident["scene"].pop("file", None)
    ident["scene"].pop("base_dir", None)
    ident["render"].pop("seed", None)
    from colorshift.sim.scene.spec import IDENTITY_NEUTRAL, IDENTITY_NEUTRAL_SECTIONS

    if not ident.get("caustics", {}).get("enabled", False):
        ident.pop("caustics", None)    # added later; off is what a scene without it meant

    for (section, key), default in IDENTITY_NEUTRAL_SECTIONS.items():
        if ident.get(section, {}).get(key, default) == default:
            ident.get(section, {}).pop(key, None)
    for obj in ident.get("objects", []):
        for key, default in IDENTITY_NEUTRAL.items():
            if key in obj and obj[key] == default:
                del obj[key]       # a key added later, at the value that means what its absence meant
        if "material_mix" in obj and obj["material_mix"] is None:
            del obj["material_mix"]
            if obj.get("kind") != "colorchecker":    # its own patch_m is the board's pitch
                obj.pop("patch_m", None)             # the mix's patch size means nothing without a mix
    return ident


def build_case(spec: SweepSpec, index: int, given: dict, files: dict) -> Case:
    """One case from its given keys (``[case]`` and the grid point); ``files`` caches scene files."""
    from colorshift.sim.scene.spec import check_scene_dict

    given = dict(given)
    base, path = None, None
    if given.get("scene"):
        path = scene_path(spec, given["scene"]).resolve()
        if path not in files:
            files[path] = _read_scene_file(path)     # read once per sweep, however many cases use it
        base = files[path]
    else:
        given.pop("scene", None)
        given.setdefault("texture_seed", spec.seed)
    raw = case_scene.scene_dict(given, base=base, waters=spec.waters, isps=spec.isp, render=_render_table(spec))
    scene = check_scene_dict(raw)
    if path is not None:
        scene["scene"]["file"] = str(path)
        scene["scene"]["base_dir"] = str(path.parent)
    values = case_scene.case_values(scene, given, from_file=base is not None)
    identity = scene_identity(scene)
    # How the case is imaged is not what it is: fast and rendered, the same scene draws the same noise.
    what = {k: v for k, v in identity.items() if k != "render"}
    case_seed = seeds.derive(spec.seed, "case", seeds.content_label(_canonical(what)))
    scene["render"]["seed"] = seeds.derive(case_seed, "render") % RENDER_SEED_MODULUS
    # Known by its file's name, not by where the checkout lies or how the spec spells the path.
    named = {**values, "scene": Path(str(values["scene"])).name if values["scene"] else ""}
    ident = {"scene": identity, "values": named, "runner": "fast" if spec.fast else "render",
             "noise_realisations": spec.noise_realisations, "seed": spec.seed,
             "resolution_block_px": spec.resolution_block_px,
             "methods": list(spec.methods), "estimator": spec.estimator_options,
             "estimator_input": spec.estimator_input, "relative_truth": spec.relative_truth,
             "align": spec.align, "min_valid_pixels": spec.min_valid_pixels}
    return Case(index=index, case_id=seeds.content_label(_canonical(ident)), seed=case_seed, values=values,
                scene=scene)


def expand(spec: SweepSpec) -> list[Case]:
    """The grid's cases in a fixed order (axes in spec order, last axis fastest), each checked."""
    axes = list(spec.grid)
    files: dict = {}
    cases = []
    for i, combo in enumerate(itertools.product(*(spec.grid[a] for a in axes))):
        try:
            cases.append(build_case(spec, i, {**spec.case, **dict(zip(axes, combo))}, files))
        except (InputError, TypeError) as exc:
            where = ", ".join(f"{a} = {json.dumps(c)}" for a, c in zip(axes, combo))
            raise InputError(f"case {i} ({where}): {exc}") from None
    ids = [c.case_id for c in cases]
    if len(set(ids)) != len(ids):
        raise InputError("two cases of the grid are identical")
    return cases
