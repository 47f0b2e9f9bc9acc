"""Band rendering (colorshift.sim.render.bands): the image mi.render gives, the same kernels for
every band, bands placed where they belong, and the same seed giving the same image."""

import numpy as np
import pytest

from test_full_transport import _thesis


def _renderer(*extra, integrator="full-transport"):
    from colorshift.sim.render.render import Renderer

    return Renderer(_thesis("I", "camera.width=40", "camera.height=24", *extra), integrator=integrator)


@pytest.mark.parametrize("integrator", ["full-transport", "beer-lambert"])
def test_one_band_over_the_whole_film_is_mi_render_bit_for_bit(integrator):
    import drjit as dr
    import mitsuba as mi

    from colorshift.sim.render import bands

    renderer = _renderer(integrator=integrator)
    film = np.array(mi.render(renderer.scene, spp=16, seed=dr.opaque(mi.UInt32, 7)), dtype=np.float64)[..., 1:]
    band = bands.render_band(renderer.scene, row0=0, rows=24, spp=16, seed=7) / 16
    assert band.shape == film.shape and np.array_equal(band, film)
    other = bands.render_band(renderer.scene, row0=0, rows=24, spp=16, seed=8) / 16   # control
    assert not np.array_equal(other, film)


def _kernel_hashes(renderer, **band):
    import drjit as dr

    from colorshift.sim.render import bands

    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        dr.kernel_history()                                             # clears it
        bands.render_band(renderer.scene, **band)
        return {k["hash"] for k in dr.kernel_history() if "hash" in k}
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)


def test_every_band_runs_the_first_bands_kernels():
    """The band's first row and the seed are opaque, so a band at other rows with another seed
    launches the same kernels (by hash). Direct light only (max_depth 2): with more vertices the
    compaction, which depends on how many paths live, may launch other kernels. Negative
    control: another sample count (a literal) gives other kernels."""
    renderer = _renderer("render.max_depth=2")
    first = _kernel_hashes(renderer, row0=0, rows=5, spp=4, seed=1)
    assert first
    assert _kernel_hashes(renderer, row0=11, rows=5, spp=4, seed=2) == first
    assert _kernel_hashes(renderer, row0=20, rows=4, spp=4, seed=3) == first
    assert _kernel_hashes(renderer, row0=11, rows=5, spp=2, seed=2) != first


@pytest.mark.parametrize("integrator", ["full-transport", "beer-lambert"])
def test_bands_land_on_their_rows_and_the_same_seed_gives_the_same_image(integrator):
    """Rendered in bands of 6, 6, 6, 6 and 1 rows (25 rows, 4 passes asked) against one pass, the
    ground-truth range of each pixel (an average over its jittered samples) agrees within the
    spread of a pixel's samples; the same map shifted by one row (a band put one row off) does
    not. Two renders with the same seed are equal bit for bit."""
    from colorshift.sim.render.passes import pass_plan

    whole = _renderer("camera.height=25", integrator=integrator).render(spp=16, seed=3, progress=False)
    renderer = _renderer("camera.height=25", "render.passes=4", integrator=integrator)
    plan = renderer._plan_for(16)
    assert [p.rows for p in plan] == [6, 6, 6, 6, 1] and plan == pass_plan(40, 25, 16, 4, integrator, "multijitter")
    banded = renderer.render(spp=16, seed=3, progress=False)
    again = renderer.render(spp=16, seed=3, progress=False)
    for name in banded.linear:
        assert np.array_equal(banded.linear[name], again.linear[name])
    a, b = whole.ground_truth["range"], banded.ground_truth["range"]
    both = (whole.ground_truth["valid"] > 0) & (banded.ground_truth["valid"] > 0)
    assert both.mean() > 0.5
    err = np.median(np.abs(a - b)[both] / a[both])
    shifted = np.roll(b, 1, axis=0)
    both_shifted = both & np.roll(both, 1, axis=0)
    err_shifted = np.median(np.abs(a - shifted)[both_shifted] / a[both_shifted])
    assert err < 0.01 and err_shifted > 3 * err, (err, err_shifted)


def test_a_cropped_film_is_refused():
    import mitsuba as mi

    from colorshift.sim.render import bands

    renderer = _renderer()
    params = mi.traverse(renderer.scene.sensors()[0])
    params["film.crop_size"] = mi.ScalarVector2u(40, 12)
    params.update()
    with pytest.raises(ValueError, match="uncropped"):
        bands.check_film(renderer.scene)
