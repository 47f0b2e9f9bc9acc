"""The pass plan (colorshift.sim.render.passes): every pixel gets exactly spp samples, in
counts the sampler takes, and a banded integrator keeps a pixel's samples in one pass."""

import numpy as np
import pytest

from colorshift.sim.render.passes import BANDED, pass_plan, pass_shape, sampler_count, samples_per_pass

SIZES = ((24, 16), (40, 24), (1920, 1080), (8192, 3))
SPPS = (1, 7, 16, 32, 35, 64, 97, 1000, 4096)
INTEGRATORS = ("full-transport", "beer-lambert", "volpathmis")


def _samples_per_pixel(plan, width, height):
    count = np.zeros((height, width), np.int64)
    for p in plan:
        assert p.rows >= 1 and 0 <= p.row0 and p.row0 + p.rows <= height, p
        count[p.row0:p.row0 + p.rows] += p.spp
    return count


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("passes", [0, 1, 3, 50])
def test_every_pixel_gets_exactly_spp_samples_in_counts_the_sampler_takes(integrator, passes):
    for width, height in SIZES:
        for spp in SPPS:
            for sampler in ("multijitter", "independent"):
                plan = pass_plan(width, height, spp, passes, integrator, sampler)
                assert np.all(_samples_per_pixel(plan, width, height) == spp), (width, height, spp, plan[:3])
                assert len({p.spp for p in plan}) == 1          # one kernel's sample count
                assert pass_shape(width, height, spp, passes, integrator, sampler) == (plan[0].rows, plan[0].spp)
                assert all(sampler_count(sampler, p.spp) == p.spp for p in plan)


@pytest.mark.parametrize("integrator", sorted(BANDED))
def test_a_banded_pass_takes_all_of_a_pixels_samples_and_keeps_to_its_budget(integrator):
    assert BANDED == {"full-transport", "beer-lambert"}
    budget = samples_per_pass(integrator)
    plan = pass_plan(1920, 1080, 16, 0, integrator, "multijitter")
    assert all(p.spp == 16 for p in plan) and max(p.rows * 1920 * p.spp for p in plan) <= budget
    assert len(plan) == -(-1080 // plan[0].rows) > 1                 # one pass per band
    # A row of samples beyond the budget: the pixel's samples are split, one row a pass.
    plan = pass_plan(8192, 3, 4096, 0, integrator, "independent")
    assert all(p.rows == 1 for p in plan) and max(p.rows * 8192 * p.spp for p in plan) <= budget
    # Negative control: Mitsuba's own integrators render through mi.render, in whole-film passes.
    assert all(p.rows == 1080 for p in pass_plan(1920, 1080, 16, 0, "volpathmis", "multijitter"))


def test_the_budget_sizes_a_huge_render_without_listing_its_passes(monkeypatch):
    """8192 x 8192 at 2^20 spp (refused by the budget) would be millions of one-row passes:
    the budget takes their shape, and making a single Pass fails the test."""
    from test_render import _spec

    from colorshift.sim.render import passes
    from colorshift.sim.render.budget import render_cost

    spec = _spec(camera__width=8192, camera__height=8192, render__spp=2 ** 20)

    def no_pass(*args, **kwargs):
        raise AssertionError("the budget listed the passes")

    monkeypatch.setattr(passes, "Pass", no_pass)
    cost = render_cost({**spec, "render": {**spec["render"], "integrator": "full-transport"}})
    assert cost.samples == 8192 * 8192 * 2 ** 20
    rows, per = pass_shape(8192, 8192, 2 ** 20, 0, "full-transport", "multijitter")
    assert rows * 8192 * per <= samples_per_pass("full-transport") and (8192 // rows) * (2 ** 20 // per) > 10 ** 6


def test_render_passes_asks_for_about_that_many():
    for passes in (1, 2, 4, 8):
        assert len(pass_plan(40, 24, 16, passes, "volpathmis")) == passes      # whole-film passes
        for integrator in sorted(BANDED):                                       # bands: whole rows
            n = len(pass_plan(40, 24, 16, passes, integrator))
            assert passes <= n <= 2 * passes, (integrator, passes, n)


def test_the_sampler_count_formula_is_the_plugins():
    """multijitter rounds a pass's count up to a x ceil(n / a) (a = floor(sqrt(n)))."""
    import mitsuba as mi

    from colorshift.sim.render.variants import use_variant

    use_variant("auto")
    for n in range(1, 70):
        for name in ("multijitter", "independent"):
            plugin = mi.load_dict({"type": name, "sample_count": n})
            plugin.set_sample_count(n)
            assert sampler_count(name, n) == plugin.sample_count(), (name, n)
