import numpy as np
import pytest

from colorshift.sim.camera import isp
from colorshift.errors import InputError


def _image(seed=0, shape=(24, 32, 3)):
    rng = np.random.default_rng(seed)
    return rng.uniform(0.0, 2.0, shape)


def test_same_seed_same_output_different_seed_differs():
    s = isp.ISPSettings(noise=True, jpeg_quality=80)
    a = isp.process(_image(), s, seed=7).pixels
    b = isp.process(_image(), s, seed=7).pixels
    c = isp.process(_image(), s, seed=8).pixels
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_noise_free_linear_16bit_roundtrip():
    s = isp.ISPSettings(noise=False, encoding="linear", bit_depth=16, exposure=0.0)
    img = np.full((4, 4, 3), 0.25)
    out = isp.process(img, s, seed=0)
    assert out.pixels.dtype == np.uint16
    assert np.allclose(out.normalised(), 0.25, atol=1 / 65535)


def test_auto_exposure_puts_green_mean_at_key():
    img = _image() * 1e-3
    out = isp.process(img, isp.ISPSettings(noise=False, encoding="linear", bit_depth=16), seed=0)
    assert out.normalised()[..., 1].mean() == pytest.approx(0.18, rel=0.02)


def test_srgb_roundtrip():
    x = np.linspace(0, 1, 101)
    assert np.allclose(isp.srgb_decode(isp.srgb_encode(x)), x, atol=1e-12)
    assert isp.srgb_encode(np.array([0.18]))[0] == pytest.approx(0.4614, abs=1e-3)


def test_shot_noise_has_poisson_variance():
    s = isp.ISPSettings(noise=True, read_noise_electrons=0.0, encoding="linear", bit_depth=16,
                        exposure=0.0, full_well_electrons=1000.0)
    img = np.full((200, 200, 3), 0.3)
    v = isp.process(img, s, seed=3).normalised() * 1000.0
    # Poisson: variance = mean = 300 electrons; the sample variance of 40 000 draws has ~0.7 % error.
    assert v.mean() == pytest.approx(300.0, rel=0.01)
    assert v.var() == pytest.approx(300.0, rel=0.05)


def test_locked_exposure_shares_the_unfiltered_scale():
    s = isp.ISPSettings(exposure="locked", noise=False)
    u, f = isp.process_pair(_image(), {"flip4-dive": _image() * 0.3}, s, seed=1)
    assert f["flip4-dive"].exposure_scale == u.exposure_scale
    s = isp.ISPSettings(exposure="auto", noise=False)
    u, f = isp.process_pair(_image(), {"flip4-dive": _image() * 0.3}, s, seed=1)
    assert f["flip4-dive"].exposure_scale == pytest.approx(u.exposure_scale / 0.3)


def test_grey_world_balances_channel_means():
    img = _image() * np.array([0.2, 1.0, 0.5])
    out = isp.process(img, isp.ISPSettings(noise=False, white_balance="grey-world", encoding="linear",
                                           bit_depth=16, exposure=-1.0), seed=0)
    m = out.normalised().reshape(-1, 3).mean(axis=0)
    assert m[0] == pytest.approx(m[1], rel=0.01) and m[2] == pytest.approx(m[1], rel=0.01)


def test_input_is_not_mutated():
    img = _image()
    copy = img.copy()
    isp.process(img, isp.ISPSettings(), seed=0)
    assert np.array_equal(img, copy)


@pytest.mark.parametrize("kwargs", [dict(bit_depth=9), dict(exposure="manual"), dict(jpeg_quality=101),
                                    dict(jpeg_quality=80, bit_depth=12), dict(white_balance=(1, -1, 1)),
                                    dict(encoding="log")])
def test_bad_settings(kwargs):
    with pytest.raises(InputError):
        isp.ISPSettings(**kwargs)


def test_bad_images():
    with pytest.raises(InputError):
        isp.process(np.ones((4, 4)), isp.ISPSettings(), seed=0)
    with pytest.raises(InputError):
        isp.process(np.full((4, 4, 3), np.nan), isp.ISPSettings(), seed=0)
    with pytest.raises(InputError, match="all black"):
        isp.process(np.zeros((4, 4, 3)), isp.ISPSettings(), seed=0)
