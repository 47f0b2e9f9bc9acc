"""``colorshift demo``: the whole chain on the thesis's first case, and the report."""

from __future__ import annotations

import contextlib
import io
import time
from pathlib import Path

import click

MAIN_CASE = "depth-8.3m_range-2.0m"


@click.command()
@click.option("--out", "out_dir", default="out/demo", show_default=True, type=click.Path(file_okay=False),
              help="Folder for everything the demo writes. It is built under a temporary name beside it and "
                   "replaces an earlier demo's folder only when complete; any other non-empty folder is "
                   "refused unless --overwrite.")
@click.option("--quick", is_flag=True, help="Small images and few samples (about 20 s): a smoke run.")
@click.option("--overwrite", is_flag=True, help="Replace --out even if it is not an earlier demo's folder.")
def demo(out_dir, quick, overwrite):
    """Render the thesis case 8.3 m deep / 2.0 m range, run every estimator on it, render the
    other four thesis cases, validate all five against ground truth, and write report.html.

    Writes to --out: render/ (the main pair: EXR, PNG/JPEG, ground_truth.exr, meta.json),
    estimate-<method>/ (maps.exr, result.json, figures/ with the thesis-style 3-D meshes),
    thesis/<case>/ (the five thesis renders), validation/ (results.csv, dmax.csv, report.html).
    Prints the report's path at the end.
    """
    from colorshift import scenes_dir
    from colorshift.cli.estimate import estimate
    from colorshift.estimator import METHODS
    from colorshift.files import atomic_folder
    from colorshift.sim.render.output import write_render
    from colorshift.sim.render.render import render
    from colorshift.sim.scene.resolve import resolve
    from colorshift.sim.scene.spec import load_scene
    from colorshift.validation.cases.thesis import table
    from colorshift.validation.sweeps import load_spec, run_sweep

    t0 = time.perf_counter()
    final = Path(out_dir)
    thesis_dir = scenes_dir() / "thesis"
    small = ["camera.width=96", "camera.height=54", "render.spp=8"] if quick else []

    def step(msg):
        click.echo(f"[{time.perf_counter() - t0:6.1f} s] {msg}")

    from colorshift.files import RUN_MARKER, atomic_write_json, read_json

    if final.is_dir() and any(final.iterdir()) and not overwrite:
        try:
            ours = read_json(final / RUN_MARKER).get("command") == "demo"
        except (OSError, ValueError, AttributeError):
            ours = False
        if not ours:
            from colorshift.errors import InputError

            raise InputError(f"output folder {final} is not empty and is not an earlier demo's; choose a new "
                             "folder or pass --overwrite to replace it")
    with atomic_folder(final, overwrite=True) as out:
        atomic_write_json(out / RUN_MARKER, {"command": "demo", "key": "demo"})
        step(f"rendering the thesis case {MAIN_CASE}")
        res = render(resolve(load_scene(thesis_dir / f"{MAIN_CASE}.toml", small)), progress=True)
        write_render(res, out / "render")
        pair = out / "render"
        ext = "jpg" if (pair / "unfiltered.jpg").exists() else "png"
        for method in METHODS:
            step(f"estimating with {method}")
            args = ["--unfiltered", str(pair / f"unfiltered.{ext}"), "--filtered", str(pair / f"filtered.{ext}"),
                    "--method", method, "--meta", str(pair / "meta.json"), "--out", str(out / f"estimate-{method}"),
                    "--quiet"]
            # the estimate writes inside the demo's temporary folder: say where its files will be
            said = io.StringIO()
            with contextlib.redirect_stdout(said):
                estimate.main(args=args, standalone_mode=False)
            click.echo(said.getvalue().replace(str(out), str(final)), nl=False)
        step("rendering the five thesis cases")
        for scene in sorted(thesis_dir.glob("*.toml")):
            over = small or ["camera.width=480", "camera.height=270"]
            write_render(render(resolve(load_scene(scene, over)), progress=False), out / "thesis" / scene.stem)
        step("validating the five cases against ground truth (scenes/sweeps/thesis.toml)")
        quick_sweep = ["case.width=96", "case.height=54", "render.spp=8"] if quick else []
        spec = load_spec(scenes_dir() / "sweeps" / "thesis.toml", quick_sweep)
        result = run_sweep(spec, out / "validation", quiet=True)
        click.echo(table(list(result.rows)))
        step("done")
    click.echo(f"report: {final / result.report_html.relative_to(out)}")
