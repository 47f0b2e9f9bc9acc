"""``colorshift estimate``: distance maps from one filtered/unfiltered image pair."""

from __future__ import annotations

import json
import time
from pathlib import Path

import click

from colorshift.errors import InputError
from colorshift.estimator.options import METHODS, NORMALS, THESIS_COEFFICIENTS, THESIS_SIGNS



def _parse_anchor(text):
    if text is None:
        return None
    parts = [t for t in str(text).replace(" ", "").split(",") if t]
    try:
        row, col, rng = int(parts[0]), int(parts[1]), float(parts[2])
        if len(parts) != 3:
            raise ValueError
    except (ValueError, IndexError):
        raise InputError(f"--anchor must be ROW,COL,RANGE_M (e.g. 540,960,2.0), not {text!r}") from None
    return row, col, rng


def _say(msg: str, quiet: bool):
    if not quiet:
        click.echo(f"colorshift estimate: {msg}", err=True)


@click.command()
@click.option("--unfiltered", "unfiltered_path", required=True,
              type=click.Path(dir_okay=False, path_type=Path),
              help="The image taken without a filter: PNG (8 or 16 bit) or JPEG after the camera "
                   "pipeline, or EXR with linear camera RGB in channels R, G, B.")
@click.option("--filtered", "filtered_path", required=True,
              type=click.Path(dir_okay=False, path_type=Path),
              help="The image taken through the red filter, same format and size.")
@click.option("--method", "method", required=True, type=click.Choice(METHODS),
              help="thesis: the 2017 MATLAB appendix exactly (relative maps red/green/blue/rgb). "
                   "beer-lambert: linear signal, exposure and per-channel effective attenuation "
                   "from the spectral model (path_m, m of water). absolute: range_m from the "
                   "camera depth and optics (needs --meta or --prior), or from one known range "
                   "(--anchor).")
@click.option("--meta", "meta_path", type=click.Path(dir_okay=False, path_type=Path),
              default=None, help="meta.json of the pair (camera, filter, water, sun, ISP, "
                                 "exposures): the estimator's optics prior is built from it, "
                                 "exactly the optics that made the pair. beer-lambert and "
                                 "absolute need it or --prior.")
@click.option("--prior", "prior_path", type=click.Path(dir_okay=False, path_type=Path),
              default=None, help="A saved optics prior (JSON, as written to --out/prior.json) "
                                 "to use instead of --meta: edit one to estimate with other "
                                 "water, filter, camera or exposures than the pair's "
                                 "(docs/estimators.md, The prior).")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="Folder to create with maps.exr (one float32 channel per map, plus 'valid'), "
                   "result.json, prior.json (the optics prior used, when one was: edit it and "
                   "give it back with --prior) and figures/*.png. Written to a temporary folder first and "
                   "renamed at the end, so nothing is left half-written.")
@click.option("--coefficients", default="appendix", show_default=True,
              type=click.Choice(THESIS_COEFFICIENTS),
              help="thesis only: phi per channel, as the appendix uses them, as Table 3 prints "
                   "them, or the absorption of the prior's water (corrected; needs --meta or "
                   "--prior).")
@click.option("--sign", default="appendix", show_default=True,
              type=click.Choice(THESIS_SIGNS),
              help="thesis only: log(F/U)/(-phi) as the appendix computes it, or eq. 3.2.")
@click.option("--crop", is_flag=True, default=False,
              help="Cut the filtered image to the unfiltered one's size from the top-left corner "
                   "(what the appendix did silently) instead of refusing different sizes.")
@click.option("--anchor", "anchor_text", default=None, metavar="ROW,COL,RANGE_M",
              help="absolute only: a known range (m) at one pixel (a laser rangefinder); "
                   "switches absolute to anchor mode.")
@click.option("--min-snr", "min_snr", default=3.0, show_default=True, type=float,
              help="beer-lambert/absolute: pixel-channels with a signal-to-noise ratio below "
                   "this in either image are masked.")
@click.option("--normal", default="auto", show_default=True,
              type=click.Choice(NORMALS),
              help="beer-lambert/absolute: surface orientation assumed for the sun/sky balance "
                   "(auto: square to the camera's optical axis).")
@click.option("--segment", is_flag=True, default=False,
              help="beer-lambert: mask open water and sand found from the blue channel.")
@click.option("--figures/--no-figures", default=True, show_default=True,
              help="Draw the 3-D mesh figures (straight-on and rotated views) as PNG.")
@click.option("--max-grid", default=160, show_default=True, type=click.IntRange(8, 2000),
              help="Largest number of mesh nodes per side in the figures (maps are decimated).")
@click.option("--force", is_flag=True, default=False,
              help="Replace --out if it exists (only once the new results are complete).")
@click.option("--quiet", is_flag=True, default=False, help="No progress lines on stderr.")
def estimate(unfiltered_path, filtered_path, method, meta_path, prior_path, out_dir, coefficients,
             sign, crop, anchor_text, min_snr, normal, segment, figures, max_grid, force, quiet):
    """Turn an image pair into distance maps with one estimator and write them to --out.

    Example: colorshift estimate --unfiltered out/pair/unfiltered.png --filtered
    out/pair/filtered.png --meta out/pair/meta.json --method beer-lambert --out out/maps

    With a deliberately different prior: edit out/maps/prior.json (e.g. its attenuation_per_m)
    and run again with --prior out/maps/prior.json instead of --meta.
    """
    import numpy as np

    import colorshift.estimator
    from colorshift.estimator import io as eio
    from colorshift.estimator import prior as eprior

    anchor = _parse_anchor(anchor_text)
    if anchor is not None and method != "absolute":
        raise InputError("--anchor is only for --method absolute")
    from colorshift.files import check_output_folder

    out_dir = Path(out_dir)
    inputs = [unfiltered_path, filtered_path, meta_path, prior_path]
    check_output_folder(out_dir, overwrite=force, flag="--force", inputs=inputs)
    t0 = time.perf_counter()
    _say(f"reading {unfiltered_path} and {filtered_path}", quiet)
    u, u_info = eio.read_image(unfiltered_path)
    f, f_info = eio.read_image(filtered_path)
    if u_info["format"] != f_info["format"] or u_info["bit_depth"] != f_info["bit_depth"]:
        raise InputError(f"the pair must share one format: unfiltered is {u_info['format']} "
                         f"({u_info['bit_depth'] or 'float'} bit), filtered {f_info['format']} "
                         f"({f_info['bit_depth'] or 'float'} bit)")
    if meta_path is not None and prior_path is not None:
        raise InputError("give --meta or --prior, not both: the prior replaces what meta.json says")
    needs_prior = method != "thesis" or coefficients == "corrected"
    if needs_prior and meta_path is None and prior_path is None:
        what = f"--method {method}" if method != "thesis" else "--coefficients corrected"
        raise InputError(f"{what} needs the render metadata (--meta meta.json) or a saved "
                         "prior (--prior prior.json)")
    from colorshift.validation import priors

    meta = priors.load_meta(meta_path) if meta_path is not None else None
    if meta is not None:
        from colorshift.cli.pair_check import check_pair_matches_meta

        check_pair_matches_meta(meta, meta_path, unfiltered_path=unfiltered_path, filtered_path=filtered_path,
                                u=u, f=f, u_info=u_info, crop=crop)
    prior = None
    if prior_path is not None:
        prior = eprior.load(prior_path)
    elif meta is not None and needs_prior:
        prior = priors.prior_from_meta(meta)          # exactly the optics that made the pair
    options = {}
    if method == "thesis":
        options.update(coefficients=coefficients, sign=sign, crop=crop)
    else:
        options.update(min_snr=min_snr, normal=normal, crop=crop)
        if u_info["kind"] == "radiance":
            options["kind"] = "radiance"
        if method == "beer-lambert":
            options["segment"] = segment
        if method == "absolute" and anchor is not None:
            options.update(mode="anchor", anchor=anchor)
    if segment and method != "beer-lambert":
        raise InputError("--segment is only for --method beer-lambert")
    _say(f"estimating ({method}) on {u.shape[1]}x{u.shape[0]} pixels", quiet)
    result = colorshift.estimator.estimate(method, u, f, prior=prior, **options)

    from colorshift.files import atomic_folder

    with atomic_folder(out_dir, overwrite=force, flag="--force", inputs=inputs) as tmp:
        maps = dict(result.maps)
        maps["valid"] = result.valid.astype(np.float32)
        _say("writing maps.exr", quiet)
        eio.write_exr(tmp / "maps.exr", maps)
        written = ["maps.exr"]
        if prior is not None:
            eprior.save(prior, tmp / "prior.json")
            written.append("prior.json")
        if figures:
            from colorshift.estimator import figures as figs

            fig_dir = tmp / "figures"
            fig_dir.mkdir()
            _say("drawing mesh figures", quiet)
            if method == "thesis":
                tm = result.extras["thesis_maps"]
                paths = figs.thesis_figures(tm, fig_dir, unfiltered=u if u.dtype == np.uint8 else None,
                                            filtered=f if f.dtype == np.uint8 else None,
                                            max_grid=max_grid)
            else:
                paths = figs.result_figures(result, fig_dir, max_grid=max_grid)
            written += [f"figures/{p.name}" for p in paths]
        summary = result.summary()
        summary.update({"inputs": {"unfiltered": str(unfiltered_path), "filtered": str(filtered_path),
                                   "meta": None if meta_path is None else str(meta_path),
                                   "prior": None if prior_path is None else str(prior_path),
                                   "format": u_info},
                        "options": {k: (list(v) if isinstance(v, tuple) else v)
                                    for k, v in options.items()},
                        "files": written + ["result.json"],
                        "seconds": round(time.perf_counter() - t0, 3)})
        (tmp / "result.json").write_text(json.dumps(summary, indent=2, default=str) + "\n")
    stats = summary["primary_stats"]
    click.echo(f"{method}: {result.primary} ({result.quantity}, sense {result.sense:+d}), "
               f"{summary['valid_pixels']} of {u.shape[0] * u.shape[1]} pixels valid"
               + (f", median {stats['median']:.4g}" if stats else ""))
    masked = {k: v for k, v in result.masked.items() if v}
    if masked:
        click.echo("masked: " + ", ".join(f"{k} {v}" for k, v in sorted(masked.items())))
    click.echo(f"wrote {out_dir}")
