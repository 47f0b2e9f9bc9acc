import pytest

from robust_helpers import ROOT


@pytest.fixture
def small_scene(tmp_path):
    """inp/scene.toml: the smoke scene, as a user's own input folder."""
    inp = tmp_path / "inp"
    inp.mkdir()
    scene = inp / "scene.toml"
    scene.write_text((ROOT / "scenes" / "smoke.toml").read_text())
    return scene
