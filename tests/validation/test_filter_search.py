"""colorshift.validation.filter_search and `colorshift filter-search`: the best logistic red filter."""

from __future__ import annotations

import json

import numpy as np
import pytest

from colorshift.errors import InputError
from colorshift.validation import filter_search as fs

SMALL = dict(midpoints_nm=(560.0, 600.0), widths_nm=(9.0,), floors=(0.05, 0.3))


@pytest.fixture(scope="module")
def ctx():
    return fs._Context(fs.Setting(exposure="locked", bit_depth=16))


def test_a_flat_filter_carries_no_range_information(ctx):
    """Negative control: a grey filter (the same transmittance at every wavelength) divides both
    images' channels by one constant, so no log ratio changes with path: the proxy fails at the
    shortest path. A red edge gives a finite D_max proxy."""
    flat = ctx.score("flat", fs.logistic(600.0, 9.0, 0.92, 0.92), (600.0, 9.0, 0.92, 0.92))
    assert np.isnan(flat.dmax_proxy_m) and flat.sigma_at_10m > 1e6     # slope 0 up to rounding
    dive, deep = fs.flip4_scores(ctx)
    assert 3.0 < dive.dmax_proxy_m < fs.PATH_MAX_M and np.isfinite(dive.sigma_at_10m)
    # a finer pipeline or a bigger object can only help: the proxy is monotone in both
    finer = fs._Context(fs.Setting(exposure="locked", bit_depth=16, block_px=16)).score(
        "dive", fs.logistic(575.0, 18.0, 0.3), (575.0, 18.0, 0.3, 0.92))
    assert finer.dmax_proxy_m >= dive.dmax_proxy_m and finer.sigma_at_10m < dive.sigma_at_10m


def test_search_ranks_by_the_proxy_and_writes_a_curve_that_camera_filters_reads(tmp_path):
    res = fs.search(fs.Setting(exposure="locked", bit_depth=16), **SMALL)
    best = res["best"]
    assert len(res["scores"]) == 4
    key = lambda s: (s.dmax_proxy_m if np.isfinite(s.dmax_proxy_m) else -1, -s.sigma_at_10m)  # noqa: E731
    assert key(best) == max(key(s) for s in res["scores"])
    path = fs.write_filter_csv(tmp_path / "best.csv", best, res["setting"])
    assert path.read_text().startswith("# citation:")
    from colorshift.sim.camera.filters import lens_filter

    flt = lens_filter(str(path))
    assert np.allclose(flt.transmittance, fs.logistic(best.midpoint_nm, best.width_nm, best.floor),
                       atol=1e-6)
    # through the scene key camera.filters (a sweep case's filter): the pair is made with it
    from colorshift.validation import sweeps as sw
    from colorshift.validation.sweeps.runners import runner_for

    spec = sw.parse_spec({"fast": True, "grid": {"filter": ["flip4-dive", str(path)]},
                          "case": {"width": 16, "height": 9}})
    cases = sw.expand(spec)
    assert cases[1].scene["camera"]["filters"] == [str(path)]
    data = [runner_for(spec).run(c, realisations=1) for c in cases]
    assert data[1].meta["filters"][0] == "best"
    assert not np.array_equal(data[0].linear_filtered, data[1].linear_filtered)
    assert np.array_equal(data[0].linear_unfiltered, data[1].linear_unfiltered)
    # and the exact prior reads the curve back from the path the resolved scene kept
    from colorshift.validation.priors import prior_from_meta

    assert np.allclose(prior_from_meta(data[1].meta).transmittance[1], flt.transmittance)


def test_bad_settings_are_refused():
    with pytest.raises(InputError, match="exposure"):
        fs.Setting(exposure="manual")
    with pytest.raises(InputError, match="bit depth"):
        fs.Setting(bit_depth=9)
    with pytest.raises(InputError, match="empty"):
        fs.search(fs.Setting(), midpoints_nm=())


def test_cli(run_cli, tmp_path):
    out_csv = tmp_path / "f.csv"
    code, out, err = run_cli("filter-search", "--exposure", "locked", "--bit-depth", "16",
                             "--midpoints", "580", "--widths", "9", "--floors", "0.1",
                             "--out", str(out_csv), "--format", "json")
    assert code == 0, err
    doc = json.loads(out)
    assert [r["name"] for r in doc["filters"]][:2] == ["flip4-dive", "flip4-deep"]
    assert doc["filters"][2]["midpoint_nm"] == 580.0 and out_csv.exists()
    code, _, err = run_cli("filter-search", "--floors", "abc")
    assert code == 2 and err.startswith("colorshift: error: --floors") and "Traceback" not in err
    code, out, _ = run_cli("filter-search", "--help")
    assert code == 0 and "--threshold" in out
