"""``colorshift filter-search``: the logistic red filter with the largest D_max proxy."""

from __future__ import annotations

import json

import click

from colorshift.errors import InputError


def _floats(text: str, name: str) -> tuple:
    try:
        vals = tuple(float(x) for x in str(text).split(",") if x.strip())
    except ValueError:
        raise InputError(f"--{name} must be comma-separated numbers, not {text!r}") from None
    if not vals:
        raise InputError(f"--{name} needs at least one value")
    return vals


@click.command("filter-search")
@click.option("--camera", default="Nikon 5100 (NPL)", show_default=True,
              help="Camera sensitivities: a registry name or a CSV (wavelength_nm,red,green,blue).")
@click.option("--water", "water_type", default="IB", show_default=True, help="Jerlov water type (I ... 9C).")
@click.option("--temperature", "temperature_c", default=27.55, show_default=True, type=float, help="Water temperature, C.")
@click.option("--salinity", "salinity_psu", default=34.6, show_default=True, type=float, help="Salinity, PSU.")
@click.option("--depth", "camera_depth_m", default=5.0, show_default=True, type=float,
              help="Camera (and object) depth, m; the path grows with range from there.")
@click.option("--sun-zenith", "sun_zenith_deg", default=30.0, show_default=True, type=float, help="Sun zenith angle, deg.")
@click.option("--bit-depth", default=8, show_default=True, type=int, help="Pipeline bit depth: 8, 10, 12, 14 or 16.")
@click.option("--exposure", type=click.Choice(["auto", "locked"]), default="auto", show_default=True,
              help="Per-image auto-exposure (green at 18 % of the full well, the GoPro's) or the "
                   "unfiltered image's for both.")
@click.option("--full-well", "full_well_electrons", default=10000.0, show_default=True, type=float,
              help="Full-well capacity, electrons.")
@click.option("--read-noise", "read_noise_electrons", default=3.0, show_default=True, type=float,
              help="Read noise, electrons.")
@click.option("--block", "block_px", default=8, show_default=True, type=int,
              help="Object size b (b x b pixels) whose path resolution is judged.")
@click.option("--threshold", "threshold_m", default=0.5, show_default=True, type=float,
              help="The proxy D_max is the longest path with sigma_P of the object <= this, m.")
@click.option("--midpoints", default=None, help="Cut-on wavelengths l_50 to try, nm, comma-separated "
              "(default 540,550,...,640).")
@click.option("--widths", default=None, help="Edge widths w to try, nm (default 5,9,15,25,40).")
@click.option("--floors", default=None, help="Floor transmittances to try, 0-1 (default 0,0.02,0.05,0.1,0.2,0.3,0.5).")
@click.option("--out", "out_csv", type=click.Path(dir_okay=False), default=None,
              help="Write the best filter's curve here (CSV wavelength_nm,transmittance; usable as camera.filters).")
@click.option("--format", "fmt", type=click.Choice(["table", "json"]), default="table", show_default=True)
def filter_search(camera, water_type, temperature_c, salinity_psu, camera_depth_m, sun_zenith_deg,
                  bit_depth, exposure, full_well_electrons, read_noise_electrons, block_px, threshold_m,
                  midpoints, widths, floors, out_csv, fmt):
    """Search logistic red filters (cut-on l_50, edge width w, floor T_short; plateau 0.92) for
    the largest D_max proxy for a camera, water and pipeline, beside the Flip4 Dive and Deep
    models. The proxy is the longest light path at which the noise-limited path resolution of a
    b x b pixel grey object stays within --threshold (docs: validation/filter_search.py).

    Example: colorshift filter-search --water IB --bit-depth 8 --out best-filter.csv
    """
    from colorshift.validation import filter_search as fs

    setting = fs.Setting(camera=camera, water_type=water_type, temperature_c=temperature_c,
                         salinity_psu=salinity_psu, sun_zenith_deg=sun_zenith_deg,
                         camera_depth_m=camera_depth_m, bit_depth=bit_depth, exposure=exposure,
                         full_well_electrons=full_well_electrons,
                         read_noise_electrons=read_noise_electrons, block_px=block_px,
                         threshold_m=threshold_m)
    grid = {}
    for name, text, lo, hi in (("midpoints", midpoints, 360.0, 830.0), ("widths", widths, 0.1, 200.0),
                               ("floors", floors, 0.0, 0.92)):
        if text is not None:
            vals = _floats(text, name)
            if any(not lo <= v <= hi for v in vals):
                raise InputError(f"--{name} values must lie in {lo:g}-{hi:g}")
            grid[{"midpoints": "midpoints_nm", "widths": "widths_nm", "floors": "floors"}[name]] = vals
    res = fs.search(setting, **grid)
    best, (dive, deep) = res["best"], res["flip4"]
    if out_csv:
        fs.write_filter_csv(out_csv, best, setting)
    rows = [dive.row(), deep.row(), {**best.row(), "name": "best: " + best.name}]
    if fmt == "json":
        click.echo(json.dumps({"setting": setting.__dict__, "filters": rows, "csv": out_csv,
                               "n_tried": len(res["scores"])}, indent=2))
        return
    click.echo(f"# {setting.camera}, water {setting.water_type} ({setting.temperature_c:g} C, "
               f"{setting.salinity_psu:g} PSU), depth {setting.camera_depth_m:g} m, sun "
               f"{setting.sun_zenith_deg:g} deg, {setting.bit_depth}-bit, exposure {setting.exposure}; proxy D_max = longest path with "
               f"sigma_P({setting.block_px}x{setting.block_px} px) <= {setting.threshold_m:g} m "
               f"(grid ends at {fs.PATH_MAX_M:g} m); {len(res['scores'])} filters tried")
    click.echo(f"{'filter':<34} {'l50_nm':>7} {'w_nm':>6} {'floor':>6} {'proxy_dmax_m':>13} {'sigma@10m_m':>12}")
    for r in rows:
        click.echo(f"{r['name']:<34} {r['midpoint_nm']:>7g} {r['width_nm']:>6g} {r['floor']:>6g} "
                   f"{r['dmax_proxy_m']:>13.2f} {r['sigma_at_10m_m']:>12.4f}")
    if out_csv:
        click.echo(f"# best curve written to {out_csv} (use it as camera.filters = [\"{out_csv}\"])")
