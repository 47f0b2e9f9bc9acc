import numpy as np
import pytest

from colorshift.sim.camera.filters import FILTERS, lens_filter
from colorshift.sim.camera.response import image_responses
from colorshift.sim.camera.sensitivities import CAMERAS, camera
from colorshift.errors import InputError
from colorshift.sim.spectral import GRID_NM


@pytest.mark.parametrize("name", CAMERAS)
def test_registered_cameras(name):
    cam = camera(name)
    assert cam.sensitivity.shape == (len(GRID_NM), 3)
    assert np.allclose(cam.sensitivity.max(axis=0), 1.0)
    # The red channel peaks at longer wavelengths than green, green than blue.
    peaks = GRID_NM[np.argmax(cam.sensitivity, axis=0)]
    assert peaks[0] > peaks[1] > peaks[2]


def test_filters_are_red_and_bounded():
    for name in FILTERS:
        t = lens_filter(name).transmittance
        assert np.all((t >= 0) & (t <= 1))
    dive, deep = lens_filter("flip4-dive").transmittance, lens_filter("flip4-deep").transmittance
    i450, i650 = np.searchsorted(GRID_NM, [450, 650])
    assert dive[i650] > 3 * dive[i450] and deep[i450] < dive[i450]


def test_user_csv_camera_and_filter(tmp_path):
    cam = tmp_path / "cam.csv"
    cam.write_text("wavelength_nm,red,green,blue\n400,0,0,1\n550,0,1,0.1\n650,2,0.1,0\n700,0,0,0\n")
    c = camera(str(cam))
    assert c.sensitivity.max() == pytest.approx(1.0)
    flt = tmp_path / "f.csv"
    flt.write_text("wavelength_nm,transmittance\n360,0.2\n830,0.9\n")
    r = image_responses(c, [str(flt)])
    assert r.image_names == ("none", "f")


def test_filter_that_does_not_cover_the_camera_is_refused(tmp_path):
    flt = tmp_path / "short.csv"
    flt.write_text("wavelength_nm,transmittance\n500,0.2\n600,0.9\n")
    with pytest.raises(InputError, match="does not cover"):
        image_responses(camera(), [str(flt)])


@pytest.mark.parametrize("text", ["wavelength_nm,transmittance\n400,1.2\n700,0.5\n",
                                  "wavelength_nm,transmittance\n400,-0.1\n700,0.5\n",
                                  "wavelength_nm,transmittance\n400,abc\n700,0.5\n",
                                  "wavelength,t\n400,0.5\n"])
def test_bad_filter_csv(tmp_path, text):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(InputError):
        lens_filter(str(p))


def test_unknown_names():
    with pytest.raises(InputError, match="did you mean 'flip4-dive'"):
        lens_filter("flip4-div")
    with pytest.raises(InputError, match="unknown camera"):
        camera("GoPro Hero 4")
    with pytest.raises(InputError, match="listed twice"):
        image_responses(camera(), ["flip4-dive", "flip4-dive"])
