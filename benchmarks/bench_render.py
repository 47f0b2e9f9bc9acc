"""Renderer benchmark: beer-lambert against volpathmis at equal wall time, and a 1080p pair.

    python -m benchmarks.bench_render [--quick] [--out DIR]

1. Efficiency, on the thesis scene 8.3 m / 2.0 m (Jerlov I) at 160 x 90 pixels:
   * a converged reference for each integrator (beer-lambert 4096 spp; volpathmis 8192 spp,
     which is itself noisy: its variance, estimated from two halves, is subtracted from the
     measured errors so the reference's noise is not charged to the renders);
   * beer-lambert at 128 spp (about a second), timed; volpathmis at the spp that takes the
     same time (calibrated on its own timing, then checked);
   * MSE of each against its own reference (noise), relative to the mean squared signal,
     averaged over the 9 channels (3 images x RGB), over K repeats with different seeds.
   The ratio MSE(volpathmis) / MSE(beer-lambert) at equal time is the figure (goal >= 50).
   Also reported: the difference of the two converged references per image and channel,
   the multiple scattering that beer-lambert leaves out.
2. The wall time of one 1920 x 1080 pair with ground truth (beer-lambert, 16 spp, all three
   images and every ground-truth channel, files not written), median of 3 (goal <= 30 s).

3. The full-transport benchmarks of :mod:`benchmarks.bench_transport` (converged agreement with
   volpathmis per region and water type, efficiency against volpathmis in I and 3C, the share of
   multiply scattered light, a 1920 x 1080 pair against beer-lambert in the same run);
   ``--skip-transport`` leaves them out, ``--transport-only`` runs only them.

Prints a table and writes bench_render.json to --out. Minutes of CPU; never part of the tests.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

import numpy as np

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "thesis" / "depth-8.3m_range-2.0m.toml"


def _resolved(width, height, extra=()):
    from colorshift.sim.scene.resolve import resolve
    from colorshift.sim.scene.spec import load_scene

    return resolve(load_scene(SCENE, [f"camera.width={width}", f"camera.height={height}", *extra]))


def _stack(result):
    return np.stack([result.linear[n] for n in result.resolved.responses.image_names], axis=0).astype(np.float64)


_RENDERERS: dict = {}


def _render(resolved, integrator, spp, seed):
    """Render with a scene built once per (scene, integrator); returns (images, render seconds)."""
    from colorshift.sim.render.render import Renderer

    key = (id(resolved), integrator)
    if key not in _RENDERERS:
        _RENDERERS[key] = Renderer(resolved, integrator=integrator)
    res = _RENDERERS[key].render(spp=spp, seed=seed, progress=False)
    return _stack(res), res.timings_s["render_s"]


def _relative_mse(img, ref, ref_var):
    # Per channel: mean over pixels of (img - ref)^2 minus the reference's own variance,
    # divided by the mean squared signal.
    err = ((img - ref) ** 2 - ref_var).mean(axis=(1, 2))       # (images, 3)
    return float(np.mean(err / (ref ** 2).mean(axis=(1, 2))))


def efficiency(*, width=160, height=90, repeats=4, ref_spp=(4096, 8192), spp_bl=128, log=print,
               cache_dir=None):
    r = _resolved(width, height)
    out = {"width": width, "height": height, "scene": str(SCENE.name)}
    refs = {}
    for integ, spp in zip(("beer-lambert", "volpathmis"), ref_spp):
        cached = None if cache_dir is None else Path(cache_dir) / f"reference_{integ}_{width}x{height}_{spp}.npz"
        if cached is not None and cached.exists():
            z = np.load(cached)
            refs[integ] = (z["mean"], z["var"])
            log(f"reference {integ}: {spp} spp from {cached}")
            continue
        a, ta = _render(r, integ, spp // 2, 9001)
        b, tb = _render(r, integ, spp // 2, 9002)
        refs[integ] = ((a + b) / 2, (a - b) ** 2 / 4)  # mean and variance of the mean
        log(f"reference {integ}: {spp} spp in {ta + tb:.1f} s")
        if cached is not None:
            cached.parent.mkdir(parents=True, exist_ok=True)
            np.savez_compressed(cached, mean=refs[integ][0], var=refs[integ][1])
    # Warm the kernels (JIT compilation is not what we time).
    _render(r, "beer-lambert", spp_bl, 1)
    _render(r, "volpathmis", 16, 1)
    t_bl = statistics.median(_render(r, "beer-lambert", spp_bl, 10 + k)[1] for k in range(3))
    # Equal time: volpathmis's cost per sample from a longer run (fixed overheads amortised),
    # then refined once on the spp it gives.
    t_vp64 = statistics.median(_render(r, "volpathmis", 64, 20 + k)[1] for k in range(2))
    spp_vp = max(1, int(round(64 * t_bl / t_vp64)))
    t_try = _render(r, "volpathmis", spp_vp, 30)[1]
    spp_vp = max(1, int(round(spp_vp * t_bl / t_try)))
    mse = {"beer-lambert": [], "volpathmis": []}
    times = {"beer-lambert": [], "volpathmis": []}
    for k in range(repeats):
        for integ, spp in (("beer-lambert", spp_bl), ("volpathmis", spp_vp)):
            img, t = _render(r, integ, spp, 100 + k)
            ref, ref_var = refs[integ]
            mse[integ].append(_relative_mse(img, ref, ref_var))
            times[integ].append(t)
    bl, vp = float(np.median(mse["beer-lambert"])), float(np.median(mse["volpathmis"]))
    eff = {k: 1.0 / (float(np.median(mse[k])) * float(np.median(times[k]))) for k in mse}
    ref_bl, ref_vp = refs["beer-lambert"][0], refs["volpathmis"][0]
    bias = ((ref_bl.mean(axis=(1, 2)) - ref_vp.mean(axis=(1, 2))) / ref_vp.mean(axis=(1, 2)))
    out.update({
        "spp_beer_lambert": spp_bl, "spp_volpathmis_equal_time": spp_vp,
        "time_s_beer_lambert": float(np.median(times["beer-lambert"])),
        "time_s_volpathmis": float(np.median(times["volpathmis"])),
        "relative_mse_beer_lambert": bl, "relative_mse_volpathmis": vp,
        "mse_ratio_volpathmis_over_beer_lambert": vp / bl if bl > 0 else float("inf"),
        "efficiency_ratio_beer_lambert_over_volpathmis": eff["beer-lambert"] / eff["volpathmis"],
        "converged_beer_lambert_minus_volpathmis_relative": bias.round(4).tolist(),
        "images": list(r.responses.image_names),
    })
    return out


def full_hd_pair(*, spp=16, repeats=3, log=print):
    from colorshift.sim.render.output import process
    from colorshift.sim.render.render import render

    r = _resolved(1920, 1080)
    render(r, spp=1, progress=False)  # compile the kernels once
    times = []
    for k in range(repeats):
        t0 = time.perf_counter()
        res = render(r, spp=spp, seed=k, progress=False)
        process(res)  # the ISP for every image: the pair as a user gets it
        times.append(time.perf_counter() - t0)
        log(f"1920x1080 at {spp} spp: {times[-1]:.1f} s")
    return {"spp": spp, "times_s": times, "median_s": float(statistics.median(times)), "goal_s": 30.0}


def python_reference_ms() -> float:
    """A fixed CPU workload timed beside the renders, so that figures from two runs (or two hosts
    of the same machine kind, whose speed varies) can be told apart from a change in the code:
    best of 5 of ``sum(range(10**6))`` (one core, pure Python), in ms."""
    import timeit

    return round(min(timeit.repeat("sum(range(10**6))", number=1, repeat=5)) * 1e3, 2)


def _cpu_model() -> str:
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        lines = []
    return next((ln.split(":", 1)[1].strip() for ln in lines if ln.startswith("model name")), platform.processor())


def main(argv=None):
    from colorshift.sim.render.output import host_facts

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller references and fewer repeats (a smoke run)")
    ap.add_argument("--out", default="out/bench", help="folder for bench_render.json")
    ap.add_argument("--skip-transport", action="store_true", help="leave out the full-transport benchmarks")
    ap.add_argument("--transport-only", action="store_true", help="run only the full-transport benchmarks")
    args = ap.parse_args(argv)
    python_ms_before = python_reference_ms()
    transport = None
    if not args.skip_transport:
        from benchmarks import bench_transport

        print("full-transport:")
        transport = bench_transport.run(quick=args.quick)
    if args.transport_only:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        result = {"full_transport": transport, "host": {"cpu": _cpu_model(), "python_sum_range_1e6_ms": {
            "before": python_ms_before, "after": python_reference_ms()}}}
        (out / "bench_render.json").write_text(json.dumps(result, indent=2))
        return result
    if args.quick:
        eff = efficiency(width=64, height=36, repeats=2, ref_spp=(512, 1024), spp_bl=32, cache_dir=args.out)
        hd = full_hd_pair(spp=4, repeats=1)
    else:
        eff = efficiency(cache_dir=args.out)
        hd = full_hd_pair()
    host = {**host_facts(), "cpu": _cpu_model(),
            "python_sum_range_1e6_ms": {"before": python_ms_before, "after": python_reference_ms()}}
    result = {"efficiency": eff, "full_hd_pair": hd, "host": host, "full_transport": transport}
    print()
    print(f"equal-time MSE (relative), {eff['width']}x{eff['height']}, thesis 8.3 m / 2.0 m, Jerlov I:")
    print(f"  beer-lambert {eff['spp_beer_lambert']:>5} spp  {eff['time_s_beer_lambert']:6.2f} s  "
          f"MSE {eff['relative_mse_beer_lambert']:.3e}")
    print(f"  volpathmis   {eff['spp_volpathmis_equal_time']:>5} spp  {eff['time_s_volpathmis']:6.2f} s  "
          f"MSE {eff['relative_mse_volpathmis']:.3e}")
    print(f"  ratio volpathmis / beer-lambert: {eff['mse_ratio_volpathmis_over_beer_lambert']:.1f} (goal >= 50); "
          f"efficiency 1/(MSE t) ratio {eff['efficiency_ratio_beer_lambert_over_volpathmis']:.1f}")
    print(f"  converged beer-lambert vs volpathmis (relative, per image R,G,B): "
          f"{eff['converged_beer_lambert_minus_volpathmis_relative']}")
    print(f"1920x1080 pair with ground truth, beer-lambert {hd['spp']} spp: median {hd['median_s']:.1f} s (goal <= 30 s)")
    ref = host["python_sum_range_1e6_ms"]
    print(f"host: {host['cpu']}; sum(range(10**6)) {ref['before']:.1f} ms before, {ref['after']:.1f} ms after "
          f"(compare runs only on like hosts)")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_render.json").write_text(json.dumps(result, indent=2))
    return result


if __name__ == "__main__":
    main()
