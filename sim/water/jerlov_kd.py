"""Jerlov's Kd and the calibration that makes the water types reproduce it.

Jerlov's classification *is* a table of Kd(l) (N. G. Jerlov, 'Marine Optics', Elsevier 1976,
Table XXVII; ``sim/data/jerlov_1976_kd.csv``, 1/m, 350-700 nm every 25 nm). The IOP sets the
project takes for each type (:mod:`colorshift.sim.water.jerlov_types`) do not give it back when
Kd is computed from them by radiative transfer (:mod:`colorshift.sim.water.kd_monte_carlo`):
Williamson & Hollins's measured types are off by -62 % (3C, 400 nm) to +42 % (IB, 450 nm), and
Solonenko & Mobley's inversion, made with HydroLight and Petzold's phase function, lands 15-33 %
low in the blue for IB-III with this project's pure water and Fournier-Forand particles.

Calibration (open, and switchable off with ``water.kd_calibration = "none"``): per type, an
absorption correction da(l) at Jerlov's wavelengths, added to a(l) and interpolated linearly
between them (held below 350 nm, tapered linearly to 0 from 700 to 750 nm), fitted by
:func:`fit_calibration` so that the Monte-Carlo Kd at 20 C, 35 PSU equals Jerlov's. Scattering
and the phase function are left as the sources give them. The fit is a damped Newton iteration
on dKd/da = 1/mu_d ~ Kd/(a + b_b) with common random numbers (fixed seeds), four steps; the
fitted values ship in ``sim/data/jerlov_kd_calibration.csv`` with the command that made them
(``python -m colorshift.sim.water.jerlov_kd --fit``). Where da < 0 the corrected absorption is
below the source's (at 700 nm for I-II it falls below pure water's: Jerlov's Kd(700) of
0.56-0.61 1/m is lower than a_w(700) = 0.62-0.65 1/m; Austin & Petzold 1986 noted the same) -
the table says what was measured, the notes of the water body say where this happens.
"""

from __future__ import annotations

import numpy as np

from colorshift.errors import check_choice
from colorshift.sim import tables

KD_CALIBRATIONS = ("jerlov1976", "none")
CALIBRATION_TABLE = "jerlov_kd_calibration"
TAPER_END_NM = 750.0
FIT_SEED = 2024
FIT_PHOTONS = 20_000
FIT_BATCHES = 4
FIT_ITERATIONS = 4


def jerlov_kd(water_type: str):
    """(wavelength_nm, Kd in 1/m) of Jerlov (1976) Table XXVII for one type."""
    t = tables.load("jerlov_1976_kd")
    from colorshift.sim.water.jerlov_types import JERLOV_TYPES

    check_choice(water_type, JERLOV_TYPES, name="Jerlov water type")
    return np.asarray(t["wavelength_nm"], float), np.asarray(t[water_type], float)


def _spread(nodes_nm, values, wavelength_nm) -> np.ndarray:
    wl = np.asarray(wavelength_nm, float)
    top = float(nodes_nm[-1])
    out = np.interp(wl, nodes_nm, values)
    taper = np.clip((TAPER_END_NM - wl) / (TAPER_END_NM - top), 0.0, 1.0)
    return np.where(wl > top, values[-1] * taper, out)


def absorption_correction(water_type: str, wavelength_nm) -> tuple[np.ndarray, str]:
    """da(l) of the shipped calibration on ``wavelength_nm`` (1/m) and the source it was
    fitted for."""
    t = tables.load(CALIBRATION_TABLE)
    nodes = np.asarray(t["wavelength_nm"], float)
    src = dict(item.split("=") for item in t.meta["sources"].replace(" ", "").split(","))
    return _spread(nodes, np.asarray(t[water_type], float), wavelength_nm), src[water_type]


def fit_calibration(types=None, *, seed: int = FIT_SEED, photons: int = FIT_PHOTONS,
                    batches: int = FIT_BATCHES, iterations: int = FIT_ITERATIONS, log=print):
    """Fit da at Jerlov's wavelengths for each type (module docstring). Returns
    {type: (nodes_nm, da, kd_final_mc, source)}."""
    from colorshift.sim.water import water_body
    from colorshift.sim.water.jerlov_types import JERLOV_TYPES
    from colorshift.sim.water.kd_monte_carlo import kd_monte_carlo

    out = {}
    for wtype in types or JERLOV_TYPES:
        nodes, kd_j = jerlov_kd(wtype)
        body = water_body(wtype, kd_calibration="none")
        a_nodes = np.interp(nodes, body.wavelength_nm, body.absorption_per_m)
        bb_nodes = _backscattering_at(body, nodes)
        da = np.zeros_like(nodes)
        for it in range(iterations + 1):
            a_grid = body.absorption_per_m + _spread(nodes, da, body.wavelength_nm)
            res = kd_monte_carlo(body, nodes, photons=photons, batches=batches, seed=seed,
                                 absorption_per_m=np.maximum(a_grid, 0.0))
            kd = np.array([r.kd_per_m for r in res])
            log(f"{wtype} iteration {it}: Kd/Jerlov " + " ".join(f"{x:.3f}" for x in kd / kd_j))
            if it == iterations:
                break
            a_now = np.maximum(a_nodes + da, 1e-4)
            slope = kd / (a_now + bb_nodes)          # ~ 1 / mu_d
            da = da + (kd_j - kd) / slope
            da = np.maximum(da, 0.02 * a_nodes - a_nodes)   # keep a >= 2 % of the source's
        out[wtype] = (nodes, da, kd, body.source)
    return out


def _backscattering_at(body, nodes):
    from colorshift.sim.render.phase_tables import interpolant_backscatter_fraction, water_phase

    ph = water_phase(body)
    bbf = [interpolant_backscatter_fraction(ph.mu_nodes, row) for row in ph.nodes_per_sr]
    return sum(np.interp(nodes, ph.wavelength_nm, bk) * f for bk, f in zip(ph.scattering_per_m, bbf))


def write_calibration(fitted: dict, path) -> None:
    """Write the fitted table with its provenance header (atomically)."""
    from colorshift.files import atomic_write_text

    types = list(fitted)
    nodes = fitted[types[0]][0]
    lines = [
        "# quantity: absorption correction da added to the Jerlov water types' absorption so that Kd by radiative transfer equals Jerlov's",
        "# citation: fitted to N. G. Jerlov, 'Marine Optics' (Elsevier, 1976), Table XXVII (sim/data/jerlov_1976_kd.csv)",
        "# doi: none (a fit made by this project)",
        "# units: wavelength_nm in nm; da in 1/m",
        f"# provenance: python -m colorshift.sim.water.jerlov_kd --fit (colorshift.sim.water.jerlov_kd.fit_calibration, seed {FIT_SEED}, "
        f"{FIT_PHOTONS} photons x {FIT_BATCHES} batches, {FIT_ITERATIONS} Newton steps; plane-parallel Monte Carlo of "
        "colorshift.sim.water.kd_monte_carlo at 20 C, 35 PSU, sun zenith 30 deg, Fournier-Forand bb/b 0.0183)",
        "# sources: " + ", ".join(f"{t}={fitted[t][3]}" for t in types),
        "wavelength_nm," + ",".join(types),
    ]
    for i, wl in enumerate(nodes):
        lines.append(f"{wl:g}," + ",".join(f"{fitted[t][1][i]:.5f}" for t in types))
    atomic_write_text(path, "\n".join(lines) + "\n")


def closure_table(types=None, *, calibration: str = "jerlov1976", photons: int = 10000, batches: int = 4,
                  seed: int = 77) -> str:
    """Markdown table of Kd(model) / Kd(Jerlov) at 400-700 nm every 25 nm, all types."""
    from colorshift.sim.water import water_body
    from colorshift.sim.water.jerlov_types import JERLOV_TYPES
    from colorshift.sim.water.kd_monte_carlo import kd_monte_carlo

    wl = np.arange(400.0, 701.0, 25.0)
    lines = ["| type | " + " | ".join(f"{w:g}" for w in wl) + " | worst |",
             "|---|" + "---|" * (len(wl) + 1)]
    for t in types or JERLOV_TYPES:
        nodes, kd_j = jerlov_kd(t)
        est = kd_monte_carlo(water_body(t, kd_calibration=calibration), wl, photons=photons, batches=batches,
                             seed=seed)
        ratio = np.array([e.kd_per_m for e in est]) / np.interp(wl, nodes, kd_j)
        lines.append(f"| {t} | " + " | ".join(f"{r:.3f}" for r in ratio)
                     + f" | {np.max(np.abs(ratio - 1)) * 100:.1f} % |")
    return "\n".join(lines)


def main(argv=None) -> int:
    import argparse
    from pathlib import Path

    p = argparse.ArgumentParser(description="Fit the Jerlov Kd calibration (sim/data/jerlov_kd_calibration.csv).")
    p.add_argument("--fit", action="store_true", help="run the fit and write the table")
    p.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "data" / f"{CALIBRATION_TABLE}.csv"))
    p.add_argument("--types", default="", help="comma-separated subset (default all)")
    p.add_argument("--table", choices=KD_CALIBRATIONS, help="print the closure table (Kd model / Jerlov) "
                   "with this calibration, Monte Carlo seed 77 (not the fit's)")
    args = p.parse_args(argv)
    types = [t for t in args.types.split(",") if t] or None
    if args.table:
        print(closure_table(types, calibration=args.table))
        return 0
    if not args.fit:
        p.print_help()
        return 0
    write_calibration(fit_calibration(types), args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
