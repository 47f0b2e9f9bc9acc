"""Speed of the estimators on a 1920 x 1080 8-bit pair, on one core.

    python -m benchmarks.bench_estimators [--repeats N] [--json PATH] [--cpu N]

The need (thesis, chapter II): an AUV at 1.5 m/s must sense, interpret and correct within a
fraction of a second; a 60 frame/s video stream leaves 16.7 ms a frame. Targets: ``thesis`` and
``beer-lambert`` each <= 16 ms per 1920 x 1080 pair, >= 100x faster than a literal per-pixel
loop port, and within 2x of a memory-bandwidth floor measured in the same run.

(One file of ~600 lines on purpose: every figure is measured in one process, on one pair, round
after round, so that the ratios compare; the loop ports it times against live here too.)

What is timed (medians of ``--repeats`` calls after one warm-up call, ``time.perf_counter``;
minor page faults per call from ``getrusage``; all cases in turn, round after round, so that
interference from other processes spreads over them alike):

* ``colorshift.estimator.estimate(method, U, F, prior=prior)`` as a caller would run it (the
  exact prior built once from the pair's meta, :func:`colorshift.validation.priors.prior_from_meta`), two ways:
  ``fresh``: new output arrays every call, whose pages the OS must fault in and zero (the
  allocator is set so that this holds for every call, see :func:`fix_allocator`; the faults
  are reported), and ``reused``: every output in ``out=`` buffers reused from frame to frame,
  as a video loop would. Each with the compiled kernels (:mod:`colorshift.estimator._kernels`, the
  default) and with the pure-numpy path (``COLORSHIFT_JIT=0``, what runs without numba).
* The floors, fresh and reused: one pass that reads both inputs and writes every output the
  method returns (same arrays, same dtypes), doing no arithmetic beyond a cast. ``compiled``:
  one fused loop (numba, like the kernels); ``numpy``: ``np.copyto`` / ``np.subtract`` of the
  input planes into the outputs. The ratio ``x floor`` is to the faster of the two in the
  same mode (the stricter test).
* What fresh outputs cost by themselves: allocating the method's output arrays and filling
  each once (``ndarray.fill``), reading no input; laid out as the estimators allocate them
  (one block: :func:`colorshift.estimator._kernels.new_arrays`), and, for comparison, as separate
  arrays. The fresh floors allocate as the estimators do.
* The literal loop ports (below, in pure Python: per pixel and channel, as the MATLAB appendix
  reads and as a naive port of beer-lambert would be written), timed on a 96 x 54 crop and
  scaled by the pixel count (they take minutes at full size): the best of 3 runs with the
  garbage collector off, the loops' best case.
* One-off costs, reported apart (a video stream pays them once): the kernels' JIT compilation
  (first call on a 2 x 2 pair with an empty numba cache; later processes load the compiled
  code from the on-disk cache), and beer-lambert's set-up, once per camera/filter/water/sun
  (spectral tables, path model) and once per exposure setting (the 8-bit look-up tables).

The pair: the thesis's first case (camera 8.3 m deep, a wall 2 m away, turned 25 deg) from the
analytic model at 480 x 270, the linear images upsampled 4x (bicubic) and then put through the
ISP at full size (auto exposure, shot and read noise, 8-bit sRGB, JPEG 90), so the noise and
the code statistics are those of a full-size frame. A second thesis case has 1 % of the
filtered red codes at 0 (dark red-absorbing patches), which takes the appendix's replacement
path.

The process pins itself to one CPU (``os.sched_setaffinity``: the least busy one over a short
sample, or ``--cpu``) and sets OMP/OpenBLAS/MKL/numba to one thread before numpy is imported;
the load average is printed before and after.
"""

from __future__ import annotations

import os
import tempfile

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
             "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import bisect  # noqa: E402
import gc  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import resource  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

WIDTH, HEIGHT = 1920, 1080
CROP = (54, 96)
FRAME_MS = 16.0


def fix_allocator() -> str:
    """Make 'fresh' outputs cost the same in every case: glibc's malloc serves large blocks
    with mmap and, by default, raises that threshold after the first free, after which some
    calls get recycled pages and others fresh ones, depending on the order of earlier
    allocations. Setting the threshold (128 KiB, glibc's initial value) fixes it: every new
    output array is fresh memory whose pages the OS must fault in and zero, for the estimators
    and the floors alike. A process that keeps glibc's default may see fresh calls nearly as
    fast as reused ones, or not."""
    try:
        import ctypes
        libc = ctypes.CDLL("libc.so.6")
        m_mmap_threshold = -3
        if libc.mallopt(m_mmap_threshold, 128 * 1024) == 1:
            return "glibc mmap threshold fixed at 128 KiB (every fresh output array is new pages)"
        return "glibc mallopt refused: fresh-output figures depend on the allocator's history"
    except (OSError, AttributeError) as exc:
        return f"allocator not fixed ({exc}): fresh-output figures depend on its history"


def _cpu_busy(sample_s: float = 0.3) -> dict:
    """Fraction of time each CPU was busy over ``sample_s`` (from /proc/stat)."""
    def read():
        out = {}
        with open("/proc/stat") as fh:
            for line in fh:
                name, *vals = line.split()
                if name.startswith("cpu") and name != "cpu":
                    v = [int(x) for x in vals]
                    out[int(name[3:])] = (sum(v), v[3] + v[4])       # total, idle + iowait
        return out
    a = read()
    time.sleep(sample_s)
    b = read()
    return {c: 1.0 - (b[c][1] - a[c][1]) / max(1, b[c][0] - a[c][0]) for c in a if c in b}


def pin_one_core(cpu: int | None = None) -> str:
    """Pin this process to one CPU: ``cpu``, else the least busy allowed one right now."""
    try:
        allowed = sorted(os.sched_getaffinity(0))
        if cpu is None:
            try:
                busy = _cpu_busy()
                cpu = min(allowed, key=lambda c: busy.get(c, 1.0))
                why = f" (least busy of {allowed}: " + ", ".join(
                    f"CPU {c} {100 * busy.get(c, 0):.0f} %" for c in allowed) + ")"
            except OSError:
                cpu, why = allowed[0], ""
        else:
            why = " (--cpu)"
        os.sched_setaffinity(0, {cpu})
        return f"pinned to CPU {cpu}{why}"
    except (AttributeError, OSError) as exc:   # not Linux
        return f"not pinned ({exc})"


def make_pair(seed: int = 0):
    """(unfiltered, filtered, meta) at 1920 x 1080: see the module docstring."""
    from PIL import Image

    from colorshift import pinhole
    from colorshift.metadata import PairMetadata
    from colorshift.validation.cases.synthetic import plane_pair
    from colorshift.sim.camera.isp import ISPSettings, process_pair

    small = plane_pair(camera_depth_m=8.3, distance_m=2.0, yaw_deg=25.0, width=WIDTH // 4,
                       height=HEIGHT // 4, fov_deg=70.0, water=("IB", 27.55, 34.6))
    names = list(small.linear)

    def up(img):
        chans = [np.asarray(Image.fromarray(img[..., k].astype(np.float32), "F")
                            .resize((WIDTH, HEIGHT), Image.BICUBIC)) for k in range(3)]
        return np.clip(np.stack(chans, axis=2).astype(np.float64), 0.0, None)

    lin = {n: up(small.linear[n]) for n in names}
    isp = ISPSettings(exposure="auto", noise=True, bit_depth=8, jpeg_quality=90)
    pu, pf = process_pair(lin[names[0]], {names[1]: lin[names[1]]}, isp, seed=seed)
    meta = dict(small.meta)   # the small pair's, scaled up: same fov, so K follows the new size
    cam = meta["camera"]
    meta["camera"] = dict(cam, width=WIDTH, height=HEIGHT, K=pinhole.intrinsics(
        width=WIDTH, height=HEIGHT, fov_deg=cam["fov_deg"], fov_axis=cam["fov_axis"]).tolist())
    meta["isp"] = {**isp.describe(), "seed": seed}
    meta["images"] = {"unfiltered": pu.meta(), "filtered": pf[names[1]].meta()}
    meta = PairMetadata.from_json(meta, source="bench_estimators.make_pair").to_json()   # the schema's checks
    return pu.pixels, pf[names[1]].pixels, meta


def timeit_round_robin(cases: dict, repeats: int) -> dict:
    """Each case called once to warm up, then ``repeats`` rounds in which every case is
    called once in turn: a burst of interference from other processes lands on all cases
    alike instead of on whichever was being timed."""
    for fn in cases.values():
        fn()
    times = {name: [] for name in cases}
    faults = dict.fromkeys(cases, 0)
    for _ in range(repeats):
        for name, fn in cases.items():
            f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
            faults[name] += resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0
    out = {}
    for name, t in times.items():
        t = np.array(t) * 1e3
        out[name] = {"median_ms": float(np.median(t)), "min_ms": float(t.min()),
                     "max_ms": float(t.max()), "page_faults_per_call": faults[name] / repeats}
    return out


# ---------------------------------------------------------------------------------------------
# Floors: one pass reading both inputs, writing every output once

THESIS_KEYS = ("red", "green", "blue", "rgb")
BL_KEYS = ("path_m", "path_sigma_m", "path_red_m", "path_green_m", "path_blue_m")


def thesis_buffers(h, w) -> dict:
    """Separate arrays, as a frame loop would allocate its ``out=`` buffers once."""
    out = {k: np.empty((h, w)) for k in THESIS_KEYS}
    out["difference"] = np.empty((h, w, 3), np.int16)
    out["valid"] = np.empty((h, w), bool)
    return out


def bl_buffers(h, w) -> dict:
    out = {k: np.empty((h, w)) for k in BL_KEYS}
    out["valid"] = np.empty((h, w), bool)
    return out


def fresh_thesis_buffers(h, w) -> dict:
    """New outputs laid out as ``thesis`` allocates them (the maps and the difference image in
    one block, the mask apart), so that the fresh floors pay the same page faults."""
    from colorshift.estimator._kernels import new_arrays

    arrays = new_arrays([((h, w), np.float64)] * 4 + [((h, w, 3), np.int16)])
    out = dict(zip(THESIS_KEYS + ("difference",), arrays))
    out["valid"] = np.empty((h, w), bool)
    return out


def fresh_bl_buffers(h, w) -> dict:
    """New outputs laid out as ``beer-lambert`` allocates them (one block)."""
    from colorshift.estimator._kernels import new_arrays

    arrays = new_arrays([((h, w), np.float64)] * 5 + [((h, w), np.bool_)])
    return dict(zip(BL_KEYS + ("valid",), arrays))


def floor_thesis(u, f, out=None):
    """numpy: the four float64 maps from input planes, the int16 difference, the bool mask."""
    h, w = u.shape[:2]
    o = out or fresh_thesis_buffers(h, w)
    for k, key in enumerate(("red", "green", "blue")):
        np.copyto(o[key], f[..., k])
    np.copyto(o["rgb"], u[..., 0])
    np.subtract(f, u, out=o["difference"], dtype=np.int16)
    np.greater(u[..., 1], f[..., 1], out=o["valid"])
    return o


def floor_beer_lambert(u, f, out=None):
    """numpy: the five float64 maps and the bool mask from input planes."""
    h, w = u.shape[:2]
    o = out or fresh_bl_buffers(h, w)
    for k in range(3):
        np.copyto(o[BL_KEYS[2 + k]], f[..., k])
    np.copyto(o["path_m"], u[..., 0])
    np.copyto(o["path_sigma_m"], u[..., 1])
    np.greater(u[..., 2], f[..., 2], out=o["valid"])
    return o


def compiled_floors():
    """The same passes as one fused compiled loop each (numba, as the estimator's kernels), or
    None without numba. Flat C-order arrays; no arithmetic beyond a cast."""
    try:
        import numba
    except ImportError:
        return None
    jit = numba.njit(nogil=True, boundscheck=False)

    @jit
    def thesis(u, f, red, green, blue, rgb, diff, valid):
        for p in range(red.size):
            q = 3 * p
            u0, u1, u2, f0, f1, f2 = u[q], u[q + 1], u[q + 2], f[q], f[q + 1], f[q + 2]
            red[p] = f0
            green[p] = f1
            blue[p] = f2
            rgb[p] = u0
            diff[q] = np.int16(f0) - np.int16(u0)
            diff[q + 1] = np.int16(f1) - np.int16(u1)
            diff[q + 2] = np.int16(f2) - np.int16(u2)
            valid[p] = u1 > f1

    @jit
    def beer_lambert(u, f, p0, p1, p2, path, sigma, valid):
        for p in range(path.size):
            q = 3 * p
            p0[p] = f[q]
            p1[p] = f[q + 1]
            p2[p] = f[q + 2]
            path[p] = u[q]
            sigma[p] = u[q + 1]
            valid[p] = u[q + 2] > f[q + 2]

    def run_thesis(u, f, out=None):
        h, w = u.shape[:2]
        o = out or fresh_thesis_buffers(h, w)
        thesis(u.reshape(-1), f.reshape(-1), *(o[k].reshape(-1) for k in THESIS_KEYS),
               o["difference"].reshape(-1), o["valid"].reshape(-1))
        return o

    def run_bl(u, f, out=None):
        h, w = u.shape[:2]
        o = out or fresh_bl_buffers(h, w)
        beer_lambert(u.reshape(-1), f.reshape(-1), *(o[k].reshape(-1) for k in BL_KEYS),
                     o["valid"].reshape(-1))
        return o

    return run_thesis, run_bl


# ---------------------------------------------------------------------------------------------
# Literal per-pixel ports


def thesis_loop(u, f, phi=(0.00689, 0.00689, 0.00331)):
    """The appendix line by line in Python: Shift = log(F./U)/(-phi) on all three columns, min
    and max over its finite values, +-Inf replaced in column c, RGB = R + G + B."""
    h, w = u.shape[:2]
    up = u.reshape(-1, 3).tolist()
    fp = f.reshape(-1, 3).tolist()
    maps = []
    for c, ph in enumerate(phi):
        shift = []
        for (u0, u1, u2), (f0, f1, f2) in zip(up, fp):
            row = []
            for a, b in ((f0, u0), (f1, u1), (f2, u2)):
                if b == 0:
                    row.append(math.nan if a == 0 else -math.inf)   # log(inf)/(-phi)
                elif a == 0:
                    row.append(math.inf)
                else:
                    row.append(math.log(a / b) / (-ph))
            shift.append(row)
        finite = [v for row in shift for v in row if math.isfinite(v)]
        lo, hi = min(finite), max(finite)
        col = []
        for row in shift:
            v = row[c]
            col.append(hi if v == math.inf else lo if v == -math.inf else v)
        maps.append(col)
    rgb = [a + b + c for a, b, c in zip(*maps)]
    return [np.array(m).reshape(h, w) for m in maps + [rgb]]


def beer_lambert_loop(u, f, setup, *, min_snr=3.0, pilot_m=10.0):
    """beer-lambert per pixel in Python: decode, undo white balance and exposure, noise per
    value, masks, log ratio, inversion of g_k by bisection, weights, fusion."""
    cal_u, cal_f = setup.calibration
    model = setup.model
    curves = []
    for k in range(3):
        lo, hi = model.branch[k]
        g = model.log_ratio[k, lo:hi + 1].tolist()
        p = model.path_m[lo:hi + 1].tolist()
        if g[-1] < g[0]:
            g, p = g[::-1], p[::-1]
        curves.append((g, p, abs(float(model.slope_at(k, pilot_m)))))

    def decode(code, cal, k):
        v = code / 255.0
        lin = v / 12.92 if v <= 0.04045 else ((v + 0.055) / 1.055) ** 2.4
        s = lin / cal.white_balance_gains[k]
        fw = cal.full_well_electrons
        var = (s * fw + cal.read_noise_electrons ** 2) / fw ** 2 if cal.noise else 0.0
        slope = 1 / 12.92 if v <= 0.04045 else 2.4 / 1.055 * ((v + 0.055) / 1.055) ** 1.4
        var += (slope / 255.0 / cal.white_balance_gains[k]) ** 2 / 12.0
        sat = code >= 255
        return s / cal.exposure_scale, (math.sqrt(var) / s if s > 0 else math.inf), sat

    h, w = u.shape[:2]
    out = np.full((h, w), np.nan)
    up = u.reshape(-1, 3).tolist()
    fp = f.reshape(-1, 3).tolist()
    for i, (uu, ff) in enumerate(zip(up, fp)):
        num = den = 0.0
        for k in range(3):
            lu, su, satu = decode(uu[k], cal_u, k)
            lf, sf, satf = decode(ff[k], cal_f, k)
            if satu or satf or lu <= 0 or lf <= 0 or 1 / su < min_snr or 1 / sf < min_snr:
                continue
            m = math.log(lu / lf)
            g, p, slope = curves[k]
            if not g[0] <= m <= g[-1]:
                continue
            j = min(max(bisect.bisect_left(g, m), 1), len(g) - 1)
            t = (m - g[j - 1]) / (g[j] - g[j - 1]) if g[j] != g[j - 1] else 0.0
            path = p[j - 1] + t * (p[j] - p[j - 1])
            sigma = math.hypot(su, sf) / slope
            wk = 1 / sigma ** 2
            num += wk * path
            den += wk
        if den > 0:
            out.flat[i] = num / den
    return out


# ---------------------------------------------------------------------------------------------


class _jit_off:
    """COLORSHIFT_JIT=0 inside the block: the pure-numpy paths."""

    def __enter__(self):
        self.old = os.environ.get("COLORSHIFT_JIT")
        os.environ["COLORSHIFT_JIT"] = "0"

    def __exit__(self, *exc):
        if self.old is None:
            os.environ.pop("COLORSHIFT_JIT", None)
        else:
            os.environ["COLORSHIFT_JIT"] = self.old


def run(repeats: int = 15, cpu: int | None = None) -> dict:
    import colorshift.estimator
    from colorshift.estimator import _kernels
    from colorshift.estimator import beer_lambert as bl

    load_before = os.getloadavg()
    pinned = pin_one_core(cpu)
    allocator = fix_allocator()
    t0 = time.perf_counter()
    u, f, meta = make_pair()
    t_pair = time.perf_counter() - t0
    from colorshift.validation.priors import prior_from_meta

    t0 = time.perf_counter()
    prior = prior_from_meta(meta)             # once, as a video loop would
    t_prior = time.perf_counter() - t0
    h, w = u.shape[:2]
    jit = _kernels.enabled()

    # one-off: JIT compilation (the numba cache directory is empty: see main)
    jit_ms = {}
    if jit:
        u2, f2 = np.ascontiguousarray(u[:2, :2]), np.ascontiguousarray(f[:2, :2])
        z2 = f2.copy()
        z2[0, 0, 0] = 0
        t0 = time.perf_counter()
        colorshift.estimator.estimate("thesis", u2, f2)
        jit_ms["thesis (first call, 2x2 pair)"] = (time.perf_counter() - t0) * 1e3
        t0 = time.perf_counter()
        colorshift.estimator.estimate("thesis", u2, z2)
        jit_ms["thesis replacement kernel (first pair with a zero)"] = \
            (time.perf_counter() - t0) * 1e3
        with _jit_off():                      # the spectral set-up and 8-bit tables first
            colorshift.estimator.estimate("beer-lambert", u2, f2, prior=prior)
        t0 = time.perf_counter()
        colorshift.estimator.estimate("beer-lambert", u2, f2, prior=prior)
        jit_ms["beer-lambert (first call, 2x2 pair; with packing its tables)"] = \
            (time.perf_counter() - t0) * 1e3

    # beer-lambert's set-up costs, measured cold
    from colorshift.estimator import attenuation as att
    att._TABLE_CACHE.clear()
    bl._MODEL_CACHE.clear()
    bl._SETUP_CACHE.clear()
    from colorshift.estimator import beer_lambert_passes
    beer_lambert_passes._LUT_CACHE.clear()
    t0 = time.perf_counter()
    s = bl.setup(u, prior=prior)
    t_setup = time.perf_counter() - t0
    t0 = time.perf_counter()
    colorshift.estimator.estimate("beer-lambert", u, f, prior=prior)
    t_first = time.perf_counter() - t0

    t_out, b_out = thesis_buffers(h, w), bl_buffers(h, w)
    fz = f.copy()
    rng = np.random.default_rng(1)
    fz[..., 0][rng.random((h, w)) < 0.01] = 0
    est = colorshift.estimator.estimate

    def numpy_path(fn):
        def call():
            with _jit_off():
                return fn()
        return call

    cases = {
        "thesis, fresh": lambda: est("thesis", u, f),
        "thesis, reused": lambda: est("thesis", u, f, out=t_out),
        "thesis, 1 % zeros, fresh": lambda: est("thesis", u, fz),
        "thesis, 1 % zeros, reused": lambda: est("thesis", u, fz, out=t_out),
        "thesis numpy path, fresh": numpy_path(lambda: est("thesis", u, f)),
        "thesis numpy path, reused": numpy_path(lambda: est("thesis", u, f, out=t_out)),
        "beer-lambert, fresh": lambda: est("beer-lambert", u, f, prior=prior),
        "beer-lambert, reused": lambda: est("beer-lambert", u, f, prior=prior, out=b_out),
        "beer-lambert numpy path, fresh": numpy_path(lambda: est("beer-lambert", u, f,
                                                                 prior=prior)),
        "beer-lambert numpy path, reused": numpy_path(lambda: est("beer-lambert", u, f,
                                                                  prior=prior, out=b_out)),
    }
    # the price of fresh outputs alone: allocate them and write each byte once
    for label, make in (("fresh thesis outputs: allocate + fill only", fresh_thesis_buffers),
                        ("fresh beer-lambert outputs: allocate + fill only", fresh_bl_buffers),
                        ("  the same, thesis's as separate arrays", thesis_buffers)):
        cases[label] = lambda mk=make: [a.fill(0) for a in mk(h, w).values()]
    cf = compiled_floors()
    for name, fl_np, fl_c, bufs in (("thesis", floor_thesis, cf and cf[0], t_out),
                                    ("beer-lambert", floor_beer_lambert, cf and cf[1], b_out)):
        cases[f"floor {name}, numpy, fresh"] = lambda fl=fl_np: fl(u, f)
        cases[f"floor {name}, numpy, reused"] = lambda fl=fl_np, b=bufs: fl(u, f, b)
        if fl_c is not None:
            cases[f"floor {name}, compiled, fresh"] = lambda fl=fl_c: fl(u, f)
            cases[f"floor {name}, compiled, reused"] = lambda fl=fl_c, b=bufs: fl(u, f, b)
    rows = timeit_round_robin(cases, repeats)

    # literal loops on a crop, scaled: the best of 3 runs with the garbage collector off (a
    # pure-Python loop's time depends on what else the process holds; this is its best case)
    ch, cw = CROP
    scale = (h * w) / (ch * cw)
    uc, fc = u[:ch, :cw].copy(), f[:ch, :cw].copy()
    pilot = bl.pilot_path(uc, fc, s, min_snr=3.0)     # what the vectorised call uses on the crop

    def best_of_3(fn):
        best = math.inf
        gc.collect()
        gc.disable()
        try:
            for _ in range(3):
                t0 = time.perf_counter()
                out = fn()
                best = min(best, time.perf_counter() - t0)
        finally:
            gc.enable()
        return out, best * scale * 1e3

    ref, t_loop_thesis = best_of_3(lambda: thesis_loop(uc, fc))
    got = colorshift.estimator.estimate("thesis", uc, fc)
    for a, key in zip(ref, THESIS_KEYS):   # the same numbers (math.log vs numpy's log: 1 ulp)
        assert np.allclose(a, got.maps[key], equal_nan=True, rtol=1e-12, atol=0), key
    ref_bl, t_loop_bl = best_of_3(lambda: beer_lambert_loop(uc, fc, s, pilot_m=pilot))
    got_bl = colorshift.estimator.estimate("beer-lambert", uc, fc, prior=prior)
    agree = np.nanmax(np.abs(ref_bl - got_bl.maps["path_m"]))
    rows["thesis, literal loop (scaled)"] = {"median_ms": t_loop_thesis}
    rows["beer-lambert, literal loop (scaled)"] = {"median_ms": t_loop_bl}

    return {"rows": rows, "pinned": pinned, "allocator": allocator, "shape": [h, w],
            "pair_seconds": t_pair, "prior_from_meta_ms": t_prior * 1e3,
            "jit": jit, "jit_first_call_ms": jit_ms,
            "beer_lambert_setup_ms": t_setup * 1e3, "beer_lambert_first_call_ms": t_first * 1e3,
            "loop_crop": list(CROP), "loop_scale": scale, "loop_beer_lambert_max_diff_m": agree,
            "load_average_before": list(load_before), "load_average_after": list(os.getloadavg()),
            "numpy": np.__version__, "numba": _numba_version(), "python": sys.version.split()[0]}


def _numba_version():
    try:
        import numba
        return numba.__version__
    except ImportError:
        return None


def _floor_of(rows, method, mode):
    """The faster (stricter) of the numpy and compiled floors for ``method`` in ``mode``."""
    keys = (f"floor {method}, numpy, {mode}", f"floor {method}, compiled, {mode}")
    cands = [rows[k] for k in keys if k in rows]
    return min(cands, key=lambda r: r["median_ms"])


def verdicts(res: dict) -> dict:
    """Per estimator row: median ms, x floor (same mode), x faster than the loop, targets met."""
    r = res["rows"]
    out = {}
    for name, row in r.items():
        if name.startswith(("floor", "fresh ", " ")) or "literal loop" in name:
            continue
        method = "thesis" if name.startswith("thesis") else "beer-lambert"
        mode = "reused" if name.endswith("reused") else "fresh"
        med = row["median_ms"]
        fl = _floor_of(r, method, mode)["median_ms"]
        loop = r[f"{method}, literal loop (scaled)"]["median_ms"]
        out[name] = {"median_ms": med, "x_floor": med / fl, "x_loop": loop / med,
                     "le_16_ms": med <= FRAME_MS, "within_2x_floor": med <= 2 * fl,
                     "ge_100x_loop": loop / med >= 100}
    return out


def report(res: dict) -> str:
    r = res["rows"]
    v = verdicts(res)
    la, lb = res["load_average_before"], res["load_average_after"]
    lines = [f"estimator speed, {res['shape'][1]}x{res['shape'][0]} uint8 pair, "
             f"{res['pinned']}; numpy {res['numpy']}, numba {res['numba']}, "
             f"python {res['python']}; kernels {'on' if res['jit'] else 'OFF'}",
             res["allocator"],
             f"load average (1, 5, 15 min) before {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}, "
             f"after {lb[0]:.2f} {lb[1]:.2f} {lb[2]:.2f}",
             f"{'case':42s} {'median ms':>9s} {'min ms':>7s} {'faults':>7s}  {'<=16ms':>6s} "
             f"{'x floor':>7s} {'x loop':>7s}"]
    for name, row in r.items():
        med = row["median_ms"]
        mn = f"{row['min_ms']:7.2f}" if "min_ms" in row else " " * 7
        pf = f"{row['page_faults_per_call']:7.0f}" if "page_faults_per_call" in row else " " * 7
        extra = ""
        if name in v:
            x = v[name]
            extra = (f"  {'yes' if x['le_16_ms'] else 'no':>6s} {x['x_floor']:7.2f} "
                     f"{x['x_loop']:7.0f}")
        lines.append(f"{name:42s} {med:9.2f} {mn} {pf}{extra}")
    lines.append("x floor: to the faster floor (numpy or compiled) in the same mode (fresh or "
                 "reused outputs), measured in this run; faults: minor page faults per call")
    for name, ms in res["jit_first_call_ms"].items():
        lines.append(f"JIT, once per process with an empty numba cache: {name}: {ms:.0f} ms")
    lines.append(f"beer-lambert set-up (spectral tables + path model, once per optics): "
                 f"{res['beer_lambert_setup_ms']:.0f} ms; first call (adds the 8-bit tables, "
                 f"once per exposure): {res['beer_lambert_first_call_ms']:.0f} ms")
    crop = f"{res['loop_crop'][1]}x{res['loop_crop'][0]}"
    lines.append(f"literal loops: best of 3 (GC off) on a {crop} crop, scaled "
                 f"x{res['loop_scale']:.0f}; the thesis loop agrees with the estimator to 1e-12 "
                 f"(relative), the beer-lambert loop to "
                 f"{res['loop_beer_lambert_max_diff_m']:.2g} m")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=15, help="timed calls per case (default 15)")
    ap.add_argument("--cpu", type=int, default=None, help="the CPU to pin to (default: the "
                    "least busy one)")
    ap.add_argument("--json", default=None, help="also write the figures to this JSON file")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="colorshift-numba-") as cache:
        # an empty cache: the first calls below pay (and report) the real compilation
        os.environ["NUMBA_CACHE_DIR"] = cache
        res = run(repeats=max(1, args.repeats), cpu=args.cpu)
    print(report(res))
    if args.json:
        res["verdicts"] = verdicts(res)
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
