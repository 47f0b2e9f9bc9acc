"""How a render's samples are split into passes (no Dr.Jit here: the budget reads it too).

A pass is one launch of the integrator's kernels over a band of image rows at some samples per
pixel. Every pass of a render holds the same number of samples per pixel, a count the sampler
takes exactly, so the image holds exactly ``spp`` samples and one set of compiled kernels
serves every pass.

* The project's integrators (:data:`BANDED`: ``full-transport``, ``beer-lambert``) are
  rendered by :mod:`colorshift.sim.render.bands`: a pass takes as many of a pixel's samples as
  fit (all of them, unless a single row of them exceeds the pass), over as many rows as fit.
  The samples of a pixel then stay one stratified set and the wavefront is coherent (measured
  in that module's docstring).
* Mitsuba's own (``volpath``, ``volpathmis``, the references) render through ``mi.render``,
  which covers the whole film in every pass, so they split ``spp``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Samples (pixels x spp) per pass when ``render.passes = 0``.
SAMPLES_PER_PASS = 8_000_000
#: Integrators whose per-sample state is larger than the default's (see
#: :mod:`colorshift.sim.render.budget`).
SAMPLES_PER_PASS_BY_INTEGRATOR = {"full-transport": 2_000_000}
#: Integrators rendered in bands of rows (:mod:`colorshift.sim.render.bands`). Mitsuba's own
#: stay on ``mi.render``: they are the references, rendered the way Mitsuba renders them.
BANDED = frozenset({"full-transport", "beer-lambert"})


def samples_per_pass(integrator: str) -> int:
    """Samples per pass of ``integrator`` when ``render.passes = 0``."""
    return SAMPLES_PER_PASS_BY_INTEGRATOR.get(integrator, SAMPLES_PER_PASS)


@dataclass(frozen=True)
class Pass:
    row0: int      # first image row of the band
    rows: int      # rows in the band
    spp: int       # samples per pixel in this pass


def sampler_count(sampler: str, n: int) -> int:
    """The samples per pixel Mitsuba's ``sampler`` really takes when asked for ``n``.

    ``independent`` takes any count; ``multijitter`` lays out a x ceil(n / a) strata with
    a = floor(sqrt(n)) and rounds up to that product (32 -> 35; measured on Mitsuba 3.9, and
    ``tests/sim/test_passes.py`` checks this formula against the plugin)."""
    if sampler == "multijitter":
        a = math.isqrt(n)
        return a * math.ceil(n / a)
    return n


def _exact_divisors(spp: int, sampler: str) -> list[int]:
    divisors = {d for k in range(1, math.isqrt(spp) + 1) if spp % k == 0 for d in (k, spp // k)}
    return sorted(d for d in divisors if sampler_count(sampler, d) == d)   # 1 is always taken


def pass_shape(width: int, height: int, spp: int, passes: int = 0, integrator: str = "",
               sampler: str = "independent") -> tuple[int, int]:
    """``(rows, spp)`` of every pass of a ``width x height`` render at ``spp`` (the last band may
    have fewer rows): :func:`pass_plan` without listing the passes, which for a render the
    budget refuses could be millions.

    ``passes`` > 0 asks for about that many (the samples of a pass are then the total over
    ``passes``); 0 sizes them by :func:`samples_per_pass`."""
    total = width * height * spp
    exact = _exact_divisors(spp, sampler)
    if integrator in BANDED:
        budget = samples_per_pass(integrator) if passes <= 0 else math.ceil(total / passes)
        per = max((d for d in exact if width * d <= budget), default=1)
        return max(1, min(height, budget // (width * per))), per
    if passes <= 0:
        passes = max(1, math.ceil(total / samples_per_pass(integrator)))
    lo = math.ceil(spp / min(passes, spp))
    # The smallest exact divisor that keeps to ``passes`` passes, else (32 spp with multijitter:
    # 32 is not taken) the largest below it.
    return height, min((d for d in exact if d >= lo), default=max(exact))


def pass_plan(width: int, height: int, spp: int, passes: int = 0, integrator: str = "",
              sampler: str = "independent") -> list[Pass]:
    """The passes of a ``width x height`` render at ``spp``, in the order they are rendered
    (band by band; :func:`pass_shape` for the arguments)."""
    rows, per = pass_shape(width, height, spp, passes, integrator, sampler)
    return [Pass(row0, min(rows, height - row0), per)
            for row0 in range(0, height, rows) for _ in range(spp // per)]
