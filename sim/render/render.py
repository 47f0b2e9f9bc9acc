"""Rendering a resolved scene: linear image per (filter) and ground truth, in passes.

The samples are split into equal passes with seeds derived from ``render.seed``
(``numpy.random.SeedSequence``), each rendered by Mitsuba and averaged in a fixed order, so the
same seed gives the same images bit for bit, and a progress bar (tqdm, shown only when a render
takes over a second) can report between passes.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..scene.resolve import ResolvedScene
from .integrators.common import GROUND_TRUTH

#: Samples (pixels x spp) per pass when ``render.passes = 0``.
SAMPLES_PER_PASS = 8_000_000


@dataclass(frozen=True, eq=False)
class RenderResult:
    resolved: ResolvedScene
    linear: dict[str, np.ndarray]          # image name ("none", filters) -> H x W x 3 float32
    ground_truth: dict[str, np.ndarray]    # GROUND_TRUTH name -> H x W float32
    variant: str
    integrator: str
    spp: int
    seed: int
    passes: int
    timings_s: dict[str, float]


def pass_plan(width: int, height: int, spp: int, passes: int = 0) -> list[int]:
    """Equal passes (each spp a divisor of ``spp``) so Mitsuba compiles one kernel."""
    if passes <= 0:
        passes = max(1, math.ceil(width * height * spp / SAMPLES_PER_PASS))
    passes = min(passes, spp)
    per = next(d for d in range(math.ceil(spp / passes), spp + 1) if spp % d == 0)
    return [per] * (spp // per)


def render(resolved: ResolvedScene, *, progress: bool = True, spp: int | None = None,
           seed: int | None = None, integrator: str | None = None) -> RenderResult:
    """Render ``resolved`` with its [render] settings (``spp``, ``seed``, ``integrator`` override them)."""
    import mitsuba as mi
    from tqdm import tqdm

    from . import mitsuba_scene
    from .variants import use_variant

    settings = resolved.spec["render"]
    spp = int(spp or settings["spp"])
    seed = int(settings["seed"] if seed is None else seed)
    integrator = integrator or settings["integrator"]
    t0 = time.perf_counter()
    variant = use_variant(settings["variant"])
    pose = resolved.pose
    plan = pass_plan(pose.width, pose.height, spp, settings["passes"])
    scene, n_channels = mitsuba_scene.build(resolved, integrator=integrator, spp=plan[0], seed=seed)
    t_build = time.perf_counter() - t0
    seeds = np.random.SeedSequence(seed).generate_state(len(plan))
    total = None
    bar = tqdm(total=spp, unit="spp", desc="render", delay=1.0, disable=not progress, leave=False)
    t1 = time.perf_counter()
    for k, n in enumerate(plan):
        img = np.array(mi.render(scene, spp=n, seed=int(seeds[k])), dtype=np.float64)
        total = img * n if total is None else total + img * n
        bar.update(n)
    bar.close()
    t_render = time.perf_counter() - t1
    total /= spp
    aovs = total[..., 1:]  # channel 0 is the film's (unused) luminance
    linear = {}
    for i, name in enumerate(resolved.responses.image_names):
        linear[name] = aovs[..., 3 * i:3 * i + 3].astype(np.float32)
    gt = {name: aovs[..., n_channels + j].astype(np.float32) for j, name in enumerate(GROUND_TRUTH)}
    timings = {"build_s": t_build, "render_s": t_render, "total_s": time.perf_counter() - t0}
    return RenderResult(resolved, linear, gt, variant, integrator, spp, seed, len(plan), timings)
