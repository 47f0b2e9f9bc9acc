"""Rendering a resolved scene: linear image per (filter) and ground truth, in passes.

The samples are split into passes (:mod:`colorshift.sim.render.passes`: bands of rows at all of
a pixel's samples for full-transport and beer-lambert, rendered by
:mod:`colorshift.sim.render.bands`; the whole film at part of them, through ``mi.render``, for
Mitsuba's volpath and volpathmis) with seeds derived from
``render.seed`` (``numpy.random.SeedSequence``), summed in a fixed order, so the same seed gives
the same images bit for bit, and a progress bar (tqdm, shown only when a render takes over a
second) can report between passes. ``render.integrator = "analytic"`` instead images
the same scene in closed form, one ray per pixel centre (:mod:`colorshift.sim.render.integrators.analytic`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from colorshift.sim.render import bands
from colorshift.sim.render.integrators.common import GROUND_TRUTH
from colorshift.sim.render.passes import BANDED, pass_plan
from colorshift.sim.scene.resolve import ResolvedScene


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
                                                              spp=plan[0].spp, seed=int(resolved.spec["render"]["seed"]))
            if self.integrator in BANDED:
                bands.check_film(self.scene)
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
        pose = self.resolved.pose
        total = None
        bar = tqdm(total=pose.width * pose.height * spp, unit="sample", unit_scale=True, desc="render", delay=1.0,
                   disable=not progress, leave=False)
        t1 = time.perf_counter()
        for k, p in enumerate(plan):
            if self.integrator in BANDED:
                sums = bands.render_band(self.scene, row0=p.row0, rows=p.rows, spp=p.spp, seed=int(seeds[k]))
            else:
                # An opaque seed: the same values as the int, but Dr.Jit's kernels do not change with
                # it, so every pass after the first reuses the compiled kernels (a literal seed
                # recompiled them for every pass, seconds each). Channel 0 is the film's (unused)
                # luminance.
                seed_k = dr.opaque(mi.UInt32, int(seeds[k]))
                sums = np.array(mi.render(self.scene, spp=p.spp, seed=seed_k), dtype=np.float64)[..., 1:] * p.spp
            if total is None:
                total = np.zeros((pose.height, pose.width, sums.shape[-1]))
            total[p.row0:p.row0 + p.rows] += sums
            bar.update(p.rows * pose.width * p.spp)
        bar.close()
        t_render = time.perf_counter() - t1
        aovs = total / spp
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
