"""Rendering a resolved scene: linear image per (filter) and ground truth, in passes.

The samples are split into equal passes with seeds derived from ``render.seed``
(``numpy.random.SeedSequence``), each rendered by Mitsuba and averaged in a fixed order, so the
same seed gives the same images bit for bit, and a progress bar (tqdm, shown only when a render
takes over a second) can report between passes. ``render.integrator = "analytic"`` instead images
the same scene in closed form, one ray per pixel centre (:mod:`colorshift.sim.render.integrators.analytic`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from colorshift.sim.scene.resolve import ResolvedScene
from colorshift.sim.render.integrators.common import GROUND_TRUTH

from colorshift.sim.render.budget import samples_per_pass  # noqa: E402  (one definition, no Dr.Jit import)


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


def sampler_count(sampler: str, n: int) -> int:
    """The samples per pixel Mitsuba's ``sampler`` really takes when asked for ``n``.

    ``independent`` takes any count; ``multijitter`` lays out a x ceil(n / a) strata with
    a = floor(sqrt(n)) and rounds up to that product (32 -> 35; measured on Mitsuba 3.9, and
    ``tests/sim/test_full_transport.py`` checks this formula against the plugin)."""
    if sampler == "multijitter":
        a = math.isqrt(n)
        return a * math.ceil(n / a)
    return n


def pass_plan(width: int, height: int, spp: int, passes: int = 0, integrator: str = "",
              sampler: str = "independent") -> list[int]:
    """Equal passes (each spp a divisor of ``spp`` that ``sampler`` takes exactly) so Mitsuba
    compiles one kernel and the image holds exactly ``spp`` samples."""
    if passes <= 0:
        passes = max(1, math.ceil(width * height * spp / samples_per_pass(integrator)))
    passes = min(passes, spp)
    lo = math.ceil(spp / passes)
    divisors = {d for k in range(1, math.isqrt(spp) + 1) if spp % k == 0 for d in (k, spp // k)}
    exact = [d for d in divisors if sampler_count(sampler, d) == d]
    # The smallest such divisor that keeps to ``passes`` passes, else (32 spp with multijitter:
    # 32 is not taken) the largest below it; 1 is always taken.
    per = min((d for d in exact if d >= lo), default=max(exact))
    return [per] * (spp // per)


def finish_ground_truth(gt: dict, object_id_sq: np.ndarray) -> dict:
    """``valid`` = 1 where every sample of the pixel hit one and the same object (the spread of
    object ids within the pixel is zero), else 0; invalid pixels get 0 maps and material -1."""
    oid = gt["object_id"]
    pure = (gt["valid"] > 1 - 1e-6) & (np.abs(object_id_sq - oid * oid) <= 1e-4 * np.maximum(1.0, oid * oid))
    out = {k: np.where(pure, v, 0.0) for k, v in gt.items()}
    out["material"] = np.where(pure, np.round(gt["material"]), -1.0)
    out["object_id"] = np.where(pure, np.round(oid), 0.0)
    out["valid"] = pure.astype(np.float64)
    return out


class Renderer:
    """A Mitsuba scene built once for one integrator, rendered as often as asked."""

    def __init__(self, resolved: ResolvedScene, *, integrator: str | None = None,
                 max_memory_gib: float | None = None, max_samples: float | None = None):
        from colorshift.sim.render import mitsuba_scene
        from colorshift.sim.render.budget import check_budget
        from colorshift.sim.render.variants import use_variant

        # Refused before Mitsuba allocates anything (an 8192 x 8192 film at 2^20 spp would run
        # for ever or be killed for memory).
        check_budget({**resolved.spec, "render": {**resolved.spec["render"],
                                                  "integrator": integrator or resolved.spec["render"]["integrator"]}},
                     max_memory_gib=max_memory_gib, max_samples=max_samples)
        t0 = time.perf_counter()
        self.resolved = resolved
        self.integrator = integrator or resolved.spec["render"]["integrator"]
        self.variant = use_variant(resolved.spec["render"]["variant"])
        pose = resolved.pose
        sampler = resolved.spec["render"]["sampler"]
        self._plan_for = lambda spp: pass_plan(pose.width, pose.height, spp, resolved.spec["render"]["passes"],
                                               self.integrator, sampler)
        self.scene = self.n_channels = None
        if self.integrator != "analytic":    # the analytic integrator builds its own ray-cast scene
            plan = self._plan_for(int(resolved.spec["render"]["spp"]))
            self.scene, self.n_channels = mitsuba_scene.build(resolved, integrator=self.integrator,
                                                              spp=plan[0], seed=int(resolved.spec["render"]["seed"]))
        self.build_s = time.perf_counter() - t0

    def render(self, *, spp: int | None = None, seed: int | None = None, progress: bool = True) -> RenderResult:
        import drjit as dr
        import mitsuba as mi
        from tqdm import tqdm

        settings = self.resolved.spec["render"]
        spp = int(spp or settings["spp"])
        seed = int(settings["seed"] if seed is None else seed)
        if self.integrator == "analytic":
            from colorshift.sim.render.integrators import analytic

            return analytic.render(self.resolved, variant=self.variant, spp=spp, seed=seed)
        plan = self._plan_for(spp)
        seeds = np.random.SeedSequence(seed).generate_state(len(plan))
        total = None
        bar = tqdm(total=spp, unit="spp", desc="render", delay=1.0, disable=not progress, leave=False)
        t1 = time.perf_counter()
        for k, n in enumerate(plan):
            # An opaque seed: the same values as the int, but Dr.Jit's kernels do not change with
            # it, so every pass after the first reuses the compiled kernels (a literal seed
            # recompiled them for every pass, seconds each).
            seed_k = dr.opaque(mi.UInt32, int(seeds[k]))
            img = np.array(mi.render(self.scene, spp=n, seed=seed_k), dtype=np.float64)
            total = img * n if total is None else total + img * n
            bar.update(n)
        bar.close()
        t_render = time.perf_counter() - t1
        total /= spp
        aovs = total[..., 1:]  # channel 0 is the film's (unused) luminance
        names = self.resolved.responses.image_names
        linear = {name: aovs[..., 3 * i:3 * i + 3].astype(np.float32) for i, name in enumerate(names)}
        gt = {name: aovs[..., self.n_channels + j] for j, name in enumerate(GROUND_TRUTH)}
        id_sq = aovs[..., self.n_channels + len(GROUND_TRUTH)]
        gt = {name: v.astype(np.float32) for name, v in finish_ground_truth(gt, id_sq).items()}
        timings = {"build_s": self.build_s, "render_s": t_render, "total_s": self.build_s + t_render}
        return RenderResult(self.resolved, linear, gt, self.variant, self.integrator, spp, seed, len(plan), timings)


def render(resolved: ResolvedScene, *, progress: bool = True, spp: int | None = None,
           seed: int | None = None, integrator: str | None = None, max_memory_gib: float | None = None,
           max_samples: float | None = None) -> RenderResult:
    """Render ``resolved`` with its [render] settings (``spp``, ``seed``, ``integrator`` override them).

    ``max_memory_gib`` / ``max_samples``: the budget (:mod:`colorshift.sim.render.budget`)."""
    return Renderer(resolved, integrator=integrator, max_memory_gib=max_memory_gib,
                    max_samples=max_samples).render(spp=spp, seed=seed, progress=progress)
