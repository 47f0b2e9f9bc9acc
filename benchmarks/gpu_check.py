"""The full-transport integrator on the GPU (cuda_ad_spectral) against the CPU (llvm_ad_spectral).

    python -m benchmarks.gpu_check [--width W] [--height H] [--spp N] [--repeats K] [--water T]
                                   [--out DIR]

Renders the thesis case 8.3 m / 2.0 m (scenes/thesis/depth-8.3m_range-2.0m.toml) K times with
different seeds in each variant, compares the means over the centre half of every image and
channel with a two-sample Z-test (standard error from the K renders of each variant; pass when
|Z| < 4 everywhere), and times both (median render time after one warm-up render that compiles
the kernels). Exit status 0 when they agree, 1 when they do not, 2 when a variant is missing.
Writes gpu_check.json to --out. ``scripts/gpu-check.sh`` runs it; ``tests/sim/test_gpu.py`` runs
a tiny version and skips without a CUDA device.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

import numpy as np

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "thesis" / "depth-8.3m_range-2.0m.toml"
Z_MAX = 4.0


def _renders(variant, *, width, height, spp, repeats, water, integrator):
    from colorshift.sim.render.render import Renderer
    from colorshift.sim.scene.resolve import resolve
    from colorshift.sim.scene.spec import load_scene

    r = resolve(load_scene(SCENE, [f"camera.width={width}", f"camera.height={height}", f'water.type="{water}"',
                                   f'render.variant="{variant}"', f'render.integrator="{integrator}"']))
    renderer = Renderer(r)
    renderer.render(spp=1, seed=1, progress=False)   # compile
    blocks, times = [], []
    sl = (slice(height // 4, 3 * height // 4), slice(width // 4, 3 * width // 4))
    for k in range(repeats):
        res = renderer.render(spp=spp, seed=1000 + k, progress=False)
        blocks.append([res.linear[n][sl].mean(axis=(0, 1)) for n in r.responses.image_names])
        times.append(res.timings_s["render_s"])
    return np.array(blocks, dtype=np.float64), float(statistics.median(times))


def check(*, width=160, height=90, spp=64, repeats=6, water="I", integrator="full-transport", log=print) -> dict:
    from colorshift.errors import InputError
    from colorshift.sim.render.variants import choose_variant

    for v in ("cuda_ad_spectral", "llvm_ad_spectral"):
        try:
            choose_variant(v)
        except InputError as exc:
            return {"ok": False, "missing": v, "reason": str(exc)}
    out = {"width": width, "height": height, "spp": spp, "repeats": repeats, "water": water, "integrator": integrator}
    data = {}
    for v in ("cuda_ad_spectral", "llvm_ad_spectral"):
        data[v] = _renders(v, width=width, height=height, spp=spp, repeats=repeats, water=water,
                           integrator=integrator)
        log(f"{v}: median render {data[v][1]:.3f} s ({width}x{height}, {spp} spp)")
    a, b = data["cuda_ad_spectral"][0], data["llvm_ad_spectral"][0]
    se = np.sqrt(a.var(axis=0, ddof=1) / len(a) + b.var(axis=0, ddof=1) / len(b))
    z = (a.mean(axis=0) - b.mean(axis=0)) / np.maximum(se, 1e-30)
    rel = a.mean(axis=0) / b.mean(axis=0) - 1
    out.update({"z": np.round(z, 2).tolist(), "relative_difference": np.round(rel, 5).tolist(),
                "time_s": {v: data[v][1] for v in data},
                "speedup_gpu_over_cpu": data["llvm_ad_spectral"][1] / data["cuda_ad_spectral"][1],
                "ok": bool(np.all(np.abs(z) < Z_MAX))})
    log(f"GPU / CPU - 1 per image and channel: {np.array2string(rel.ravel(), precision=4)}; "
        f"max |Z| {np.max(np.abs(z)):.2f} (pass < {Z_MAX:g}); speed-up {out['speedup_gpu_over_cpu']:.1f}x")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--width", type=int, default=160)
    ap.add_argument("--height", type=int, default=90)
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--repeats", type=int, default=6)
    ap.add_argument("--water", default="I")
    ap.add_argument("--integrator", default="full-transport")
    ap.add_argument("--out", default="out/gpu-check")
    args = ap.parse_args(argv)
    result = check(width=args.width, height=args.height, spp=args.spp, repeats=args.repeats, water=args.water,
                   integrator=args.integrator)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "gpu_check.json").write_text(json.dumps(result, indent=2))
    if "missing" in result:
        print(f"gpu-check: {result['reason']}", file=sys.stderr)
        return 2
    return 0 if result["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
