"""``colorshift dataset``: generate benchmark datasets from a spec, and verify them."""

from __future__ import annotations

import click


@click.group()
def dataset():
    """Benchmark datasets: many seeded renders with ground truth, a manifest, checksums.

    `colorshift dataset generate SPEC.toml --out DIR` renders every sample of a dataset spec
    (scenes/datasets/README.md); `colorshift dataset verify DIR` checks it. In Python,
    `colorshift.validation.datasets.open(DIR)` iterates the samples as arrays plus metadata.
    """


@dataset.command()
@click.argument("spec", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="Dataset folder: created if new; if it holds an unfinished (or finished) dataset of the "
                   "same spec, seed and package versions, only the missing samples are rendered (resume).")
@click.option("--workers", type=int, default=None, metavar="N",
              help="Local worker processes (default: the number of CPUs). Each renders one sample at a "
                   "time on --threads-per-worker Dr.Jit threads. Not with --scheduler.")
@click.option("--threads-per-worker", type=int, default=1, show_default=True, metavar="T",
              help="Dr.Jit (LLVM) threads in each worker, local or Dask. 1 lets N workers use N cores "
                   "without contention.")
@click.option("--scheduler", metavar="ADDRESS", default=None,
              help="Render on a Dask distributed cluster instead, e.g. tcp://10.0.0.1:8786 (needs the "
                   "'dask' extra; --out must be a folder every worker sees at the same path; start "
                   "workers with --nthreads 1). See docs/datasets.md for SLURM with dask-jobqueue.")
@click.option("--seed", type=int, default=None,
              help="Root seed, replacing the spec's `seed` (same spec and seed: the same dataset, bit for bit).")
@click.option("--quiet", is_flag=True,
              help="No progress bar, for log files: one plain progress line (count, rate, ETA) on "
                   "stderr per minute, the closing summary line and errors.")
def generate(spec, out_dir, workers, threads_per_worker, scheduler, seed, quiet):
    """Render every sample of SPEC (a dataset spec TOML) into --out.

    Sample i depends only on the root seed and i, so 1 or N workers, or a Dask cluster, give the
    same files byte for byte. Each sample folder (samples/<id>/) holds the files of `colorshift
    render`, sample.json (seeds, parameters, sha256 of every other file) and timing.json
    (wall-clock time and host; not checksummed). Every folder appears complete or not at all,
    so a killed run (even kill -9) is resumed by the same command. When every sample is there,
    manifest.parquet and manifest.csv list them: paths, parameters, seeds, checksums, versions.
    """
    from colorshift.validation.datasets.run import DatasetError, generate as run

    try:
        summary = run(spec, out_dir, workers=workers, scheduler=scheduler,
                      threads_per_worker=threads_per_worker, seed=seed, progress="log" if quiet else True)
    except DatasetError as exc:
        raise _Failed(str(exc)) from None
    if not summary.rendered:
        click.echo(f"dataset {summary.out_dir}: all {summary.n_samples} samples already there; manifest rewritten "
                   f"in {summary.seconds:.1f} s")
        return
    where = f"Dask at {scheduler}" if scheduler else f"{summary.workers} worker(s)"
    click.echo(f"dataset {summary.out_dir}: {summary.n_samples} samples ({summary.rendered} rendered, "
               f"{summary.existing} already there) on {where} in {summary.seconds:.1f} s, "
               f"{summary.samples_per_minute:.1f} samples/min")


@dataset.command()
@click.argument("directory", type=click.Path(file_okay=False))
@click.option("--quiet", is_flag=True, help="No progress bar; problems and the summary line only.")
def verify(directory, quiet):
    """Check the dataset in DIRECTORY against its manifest.

    Every file listed must be present with its size and sha256; JSON, EXR and PNG/JPEG files must
    read, with the image size of the manifest; ground-truth maps must be finite and physically
    consistent (ranges >= 0, z <= range, path = sun_path + range, normals of length <= 1, ...);
    leftovers of an interrupted run and unlisted files are reported. Exit status 0 when the
    dataset is whole, else each problem on its own line and exit status 1.
    """
    from colorshift.validation.datasets.verify import verify as check

    problems = check(directory, progress=not quiet)
    for p in problems:
        click.echo(str(p))
    if problems:
        raise _NotWhole(f"{directory}: {len(problems)} problem(s)")
    click.echo(f"{directory}: whole")


class _Failed(click.ClickException):
    """Exit status 1 with one line, in the CLI's style (click returns, not raises, a plain Exit here)."""

    exit_code = 1
    prefix = "colorshift: error: "

    def show(self, file=None):
        click.echo(f"{self.prefix}{self.message}", err=True)


class _NotWhole(_Failed):
    prefix = "colorshift: "
