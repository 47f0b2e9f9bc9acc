"""The compiled 8-bit kernels (colorshift.estimator._kernels) against the pure-numpy paths: the same bits.

``thesis``: every map bit for bit (NaN payloads included) and the limits and counts, with and
without zeros, across chunk boundaries, on both replacement routes; both paths also equal
the independent appendix transliteration. ``beer-lambert``: every map bit for bit (tolerance
0), the same masks and reason counts."""

import numpy as np
import pytest
from appendix_reference import appendix
from conftest import pair, thesis_water_prior

import colorshift.estimator
from colorshift.validation.priors import prior_from_meta
from colorshift.estimator import _kernels
from colorshift.estimator import thesis
from colorshift.estimator import thesis_uint8
from colorshift.errors import InputError

pytest.importorskip("numba")

THESIS_MAPS = ("red", "green", "blue", "rgb")


@pytest.fixture
def jit(monkeypatch):
    """Run a call with the kernels on (True) or off (False)."""
    def run(on, fn, *args, **kwargs):
        monkeypatch.setenv("COLORSHIFT_JIT", "1" if on else "0")
        assert _kernels.enabled() is on
        return fn(*args, **kwargs)
    return run


def _bits(a):
    return a.view(np.uint64) if a.dtype == np.float64 else a


def _same_thesis(a, b):
    for k in THESIS_MAPS:
        assert a[k].dtype == b[k].dtype == np.float64
        np.testing.assert_array_equal(_bits(a[k]), _bits(b[k]), err_msg=k)
    assert a["difference"].dtype == b["difference"].dtype == np.int16
    np.testing.assert_array_equal(a["difference"], b["difference"])
    for c in a.limits:
        np.testing.assert_array_equal(a.limits[c], b.limits[c], err_msg=c)
    assert a.replaced == b.replaced and a.zero_over_zero == b.zero_over_zero


def _codes(rng, shape, top=256, zeros=True):
    u = rng.integers(0, top, shape + (3,)).astype(np.uint8)
    f = rng.integers(0, top, shape + (3,)).astype(np.uint8)
    if not zeros:
        u[u == 0] = 1
        f[f == 0] = 1
    return u, f


def test_switch(monkeypatch):
    for off in ("0", "off", "False"):
        monkeypatch.setenv("COLORSHIFT_JIT", off)
        assert _kernels.get() is None and not _kernels.enabled()
    monkeypatch.setenv("COLORSHIFT_JIT", "1")
    assert _kernels.get() is not None
    monkeypatch.delenv("COLORSHIFT_JIT")
    assert _kernels.enabled()                     # on by default


@pytest.mark.parametrize("coefficients", ["appendix", "table3", "corrected"])
@pytest.mark.parametrize("sign", ["appendix", "equation"])
@pytest.mark.parametrize("zeros", [True, False])
def test_thesis_kernel_gives_the_numpy_paths_bits(jit, rng, coefficients, sign, zeros):
    for shape in ((1, 1), (3, 7), (23, 31), (61, 97)):        # 61 x 97 spans 3 chunks
        for top in (2, 6, 256):
            u, f = _codes(rng, shape, top, zeros)
            if top == 2 and not zeros:
                continue                                       # all ones: nothing to test
            kw = dict(coefficients=coefficients, sign=sign, prior=thesis_water_prior())
            try:
                a = jit(True, thesis.estimate, u, f, **kw)
            except InputError:
                with pytest.raises(InputError, match="no pixel has a finite ratio"):
                    jit(False, thesis.estimate, u, f, **kw)
                continue
            _same_thesis(a, jit(False, thesis.estimate, u, f, **kw))


@pytest.mark.parametrize("on", [True, False])
def test_both_thesis_paths_match_the_appendix(jit, rng, on):
    u, f = _codes(rng, (41, 67))
    u[0, :5] = 0
    f[1, :5] = 0
    u[2, :3] = f[2, :3] = 0
    for coefficients in ("appendix", "table3"):
        phi = thesis.phi_per_m(coefficients)
        ours = jit(on, thesis.estimate, u, f, coefficients=coefficients)
        ref = appendix(u, f, (phi["red"], phi["green"], phi["blue"]))
        for k in THESIS_MAPS:
            np.testing.assert_array_equal(ours[k], ref[k], err_msg=k)
        for k, c in enumerate(("red", "green", "blue")):
            assert ours.limits[c] == ref["limits"][k]
        np.testing.assert_array_equal(ours["difference"], ref["difference"])


def test_thesis_zeros_only_in_a_late_chunk(jit, rng):
    """The first pass stops at the first chunk with a zero; the second redoes every chunk
    with the extremes, which must include the chunks before it."""
    h, w = 50, 100                                   # 5000 pixels: chunks of 2048
    u, f = _codes(rng, (h, w), zeros=False)
    u[0, 0], f[0, 0] = (1, 1, 1), (255, 255, 255)    # the extreme ratios, in chunk 0
    u[0, 1], f[0, 1] = (255, 255, 255), (1, 1, 1)
    f[h - 1, w - 1, 0] = 0                           # the only zero, in the last chunk
    a = jit(True, thesis.estimate, u, f)
    _same_thesis(a, jit(False, thesis.estimate, u, f))
    assert a["red"][h - 1, w - 1] == a.limits["red"][1]      # +inf -> max_Red
    assert a.limits["red"] == (np.log(255.0 / 1.0) / -0.00689, np.log(1.0 / 255.0) / -0.00689)


def test_thesis_replacement_by_chunks_when_positions_overflow(jit, rng, monkeypatch):
    u, f = _codes(rng, (47, 89))
    ref = jit(False, thesis.estimate, u, f)
    for cap in (0, 3, 10**6):
        monkeypatch.setattr(thesis_uint8, "_NAN_POSITIONS", cap)
        _same_thesis(jit(True, thesis.estimate, u, f), ref)


def test_thesis_kernel_with_views_and_buffers(jit, rng):
    """Non-contiguous inputs (crop, channel-reversed views), a non-contiguous difference
    buffer and reused map buffers give the same bits, and the inputs stay untouched."""
    u, f = _codes(rng, (30, 40))
    big = np.zeros((34, 45, 3), np.uint8)
    big[:30, :40] = f
    ref = jit(False, thesis.estimate, u, f)
    _same_thesis(jit(True, thesis.estimate, u, big, crop=True), ref)
    ub, fb = u[..., ::-1].copy()[..., ::-1], f[..., ::-1].copy()[..., ::-1]
    assert not ub.flags.c_contiguous
    ub.setflags(write=False)
    _same_thesis(jit(True, thesis.estimate, ub, fb), ref)
    out = {k: np.full((30, 40), 7.0) for k in THESIS_MAPS}
    out["difference"] = np.zeros((30, 40, 6), np.int16)[..., ::2]
    m = jit(True, thesis.estimate, u, f, out=out)
    assert m["red"] is out["red"] and m["difference"] is out["difference"]
    _same_thesis(m, ref)
    _same_thesis(jit(True, thesis.estimate, u, f, out=out), ref)     # again, reused
    np.testing.assert_array_equal(ub, u)
    with pytest.raises(InputError, match="difference"):
        jit(True, thesis.estimate, u, f, out={"difference": np.empty((30, 40, 3), np.int32)})


def test_thesis_all_zero_over_zero_and_no_finite_ratio(jit):
    z = np.zeros((3, 4, 3), np.uint8)
    m = jit(True, thesis.estimate, z, z)
    assert np.isnan(m["red"]).all() and np.isnan(m["rgb"]).all()
    _same_thesis(m, jit(False, thesis.estimate, z, z))
    with pytest.raises(InputError, match="no pixel has a finite ratio"):
        jit(True, thesis.estimate, z, np.full((3, 4, 3), 9, np.uint8))


# --- beer-lambert ---------------------------------------------------------------------------


def _same_bl(a, b):
    assert set(a.maps) == set(b.maps)
    for k in a.maps:
        assert a.maps[k].dtype == b.maps[k].dtype == np.float64
        np.testing.assert_array_equal(_bits(a.maps[k]), _bits(b.maps[k]), err_msg=k)
    np.testing.assert_array_equal(a.valid, b.valid)
    assert a.masked == b.masked
    assert a.info == b.info and a.quantity == b.quantity


LOCKED8 = (("exposure", "locked"), ("noise", False), ("bit_depth", 8))
LOCKED8_NOISY = (("exposure", "locked"), ("noise", True), ("bit_depth", 8))


def test_beer_lambert_kernel_gives_the_numpy_paths_bits_with_masks(jit):
    p = pair(isp=LOCKED8, width=40, height=30, distance_m=3.0)
    u, f = p.unfiltered.copy(), p.filtered.copy()
    u[0, :6, 0] = 0
    f[1, :4, 0] = 255
    u[2, :3, 0] = 1
    u[3, :5, :] = 0
    for min_snr in (0.0, 5.0):
        a = jit(True, colorshift.estimator.estimate, "beer-lambert", u, f, prior=prior_from_meta(p.meta), min_snr=min_snr)
        _same_bl(a, jit(False, colorshift.estimator.estimate, "beer-lambert", u, f, prior=prior_from_meta(p.meta),
                        min_snr=min_snr))
    assert a.masked["red.zero"] == 11 and a.masked["no_usable_channel"] == 5


@pytest.mark.parametrize("channels", [("red", "green", "blue"), "red", ("green", "blue"),
                                      ("red", "blue")])
def test_beer_lambert_kernel_channels_and_relative_mode(jit, channels):
    p = pair(isp=LOCKED8_NOISY, seed=5, width=72, height=60, yaw_deg=30.0)   # 3 chunks
    blind = {k: v for k, v in p.meta.items() if k != "images"}
    for meta in (p.meta, blind):
        kw = dict(prior=prior_from_meta(meta), channels=channels)
        _same_bl(jit(True, colorshift.estimator.estimate, "beer-lambert", p.unfiltered, p.filtered, **kw),
                 jit(False, colorshift.estimator.estimate, "beer-lambert", p.unfiltered, p.filtered, **kw))


def test_beer_lambert_kernel_counts_across_chunks_and_reused_buffers(jit, rng):
    """Many masked pixels in no order (the packed counters), over several chunks; out=
    buffers reused; non-contiguous inputs."""
    from colorshift.estimator import beer_lambert as bl

    p = pair(isp=LOCKED8_NOISY, seed=7, width=96, height=70)
    u, f = p.unfiltered.copy(), p.filtered.copy()
    hit = rng.random(u.shape) < 0.3
    u[hit] = rng.choice(np.array([0, 1, 255], np.uint8), size=np.count_nonzero(hit))
    ref = jit(False, colorshift.estimator.estimate, "beer-lambert", u, f, prior=prior_from_meta(p.meta))
    assert sum(v for k, v in ref.masked.items() if "." in k) > 3000
    out = {k: np.full(u.shape[:2], 3.0) for k in bl.MAP_KEYS}
    out["valid"] = np.zeros(u.shape[:2], bool)
    for _ in range(2):
        _same_bl(jit(True, colorshift.estimator.estimate, "beer-lambert", u, f, prior=prior_from_meta(p.meta), out=out), ref)
    fv = np.ascontiguousarray(f[:, ::-1])[:, ::-1]
    _same_bl(jit(True, colorshift.estimator.estimate, "beer-lambert", u, fv, prior=prior_from_meta(p.meta)), ref)


@pytest.mark.parametrize("on", [True, False])
def test_thesis_entry_point_valid_mask_and_buffer(jit, rng, on):
    u, f = _codes(rng, (20, 30), zeros=False)
    out = {"valid": np.zeros((20, 30), bool)}
    r = jit(on, colorshift.estimator.estimate, "thesis", u, f, out=out)
    assert r.valid is out["valid"] and r.valid.all() and r.masked["zero_over_zero"] == 0
    u[3, 4] = f[3, 4] = 0                               # 0/0 in every channel
    u[5, 6, 0] = 0                                      # an infinity: replaced, still valid
    for channel in ("red", "rgb"):
        r = jit(on, colorshift.estimator.estimate, "thesis", u, f, out=out, channel=channel)
        assert r.valid is out["valid"] and r.masked["zero_over_zero"] == 1
        assert not r.valid[3, 4] and np.count_nonzero(~r.valid) == 1
    with pytest.raises(InputError, match="out\\['valid'\\]"):
        jit(on, colorshift.estimator.estimate, "thesis", u, f, out={"valid": np.zeros((20, 30))})


def test_new_outputs_are_separate_contiguous_arrays(rng):
    parts = _kernels.new_arrays([((5, 7), np.float64), ((5, 7, 3), np.int16), ((5, 7), np.bool_),
                                 ((3,), np.float64)])
    for a, (shape, dt) in zip(parts, [((5, 7), np.float64), ((5, 7, 3), np.int16),
                                      ((5, 7), np.bool_), ((3,), np.float64)]):
        assert a.shape == shape and a.dtype == dt and a.flags.c_contiguous and a.flags.writeable
        assert a.ctypes.data % 64 == 0
    for i, a in enumerate(parts):
        for b in parts[i + 1:]:
            assert not np.shares_memory(a, b)
    u, f = _codes(rng, (9, 11))
    m = thesis.estimate(u, f)
    r = colorshift.estimator.estimate("beer-lambert", *_bl_pair(), prior=prior_from_meta(
        pair(isp=LOCKED8, width=12, height=9).meta))
    for maps in ([m[k] for k in (*THESIS_MAPS, "difference")], [*r.maps.values(), r.valid]):
        for i, a in enumerate(maps):
            assert a.flags.c_contiguous and a.flags.writeable
            for b in maps[i + 1:]:
                assert not np.shares_memory(a, b)


def _bl_pair():
    p = pair(isp=LOCKED8, width=12, height=9)
    return p.unfiltered, p.filtered


def test_frames_on_threads_give_the_serial_results(rng):
    """The kernels release the GIL and keep their scratch per thread: frames estimated on
    several threads at once equal the same frames estimated one after another."""
    from concurrent.futures import ThreadPoolExecutor

    frames = [_codes(rng, (64, 96)) for _ in range(6)]
    for u, f in frames[::2]:
        u[0, :3] = 0                                  # some frames take the zero path
    serial = [thesis.estimate(u, f) for u, f in frames]
    with ThreadPoolExecutor(max_workers=3) as pool:
        threaded = list(pool.map(lambda uf: thesis.estimate(*uf), frames))
    for a, b in zip(threaded, serial):
        _same_thesis(a, b)
