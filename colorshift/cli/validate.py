"""``colorshift validate``: a sweep of cases through every estimator, judged against ground truth."""

from __future__ import annotations

from pathlib import Path

import click


@click.command()
@click.argument("sweep", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="Results folder: results.csv, dmax.csv, report.html, cases/ (resumable).")
@click.option("--no-resume", is_flag=True, help="Recompute every case instead of reusing finished ones.")
@click.option("--update-reference", is_flag=True,
              help="Rewrite the sweep's committed regression reference (its `reference` key) from this run.")
@click.option("--check-reference", is_flag=True,
              help="Compare this run with the sweep's reference; exit 1 and list every difference.")
@click.option("--no-report", is_flag=True, help="Skip report.html.")
@click.option("--overwrite", is_flag=True,
              help="Replace --out when it holds anything but an earlier run of this same spec.")
@click.option("--set", "overrides", multiple=True, metavar="KEY.PATH=VALUE",
              help="Override a sweep-spec key, e.g. --set grid.water='[\"I\"]' --set noise_realisations=2 "
                   "--set dmax.refine_steps=2 (values are TOML, as for render --set). Repeatable.")
@click.option("--quick", is_flag=True,
              help="A first look: every grid axis but depth_m and range_m keeps only its first value, "
                   "and D_max is refined by at most 2 steps.")
@click.option("--max-cases", type=click.IntRange(min=1), default=None,
              help="Compute at most this many new cases, then write what is finished (a rerun resumes).")
@click.option("--quiet", is_flag=True, help="No progress bar.")
def validate(sweep, out_dir, no_resume, update_reference, check_reference, no_report, overwrite,
             overrides, quick, max_cases, quiet):
    """Run the sweep SWEEP (a TOML file, see scenes/sweeps/README.md) into --out.

    Each case is imaged (fast = true: the analytic model; else rendered with Mitsuba), every
    estimator method runs on it, and the metrics against ground truth go to results.csv (one
    row per case x method); dmax.csv holds D_max per setting and criterion, report.html the
    figures. An interrupted run resumes where it stopped. --out must be new, empty or an earlier
    run of the same spec (its .colorshift-run.json marker); --overwrite replaces anything else. For the thesis sweep
    (scenes/sweeps/thesis.toml) the five-case table is printed.
    """
    from colorshift.errors import InputError

    from colorshift.validation import reference as ref
    from colorshift.validation.sweeps import load_spec, run_sweep
    from colorshift.validation.cases.thesis import is_thesis_sweep, table

    spec = load_spec(sweep, list(overrides))
    if quick:
        spec = load_spec(sweep, list(overrides) + quick_overrides(spec))
    if (update_reference or check_reference) and spec.reference_path is None:
        raise InputError(f"sweep {sweep} has no `reference` key; add e.g. reference = \"reference/NAME.json\"")
    result = run_sweep(spec, out_dir, quiet=quiet, resume=not no_resume,
                       report=False if no_report else None, overwrite=overwrite, max_cases=max_cases)
    rows = list(result.rows)
    if is_thesis_sweep(rows):
        click.echo(table(rows))
    ok = sum(1 for r in rows if r["status"] == "ok")
    click.echo(f"{result.n_cases} cases ({result.n_computed} computed, {result.n_resumed} resumed), "
               f"{ok}/{len(rows)} result rows with metrics")
    for row in result.dmax_rows:
        setting = ", ".join(f"{k}={row[k]}" for k in spec.dmax_setting if k in row)
        value = row.get("d_max_m")
        shown = f"{float(value):.1f} m" if value not in (None, "") and value == value else row.get("outcome")
        lo, hi = row.get("d_max_lo_m"), row.get("d_max_hi_m")
        if isinstance(lo, float) and isinstance(hi, float) and lo == lo and hi == hi:
            shown += f" [{lo:.1f}, {hi:.1f}]"
        click.echo(f"D_max [{row.get('criterion')} {row.get('threshold')}] {setting}: {shown} ({row.get('outcome')})")
    if max_cases is not None and result.n_computed + result.n_resumed < result.n_cases:
        click.echo(f"stopped after --max-cases {max_cases}: rerun to resume the rest")
    click.echo(f"results: {result.results_csv}")
    click.echo(f"D_max:   {result.dmax_csv}")
    if result.report_html:
        click.echo(f"report:  {result.report_html}")
    if (Path(out_dir) / "boundary-fit.csv").exists():
        click.echo(f"boundary: {Path(out_dir) / 'boundary.csv'}, {Path(out_dir) / 'boundary-fit.csv'}")
    if update_reference:
        path = ref.write(spec.reference_path, rows)
        click.echo(f"reference rewritten: {path}")
    if check_reference:
        problems = ref.compare(rows, ref.load(spec.reference_path))
        for p in problems:
            click.echo(f"reference: {p}", err=True)
        if problems:
            raise click.exceptions.Exit(1)
        click.echo(f"reference: all {len(rows)} rows within tolerance of {Path(spec.reference_path)}")


def quick_overrides(spec) -> list[str]:
    """``--quick``'s overrides: each grid axis but depth and range cut to its first value,
    ``[dmax] refine_steps`` to at most 2."""
    import json

    from colorshift.validation.sweeps.spec import PATH_AXES

    out = [f"grid.{axis}=[{json.dumps(values[0])}]" for axis, values in spec.grid.items()
           if axis not in PATH_AXES and len(values) > 1
           and isinstance(values[0], (str, int, float, bool))]
    if spec.dmax_refine_steps > 2:
        out.append("dmax.refine_steps=2")
    return out
