"""Runners: one sweep case in, an image pair with ground truth and K noise realisations out.

``fast = true`` uses :class:`FastRunner` (the analytic model), ``fast = false`` :class:`RenderRunner`
(Mitsuba); both return the same :class:`CaseData`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from colorshift.validation.sweeps.grid import Case, case_params
from colorshift.validation.sweeps.spec import SweepSpec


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

