"""The power-spectrum statistic on synthetic images of known slope (issue 16)."""

import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.validation import image_stats as S

# Over 20 seeds at 256 x 256 the estimate has a standard deviation of 0.09 and a bias of -0.04
# (Hann window, ring averaging); one image is held to 0.3 (3 sigma + bias).
TOLERANCE = 0.3


@pytest.mark.parametrize("alpha", [1.0, 2.0, 3.0])
@pytest.mark.parametrize("seed", [0, 1])
def test_known_alpha_is_recovered(alpha, seed):
    img = S.power_law_noise(alpha=alpha, shape=(256, 256), seed=seed)
    assert abs(S.spectral_slope(img) - alpha) < TOLERANCE


def test_mean_over_seeds_is_unbiased_to_a_stated_error():
    """Z-test of the mean of 12 estimates at alpha = 2 (sigma from their own spread)."""
    v = np.array([S.spectral_slope(S.power_law_noise(alpha=2.0, shape=(128, 192), seed=s)) for s in range(12)])
    assert abs(v.mean() - 2.0) < 4 * v.std(ddof=1) / np.sqrt(len(v)) + 0.05


def test_white_noise_is_the_negative_control():
    rng = np.random.default_rng(5)
    a = S.spectral_slope(rng.normal(size=(256, 256)))
    assert abs(a) < TOLERANCE
    assert not 1.8 <= a <= 2.4


def test_rgb_and_bad_input():
    img = S.power_law_noise(alpha=2.0, shape=(128, 128), seed=3)
    rgb = np.stack([img, img, img], -1)
    assert S.spectral_slope(rgb) == pytest.approx(S.spectral_slope(img))
    with pytest.raises(InputError, match="flat"):
        S.spectral_slope(np.ones((64, 64)))
    with pytest.raises(InputError, match="32 x 32"):
        S.spectral_slope(np.ones((16, 64)))
    with pytest.raises(InputError, match="NaN"):
        S.spectral_slope(np.full((64, 64), np.nan))


def test_noise_correction_recovers_the_scene_slope_under_white_noise():
    """Two 'renders' = one 1/f^2.5 scene (unit variance) + independent white noise (sigma 1)
    that drags the raw slope below 1.8; subtracting the power of their half difference recovers 2.5. Negative
    control: the raw slope of either render is far from 2.5."""
    rng = np.random.default_rng(11)
    scene = S.power_law_noise(alpha=2.5, shape=(256, 256), seed=4)
    scene /= scene.std()
    sigma = 1.0
    a = scene + sigma * rng.normal(size=scene.shape)
    b = scene + sigma * rng.normal(size=scene.shape)
    raw = S.spectral_slope(a)
    assert raw < 1.8 and abs(raw - 2.5) > TOLERANCE
    corrected = S.noise_corrected_slope(a, b)
    assert abs(corrected - 2.5) < TOLERANCE
    assert abs(corrected - S.spectral_slope(scene)) < 0.15     # the noise-free image's own estimate
    with pytest.raises(InputError, match="shape"):
        S.power_spectrum(a, noise=b[:100])


def test_the_command_prints_raw_and_noise_corrected_alpha(tmp_path, capsys):
    """--pair on two EXR 'renders' (scene 1/f^2.5 + independent white noise): the corrected
    figure is the scene's, the raw one of either image is not; bad input is one line, exit 2."""
    from colorshift.imageio import write_exr

    rng = np.random.default_rng(11)
    scene = S.power_law_noise(alpha=2.5, shape=(128, 192), seed=4)
    scene = 2.0 + scene / scene.std()
    paths = []
    for k in range(2):
        img = scene + rng.normal(size=scene.shape)
        paths.append(write_exr(tmp_path / f"r{k}.exr", {"R": img, "G": img, "B": img}))
    assert S.main([str(paths[0]), "--pair", str(paths[0]), str(paths[1])]) == 0
    raw_line, pair_line = capsys.readouterr().out.splitlines()[1:]
    assert abs(float(pair_line.split()[0]) - 2.5) < TOLERANCE
    assert abs(float(raw_line.split()[0]) - 2.5) > TOLERANCE
    small = write_exr(tmp_path / "small.exr", {"R": scene[:64], "G": scene[:64], "B": scene[:64]})
    assert S.main(["--pair", str(paths[0]), str(small)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("image_stats: error:") and "differ in size" in err and err.count("\n") == 1


def test_pixel_means_average_each_footprint():
    # A step edge a quarter of the way into pixel 1, sampled at 4 points per pixel and axis.
    fine = np.zeros((8, 16))
    fine[:, 5:] = 1.0
    coarse = S.pixel_means(fine, 4)
    assert coarse.shape == (2, 4)
    assert np.array_equal(coarse[0], [0.0, 0.75, 1.0, 1.0])
    rgb = np.stack([fine, 2 * fine, 3 * fine], -1)
    assert np.array_equal(S.pixel_means(rgb, 4)[..., 2], 3 * coarse)
    assert np.array_equal(S.pixel_means(fine, 1), fine)
    with pytest.raises(InputError, match="multiples of the factor 3"):
        S.pixel_means(fine, 3)


def test_pixel_footprints_steepen_the_slope_by_the_box_filter_alone():
    """A 1/f^2 image at 4x the resolution, averaged per pixel, reads 2 plus the box filter's own
    steepening over the fit band (sinc^2: 0.054), within a stated 0.06 (bias and spread of the
    estimate over 4 seeds); the same image point-sampled (one value per pixel, power above the
    Nyquist frequency folded back) is the negative control: more than 0.1 flatter."""
    f = np.geomspace(S.LOW_CYCLES / 256, S.HIGH_CPP, 64)
    box = -np.polyfit(np.log(f), np.log(np.sinc(f) ** 2), 1)[0]
    assert 0.04 < box < 0.07
    footprint, point = [], []
    for seed in range(4):
        fine = S.power_law_noise(alpha=2.0, shape=(1024, 1024), seed=seed)
        footprint.append(S.spectral_slope(S.pixel_means(fine, 4)))
        point.append(S.spectral_slope(fine[1::4, 1::4]))
    assert abs(np.mean(footprint) - (2.0 + box)) < 0.06
    assert np.mean(point) < np.mean(footprint) - 0.1
