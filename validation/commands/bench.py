"""``colorshift bench``: the speed and accuracy benchmarks (minutes; never part of the tests)."""

from __future__ import annotations

import importlib

import click

BENCHES = {"render": "validation.bench_render", "estimators": "validation.bench_estimators",
           "dataset": "validation.bench_dataset"}


@click.command()
@click.option("--only", type=click.Choice(list(BENCHES)), multiple=True,
              help="Run only these benchmarks (repeatable). Default: all.")
@click.option("--out", "out_dir", default="out/bench", show_default=True, type=click.Path(file_okay=False),
              help="Folder for the JSON results each benchmark writes.")
@click.option("--quick", is_flag=True, help="Smaller, faster runs (a smoke test of the benchmarks).")
def bench(only, out_dir, quick):
    """Run the benchmarks: render (beer-lambert vs volpathmis MSE at equal time, a 1920x1080
    pair), estimators (1920x1080 pair per method against a loop port and a memory-bandwidth
    floor), dataset (samples per minute with 1 and 2 workers). Each prints a table with the
    baseline measured in the same run."""
    for name in (only or BENCHES):
        try:
            module = importlib.import_module(BENCHES[name])
        except ImportError:
            click.echo(f"benchmark {name}: not available in this build", err=True)
            continue
        click.echo(f"== {name}")
        if name == "estimators":
            args = ["--json", f"{out_dir}/bench_estimators.json"] + (["--repeats", "5"] if quick else [])
        elif name == "dataset":
            args = ["--out", str(out_dir)] + (["--samples", "4"] if quick else ["--rounds", "2"])
        else:
            args = ["--out", str(out_dir)] + (["--quick"] if quick else [])
        module.main(args)
