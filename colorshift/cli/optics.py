"""``colorshift optics``: a(l), b(l), c(l) of a water body at chosen wavelengths."""

from __future__ import annotations

import json

import click

from colorshift.errors import InputError


@click.command()
@click.option("--water", "water_type", default="pure", show_default=True,
              help="Water type: pure, a Jerlov type (I, IA, IB, II, III, 1C, 3C, 5C, 7C, 9C).")
@click.option("--temperature", "temperature_c", default=20.0, show_default=True, type=str,
              help="Water temperature in C (-2 to 40).")
@click.option("--salinity", "salinity_psu", default=35.0, show_default=True, type=str,
              help="Practical salinity in PSU (0 to 42). With --water pure, 0 is pure water "
                   "and anything above is pure sea water.")
@click.option("--wavelengths", default="440,510,620", show_default=True,
              help="Comma-separated wavelengths in nm, within 360-830.")
@click.option("--source", default="auto", show_default=True,
              help="Jerlov data set: auto, williamson2022 or solonenko2015.")
@click.option("--format", "fmt", type=click.Choice(["table", "json"]), default="table",
              show_default=True, help="Output format.")
def optics(water_type, temperature_c, salinity_psu, wavelengths, source, fmt):
    """Print absorption a, scattering b and attenuation c = a + b (1/m) of a water body.

    Example: colorshift optics --water IB --temperature 27.55 --salinity 34.6
    """
    from colorshift.errors import check_range
    from colorshift.sim.spectral import parse_wavelength_list
    from colorshift.sim.water import water_body

    t = check_range(temperature_c, -2.0, 40.0, name="temperature", unit="C")
    s = check_range(salinity_psu, 0.0, 42.0, name="salinity", unit="PSU")
    wl = parse_wavelength_list(wavelengths)
    if water_type == "custom":
        raise InputError("--water custom needs constituent parameters; use a scene file's "
                         "[water] table for custom water")
    body = water_body(water_type, temperature_c=t, salinity_psu=s, source=source)
    a, b, c = body.a(wl), body.b(wl), body.c(wl)
    rows = [{"wavelength_nm": float(w), "a_per_m": float(x), "b_per_m": float(y), "c_per_m": float(z)}
            for w, x, y, z in zip(wl, a, b, c)]
    if fmt == "json":
        click.echo(json.dumps({"water": body.describe(), "coefficients": rows}, indent=2))
        return
    click.echo(f"# water {water_type} at {t:g} C, {s:g} PSU (source: {body.source})")
    click.echo(f"{'wavelength_nm':>13}  {'a_per_m':>10}  {'b_per_m':>10}  {'c_per_m':>10}")
    for row in rows:
        click.echo(f"{row['wavelength_nm']:>13g}  {row['a_per_m']:>10.5f}  {row['b_per_m']:>10.5f}  "
                   f"{row['c_per_m']:>10.5f}")
    for note in body.notes:
        click.echo(f"# note: {note}")
