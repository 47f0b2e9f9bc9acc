"""``colorshift calibrate``: fit the water of a prior from one pair and one known range.

The field workflow of :mod:`colorshift.estimator.calibrate`: a diver knows the camera, the filter,
the sun and the depth (the pair's meta.json, whose water is only a first guess) and one measured
distance in the frame (a laser rangefinder's spot, or a board at a taped distance). The command
fits the water's attenuation on the Jerlov ladder (at the meta's temperature and salinity) so
that the beer-lambert estimator puts the known region at the known range, and writes the fitted
prior for ``colorshift estimate --prior``.
"""

from __future__ import annotations

from pathlib import Path

import click

from colorshift.errors import InputError


def parse_box(text: str, shape) -> tuple[slice, slice]:
    """ROW0,COL0,ROW1,COL1 (pixels, ends exclusive) -> (rows, cols), checked against shape."""
    try:
        r0, c0, r1, c1 = (int(t) for t in str(text).replace(" ", "").split(","))
    except ValueError:
        raise InputError(f"--box must be ROW0,COL0,ROW1,COL1 in pixels (e.g. 10,20,16,26), not {text!r}") from None
    h, w = shape[:2]
    if not (0 <= r0 < r1 <= h and 0 <= c0 < c1 <= w):
        raise InputError(f"--box {text} is not inside the {w} x {h} image with ROW0 < ROW1 and COL0 < COL1")
    return slice(r0, r1), slice(c0, c1)


@click.command()
@click.option("--unfiltered", "unfiltered_path", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="The image taken without a filter (as for colorshift estimate).")
@click.option("--filtered", "filtered_path", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="The image taken through the red filter, same format and size.")
@click.option("--meta", "meta_path", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="meta.json of the pair: camera, filter, sun, depth, ISP and exposures; its water "
                   "type is the first guess where the search starts.")
@click.option("--box", "box_text", required=True, metavar="ROW0,COL0,ROW1,COL1",
              help="The pixels at the known range (ends exclusive): the rangefinder's spot or the "
                   "board.")
@click.option("--range", "known_range_m", required=True, type=click.FloatRange(min=0.01, max=1000.0),
              help="The measured distance from the camera to the box's surface, m.")
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="Where to write the fitted prior (JSON), for colorshift estimate --prior.")
@click.option("--force", is_flag=True, default=False, help="Replace --out if it exists.")
def calibrate(unfiltered_path, filtered_path, meta_path, box_text, known_range_m, out_path, force):
    """Fit the water of the pair's prior from the pair and one known range; write the prior.

    Example: colorshift calibrate --unfiltered out/pair/unfiltered.png --filtered
    out/pair/filtered.png --meta out/pair/meta.json --box 60,100,70,110 --range 2.0 --out
    out/fitted-prior.json, then colorshift estimate ... --prior out/fitted-prior.json.
    """
    import numpy as np

    from colorshift.cli.pair_check import check_pair_matches_meta
    from colorshift.estimator import io as eio
    from colorshift.estimator import prior as eprior
    from colorshift.estimator.calibrate import calibrate_water
    from colorshift.validation import mismatch, priors

    out_path = Path(out_path)
    if out_path.exists() and not force:
        raise InputError(f"{out_path} exists; give --force to replace it")
    if out_path.resolve() in {Path(p).resolve() for p in (unfiltered_path, filtered_path, meta_path)}:
        raise InputError(f"--out {out_path} is one of the inputs")
    u, u_info = eio.read_image(unfiltered_path)
    f, f_info = eio.read_image(filtered_path)
    if u_info["format"] != f_info["format"]:
        raise InputError(f"the pair must share one format: {u_info['format']} and {f_info['format']}")
    meta = priors.load_meta(meta_path)
    check_pair_matches_meta(meta, meta_path, unfiltered_path=unfiltered_path, filtered_path=filtered_path,
                            u=u, f=f, u_info=u_info, crop=False)
    rows, cols = parse_box(box_text, u.shape)
    region = np.zeros(u.shape[:2], bool)
    region[rows, cols] = True
    prior = priors.prior_from_meta(meta)
    desc = prior.description
    labels, att, absn = mismatch.ladder_family(meta, temperature_c=desc.get("temperature_c"),
                                               salinity_psu=desc.get("salinity_psu"))
    options = {"kind": "radiance"} if u_info["kind"] == "radiance" else {}
    fit = calibrate_water(u, f, prior=prior, known_range_m=float(known_range_m), region=region,
                          family_attenuation_per_m=att, family_absorption_per_m=absn, family_labels=labels,
                          start_index=mismatch.ladder_index(desc.get("water")), **options)
    eprior.save(fit.prior, out_path)
    click.echo(f"calibrated water: position {fit.index:.3f} on the Jerlov ladder "
               f"({', '.join(labels)}), nearest {fit.nearest_label}; known path {fit.known_path_m:.3f} m, "
               f"estimated {fit.estimated_path_m:.3f} m (residual {fit.residual_m:+.3f} m) after "
               f"{fit.evaluations} evaluations")
    for note in fit.notes:
        click.echo(f"note: {note}")
    click.echo(f"prior: {out_path}")
