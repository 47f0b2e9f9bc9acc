"""Speed of the estimators on a 1920 x 1080 8-bit pair, on one core.

    python -m validation.bench_estimators [--repeats N] [--json PATH]

The need (thesis, chapter II): an AUV at 1.5 m/s must sense, interpret and correct within a
fraction of a second; a 60 frame/s video stream leaves 16.7 ms a frame. Targets: ``thesis`` and
``beer-lambert`` each <= 16 ms per 1920 x 1080 pair, >= 100x faster than a literal per-pixel
loop port, and within 2x of a memory-bandwidth floor measured in the same run.

What is timed (medians of ``--repeats`` calls after one warm-up call, ``time.perf_counter``):

* ``estimator.estimate(method, U, F, meta=meta)`` as a caller would run it: fresh output
  arrays every call (their page faults included), and with ``out=`` buffers reused from frame
  to frame, as a video loop would.
* The floor: one pass that reads both inputs and writes every output the method returns
  (``np.copyto`` / ``np.subtract`` of the input planes into the output arrays, cast to their
  dtypes), fresh and reused. It is what any implementation must at least do in numpy.
* The literal loop ports (below, in pure Python: per pixel and channel, as the MATLAB appendix
  reads and as a naive port of beer-lambert would be written), timed on a 96 x 54 crop and
  scaled by the pixel count (they take minutes at full size).
* beer-lambert's set-up, once per camera/filter/water/sun (spectral tables, path model) and once
  per exposure setting (the 8-bit look-up tables), reported apart: a video stream pays it once.

The pair: the thesis's first case (camera 8.3 m deep, a wall 2 m away, turned 25 deg) from the
analytic model at 480 x 270, the linear images upsampled 4x (bicubic) and then put through the
ISP at full size (auto exposure, shot and read noise, 8-bit sRGB, JPEG 90), so the noise and
the code statistics are those of a full-size frame. A second thesis case has 1 % of the
filtered red codes at 0 (dark red-absorbing patches), which takes the appendix's replacement
path.

The process pins itself to one CPU (``os.sched_setaffinity``) and sets OMP/OpenBLAS/MKL to
one thread before numpy is imported.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import bisect  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

WIDTH, HEIGHT = 1920, 1080
CROP = (54, 96)
FRAME_MS = 16.0


def pin_one_core() -> str:
    try:
        cpu = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpu})
        return f"pinned to CPU {cpu}"
    except (AttributeError, OSError) as exc:   # not Linux
        return f"not pinned ({exc})"


def make_pair(seed: int = 0):
    """(unfiltered, filtered, meta) at 1920 x 1080: see the module docstring."""
    from PIL import Image

    from estimator.synthetic import plane_pair
    from sim.camera.isp import ISPSettings, process_pair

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
    meta = dict(small.meta)
    meta["camera"] = dict(meta["camera"], width=WIDTH, height=HEIGHT)
    meta["isp"] = isp.describe()
    meta["images"] = {"unfiltered": pu.meta(), "filtered": pf[names[1]].meta()}
    return pu.pixels, pf[names[1]].pixels, meta


def timeit(fn, repeats: int) -> dict:
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    t = np.array(times) * 1e3
    return {"median_ms": float(np.median(t)), "min_ms": float(t.min()), "max_ms": float(t.max())}


# ---------------------------------------------------------------------------------------------
# Floors: one pass reading both inputs, writing every output once


def floor_thesis(u, f, out=None):
    h, w = u.shape[:2]
    o = out or {k: np.empty((h, w)) for k in ("red", "green", "blue", "rgb")}
    for k, key in enumerate(("red", "green", "blue")):
        np.copyto(o[key], f[..., k])
    np.copyto(o["rgb"], u[..., 0])
    d = out["difference"] if out else None
    return np.subtract(f, u, out=d, dtype=np.int16)


def floor_beer_lambert(u, f, out=None):
    h, w = u.shape[:2]
    keys = ("path_m", "path_sigma_m", "path_red_m", "path_green_m", "path_blue_m")
    o = out or {k: np.empty((h, w)) for k in keys}
    valid = out["valid"] if out else np.empty((h, w), bool)
    for k in range(3):
        np.copyto(o[keys[2 + k]], f[..., k])
    np.copyto(o["path_m"], u[..., 0])
    np.copyto(o["path_sigma_m"], u[..., 1])
    np.greater(u[..., 2], f[..., 2], out=valid)
    return o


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


def run(repeats: int = 15) -> dict:
    import estimator
    from estimator import beer_lambert as bl

    pinned = pin_one_core()
    t0 = time.perf_counter()
    u, f, meta = make_pair()
    t_pair = time.perf_counter() - t0
    h, w = u.shape[:2]
    rows = {}

    # thesis
    rows["thesis"] = timeit(lambda: estimator.estimate("thesis", u, f), repeats)
    t_out = {k: np.empty((h, w)) for k in ("red", "green", "blue", "rgb")}
    t_out["difference"] = np.empty((h, w, 3), np.int16)
    rows["thesis, out= buffers"] = timeit(lambda: estimator.estimate("thesis", u, f, out=t_out),
                                          repeats)
    fz = f.copy()
    rng = np.random.default_rng(1)
    fz[..., 0][rng.random((h, w)) < 0.01] = 0
    rows["thesis, 1 % zeros"] = timeit(lambda: estimator.estimate("thesis", u, fz), repeats)
    rows["floor (thesis outputs)"] = timeit(lambda: floor_thesis(u, f), repeats)
    rows["floor (thesis outputs), reused"] = timeit(lambda: floor_thesis(u, f, t_out), repeats)

    # beer-lambert: set-up costs first, measured cold
    from estimator import attenuation as att
    att._TABLE_CACHE.clear()
    bl._MODEL_CACHE.clear()
    bl._LUT_CACHE.clear()
    t0 = time.perf_counter()
    s = bl.setup(u, meta=meta)
    t_setup = time.perf_counter() - t0
    t0 = time.perf_counter()
    estimator.estimate("beer-lambert", u, f, meta=meta)
    t_first = time.perf_counter() - t0
    rows["beer-lambert"] = timeit(lambda: estimator.estimate("beer-lambert", u, f, meta=meta),
                                  repeats)
    b_out = {k: np.empty((h, w)) for k in bl.MAP_KEYS}
    b_out["valid"] = np.empty((h, w), bool)
    rows["beer-lambert, out= buffers"] = timeit(
        lambda: estimator.estimate("beer-lambert", u, f, meta=meta, out=b_out), repeats)
    rows["floor (beer-lambert outputs)"] = timeit(lambda: floor_beer_lambert(u, f), repeats)
    rows["floor (beer-lambert outputs), reused"] = timeit(lambda: floor_beer_lambert(u, f, b_out),
                                                          repeats)

    # literal loops on a crop, scaled
    ch, cw = CROP
    scale = (h * w) / (ch * cw)
    uc, fc = u[:ch, :cw].copy(), f[:ch, :cw].copy()
    t0 = time.perf_counter()
    ref = thesis_loop(uc, fc)
    t_loop_thesis = (time.perf_counter() - t0) * scale * 1e3
    got = estimator.estimate("thesis", uc, fc)
    assert np.allclose(ref[0], got.maps["red"], equal_nan=True, rtol=1e-12)   # same numbers
    pilot = bl.pilot_path(uc, fc, s, min_snr=3.0)     # what the vectorised call uses on the crop
    t0 = time.perf_counter()
    ref_bl = beer_lambert_loop(uc, fc, s, pilot_m=pilot)
    t_loop_bl = (time.perf_counter() - t0) * scale * 1e3
    got_bl = estimator.estimate("beer-lambert", uc, fc, meta=meta)
    agree = np.nanmax(np.abs(ref_bl - got_bl.maps["path_m"]))
    rows["thesis, literal loop (scaled)"] = {"median_ms": t_loop_thesis}
    rows["beer-lambert, literal loop (scaled)"] = {"median_ms": t_loop_bl}

    return {"rows": rows, "pinned": pinned, "shape": [h, w], "pair_seconds": t_pair,
            "beer_lambert_setup_ms": t_setup * 1e3, "beer_lambert_first_call_ms": t_first * 1e3,
            "loop_crop": list(CROP), "loop_scale": scale, "loop_beer_lambert_max_diff_m": agree,
            "numpy": np.__version__, "python": sys.version.split()[0]}


def report(res: dict) -> str:
    r = res["rows"]
    lines = [f"estimator speed, {res['shape'][1]}x{res['shape'][0]} uint8 pair, "
             f"{res['pinned']}, numpy {res['numpy']}, python {res['python']}",
             f"{'case':40s} {'median ms':>10s} {'min ms':>8s}  {'<=16 ms':>7s} "
             f"{'x floor':>8s} {'x faster than loop':>19s}"]
    pairs = {"thesis": ("floor (thesis outputs)", "thesis, literal loop (scaled)"),
             "thesis, 1 % zeros": ("floor (thesis outputs)", "thesis, literal loop (scaled)"),
             "thesis, out= buffers": ("floor (thesis outputs), reused",
                                      "thesis, literal loop (scaled)"),
             "beer-lambert": ("floor (beer-lambert outputs)", "beer-lambert, literal loop (scaled)"),
             "beer-lambert, out= buffers": ("floor (beer-lambert outputs), reused",
                                            "beer-lambert, literal loop (scaled)")}
    for name, row in r.items():
        med = row["median_ms"]
        mn = f"{row['min_ms']:8.2f}" if "min_ms" in row else " " * 8
        if name in pairs:
            fl, loop = pairs[name]
            ok = "yes" if med <= FRAME_MS else "no"
            extra = (f"  {ok:>7s} {med / r[fl]['median_ms']:8.2f} "
                     f"{r[loop]['median_ms'] / med:19.0f}")
        else:
            extra = ""
        lines.append(f"{name:40s} {med:10.2f} {mn}{extra}")
    lines.append(f"beer-lambert set-up (spectral tables + path model, once per optics): "
                 f"{res['beer_lambert_setup_ms']:.0f} ms; first call (adds the 8-bit tables, "
                 f"once per exposure): {res['beer_lambert_first_call_ms']:.0f} ms")
    lines.append(f"literal loops timed on a {res['loop_crop'][1]}x{res['loop_crop'][0]} crop and "
                 f"scaled x{res['loop_scale']:.0f}; the beer-lambert loop agrees with the "
                 f"vectorised code to {res['loop_beer_lambert_max_diff_m']:.2g} m")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=15, help="timed calls per case (default 15)")
    ap.add_argument("--json", default=None, help="also write the figures to this JSON file")
    args = ap.parse_args(argv)
    res = run(repeats=max(1, args.repeats))
    print(report(res))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
