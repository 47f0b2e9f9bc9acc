"""The README's gallery: one render per scene family (unfiltered and filtered) plus the
looking-up scene and the thesis case 5 in clear and in turbid water (veiling light), as small
PNGs, with the power-spectrum slope alpha of each.

``colorshift gallery --out docs/gallery`` (or ``python -m colorshift.validation.gallery``)
renders every scene of :func:`gallery_scenes` at ``--width`` x ``--height`` (default 480 x 270)
and ``--spp`` (default 32) with PNG output, copies ``unfiltered.png`` and ``filtered.png`` to
``OUT/<name>-unfiltered.png`` / ``OUT/<name>-filtered.png``, and writes ``OUT/gallery.json``
(scene, the keys it sets on it, size, spp, render seconds, and the power-spectrum slope of the
linear unfiltered image from :mod:`colorshift.validation.image_stats`: ``alpha_raw`` of the render as it is, ``alpha``
with the Monte-Carlo noise removed, from a second render with the next seed, fitted up to
``alpha_fit_hi_cpp`` cycles/pixel, where the scene's power still exceeds the noise's, and
``alpha_direct`` of the noise-free analytic-integrator image of the same scene: direct light on the
same meshes and materials, no shadows or scattered light, imaged at ``DIRECT_SUPERSAMPLE`` times the
resolution (``direct_supersample`` in the row; fewer where that would exceed ``DIRECT_MAX_RAYS``
rays) and averaged back, so that its pixels integrate their footprint as the render's box
filter does; ``alpha_direct_centre``: the same image with one ray per pixel centre, which keeps
the power near Nyquist that a pixel's footprint removes and reads 0.09-0.11 flatter on the
families, 2026-12-24). A slope that cannot be fitted (a flat image, or one below its noise in
every ring) is null in gallery.json and "n/a" in the printout. The thesis case as
it was before the reef rebuild (``benchmarks/scenes/``, source checkout) is rendered beside the
others. The renders themselves go to ``OUT/renders/<name>``
unless ``--keep-renders`` is off (the default removes them).
"""

from __future__ import annotations

import json
import math
import shutil
import time
from pathlib import Path

from colorshift.errors import InputError

import colorshift.scenes

SCENES_DIR = Path(colorshift.scenes.__file__).resolve().parent
ROOT = SCENES_DIR.parent

#: Scenes always in the gallery: (name, path relative to scenes/). Scene families found in
#: ``scenes/families/*.toml`` are added after these.
FIXED = (
    ("thesis-case-1", "thesis/depth-8.3m_range-2.0m.toml"),
    ("thesis-case-5", "thesis/depth-5.0m_range-8.3m.toml"),
    ("thesis-case-5-jerlov-III", "thesis/depth-5.0m_range-8.3m.toml"),
    ("sandy-bottom", "sandy-bottom.toml"),
    ("snell-window", "snell-window.toml"),
)
#: Scene keys a gallery image sets on its file (``--set`` syntax): the thesis case 5 (8.3 m away)
#: again in turbid oceanic water (Jerlov III), where the veiling light (light scattered into the
#: camera ray) hides the wall that stands out in Jerlov I.
OVERRIDES = {"thesis-case-5-jerlov-III": ('water.type="III"',)}


#: Today's thesis scene before the reef rebuild (source checkout only): printed beside the others.
BEFORE = ("thesis-case-1-before-reef", ROOT / "benchmarks" / "scenes" / "thesis-8.3m-2.0m-before-reef.toml")


def gallery_scenes() -> list[tuple[str, Path]]:
    """(name, scene file) of every gallery image, fixed scenes first, then the families."""
    out = [(n, SCENES_DIR / p) for n, p in FIXED if (SCENES_DIR / p).exists()]
    if BEFORE[1].exists():
        out.insert(1, BEFORE)
    fam = SCENES_DIR / "families"
    if fam.is_dir():
        out += [(p.stem, p) for p in sorted(fam.glob("*.toml"))]
    return out


#: The analytic image behind ``alpha_direct`` is rendered at this many times the gallery's width and
#: height and averaged back (:func:`colorshift.validation.image_stats.pixel_means`): 16 rays per pixel...
DIRECT_SUPERSAMPLE = 4
#: ... or fewer, so that the supersampled image has at most this many rays (the analytic image holds
#: its ground truth per ray: an 8192 x 8192 gallery at 4 x 4 would be 10^9 of them).
DIRECT_MAX_RAYS = 16_000_000


def direct_supersample(width: int, height: int) -> int:
    """The factor :func:`direct_alphas` uses at width x height (DIRECT_SUPERSAMPLE, or less)."""
    fits = int(math.isqrt(DIRECT_MAX_RAYS // (width * height)))
    return max(1, min(DIRECT_SUPERSAMPLE, fits))


def direct_alphas(scene: Path, sets, resolved, *, factor: int | None = None):
    """(alpha of the analytic image with pixel footprints, alpha with one ray per pixel centre)
    for ``scene`` with the overrides ``sets``, already resolved as ``resolved`` at the gallery's
    size (module docstring); ``factor``: rays per pixel and axis, :func:`direct_supersample` by
    default."""
    from colorshift.sim.render.render import render as run
    from colorshift.sim.scene.resolve import resolve
    from colorshift.sim.scene.spec import load_scene
    from colorshift.validation import image_stats

    width, height = resolved.spec["camera"]["width"], resolved.spec["camera"]["height"]
    factor = direct_supersample(width, height) if factor is None else int(factor)
    centre = run(resolved, integrator="analytic", progress=False).linear["none"]
    if factor == 1:
        footprint = centre
    else:
        fine = resolve(load_scene(scene, [*sets, f"camera.width={width * factor}",
                                          f"camera.height={height * factor}"]))
        footprint = image_stats.pixel_means(run(fine, integrator="analytic", progress=False).linear["none"], factor)
    return _or_none(image_stats.spectral_slope, footprint), _or_none(image_stats.spectral_slope, centre)


def render_one(name: str, scene: Path, out: Path, *, width: int, height: int, spp: int,
               overrides=()) -> dict:
    """Render ``scene`` into ``out/renders/name``; copy its PNGs to ``out``; return its row."""
    from colorshift.sim.render.output import write_render
    from colorshift.sim.render.render import render as run
    from colorshift.sim.scene.resolve import resolve
    from colorshift.sim.scene.spec import load_scene
    from colorshift.validation import image_stats

    sets = [f"camera.width={width}", f"camera.height={height}", f"render.spp={spp}",
            "isp.jpeg_quality=0", *overrides]
    spec = load_scene(scene, sets)
    t0 = time.perf_counter()
    resolved = resolve(spec)
    result = run(resolved, progress=False)
    seconds = time.perf_counter() - t0
    # A second render with another seed: its difference from the first is the Monte-Carlo noise,
    # whose white power image_stats.noise_corrected_slope subtracts.
    spec_b = load_scene(scene, sets + [f"render.seed={(spec['render']['seed'] + 1) % 2**31}"])
    other = run(resolve(spec_b), progress=False)
    rdir = out / "renders" / name
    write_render(result, rdir, overwrite=True)
    from colorshift.files import atomic_write_bytes

    for kind in ("unfiltered", "filtered"):
        atomic_write_bytes(out / f"{name}-{kind}.png", (rdir / f"{kind}.png").read_bytes())
    a, b = result.linear["none"], other.linear["none"]
    alpha_raw = _or_none(image_stats.spectral_slope, a)
    corrected = _or_none(image_stats.noise_corrected_spectrum, a, b)
    # The same meshes and materials through the noise-free analytic integrator (direct sun and sky,
    # no shadows or scattered light): the geometry's and texture's own slope, with no noise to remove.
    alpha_direct, alpha_centre = direct_alphas(scene, sets, resolved)
    rel = scene.resolve()
    try:
        rel = rel.relative_to(ROOT)
    except ValueError:
        pass
    fitted = corrected is not None
    return {"name": name, "scene": str(rel), "overrides": list(overrides), "width": width, "height": height,
            "spp": spp, "integrator": result.integrator, "render_s": round(seconds, 1),
            "alpha": _rounded(corrected.alpha if fitted else None),
            "alpha_fit_hi_cpp": _rounded(corrected.f_hi_cpp if fitted else None), "alpha_raw": _rounded(alpha_raw),
            "alpha_direct": _rounded(alpha_direct), "alpha_direct_centre": _rounded(alpha_centre),
            "direct_supersample": direct_supersample(width, height)}


def _or_none(fit, *images):
    """A slope fit, or None where the image has no power to fit one (a flat image, or one whose
    every ring is below the noise: image_stats refuses it)."""
    try:
        return fit(*images)
    except InputError:
        return None


def _rounded(x):
    return None if x is None else round(x, 3)


def _shown(x, width: int, digits: int = 2) -> str:
    return f"{'n/a':>{width}}" if x is None else f"{x:>{width}.{digits}f}"


def make_gallery(out, *, width: int = 480, height: int = 270, spp: int = 32, only=(), keep_renders=False,
                 echo=print) -> list[dict]:
    out = Path(out)
    scenes = gallery_scenes()
    if only:
        names = {n for n, _ in scenes}
        unknown = [o for o in only if o not in names]
        if unknown:
            from colorshift.errors import suggest

            raise InputError(f"no gallery scene {unknown[0]!r}{suggest(unknown[0], sorted(names))}; "
                             f"choose from: {', '.join(sorted(names))}")
        scenes = [(n, p) for n, p in scenes if n in only]
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    k = direct_supersample(width, height)
    echo(f"{'scene':<26} {'alpha':>6} {'fit to':>7} {'raw':>6} {'direct':>7} {'centre':>7} {'render_s':>9}   "
         "(alpha: noise-corrected, two seeds, fitted up to 'fit to' cycles/pixel where the scene's power "
         "exceeds the noise's; raw: one render; direct: the noise-free analytic image of the same scene, "
         f"{k} x {k} rays per pixel averaged; centre: one ray per pixel centre)")
    for name, path in scenes:
        row = render_one(name, path, out, width=width, height=height, spp=spp, overrides=OVERRIDES.get(name, ()))
        rows.append(row)
        echo(f"{name:<26} {_shown(row['alpha'], 6)} {_shown(row['alpha_fit_hi_cpp'], 7, 3)} "
             f"{_shown(row['alpha_raw'], 6)} {_shown(row['alpha_direct'], 7)} {_shown(row['alpha_direct_centre'], 7)} "
             f"{row['render_s']:>9.1f}")
    if not keep_renders:
        shutil.rmtree(out / "renders", ignore_errors=True)
    from colorshift.files import atomic_write_text

    old = []
    index = out / "gallery.json"
    order = {n: i for i, (n, _) in enumerate(gallery_scenes())}
    if index.exists() and only:
        # Rows of images no longer in the gallery (a renamed entry) are dropped with the rest.
        old = [r for r in json.loads(index.read_text()) if r["name"] not in only and r["name"] in order]
    merged = sorted(old + rows, key=lambda r: order.get(r["name"], len(order)))
    atomic_write_text(index, json.dumps(merged, indent=2) + "\n")
    return rows


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m colorshift.validation.gallery", description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="docs/gallery")
    ap.add_argument("--width", type=int, default=480)
    ap.add_argument("--height", type=int, default=270)
    ap.add_argument("--spp", type=int, default=32)
    ap.add_argument("--only", action="append", default=[])
    a = ap.parse_args(argv)
    make_gallery(a.out, width=a.width, height=a.height, spp=a.spp, only=a.only)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
