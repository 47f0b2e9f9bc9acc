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
@click.option("--kd-calibration", "kd_calibration", default="jerlov1976", show_default=True,
              help="Jerlov types: jerlov1976 (absorption fitted so Kd matches Jerlov 1976) or none.")
@click.option("--kd", "with_kd", is_flag=True,
              help="Also compute Kd(l) by radiative transfer (seeded plane-parallel Monte Carlo, sun at "
                   "30 deg) at Jerlov's wavelengths 400-700 nm and print it beside Jerlov's (1976) Kd.")
@click.option("--kd-photons", default=10000, show_default=True, type=click.IntRange(1000, 10_000_000),
              help="Photons per batch (4 batches) for --kd.")
@click.option("--format", "fmt", type=click.Choice(["table", "json"]), default="table",
              show_default=True, help="Output format.")
def optics(water_type, temperature_c, salinity_psu, wavelengths, source, kd_calibration, with_kd, kd_photons, fmt):
    """Print absorption a, scattering b and attenuation c = a + b (1/m) of a water body.

    Example: colorshift optics --water IB --temperature 27.55 --salinity 34.6

    With --kd: Kd by radiative transfer beside Jerlov's Table XXVII and their ratio.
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
    from colorshift.errors import check_choice
    from colorshift.sim.water.jerlov_kd import KD_CALIBRATIONS

    check_choice(kd_calibration, KD_CALIBRATIONS, name="--kd-calibration")
    body = water_body(water_type, temperature_c=t, salinity_psu=s, source=source, kd_calibration=kd_calibration)
    a, b, c = body.a(wl), body.b(wl), body.c(wl)
    rows = [{"wavelength_nm": float(w), "a_per_m": float(x), "b_per_m": float(y), "c_per_m": float(z)}
            for w, x, y, z in zip(wl, a, b, c)]
    kd_rows = _kd_rows(body, kd_photons) if with_kd else None
    if fmt == "json":
        out = {"water": body.describe(), "coefficients": rows}
        if kd_rows is not None:
            out["kd"] = kd_rows
        click.echo(json.dumps(out, indent=2))
        return
    click.echo(f"# water {water_type} at {t:g} C, {s:g} PSU (source: {body.source})")
    click.echo(f"{'wavelength_nm':>13}  {'a_per_m':>10}  {'b_per_m':>10}  {'c_per_m':>10}")
    for row in rows:
        click.echo(f"{row['wavelength_nm']:>13g}  {row['a_per_m']:>10.5f}  {row['b_per_m']:>10.5f}  "
                   f"{row['c_per_m']:>10.5f}")
    if kd_rows is not None:
        click.echo("# Kd by plane-parallel Monte Carlo (colorshift.sim.water.kd_monte_carlo; sun 30 deg, "
                   "mean over the first attenuation depth, sigma from 4 seeded batches)")
        click.echo(f"{'wavelength_nm':>13}  {'kd_model':>9}  {'sigma':>7}  {'kd_jerlov':>9}  {'ratio':>6}")
        for row in kd_rows:
            jer = "" if row["kd_jerlov_per_m"] is None else f"{row['kd_jerlov_per_m']:>9.4f}"
            ratio = "" if row["ratio"] is None else f"{row['ratio']:>6.3f}"
            click.echo(f"{row['wavelength_nm']:>13g}  {row['kd_per_m']:>9.4f}  {row['sigma_per_m']:>7.4f}  "
                       f"{jer:>9}  {ratio:>6}")
    for note in body.notes:
        click.echo(f"# note: {note}")


def _kd_rows(body, photons: int) -> list[dict]:
    import numpy as np

    from colorshift.sim.water.jerlov_kd import jerlov_kd
    from colorshift.sim.water.jerlov_types import JERLOV_TYPES
    from colorshift.sim.water.kd_monte_carlo import kd_monte_carlo

    wl = np.arange(400.0, 701.0, 25.0)
    jer = None
    if body.water_type in JERLOV_TYPES:
        nodes, kd_j = jerlov_kd(body.water_type)
        jer = np.interp(wl, nodes, kd_j)
    est = kd_monte_carlo(body, wl, photons=photons, batches=4)
    return [{"wavelength_nm": float(e.wavelength_nm), "kd_per_m": e.kd_per_m, "sigma_per_m": e.sigma_per_m,
             "kd_jerlov_per_m": None if jer is None else float(jer[i]),
             "ratio": None if jer is None else e.kd_per_m / float(jer[i])} for i, e in enumerate(est)]
