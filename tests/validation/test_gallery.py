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
    # The veiling-light pair: one scene file, the second image in turbid water.
    assert {"thesis-case-5", "thesis-case-5-jerlov-III"} <= set(names)
    assert set(gallery.OVERRIDES) <= set(names)


def test_an_unknown_gallery_scene_is_refused(tmp_path, run_cli):
    with pytest.raises(InputError, match="no gallery scene 'snell-windw'.*snell-window"):
        gallery.make_gallery(tmp_path, only=["snell-windw"])
    code, _, err = run_cli("gallery", "--out", tmp_path, "--only", "nope")
    assert code == 2 and err.startswith("colorshift: error: no gallery scene")


@pytest.mark.slow
def test_a_tiny_gallery(tmp_path):
    # A row of an image the gallery no longer has (a renamed entry) is dropped; a current one is kept.
    kept = {"name": "reef-wall", "alpha": 2.0}
    (tmp_path / "gallery.json").write_text(json.dumps([{"name": "renamed-away", "alpha": 1.0}, kept]))
    rows = gallery.make_gallery(tmp_path, width=64, height=36, spp=1, only=["snell-window"], echo=lambda *_: None)
    assert (tmp_path / "snell-window-unfiltered.png").stat().st_size > 0
    assert (tmp_path / "snell-window-filtered.png").stat().st_size > 0
    assert json.loads((tmp_path / "gallery.json").read_text()) == rows + [kept]
    assert not (tmp_path / "renders").exists()
    assert rows[0]["direct_supersample"] == gallery.DIRECT_SUPERSAMPLE


def test_the_direct_image_is_supersampled_within_a_ray_budget():
    assert gallery.direct_supersample(480, 270) == gallery.DIRECT_SUPERSAMPLE
    for w, h in [(1920, 1080), (4096, 2160), (8192, 8192)]:
        k = gallery.direct_supersample(w, h)
        assert k >= 1 and (k == 1 or w * h * k * k <= gallery.DIRECT_MAX_RAYS)
    assert gallery.direct_supersample(8192, 8192) == 1


def test_a_slope_that_cannot_be_fitted_is_null_not_an_error():
    import numpy as np

    from colorshift.validation import image_stats

    flat = np.full((36, 64), 0.5)
    assert gallery._or_none(image_stats.spectral_slope, flat) is None
    assert gallery._rounded(None) is None and gallery._shown(None, 6) == "   n/a"
    # Negative control: an image with structure has a slope.
    rng = np.random.default_rng(1)
    assert gallery._or_none(image_stats.spectral_slope, flat + rng.normal(size=flat.shape)) is not None
