"""Bad input: one clear line naming what is wrong and what is allowed."""

import subprocess
import sys

import numpy as np
import pytest
from conftest import pair

import colorshift.estimator
from colorshift.validation.priors import prior_from_meta
from colorshift.errors import InputError

GOOD = np.full((4, 5, 3), 100, np.uint8)


def _nan():
    a = np.ones((4, 5, 3))
    a[1, 2, 0] = np.nan
    return a


def _inf():
    a = np.ones((4, 5, 3))
    a[0, 0, 1] = np.inf
    return a


BAD = [
    (np.ones((4, 5)), "H x W x 3"),
    (np.ones((4, 5, 4), np.uint8), "4 channels (drop the alpha channel first); allowed: 3"),
    (np.ones((4, 5, 1), np.uint8), "1 channels"),
    (np.ones((4, 5, 3), np.int32), "dtype int32; allowed: uint8, uint16 or floating point"),
    (np.ones((4, 5, 3), bool), "dtype bool"),
    (np.ones((4, 5, 3), complex), "dtype complex128"),
    (np.array([[["a"] * 3] * 5] * 4, dtype=object), "dtype object"),
    (np.zeros((0, 5, 3), np.uint8), "is empty"),
    (_nan(), "1 NaN and 0 infinite"),
    (_inf(), "0 NaN and 1 infinite"),
    (-np.ones((4, 5, 3)), "negative values"),
    (None, "missing"),
]


@pytest.mark.parametrize("method", colorshift.estimator.METHODS)
@pytest.mark.parametrize("bad, match", BAD)
def test_bad_images_are_refused(method, bad, match):
    meta = pair(width=5, height=4).meta
    good = GOOD if not (isinstance(bad, np.ndarray) and bad.dtype.kind == "f") else np.ones((4, 5, 3))
    for args in ((bad, good), (good, bad)):
        with pytest.raises(InputError) as exc:
            colorshift.estimator.estimate(method, *args, prior=prior_from_meta(meta))
        msg = str(exc.value)
        assert match in msg and "\n" not in msg


@pytest.mark.parametrize("method", colorshift.estimator.METHODS)
def test_mismatched_pairs_are_refused(method):
    meta = pair(width=5, height=4).meta
    with pytest.raises(InputError, match="image sizes differ"):
        colorshift.estimator.estimate(method, GOOD, GOOD[:3], prior=prior_from_meta(meta))
    with pytest.raises(InputError, match="same dtype"):
        colorshift.estimator.estimate(method, GOOD, GOOD.astype(np.uint16), prior=prior_from_meta(meta))


def test_unknown_method_lists_the_valid_ones():
    with pytest.raises(InputError, match="choose one of: thesis, beer-lambert, absolute"):
        colorshift.estimator.estimate("beer_lambert", GOOD, GOOD)
    with pytest.raises(InputError, match="takes prior=, not meta="):
        colorshift.estimator.estimate("thesis", GOOD, GOOD, meta="meta.json")
    with pytest.raises(InputError, match="prior must be an OpticsPrior"):
        colorshift.estimator.estimate("thesis", GOOD, GOOD, prior={"water": "I"})


def test_values_a_calibration_cannot_produce_are_refused():
    meta = pair(width=5, height=4).meta
    with pytest.raises(InputError, match="above 1"):
        colorshift.estimator.estimate("beer-lambert", GOOD * 2.0, GOOD * 2.0, prior=prior_from_meta(meta), kind="processed")
    with pytest.raises(InputError, match="must be floating point"):
        colorshift.estimator.estimate("beer-lambert", GOOD, GOOD, prior=prior_from_meta(meta), kind="radiance")
    with pytest.raises(InputError, match="above 1023"):
        g = np.full((4, 5, 3), 2000, np.uint16)
        colorshift.estimator.estimate("beer-lambert", g, g, prior=prior_from_meta(meta), bit_depth=10)
    with pytest.raises(InputError, match="min_snr"):
        colorshift.estimator.estimate("beer-lambert", GOOD, GOOD, prior=prior_from_meta(meta), min_snr=-1)
    with pytest.raises(InputError, match="unknown channel"):
        colorshift.estimator.estimate("beer-lambert", GOOD, GOOD, prior=prior_from_meta(meta), channels=("red", "cyan"))
    with pytest.raises(InputError, match="camera is 5x4 pixels"):
        colorshift.estimator.estimate("absolute", GOOD[:, :4], GOOD[:, :4], prior=prior_from_meta(meta),
                           exposure_scales=(1.0, 1.0))


