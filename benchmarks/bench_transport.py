"""full-transport benchmarks (part of ``colorshift bench --only render``, see bench_render.py).

1. **Converged agreement** with ``volpathmis`` (max_depth 64, the same binned 550 nm phase
   table) on region means of the thesis scene 8.3 m / 2.0 m: object (every valid pixel that is
   not sand), sand and open water (no object), per image and channel, for pure, I, III, 3C, 9C.
   Each integrator renders 8 images with independent seeds; the standard error of a region mean
   is the spread of its 8 values, combined over both integrators; the figures are the relative
   difference (goal: within 0.5 %), its Z and each integrator's relative standard error (the
   difference is resolved to about twice the larger one).
2. **Efficiency** 1/(MSE t) against volpathmis in I and 3C: each integrator at a fixed spp,
   timed, repeated with different seeds, the two integrators' renders alternated; MSE against its own converged reference of part 1 (the
   variance of that mean of 8 seeds subtracted), relative to the mean squared signal, averaged over
   the channels (goals: >= 100 x in I, >= 30 x in 3C). A figure whose references' own variance
   is more than REFERENCE_SHARE_MAX of a raw squared error is flagged as not usable. At 40 x 24
   a full-transport render's fixed cost is most of its time, so the full run measures Jerlov I
   at 160 x 90 too (:func:`efficiency_at_size`), there also with both integrators at 64 spp:
   stratified sampling makes the MSE fall faster than 1 / spp, so the figure depends on the
   samples, and 16 against 64 spp compares full-transport at a quarter of volpathmis's.
3. **Multiple scattering** in I, III, 3C: the image fraction per channel that full-transport
   has beyond (a) the direct light and light scattered once along the camera ray
   (full-transport with max_depth = 2) and (b) ``beer-lambert`` (single scattering and one
   interreflection), 1 - mean(short) / mean(full) over the whole frame.
4. **A large pair with ground truth** (1920 x 1080 at 16 spp in the full run), full-transport
   against beer-lambert in the same run, the two integrators' renders alternated and the ratio
   taken per pair (goal: at most 1.5 x).
5. **The sun's disk with multiple importance sampling** against the point sun (next-event
   estimation only), full-transport in both: 1/(MSE t) ratio in 3C and I, MSE against the disk
   render's own converged reference (its variance subtracted), and the frame means of both
   (they must agree: the disk's 0.27 degrees do not change the diffuse light). Also
   ``python -m benchmarks.bench_transport --sun-disk``.
6. **Sampling around the sun** (``render.sun_lobe``): the scene family "sloping reef" (a sunlit
   bed in IB water), beer-lambert and full-transport with the share at 0 and at its default:
   the standard deviation of a pixel over two seeds relative to the frame mean (sensor noise
   off), its kurtosis (fireflies make it large), and the render time. Also
   ``python -m benchmarks.bench_transport --sun-lobe``.
7. **Scene variety**, what a dataset pays for samples that differ: thesis scenes whose water
   (I, IA, IB, II), sun zenith (10-60 degrees) and camera depth (3-12 m) are drawn at random, each
   resolved, built and rendered from scratch as a dataset sample is, against the same number of
   samples of one fixed scene made the same way (the baseline, measured in the same run): the
   ratio of their median seconds per sample (build and render; goal: near 1, nothing compiled for
   a new sun or water) and the kernels each sequence compiled after its first sample. Also
   ``python -m benchmarks.bench_transport --scene-variety``.
"""

from __future__ import annotations

import functools
import statistics
import time

from pathlib import Path

import numpy as np

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "thesis" / "depth-8.3m_range-2.0m.toml"

REGIONS = ("object", "sand", "open water")


def resolved_thesis(width, height, extra=()):
    from colorshift.sim.scene.resolve import resolve
    from colorshift.sim.scene.spec import load_scene

    return resolve(load_scene(SCENE, [f"camera.width={width}", f"camera.height={height}", *extra]))


def stack(result):
    """(images, H, W, 3) float64."""
    return np.stack([result.linear[n] for n in result.resolved.responses.image_names]).astype(np.float64)


def _renderer(resolved, integrator, cache):
    from colorshift.sim.render.render import Renderer

    key = (id(resolved), integrator)
    if key not in cache:
        cache[key] = Renderer(resolved, integrator=integrator)
    return cache[key]


def _run(resolved, integrator, spp, seed, cache):
    res = _renderer(resolved, integrator, cache).render(spp=spp, seed=seed, progress=False)
    return res, res.timings_s["render_s"]


@functools.cache
def _simulator_code_label() -> str:
    """A label of the simulator's code (every file under ``sim/``) and of the Mitsuba and
    Dr.Jit versions: a checkpointed render made by other code is not reused."""
    import drjit as dr
    import mitsuba as mi

    from colorshift.seeds import content_label

    root = Path(__file__).resolve().parents[1] / "sim"
    parts = [f"{p.relative_to(root)}\0{p.read_text()}" for p in sorted(root.rglob("*.py"))]
    return content_label("\0".join([mi.__version__, dr.__version__, *parts]))


def _checkpointed_run(resolved, integrator, spp, seed, cache, checkpoint):
    """(images (n, H, W, 3), region masks of this render, render seconds) of one render, read
    from ``checkpoint`` (a folder, or None for none) when an earlier run left it there. A file
    is named after what made it (the resolved scene, integrator, spp, seed and the simulator's
    code), written atomically, so a run that is killed loses at most the render in progress, and
    a changed scene or renderer never reads another's images."""
    import io
    import json

    from colorshift.files import atomic_write_bytes
    from colorshift.seeds import content_label

    path = None
    if checkpoint is not None:
        ident = json.dumps({"spec": resolved.spec, "integrator": integrator, "spp": spp, "seed": seed,
                            "code": _simulator_code_label()}, sort_keys=True, default=str)
        path = Path(checkpoint) / f"{integrator}-{spp}spp-seed{seed}-{content_label(ident)}.npz"
        if path.exists():
            with np.load(path) as f:
                masks = {name: f[f"mask_{k}"] for k, name in enumerate(REGIONS)}
                return f["images"], masks, float(f["render_s"])
    res, t = _run(resolved, integrator, spp, seed, cache)
    images, masks = stack(res), region_masks(res)
    if path is not None:
        buf = io.BytesIO()
        np.savez(buf, images=images, render_s=t, **{f"mask_{k}": masks[name] for k, name in enumerate(REGIONS)})
        atomic_write_bytes(path, buf.getvalue())
    return images, masks, t


def region_masks(result):
    gt = result.ground_truth
    names = result.resolved.material_names
    sand = [i for i, n in enumerate(names) if "sand" in str(n)]
    valid = gt["valid"] > 0.5
    is_sand = valid & np.isin(np.round(gt["material"]).astype(int), sand)
    return {"object": valid & ~is_sand, "sand": is_sand, "open water": ~valid & (gt["object_id"] == 0)}


def _region_means(img, masks):
    """(regions, images, 3) means; NaN for an empty region."""
    out = []
    for name in REGIONS:
        m = masks[name]
        out.append(img[:, m].mean(axis=1) if m.any() else np.full((img.shape[0], 3), np.nan))
    return np.array(out)


def converged(*, waters=("pure", "I", "III", "3C", "9C"), width=40, height=24, spp=(4096, 16384), seeds=8,
              checkpoint=None, log=print):
    """Part 1; also returns the references for part 2.

    Each integrator renders ``seeds`` images with independent seeds, spp[k] / seeds samples each;
    a region mean's standard error is the spread of its ``seeds`` values (seeds - 1 degrees of
    freedom). Two halves (one degree of freedom) were used before 2026-12-24: in 3C both
    integrators' sand means are heavy-tailed (rare, very bright samples), and a 50-80 % difference
    in sand looked like |Z| 8-15 where eight seeds show errors of about 10 % (README).

    ``checkpoint``: a folder that keeps every render (:func:`_checkpointed_run`), so that a run
    of hours (resolving 0.5 % in turbid water takes that on a 2-core machine) resumes where it
    was killed; the renders are made seed by seed, the two integrators alternated, so whatever
    is done is spread over both."""
    from colorshift.errors import InputError

    if int(seeds) < 2 or any(int(n) < seeds or int(n) % seeds for n in spp):
        raise InputError(f"converged: seeds must be at least 2 and divide each spp, which are totals over the "
                         f"seeds (got seeds={seeds}, spp={tuple(spp)})")
    if checkpoint is not None and Path(checkpoint).exists() and not Path(checkpoint).is_dir():
        raise InputError(f"converged: the checkpoint {checkpoint} is a file; give a folder (made if missing)")
    rows, refs = [], {}
    for water in waters:
        r = resolved_thesis(width, height, [f'water.type="{water}"', "render.max_depth=64"])
        cache: dict = {}
        integrators = ("full-transport", "volpathmis")
        runs = {integ: [] for integ in integrators}
        for k in range(seeds):
            for integ, n in zip(integrators, spp):
                runs[integ].append(_checkpointed_run(r, integ, n // seeds, 9001 + k, cache, checkpoint))
        # One set of regions for every render: a pixel on a border is classified from its
        # samples' mean ground truth, which differs from seed to seed (measured: each
        # integrator's own regions put sand and open water 1-2 % apart in Jerlov I).
        masks = runs["full-transport"][0][1]
        images = {integ: np.array([img for img, _, _ in v]) for integ, v in runs.items()}
        times = {integ: sum(t for _, _, t in v) for integ, v in runs.items()}
        region = {k: np.array([_region_means(img, masks) for img in v]) for k, v in images.items()}
        (m_ft, se_ft), (m_vp, se_vp) = ((x.mean(axis=0), x.std(axis=0, ddof=1) / np.sqrt(seeds))
                                        for x in (region["full-transport"], region["volpathmis"]))
        se = np.sqrt(se_ft ** 2 + se_vp ** 2)
        rel = m_ft / m_vp - 1
        z = (m_ft - m_vp) / np.maximum(se, 1e-30)
        for k, name in enumerate(REGIONS):
            if np.all(np.isnan(rel[k])):
                continue
            rows.append({"water": water, "region": name, "relative_difference": np.round(rel[k], 4).tolist(),
                         "z": np.round(z[k], 2).tolist(), "max_abs_relative": float(np.nanmax(np.abs(rel[k]))),
                         "relative_se": {"full-transport": float(np.nanmax(se_ft[k] / m_ft[k])),
                                         "volpathmis": float(np.nanmax(se_vp[k] / m_vp[k]))}})
            log(f"  {water:>4} {name:<10} full-transport / volpathmis - 1: "
                f"{np.array2string(rel[k].ravel(), precision=4)}  max |Z| {np.nanmax(np.abs(z[k])):.1f}; "
                f"relative standard error up to {np.nanmax(se_ft[k] / m_ft[k]):.2%} (full-transport), "
                f"{np.nanmax(se_vp[k] / m_vp[k]):.2%} (volpathmis)")
        refs[water] = {k: (v.mean(axis=0), v.var(axis=0, ddof=1) / seeds) for k, v in images.items()}
        refs[water]["_resolved"] = r
        refs[water]["_cache"] = cache
        log(f"  {water:>4} reference time: full-transport {times['full-transport']:.1f} s ({spp[0]} spp), "
            f"volpathmis {times['volpathmis']:.1f} s ({spp[1]} spp), {seeds} seeds each")
    return {"width": width, "height": height, "spp": list(spp), "seeds": seeds, "rows": rows}, refs


def _relative_mse(img, ref, ref_var):
    """(relative MSE with the reference's variance subtracted, that variance's share of the raw
    squared error)."""
    raw = ((img - ref) ** 2).mean(axis=(1, 2))
    err = raw - ref_var.mean(axis=(1, 2))
    return float(np.mean(err / (ref ** 2).mean(axis=(1, 2)))), float(ref_var.mean() / max(raw.mean(), 1e-300))


def _timed_mse(resolved, integrator, spp, repeats, ref, ref_var, cache):
    """(median relative MSE against ``ref``, median render seconds, median share of the raw
    squared error that was the reference's own variance) of ``repeats`` renders with other
    seeds, after one untimed render that compiles the kernels: :func:`_alternated_timed_mse`
    of one run."""
    return _alternated_timed_mse(resolved, [(integrator, spp)], repeats, {integrator: (ref, ref_var)},
                                 cache)[integrator]


# Above this share of the raw squared error the subtracted reference variance decides the MSE,
# and the efficiency is not a usable figure (heavy-tailed references, too few of their samples).
REFERENCE_SHARE_MAX = 0.25


def _alternated_timed_mse(resolved, runs, repeats, refs, cache):
    """:func:`_timed_mse` of several (integrator, spp) runs (``refs``: {integrator: (ref,
    ref_var)}), their renders alternated (one of each, then the next seed), so that the
    machine's drift over the minutes of a measurement moves every run alike; medians over
    ``repeats`` seeds. Returns {integrator: (mse, s, share)}."""
    for integ, n in runs:
        _run(resolved, integ, n, 1, cache)        # compile
    got = {integ: ([], [], []) for integ, _ in runs}
    for k in range(repeats):
        for integ, n in runs:
            img, t = _run(resolved, integ, n, 100 + k, cache)
            m, f = _relative_mse(stack(img), *refs[integ])
            for store, v in zip(got[integ], (m, t, f)):
                store.append(v)
    return {integ: tuple(float(np.median(v)) for v in vals) for integ, vals in got.items()}


def efficiency(refs, *, waters=("I", "3C"), spp=(16, 64), repeats=3, log=print):
    """Part 2: 1/(MSE t) of full-transport at spp[0] over volpathmis's at spp[1], the renders
    alternated (:func:`_alternated_timed_mse`)."""
    out = {}
    for water in waters:
        r, cache = refs[water]["_resolved"], refs[water]["_cache"]
        res = _alternated_timed_mse(r, list(zip(("full-transport", "volpathmis"), spp)), repeats, refs[water], cache)
        eff = {k: 1.0 / (m * t) for k, (m, t, _) in res.items()}
        ratio = eff["full-transport"] / eff["volpathmis"]
        share = {k: v[2] for k, v in res.items()}
        usable = all(f <= REFERENCE_SHARE_MAX for f in share.values()) and all(v[0] > 0 for v in res.values())
        out[water] = {"spp": list(spp), "relative_mse": {k: v[0] for k, v in res.items()},
                      "time_s": {k: v[1] for k, v in res.items()}, "efficiency_ratio": ratio,
                      "reference_variance_share": share, "usable": usable}
        log(f"  {water:>4} 1/(MSE t): full-transport / volpathmis = {ratio:.1f} "
            f"(MSE {res['full-transport'][0]:.2e} in {res['full-transport'][1]:.2f} s at {spp[0]} spp; "
            f"{res['volpathmis'][0]:.2e} in {res['volpathmis'][1]:.2f} s at {spp[1]} spp; the references' "
            f"own variance {share['full-transport']:.0%} and {share['volpathmis']:.0%} of the squared error"
            + ("" if usable else f": above {REFERENCE_SHARE_MAX:.0%}, not a usable figure") + ")")
    return out


def efficiency_at_size(*, water="I", width=160, height=90, spp=(1024, 4096), log=print):
    """Part 2 at a larger image: references (part 1's method, 8 seeds) and the efficiency of
    ``water`` at width x height. At 40 x 24 a 16 spp full-transport render (15 360 samples) is
    mostly fixed cost (about 38 us a sample against 4 us at 480 x 270)."""
    log(f"  efficiency at {width} x {height}, Jerlov {water}:")
    conv, refs = converged(waters=(water,), width=width, height=height, spp=spp, log=log)
    # Also at equal samples: stratified sampling makes the MSE fall faster than 1 / spp, so
    # 16 against 64 spp compares full-transport at a quarter of volpathmis's samples.
    return {"converged_agreement": conv, "efficiency": efficiency(refs, waters=(water,), log=log),
            "efficiency_equal_spp": efficiency(refs, waters=(water,), spp=(64, 64), log=log)}


def multiple_scattering(*, waters=("I", "III", "3C"), width=40, height=24, spp=256, log=print):
    out = {}
    for water in waters:
        cache: dict = {}
        full_r = resolved_thesis(width, height, [f'water.type="{water}"', "render.max_depth=64"])
        short_r = resolved_thesis(width, height, [f'water.type="{water}"', "render.max_depth=2"])
        full = stack(_run(full_r, "full-transport", spp, 7, cache)[0]).mean(axis=(1, 2))
        short = stack(_run(short_r, "full-transport", spp, 7, cache)[0]).mean(axis=(1, 2))
        bl = stack(_run(full_r, "beer-lambert", spp, 7, cache)[0]).mean(axis=(1, 2))
        out[water] = {"beyond_max_depth_2": np.round(1 - short / full, 4).tolist(),
                      "beyond_beer_lambert": np.round(1 - bl / full, 4).tolist()}
        log(f"  {water:>4} share of the light beyond direct + once scattered on the camera ray: "
            f"{np.array2string((1 - short / full).ravel(), precision=3)}; beyond beer-lambert: "
            f"{np.array2string((1 - bl / full).ravel(), precision=3)}")
    return out


def large_pair(*, width=1920, height=1080, spp=16, repeats=1, log=print):
    """Part 4: each integrator's time for a pair with ground truth and the ISP, the two
    alternated (beer-lambert, full-transport, beer-lambert, ...) so that the machine's speed,
    which drifts by tens of per cent over minutes on a shared host, moves both alike; the ratio
    is the median of the ``repeats`` pairs' own ratios, beside the ratio of the medians."""
    from colorshift.sim.render.output import process
    from colorshift.sim.render.render import render

    r = resolved_thesis(width, height)
    integrators = ("beer-lambert", "full-transport")
    out = {"width": width, "height": height, "spp": spp}
    for integ in integrators:
        render(r, integrator=integ, spp=1, progress=False)   # compile once
    times = {integ: [] for integ in integrators}
    for k in range(repeats):
        for integ in integrators:
            t0 = time.perf_counter()
            res = render(r, integrator=integ, spp=spp, seed=k, progress=False)
            process(res)
            times[integ].append(time.perf_counter() - t0)
        log(f"  {width}x{height} at {spp} spp with ground truth, pair {k + 1}/{repeats}: beer-lambert "
            f"{times['beer-lambert'][-1]:.1f} s, full-transport {times['full-transport'][-1]:.1f} s")
    for integ in integrators:
        out[integ] = float(statistics.median(times[integ]))
    out["pair_ratios"] = [f / b for b, f in zip(times["beer-lambert"], times["full-transport"])]
    out["ratio_full_transport_over_beer_lambert"] = float(statistics.median(out["pair_ratios"]))
    log(f"  medians: beer-lambert {out['beer-lambert']:.1f} s, full-transport {out['full-transport']:.1f} s "
        f"(ratio of medians {out['full-transport'] / out['beer-lambert']:.2f})")
    log(f"  ratio full-transport / beer-lambert, median of {repeats} alternated pairs: "
        f"{out['ratio_full_transport_over_beer_lambert']:.2f} (goal <= 1.5; pairs "
        + ", ".join(f"{x:.2f}" for x in out["pair_ratios"]) + ")")
    return out


def sun_disk(*, waters=("3C", "I"), width=40, height=24, ref_spp=1024, spp=16, repeats=4, log=print):
    """Part 5: the disk (sun.angular_radius_deg default, MIS) against the point sun (0)."""
    out = {}
    for water in waters:
        cache: dict = {}
        disk = resolved_thesis(width, height, [f'water.type="{water}"', "render.max_depth=64"])
        point = resolved_thesis(width, height, [f'water.type="{water}"', "render.max_depth=64",
                                                "sun.angular_radius_deg=0"])
        a = stack(_run(disk, "full-transport", ref_spp // 2, 9001, cache)[0])
        b = stack(_run(disk, "full-transport", ref_spp // 2, 9002, cache)[0])
        ref, ref_var = (a + b) / 2, (a - b) ** 2 / 4
        res = {}
        for name, r in (("disk", disk), ("point", point)):
            res[name] = _timed_mse(r, "full-transport", spp, repeats, ref, ref_var, cache)
        point_mean = stack(_run(point, "full-transport", ref_spp // 2, 9003, cache)[0]).mean()
        ratio = (res["point"][0] * res["point"][1]) / (res["disk"][0] * res["disk"][1])
        out[water] = {"relative_mse": {k: v[0] for k, v in res.items()}, "time_s": {k: v[1] for k, v in res.items()},
                      "efficiency_ratio_disk_over_point": ratio,
                      "frame_mean_point_over_disk": float(point_mean / ref.mean())}
        log(f"  {water:>4} sun disk + MIS against the point sun, 1/(MSE t): {ratio:.1f}x "
            f"(MSE {res['disk'][0]:.3g} vs {res['point'][0]:.3g} at {spp} spp); frame mean point / disk "
            f"{point_mean / ref.mean():.3f} (reference {ref_spp} spp)")
    return out


FAMILY = Path(__file__).resolve().parents[1] / "scenes" / "families" / "sloping-reef.toml"


def sun_lobe(*, width=160, height=90, spp=64, log=print):
    """Part 6: render.sun_lobe at 0 against its default, on a sunlit bed."""
    from colorshift.sim.render.render import Renderer
    from colorshift.sim.scene.resolve import resolve
    from colorshift.sim.scene.spec import SCHEMA, load_scene
    from colorshift.validation import image_stats

    default = SCHEMA["render"]["sun_lobe"].default
    base = [f"camera.width={width}", f"camera.height={height}", "isp.noise=false"]
    out = {}
    for integrator in ("beer-lambert", "full-transport"):
        for lobe in (0.0, default):
            r = resolve(load_scene(FAMILY, base + [f'render.integrator="{integrator}"', f"render.sun_lobe={lobe}"]))
            renderer = Renderer(r)
            renderer.render(spp=1, seed=0, progress=False)      # compile the kernels
            runs = [renderer.render(spp=spp, seed=s, progress=False) for s in (1, 2)]
            y = [image_stats.luminance(x.linear["none"]) for x in runs]
            noise = (y[0] - y[1]) / np.sqrt(2.0)
            rel = float(noise.std() / np.mean(y))
            kurt = float(np.mean((noise - noise.mean()) ** 4) / noise.var() ** 2)
            t = float(np.mean([x.timings_s["render_s"] for x in runs]))
            out[f"{integrator}/{lobe:g}"] = {"relative_noise": rel, "kurtosis": kurt, "render_s": t}
            log(f"  {integrator:>14} sun_lobe {lobe:g}: pixel noise / mean {rel:.3f}, kurtosis {kurt:.0f}, "
                f"{t:.1f} s per render ({width} x {height}, {spp} spp)")
    return out


def _compiled(history) -> int:
    """Kernels of a Dr.Jit kernel history that were compiled (found in neither the memory nor
    the disk cache)."""
    import drjit as dr

    return sum(1 for k in history if k.get("type") == dr.KernelType.JIT and not k.get("cache_hit", True)
               and not k.get("cache_disk", False))


def scene_variety(*, samples=6, width=96, height=54, spp=8, seed=2026, log=print):
    """Part 7 (module docstring)."""
    import drjit as dr

    from colorshift.sim.render.render import Renderer

    rng = np.random.default_rng(seed)
    varied = [[f'water.type="{rng.choice(["I", "IA", "IB", "II"])}"', f"sun.zenith_deg={rng.uniform(10, 60):.3f}",
               f"camera.depth_m={rng.uniform(3, 12):.3f}"] for _ in range(samples)]
    fixed = [['water.type="I"', "sun.zenith_deg=30.0", "camera.depth_m=8.3"]] * samples
    out = {}
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        for name, scenes in (("fixed", fixed), ("varied", varied)):
            seconds, compiled = [], []
            for k, extra in enumerate(scenes):
                dr.kernel_history()
                t0 = time.perf_counter()
                Renderer(resolved_thesis(width, height, extra), integrator="full-transport").render(
                    spp=spp, seed=k, progress=False)
                seconds.append(time.perf_counter() - t0)
                compiled.append(_compiled(dr.kernel_history()))
            out[name] = {"seconds": [round(x, 3) for x in seconds], "compiled_kernels": compiled,
                         "median_s": float(statistics.median(seconds[1:]))}
            log(f"  {name:>6} scenes, {width} x {height} at {spp} spp, seconds per sample (build + render): "
                f"{' '.join(f'{x:.2f}' for x in seconds)}; kernels compiled: {compiled}")
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    out["ratio_varied_over_fixed"] = out["varied"]["median_s"] / out["fixed"]["median_s"]
    log(f"  median after the first sample: varied {out['varied']['median_s']:.2f} s, fixed "
        f"{out['fixed']['median_s']:.2f} s, ratio {out['ratio_varied_over_fixed']:.2f} (goal: near 1)")
    return out


def run(*, quick: bool, log=print) -> dict:
    extra = {}
    if quick:
        conv, refs = converged(waters=("I", "3C"), width=24, height=16, spp=(128, 512), seeds=4, log=log)
        eff = efficiency(refs, spp=(4, 16), repeats=2, log=log)
        ms = multiple_scattering(width=24, height=16, spp=32, log=log)
        pair = large_pair(width=320, height=180, spp=4, log=log)
        disk = sun_disk(width=24, height=16, ref_spp=256, spp=8, repeats=2, log=log)
        lobe = sun_lobe(width=80, height=45, spp=16, log=log)
        variety = scene_variety(samples=3, width=48, height=27, spp=4, log=log)
    else:
        conv, refs = converged(log=log)
        eff = efficiency(refs, log=log)
        extra["efficiency_160x90"] = efficiency_at_size(log=log)
        ms = multiple_scattering(log=log)
        pair = large_pair(repeats=3, log=log)
        disk = sun_disk(log=log)
        lobe = sun_lobe(log=log)
        variety = scene_variety(log=log)
    return {"converged_agreement": conv, "efficiency": eff, "multiple_scattering": ms, "large_pair": pair,
            "sun_disk": disk, "sun_lobe": lobe, "scene_variety": variety, **extra}


if __name__ == "__main__":  # pragma: no cover
    import argparse

    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench_transport",
                                 description="full-transport benchmarks; --sun-disk runs part 5 alone, --sun-lobe part 6, "
                                             "--scene-variety part 7")
    ap.add_argument("--sun-disk", action="store_true", help="only part 5 (sun disk + MIS against the point sun)")
    ap.add_argument("--sun-lobe", action="store_true", help="only part 6 (render.sun_lobe at 0 and at its default)")
    ap.add_argument("--scene-variety", action="store_true", help="only part 7 (random sun, water and depth "
                                                                   "against one fixed scene)")
    ap.add_argument("--converged", metavar="WATER", nargs="+",
                    help="only part 1 (agreement with volpathmis) in these water types, with --spp, --seeds and "
                         "--checkpoint")
    ap.add_argument("--spp", metavar=("FULL_TRANSPORT", "VOLPATHMIS"), type=int, nargs=2, default=(4096, 16384),
                    help="--converged: total samples per pixel of each integrator over all seeds (default 4096 16384)")
    ap.add_argument("--seeds", type=int, default=8, help="--converged: renders per integrator (default 8)")
    ap.add_argument("--checkpoint", metavar="FOLDER",
                    help="--converged: keep every render in FOLDER and reuse what is there (a killed run resumes)")
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    if a.converged:
        from colorshift.errors import InputError

        try:
            converged(waters=tuple(a.converged), spp=tuple(a.spp), seeds=a.seeds, checkpoint=a.checkpoint)
        except InputError as exc:
            ap.exit(2, f"{ap.prog}: error: {exc}\n")
    elif a.scene_variety:
        scene_variety(**(dict(samples=3, width=48, height=27, spp=4) if a.quick else {}))
    elif a.sun_lobe:
        sun_lobe(**(dict(width=80, height=45, spp=16) if a.quick else {}))
    elif a.sun_disk:
        sun_disk(**(dict(width=24, height=16, ref_spp=256, spp=8, repeats=2) if a.quick else {}))
    else:
        run(quick=a.quick)
