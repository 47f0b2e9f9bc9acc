"""Render cost of the reef rebuild: the thesis case 8.3 m / 2.0 m before and after, same run.

    python -m benchmarks.bench_reef [--width 960] [--height 540] [--spp 32] [--repeats 1] [--out DIR]

Issue 16 asks that the rebuilt thesis case (scenes/thesis/depth-8.3m_range-2.0m.toml: reef
generators of colorshift.sim.scene.shapes) render at 960 x 540, 32 spp in no more than twice the
time of the scene it replaced (benchmarks/scenes/thesis-8.3m-2.0m-before-reef.toml). Both are
resolved (meshes generated) and rendered with beer-lambert, alternately, ``--repeats`` times each;
the figure is the ratio of the medians (resolve + render wall time). Also printed: triangles and
the time to generate the meshes. Writes bench_reef.json to --out. Minutes of CPU; not a test.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENES = {"before": ROOT / "benchmarks" / "scenes" / "thesis-8.3m-2.0m-before-reef.toml",
          "reef": ROOT / "scenes" / "thesis" / "depth-8.3m_range-2.0m.toml"}


def one(path: Path, *, width: int, height: int, spp: int) -> dict:
    from colorshift.sim.render.render import render
    from colorshift.sim.scene.resolve import resolve
    from colorshift.sim.scene.spec import load_scene

    t0 = time.perf_counter()
    resolved = resolve(load_scene(path, [f"camera.width={width}", f"camera.height={height}", f"render.spp={spp}"]))
    t1 = time.perf_counter()
    render(resolved, progress=False)
    t2 = time.perf_counter()
    return {"resolve_s": t1 - t0, "render_s": t2 - t1, "total_s": t2 - t0,
            "faces": int(sum(len(sm.part.mesh.faces) for sm in resolved.meshes))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--width", type=int, default=960)
    ap.add_argument("--height", type=int, default=540)
    ap.add_argument("--spp", type=int, default=32)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("out/bench"))
    a = ap.parse_args(argv)
    one(SCENES["before"], width=16, height=9, spp=1)          # warm-up: Dr.Jit kernels, tables
    runs = {k: [] for k in SCENES}
    for _ in range(a.repeats):
        for name, path in SCENES.items():
            runs[name].append(one(path, width=a.width, height=a.height, spp=a.spp))
    med = {k: {f: statistics.median(r[f] for r in v) for f in v[0]} for k, v in runs.items()}
    ratio = med["reef"]["total_s"] / med["before"]["total_s"]
    print(f"{'scene':<8} {'faces':>9} {'resolve_s':>10} {'render_s':>9} {'total_s':>8}   ({a.width} x {a.height}, "
          f"{a.spp} spp, beer-lambert, median of {a.repeats})")
    for k, m in med.items():
        print(f"{k:<8} {m['faces']:>9.0f} {m['resolve_s']:>10.2f} {m['render_s']:>9.2f} {m['total_s']:>8.2f}")
    print(f"reef / before: {ratio:.2f} x (goal <= 2)")
    a.out.mkdir(parents=True, exist_ok=True)
    from colorshift.files import atomic_write_text

    atomic_write_text(a.out / "bench_reef.json", json.dumps(
        {"width": a.width, "height": a.height, "spp": a.spp, "repeats": a.repeats, "runs": runs, "median": med,
         "ratio_total": ratio}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
