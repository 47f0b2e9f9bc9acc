"""Runners: one sweep case in, an image pair with ground truth and K noise realisations out.

``fast = true`` uses :class:`FastRunner`, ``fast = false`` :class:`RenderRunner`; both image the
case's one checked scene the same way and differ only in the ``render.integrator`` the grid put
in it (``analytic``, or the sweep's Monte-Carlo integrator). Both return :class:`CaseData`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from colorshift.validation.sweeps.grid import Case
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


class SceneRunner:
    """Images a case's scene (:func:`colorshift.validation.cases.render.image_case`) with the
    integrator its ``[render]`` table names: the one code path of both runners."""

    name = "scene"

    def check(self):
        from colorshift.sim.render.variants import use_variant

        use_variant("auto")

    def run(self, case: Case, *, realisations: int) -> CaseData:
        from colorshift.validation.cases.render import image_case

        out = image_case(case.scene, seed=case.seed, realisations=realisations)
        reals = tuple(Realisation(u, f, m) for u, f, m in out["realisations"])
        return CaseData(linear_unfiltered=out["linear_unfiltered"], linear_filtered=out["linear_filtered"],
                        realisations=reals, truth=out["truth"], meta=reals[0].meta)


class FastRunner(SceneRunner):
    """``fast = true``: the analytic model over the scene's meshes (``render.integrator = "analytic"``)."""

    name = "fast"


class RenderRunner(SceneRunner):
    """``fast = false``: Mitsuba, at the sweep's ``[render]`` spp and integrator."""

    name = "render"


RUNNERS: dict[str, Callable[[], object]] = {"fast": FastRunner, "render": RenderRunner}


def runner_for(spec: SweepSpec):
    return RUNNERS["fast" if spec.fast else "render"]()
