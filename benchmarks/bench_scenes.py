"""Scene benchmark (issue 16): render cost and image statistics of the thesis case, old vs new.

    python -m benchmarks.bench_scenes [--quick] [--out DIR] [--repeats K]

Renders, in the same process and alternating (old, new, old, new, ...):

* old: ``benchmarks/scenes/thesis-8.3m-2.0m-before-reef.toml``, the thesis case 1 scene as it was
  before issue 16 (smooth blobs on a teal wall, modelled spectra);
* new: ``scenes/thesis/depth-8.3m_range-2.0m.toml`` as it is now;

at 960 x 540, 32 spp (beer-lambert; ``--quick``: 240 x 135, 8 spp), timing the scene build
(geometry, materials) and the render. Prints the median seconds of each, the ratio new / old
(issue 16's goal: <= 2) and the power-spectrum slope alpha of each unfiltered image
(colorshift.validation.image_stats; goal 1.8-2.4). Writes bench_scenes.json to --out. Minutes
of CPU; never part of the tests.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OLD = ROOT / "benchmarks" / "scenes" / "thesis-8.3m-2.0m-before-reef.toml"
NEW = ROOT / "scenes" / "thesis" / "depth-8.3m_range-2.0m.toml"


def _one(scene: Path, width: int, height: int, spp: int, seed: int) -> dict:
    from colorshift.sim.render.render import render
    from colorshift.sim.scene.resolve import resolve
    from colorshift.sim.scene.spec import load_scene
    from colorshift.validation import image_stats

    spec = load_scene(scene, [f"camera.width={width}", f"camera.height={height}", f"render.spp={spp}",
                              f"render.seed={seed}", 'render.integrator="beer-lambert"'])
    t0 = time.perf_counter()
    resolved = resolve(spec)
    t1 = time.perf_counter()
    result = render(resolved, progress=False)
    t2 = time.perf_counter()
    faces = sum(len(sm.part.mesh.faces) for sm in resolved.meshes)
    return {"build_s": t1 - t0, "render_s": t2 - t1, "total_s": t2 - t0, "faces": int(faces),
            "materials": len(resolved.material_names),
            "alpha": image_stats.spectral_slope(result.linear["none"])}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default="out/bench")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--old", default=str(OLD))
    ap.add_argument("--new", default=str(NEW))
    a = ap.parse_args(argv)
    width, height, spp = (240, 135, 8) if a.quick else (960, 540, 32)
    runs = {"old": [], "new": []}
    for which in (a.old, a.new):         # warm-up: Dr.Jit compiles each scene's kernels once
        _one(Path(which), width, height, 1, 0)
    for k in range(a.repeats):
        for which in ("old", "new"):
            runs[which].append(_one(Path(a.old if which == "old" else a.new), width, height, spp, seed=k))
    med = {w: {key: statistics.median(r[key] for r in rs) for key in rs[0]} for w, rs in runs.items()}
    ratio = med["new"]["total_s"] / med["old"]["total_s"]
    print(f"thesis case 1 at {width} x {height}, {spp} spp, beer-lambert, median of {a.repeats}")
    print(f"{'scene':<5} {'faces':>8} {'mats':>5} {'build_s':>8} {'render_s':>9} {'total_s':>8} {'alpha':>6}")
    for w in ("old", "new"):
        m = med[w]
        print(f"{w:<5} {int(m['faces']):>8} {int(m['materials']):>5} {m['build_s']:>8.1f} {m['render_s']:>9.1f} "
              f"{m['total_s']:>8.1f} {m['alpha']:>6.2f}")
    print(f"new / old total time: {ratio:.2f} (goal <= 2)")
    out = {"width": width, "height": height, "spp": spp, "repeats": a.repeats, "old": a.old, "new": a.new,
           "runs": runs, "median": med, "ratio_new_over_old": ratio, "host": platform.node(),
           "machine": platform.machine()}
    Path(a.out).mkdir(parents=True, exist_ok=True)
    from colorshift.files import atomic_write_text

    atomic_write_text(Path(a.out) / "bench_scenes.json", json.dumps(out, indent=2) + "\n")
    return out


if __name__ == "__main__":
    main()
