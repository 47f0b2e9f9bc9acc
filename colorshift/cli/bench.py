"""``colorshift bench``: the speed and accuracy benchmarks (minutes; never part of the tests).

The benchmarks are not part of the library: they live in ``benchmarks/`` of the source checkout
(``python -m benchmarks.bench_render`` there runs one directly) and this command finds that folder
next to the package it runs from; from an installed wheel it says so and exits.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import click

from colorshift.errors import InputError

BENCHES = {"render": "benchmarks.bench_render", "estimators": "benchmarks.bench_estimators",
           "dataset": "benchmarks.bench_dataset"}


@click.command()
@click.option("--only", type=click.Choice(list(BENCHES)), multiple=True,
              help="Run only these benchmarks (repeatable). Default: all.")
@click.option("--out", "out_dir", default="out/bench", show_default=True, type=click.Path(file_okay=False),
              help="Folder for the JSON results each benchmark writes.")
@click.option("--quick", is_flag=True, help="Smaller, faster runs (a smoke test of the benchmarks).")
def bench(only, out_dir, quick):
    """Run the benchmarks: render (beer-lambert vs volpathmis MSE at equal time, a 1920x1080
    pair; full-transport's converged agreement with volpathmis, efficiency, multiply scattered
    share and a large pair against beer-lambert), estimators (1920x1080 pair per method against a loop port and a memory-bandwidth
    floor), dataset (samples per minute with 1 and 2 workers). Each prints a table with the
    baseline measured in the same run."""
    checkout = benchmarks_checkout()
    if str(checkout) not in sys.path:
        sys.path.insert(0, str(checkout))
    for name in (only or BENCHES):
        module = importlib.import_module(BENCHES[name])
        click.echo(f"== {name}")
        if name == "estimators":
            args = ["--json", f"{out_dir}/bench_estimators.json"] + (["--repeats", "5"] if quick else [])
        elif name == "dataset":
            args = ["--out", str(out_dir)] + (["--samples", "4"] if quick else ["--rounds", "2"])
        else:
            args = ["--out", str(out_dir)] + (["--quick"] if quick else [])
        module.main(args)


def benchmarks_checkout() -> Path:
    """The source checkout whose ``benchmarks/`` folder belongs to this package."""
    import colorshift

    root = Path(colorshift.__file__).resolve().parents[1]
    if not (root / "benchmarks" / "bench_render.py").is_file():
        raise InputError("the benchmarks ship with the source repository (benchmarks/), not with the "
                         "installed package; run `colorshift bench` from a checkout installed with "
                         "`pip install -e .` (or `make bench`)")
    return root
