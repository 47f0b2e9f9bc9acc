"""Dataset generation benchmark: samples per minute at 640 x 360 with 1 and 2 local workers.

    python -m benchmarks.bench_dataset [--samples N] [--rounds R] [--out DIR]

Generates the first ``--samples`` samples (16 by default) of ``scenes/datasets/bench-640x360.toml``
(640 x 360, 8 spp, random depth, range, sun and Jerlov type), each run into a fresh folder with a
fresh, empty Dr.Jit kernel cache (``DRJIT_CACHE_DIR``), so that no run reuses kernels another
compiled: every sample of a real dataset has new scene constants and compiles its own kernels,
so a cold cache is the honest case. Configurations:

1. 1 worker, 1 Dr.Jit thread;
2. 2 workers, 1 Dr.Jit thread each: the default on this 2-core machine;
3. for reference, once at the end, 1 worker with 2 Dr.Jit threads (what a plain loop of
   `colorshift render` gets).

``--rounds R`` repeats 1 and 2 in alternating order (1-2, 2-1, ...); the best run of each
configuration is the least disturbed by other work on a shared machine, and the speed-up is
given from those and per round.

Each wall time is `generate()` from start to the manifest on disk: process start-up, scene
checks and building, kernel compilation, rendering, ISP, files and checksums all included.
Prints samples/min, the speed-up of 2 workers over 1 (goal >= 1.7), whether all datasets are
identical (they must be), the median per-sample times from timing.json, and writes
bench_dataset.json.

A speed-up can only be as good as the machine allows, so it first measures, as a reference, what
the machine gives two CPU-bound processes: a pure-Python loop (a few seconds) in 1 and then 2
spawned processes (2x at most on 2 cores; less when the cores are shared with other work). The
load average before each run is printed too.
Minutes of CPU; never part of the tests.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import shutil
import statistics
import tempfile
import time
import tomllib
from pathlib import Path

SPEC = Path(__file__).resolve().parents[1] / "scenes" / "datasets" / "bench-640x360.toml"
CONFIGS = (("1 worker x 1 thread", 1, 1), ("2 workers x 1 thread", 2, 1), ("1 worker x 2 threads", 1, 2))


def _spec_with(samples: int):
    """The benchmark spec cut to its first ``samples`` samples."""
    from colorshift.validation.datasets.spec import parse_dataset_spec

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
    from colorshift.validation.datasets.manifest import read_manifest

    return [r["files"] for r in read_manifest(out)]


def _spin(n: int) -> float:
    t = time.perf_counter()
    x = 0
    for i in range(n):
        x += i * i
    return time.perf_counter() - t


def machine_ceiling(n: int = 15_000_000) -> float:
    """Throughput of 2 processes over 1 for pure CPU work: a short, rough reference for a 2-worker
    speed-up (other work on the machine during those seconds lowers it)."""
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(1) as pool:
        one = pool.map(_spin, [n])[0]
    with ctx.Pool(2) as pool:
        t0 = time.perf_counter()
        pool.map(_spin, [n, n], chunksize=1)
        two = time.perf_counter() - t0
    return 2 * one / two


def _one(spec, label, workers, threads, folder: Path, log) -> dict:
    """One timed generate() into a fresh folder with a fresh kernel cache."""
    from colorshift.validation.datasets import generate

    cache = folder / "kernel-cache"
    cache.mkdir(parents=True)
    saved = os.environ.get("DRJIT_CACHE_DIR")
    os.environ["DRJIT_CACHE_DIR"] = str(cache)          # inherited by the spawned workers
    try:
        load = os.getloadavg()[0]
        s = generate(spec, folder / "dataset", workers=workers, threads_per_worker=threads, progress=False)
    finally:
        if saved is None:
            os.environ.pop("DRJIT_CACHE_DIR", None)
        else:
            os.environ["DRJIT_CACHE_DIR"] = saved
    assert s.rendered == spec.n_samples, s
    row = {"config": label, "workers": workers, "threads_per_worker": threads, "load_before": load,
           "samples": spec.n_samples, "wall_s": s.seconds, "samples_per_min": 60.0 * spec.n_samples / s.seconds,
           **{f"median_{k}": v for k, v in _sample_times(folder / "dataset").items()},
           "checksums": _checksums(folder / "dataset")}
    log(f"{label:22s} {spec.n_samples} samples in {s.seconds:6.1f} s: {row['samples_per_min']:5.1f} samples/min "
        f"(median per sample: build {row['median_build_s']:.2f} s, render {row['median_render_s']:.2f} s, "
        f"all {row['median_sample_s']:.2f} s; load before {load:.1f})")
    shutil.rmtree(folder)
    return row


def run(samples: int = 16, out_dir: Path | None = None, rounds: int = 1, log=print) -> dict:
    """``rounds`` alternate 1 and 2 workers (1-2, then 2-1, ...); the reference runs once, last.

    On a machine shared with other work the best round of each configuration is the least
    disturbed one, so the speed-up is given from the best rounds and per round."""
    ceiling = machine_ceiling()
    log(f"machine: {os.cpu_count()} CPUs; 2 processes of pure Python run at {ceiling:.2f}x one "
        f"(a rough reference for a 2-worker speed-up here)")
    spec = _spec_with(samples)
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-dataset-") as tmp:
        for r in range(rounds):
            order = CONFIGS[:2] if r % 2 == 0 else CONFIGS[1::-1]
            round_rows = {label: _one(spec, label, w, t, Path(tmp) / f"r{r}-{w}-{t}", log)
                          for label, w, t in order}
            for row in round_rows.values():
                row["round"] = r
            rows += round_rows.values()
            log(f"round {r + 1}: 2 workers over 1 = "
                f"{round_rows[CONFIGS[1][0]]['samples_per_min'] / round_rows[CONFIGS[0][0]]['samples_per_min']:.2f}x")
        label, w, t = CONFIGS[2]
        rows.append({**_one(spec, label, w, t, Path(tmp) / "reference", log), "round": rounds})
    identical = all(r["checksums"] == rows[0]["checksums"] for r in rows)
    for r in rows:
        del r["checksums"]
    best = {label: max(r["samples_per_min"] for r in rows if r["config"] == label) for label, _, _ in CONFIGS}
    one, two, ref = (best[c[0]] for c in CONFIGS)
    ratio = two / one
    log(f"best of {rounds} round(s): 1 worker {one:.1f}, 2 workers {two:.1f} samples/min: speed-up {ratio:.2f}x "
        f"(goal >= 1.7; pure-Python reference {ceiling:.2f}x); 2 workers over 1 worker x 2 threads ({ref:.1f}): "
        f"{two / ref:.2f}x")
    log(f"datasets identical across all {len(rows)} runs: {'yes' if identical else 'NO'}")
    report = {"spec": SPEC.name, "cpus": os.cpu_count(), "machine_ceiling": ceiling, "rounds": rounds,
              "runs": rows, "best_samples_per_min": best, "speedup_2_over_1": ratio, "identical": identical}
    if out_dir is not None:
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "bench_dataset.json").write_text(json.dumps(report, indent=1))
    return report


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=16, help="samples per configuration (default 16)")
    ap.add_argument("--rounds", type=int, default=1,
                    help="alternating rounds of 1 and 2 workers; the best of each is reported (default 1)")
    ap.add_argument("--out", type=Path, default=None, help="write bench_dataset.json here")
    args = ap.parse_args(argv)
    if args.samples < 2:
        ap.error("--samples must be at least 2")
    if args.rounds < 1:
        ap.error("--rounds must be at least 1")
    report = run(args.samples, args.out, rounds=args.rounds)
    return 0 if report["identical"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
