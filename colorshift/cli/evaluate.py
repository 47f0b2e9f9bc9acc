"""``colorshift evaluate``: score a dataset against any estimator or a folder of predicted maps."""

from __future__ import annotations

import click


@click.command()
@click.argument("dataset", type=click.Path(file_okay=False))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="Results folder: results.csv (one row per sample x method), dmax.csv, report.html.")
@click.option("--method", "methods", multiple=True, metavar="NAME",
              help="A built-in method or baseline, 'module:function', or a name registered in the "
                   "entry-point group colorshift.estimators (repeatable). Default without "
                   "--predictions: thesis, beer-lambert, absolute, constant, red-channel, udcp.")
@click.option("--predictions", type=click.Path(file_okay=False),
              help="Folder of predicted maps: <sample_id>.npy / .exr (float) / .png (16-bit) and "
                   "quantity.json (see docs/evaluate.md).")
@click.option("--quantity", metavar="KIND[,SCALE[,SENSE]]",
              help="What the predictions are, overriding quantity.json: kind range, z or path; scale "
                   "absolute (default) or relative; sense +1 (larger = farther, default) or -1.")
@click.option("--png-scale-m", type=float, default=None,
              help="Metres per count of 16-bit PNG predictions (default 0.001).")
@click.option("--input", "estimator_input", default="images", show_default=True,
              help="What methods see: the processed 'images' (PNG, as sweeps) or the 'linear' EXRs.")
@click.option("--split", default=None, help="Score only the samples of this split (train, val, test).")
@click.option("--no-report", is_flag=True, help="Skip report.html.")
@click.option("--no-resume", is_flag=True, help="Score every sample again instead of reusing finished ones.")
@click.option("--overwrite", is_flag=True,
              help="Replace --out when it holds anything but an earlier evaluation with the same inputs.")
@click.option("--quiet", is_flag=True, help="No progress line.")
def evaluate(dataset, out_dir, methods, predictions, quantity, png_scale_m, estimator_input, split,
             no_report, no_resume, overwrite, quiet):
    """Score DATASET (a `colorshift dataset generate` folder) into --out.

    Every sample is judged against its ground truth by what the prediction declares it is
    (range, z or path; absolute or relative; sense), with the metrics of `colorshift validate`,
    beside the no-information constant. A prediction that looks mis-declared is warned about.
    --out must be new, empty or an earlier evaluation with the same inputs and options; an
    interrupted evaluation resumes from its finished samples (OUT/samples/<id>.json).
    """
    import warnings

    from colorshift.errors import InputError, check_range

    from colorshift.validation.evaluate import evaluate_dataset
    from colorshift.validation.evaluate.score import QuantityWarning, no_better_than_constant

    if quantity and not predictions:
        raise InputError("--quantity describes --predictions; give the prediction folder too "
                         "(a method declares its own quantity)")
    if png_scale_m is not None:
        check_range(png_scale_m, 1e-9, 1e3, name="--png-scale-m", unit="m")

    def progress(i, n):
        if not quiet and (i == n or i % 10 == 0):
            click.echo(f"scored sample {i}/{n}", err=True)

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", QuantityWarning)
        result = evaluate_dataset(dataset, out_dir, methods=methods or None, predictions=predictions,
                                  quantity=quantity, estimator_input=estimator_input,
                                  png_scale_m=png_scale_m, split=split, report=not no_report,
                                  on_sample=progress, resume=not no_resume, overwrite=overwrite)
    n_q = sum(1 for w in caught if issubclass(w.category, QuantityWarning))
    for w in caught:
        if not issubclass(w.category, QuantityWarning):
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    rows = result.rows
    for m, (n, k) in no_better_than_constant(rows).items():
        med = sorted(r["spearman"] for r in rows if r["method"] == m and r["spearman"] == r["spearman"])
        rho = f"median Spearman {med[len(med) // 2]:.2f}" if med else "no rank correlation"
        verdict = ("does no better than the constant (no-information) predictor in any sample"
                   if k == 0 else f"beats the constant predictor in {k} of {n} samples")
        click.echo(f"{m}: {rho}; {verdict}")
    bad = [r for r in rows if r.get("status") != "ok"]
    if bad:
        click.echo(f"{len(bad)} of {len(rows)} rows without metrics (see the status column)", err=True)
    if n_q:
        first = next(r for r in rows if r.get("quantity_check"))
        click.echo(f"warning: {n_q} prediction(s) look mis-declared, e.g. {first['method']} on "
                   f"{first['sample_id']}: {first['quantity_check']}", err=True)
    click.echo(f"results: {result.results_csv}")
    click.echo(f"D_max:   {result.dmax_csv}")
    if result.report_html:
        click.echo(f"report:  {result.report_html}")
