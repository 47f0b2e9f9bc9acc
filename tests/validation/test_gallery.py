"""The gallery command: which scenes, bad names, and a tiny run (slow)."""

import json

import pytest

from colorshift.errors import InputError
from colorshift.validation import gallery


def test_gallery_has_the_families_the_looking_up_scene_and_the_thesis_before_and_after():
    names = [n for n, _ in gallery.gallery_scenes()]
    assert {"snell-window", "thesis-case-1", "reef-wall", "sloping-reef", "sand-rocks", "open-water"} <= set(names)
    assert "thesis-case-1-before-reef" in names
    assert all(p.exists() for _, p in gallery.gallery_scenes())


def test_an_unknown_gallery_scene_is_refused(tmp_path, run_cli):
    with pytest.raises(InputError, match="no gallery scene 'snell-windw'.*snell-window"):
        gallery.make_gallery(tmp_path, only=["snell-windw"])
    code, _, err = run_cli("gallery", "--out", tmp_path, "--only", "nope")
    assert code == 2 and err.startswith("colorshift: error: no gallery scene")


@pytest.mark.slow
def test_a_tiny_gallery(tmp_path):
    rows = gallery.make_gallery(tmp_path, width=64, height=36, spp=1, only=["snell-window"], echo=lambda *_: None)
    assert (tmp_path / "snell-window-unfiltered.png").stat().st_size > 0
    assert (tmp_path / "snell-window-filtered.png").stat().st_size > 0
    assert json.loads((tmp_path / "gallery.json").read_text()) == rows
    assert not (tmp_path / "renders").exists()
    assert rows[0]["direct_supersample"] == gallery.DIRECT_SUPERSAMPLE


def test_the_direct_image_is_supersampled_within_a_ray_budget():
    assert gallery.direct_supersample(480, 270) == gallery.DIRECT_SUPERSAMPLE
    for w, h in [(1920, 1080), (4096, 2160), (8192, 8192)]:
        k = gallery.direct_supersample(w, h)
        assert k >= 1 and (k == 1 or w * h * k * k <= gallery.DIRECT_MAX_RAYS)
    assert gallery.direct_supersample(8192, 8192) == 1
