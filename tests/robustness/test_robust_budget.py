"""Category "work wasted or resources exhausted": the cost of a render is estimated up front and
refused above a stated budget with the number; --out is checked before any work."""

import pytest

from colorshift.errors import InputError
from robust_helpers import ROOT, cli, one_line_error

SMOKE = ROOT / "scenes" / "smoke.toml"


def _spec(*overrides):
    from colorshift.sim.scene.spec import load_scene

    return load_scene(SMOKE, list(overrides))


def test_an_8192_squared_render_at_2_to_the_20_spp_is_refused_with_the_number():
    from colorshift.sim.render.budget import check_budget, render_cost

    spec = _spec("camera.width=8192", "camera.height=8192", "render.spp=1048576")
    cost = render_cost(spec)
    assert cost.samples == 8192 * 8192 * 2 ** 20
    with pytest.raises(InputError, match=r"GiB of memory, more than the budget of 8 GiB"):
        check_budget(spec)
    with pytest.raises(InputError, match=r"samples, more than the budget"):
        check_budget(spec, max_memory_gib=1e4)
    check_budget(spec, max_memory_gib=1e4, max_samples=1e17)          # raised by the user: accepted


def test_the_default_scene_fits_the_budget_and_the_cost_grows_with_size():
    from colorshift.sim.render.budget import check_budget, render_cost

    small = check_budget(_spec())
    big = render_cost(_spec("camera.width=1920", "camera.height=1080"))
    assert 0 < small.memory_bytes < big.memory_bytes
    assert big.pixels == 1920 * 1080


def test_the_budget_reads_the_environment(monkeypatch):
    from colorshift.sim.render.budget import check_budget

    monkeypatch.setenv("COLORSHIFT_MAX_SAMPLES", "10")
    with pytest.raises(InputError, match="budget of 10"):
        check_budget(_spec())
    monkeypatch.setenv("COLORSHIFT_MAX_SAMPLES", "lots")
    with pytest.raises(InputError, match="must be a number"):
        check_budget(_spec())


def test_render_cli_refuses_the_cost_before_rendering(tmp_path):
    code, _, err = cli("render", SMOKE, "--out", tmp_path / "o", "--set", "camera.width=8192",
                       "--set", "camera.height=8192", "--set", "render.spp=1048576", timeout=60)
    one_line_error(code, err, match="--max-memory-gib")


def test_a_non_empty_out_is_refused_before_the_render(tmp_path, monkeypatch, capsys):
    """The render would take long; the refusal must come first (the renderer is never called)."""
    import colorshift.sim.render.render as rr
    from colorshift.cli import main

    out = tmp_path / "o"
    out.mkdir()
    (out / "x").write_text("mine")

    def never(*a, **k):
        raise AssertionError("rendered before --out was checked")

    monkeypatch.setattr(rr, "render", never)
    code = main(["render", str(SMOKE), "--out", str(out)])
    one_line_error(code, capsys.readouterr().err, match="not empty")
