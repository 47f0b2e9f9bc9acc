"""The looking-up scene: the refracted sun disk is seen where Snell's law puts it (beer-lambert and
full-transport)."""

from pathlib import Path

import numpy as np
import pytest

from colorshift.sim.scene.resolve import resolve
from colorshift.sim.scene.spec import load_scene

SCENE = Path(__file__).resolve().parents[2] / "scenes" / "snell-window.toml"


def _aimed_at_sun(radius_deg, integrator="beer-lambert"):
    """A 2-degree view centred on the refracted sun (zenith 35 deg in air, n = 1.34)."""
    theta_w = np.degrees(np.arcsin(np.sin(np.radians(35.0)) / 1.34))
    spec = load_scene(SCENE, ["camera.width=32", "camera.height=18", "camera.fov_deg=2.0",
                              f"camera.pitch_deg={90.0 - theta_w}", "camera.yaw_deg=15.0", "render.spp=4",
                              f"sun.angular_radius_deg={radius_deg}", "isp.noise=false",
                              f'render.integrator="{integrator}"'])
    from colorshift.sim.render.render import render

    return render(resolve(spec), progress=False).linear["none"][..., 1].astype(float)


@pytest.mark.slow
@pytest.mark.parametrize("integrator", ["beer-lambert", "full-transport"])
def test_the_sun_disk_is_seen_at_the_refracted_direction(integrator):
    """With the disk (0.2666 deg in air -> semi-axes 0.18-0.20 deg in water, 6 x 6 pixels of
    0.0625 deg here) the centre pixels are hundreds of times the glare around them; with a point
    sun (the negative control) the same pixels are glare only, within a factor 3 of the edge."""
    g = _aimed_at_sun(0.2666, integrator)
    centre = g[8:10, 15:17].mean()
    edge = np.concatenate([g[0], g[-1]]).mean()
    assert centre > 100 * edge
    g0 = _aimed_at_sun(0.0, integrator)
    assert g0[8:10, 15:17].mean() < 3 * np.concatenate([g0[0], g0[-1]]).mean()
    assert g0.max() < 0.01 * g.max()
