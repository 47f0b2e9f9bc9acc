"""``colorshift render``: a scene file to a filtered/unfiltered pair with ground truth."""

from __future__ import annotations

import click


@click.command()
@click.argument("scene", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="Output folder (created; must be empty unless --overwrite).")
@click.option("--set", "overrides", multiple=True, metavar="KEY.PATH=VALUE",
              help="Override a scene key, e.g. --set camera.depth_m=5 --set objects.0.material=grey50 "
                   "(values are TOML: numbers, true/false, \"strings\", [lists]). Repeatable.")
@click.option("--overwrite", is_flag=True, help="Replace the contents of an existing --out folder.")
@click.option("--max-memory-gib", type=click.FloatRange(min=0.001, max=1e6), default=None,
              help="Refuse a render estimated to need more memory than this, GiB (default 8, or "
                   "COLORSHIFT_MAX_MEMORY_GIB).")
@click.option("--max-samples", type=click.FloatRange(min=1, max=1e18), default=None,
              help="Refuse a render of more samples (pixels x spp) than this (default 2^32, or "
                   "COLORSHIFT_MAX_SAMPLES).")
@click.option("--quiet", is_flag=True, help="No progress bar or summary.")
def render(scene, out_dir, overrides, overwrite, max_memory_gib, max_samples, quiet):
    """Render SCENE (a TOML scene file, see scenes/README.md) with Mitsuba 3.

    Writes to --out: unfiltered.exr and filtered.exr (linear camera RGB, float32),
    filtered-<filter>.exr for every filter, unfiltered.png and filtered.png after the camera
    pipeline (.jpg when isp.jpeg_quality > 0), ground_truth.exr (range, z, depth, sun_path,
    path, normal, object_id, valid) and meta.json (resolved scene, seeds, versions, timings).
    All files appear together or not at all. --out and the cost of the render (memory, samples:
    docs/robustness.md) are checked before anything is rendered.
    """
    from colorshift.files import check_output_folder
    from colorshift.sim.render.budget import check_budget
    from colorshift.sim.render.variants import choose_variant
    from colorshift.sim.scene.spec import load_scene

    spec = load_scene(scene, list(overrides))
    check_budget(spec, max_memory_gib=max_memory_gib, max_samples=max_samples)
    choose_variant(spec["render"]["variant"])     # refuses a missing libLLVM before Dr.Jit loads

    from colorshift.sim.render.output import input_files, write_render
    from colorshift.sim.render.render import render as run
    from colorshift.sim.scene.resolve import resolve

    check_output_folder(out_dir, overwrite=overwrite, inputs=input_files(spec))
    resolved = resolve(spec)
    result = run(resolved, progress=not quiet, max_memory_gib=max_memory_gib, max_samples=max_samples)
    path = write_render(result, out_dir, overwrite=overwrite)
    if not quiet:
        cam = spec["camera"]
        click.echo(f"rendered {cam['width']}x{cam['height']} at {result.spp} spp with {result.integrator} "
                   f"({result.variant}) in {result.timings_s['total_s']:.1f} s -> {path}")
