"""Dataset generation benchmark: samples per minute at 640 x 360 with 1 and 2 local workers.

    python -m validation.bench_dataset [--samples N] [--out DIR]

Generates ``scenes/datasets/bench-640x360.toml`` (640 x 360, 8 spp, random depth, range, sun and
Jerlov type; the first ``--samples`` of it, 16 by default) three times, each into a fresh folder
and with a fresh, empty Dr.Jit kernel cache (``DRJIT_CACHE_DIR``), so that no configuration
reuses kernels another one compiled: every sample of a real dataset has new scene constants and
compiles its own kernels, so a cold cache is the honest case.

1. 1 worker, 1 Dr.Jit thread;
2. 2 workers, 1 Dr.Jit thread each: the default on this 2-core machine;
3. for reference, 1 worker with 2 Dr.Jit threads (what a plain `colorshift render` loop gets).

Each wall time is `generate()` from start to the manifest on disk: process start-up, scene
building, kernel compilation, rendering, ISP, files and checksums all included. Prints
samples/min, the speed-up of 2 workers over 1 (goal >= 1.7), whether the datasets are identical
(they must be), the median per-sample times from timing.json, and writes bench_dataset.json.

Because a speed-up can only be as good as the machine allows, it first measures the machine's
own ceiling: a pure-Python loop in 1 and then 2 spawned processes (on a quiet 2-core machine
about 2x; less when the cores are shared). The load average before each run is printed too: on
a busy machine the figures mean little. Minutes of CPU; never part of the tests.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import statistics
import tempfile
import time
import tomllib
from pathlib import Path

SPEC = Path(__file__).resolve().parents[1] / "scenes" / "datasets" / "bench-640x360.toml"
CONFIGS = (("1 worker x 1 thread", 1, 1), ("2 workers x 1 thread", 2, 1), ("1 worker x 2 threads", 1, 2))


def _spec_with(samples: int):
    """The benchmark spec cut to its first ``samples`` samples."""
    from validation.dataset_spec import parse_dataset_spec

    raw = tomllib.loads(SPEC.read_text())
    return parse_dataset_spec({**raw, "samples_per_point": samples}, path=SPEC)


def _sample_times(out: Path) -> dict:
    build, render, sample = [], [], []
    for p in sorted((out / "samples").glob("*/timing.json")):
        t = json.loads(p.read_text())
        build.append(t["timings_s"]["build_s"])
        render.append(t["timings_s"]["render_s"])
        sample.append(t["sample_s"])
    med = statistics.median
    return {"build_s": med(build), "render_s": med(render), "sample_s": med(sample)}


def _checksums(out: Path) -> list:
    from validation.dataset_manifest import read_manifest

    return [r["files"] for r in read_manifest(out)]


def _spin(n: int) -> float:
    t = time.perf_counter()
    x = 0
    for i in range(n):
        x += i * i
    return time.perf_counter() - t


def machine_ceiling(n: int = 15_000_000) -> float:
    """Throughput of 2 processes over 1 for pure CPU work: what any 2-worker speed-up is bounded by."""
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(1) as pool:
        one = pool.map(_spin, [n])[0]
    with ctx.Pool(2) as pool:
        t0 = time.perf_counter()
        pool.map(_spin, [n, n], chunksize=1)
        two = time.perf_counter() - t0
    return 2 * one / two


def run(samples: int = 16, out_dir: Path | None = None, log=print) -> dict:
    from validation.datasets import generate

    ceiling = machine_ceiling()
    log(f"machine: {os.cpu_count()} CPUs; 2 processes of pure Python run at {ceiling:.2f}x one "
        f"(the ceiling of any 2-worker speed-up here)")
    results = []
    with tempfile.TemporaryDirectory(prefix="bench-dataset-") as tmp:
        tmp = Path(tmp)
        spec = _spec_with(samples)
        saved = os.environ.get("DRJIT_CACHE_DIR")
        try:
            for k, (label, workers, threads) in enumerate(CONFIGS):
                cache = tmp / f"kernel-cache-{k}"
                cache.mkdir()
                os.environ["DRJIT_CACHE_DIR"] = str(cache)     # inherited by the spawned workers
                out = tmp / f"dataset-{k}"
                load = os.getloadavg()[0]
                s = generate(spec, out, workers=workers, threads_per_worker=threads, progress=False)
                assert s.rendered == samples, s
                row = {"config": label, "workers": workers, "threads_per_worker": threads, "load_before": load,
                       "samples": samples, "wall_s": s.seconds, "samples_per_min": 60.0 * samples / s.seconds,
                       **{f"median_{k2}": v for k2, v in _sample_times(out).items()}}
                row["checksums"] = _checksums(out)
                results.append(row)
                log(f"{label:22s} {samples} samples in {s.seconds:6.1f} s: {row['samples_per_min']:5.1f} samples/min "
                    f"(median per sample: build {row['median_build_s']:.2f} s, render {row['median_render_s']:.2f} s, "
                    f"all {row['median_sample_s']:.2f} s; load before {load:.1f})")
        finally:
            if saved is None:
                os.environ.pop("DRJIT_CACHE_DIR", None)
            else:
                os.environ["DRJIT_CACHE_DIR"] = saved
    identical = all(r["checksums"] == results[0]["checksums"] for r in results)
    for r in results:
        del r["checksums"]
    ratio = results[1]["samples_per_min"] / results[0]["samples_per_min"]
    log(f"speed-up, 2 workers over 1: {ratio:.2f}x (goal >= 1.7); over 1 worker x 2 threads: "
        f"{results[1]['samples_per_min'] / results[2]['samples_per_min']:.2f}x")
    log(f"datasets identical across the three runs: {'yes' if identical else 'NO'}")
    report = {"spec": SPEC.name, "cpus": os.cpu_count(), "machine_ceiling": ceiling, "results": results,
              "speedup_2_over_1": ratio,
              "identical": identical}
    if out_dir is not None:
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "bench_dataset.json").write_text(json.dumps(report, indent=1))
    return report


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=16, help="samples per configuration (default 16)")
    ap.add_argument("--out", type=Path, default=None, help="write bench_dataset.json here")
    args = ap.parse_args(argv)
    if args.samples < 2:
        ap.error("--samples must be at least 2")
    report = run(args.samples, args.out)
    return 0 if report["identical"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
