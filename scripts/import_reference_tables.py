"""Maintainer tool: rebuild sim/data/*.csv from the raw published tables.

    python scripts/import_reference_tables.py RAW_TABLES_DIR   (the raw published files, with their SOURCES.md)

Users never run this: the CSVs it writes are committed, and the package reads only those. It
exists so that every number in sim/data can be traced back to its raw file, with the unit
conversion done here, once, in code rather than by hand.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parents[1] / "sim" / "data"


def write(name: str, header: dict[str, str], columns: list[str], rows) -> None:
    path = OUT / name
    with path.open("w", newline="") as f:
        for key, value in header.items():
            f.write(f"# {key}: {value}\n")
        w = csv.writer(f, lineterminator="\n")
        w.writerow(columns)
        for row in rows:
            w.writerow([f"{v:.6g}" if isinstance(v, float) else v for v in row])
    print("wrote", path)


def numeric_rows(path: Path, *, encoding="latin-1"):
    out = []
    for line in path.read_text(encoding=encoding).splitlines():
        parts = line.replace(",", " ").split()
        try:
            out.append([float(p) for p in parts])
        except ValueError:
            continue
    return [r for r in out if r]


def main(src: Path) -> None:
    pf = np.array(numeric_rows(src / "pope_fry_1997_aw_380-727.5nm_2.5nm_units_per_cm.dat"))
    write("pope_fry_1997_aw.csv", {
        "quantity": "absorption coefficient of pure water",
        "citation": "R. M. Pope and E. S. Fry, 'Absorption spectrum (380-700 nm) of pure water. "
                    "II. Integrating cavity measurements', Appl. Opt. 36(33), 8710-8723 (1997)",
        "doi": "10.1364/AO.36.008710",
        "conditions": "measured at 22 C",
        "units": "wavelength_nm in nm; a_per_m in 1/m",
        "provenance": "OMLC/Prahl transcription (hygeos/smartg pope97.dat), tabulated in 1/cm; "
                      "multiplied by 100 here",
    }, ["wavelength_nm", "a_per_m"], [(r[0], r[1] * 100.0) for r in pf])

    kou = np.array(numeric_rows(src / "kou_labrie_chylek_1993_aw_667-2500nm_units_per_cm.dat"))
    kou = kou[np.argsort(kou[:, 0])]
    kou = kou[(kou[:, 0] >= 700) & (kou[:, 0] <= 900)]
    write("kou_labrie_chylek_1993_aw.csv", {
        "quantity": "absorption coefficient of pure water (from the imaginary refractive index)",
        "citation": "L. Kou, D. Labrie and P. Chylek, 'Refractive indices of water and ice in the "
                    "0.65-2.5 um spectral range', Appl. Opt. 32(19), 3531-3540 (1993)",
        "doi": "10.1364/AO.32.003531",
        "conditions": "water at 22 C",
        "units": "wavelength_nm in nm; a_per_m in 1/m",
        "provenance": "OMLC transcription (kou93b.dat), descending and in 1/cm; sorted and "
                      "multiplied by 100 here; 700-900 nm kept",
    }, ["wavelength_nm", "a_per_m"], [(r[0], r[1] * 100.0) for r in kou])

    # Smith & Baker (1981) Table I, the rows this project uses below Pope & Fry's 380 nm.
    sb = np.array(numeric_rows(src / "nasa_giop_pureH2O_iop_200-850nm_aw_bw_per_m_DERIVED.csv"))
    sb = sb[np.isin(sb[:, 0], [340.0, 350.0, 360.0, 370.0])]
    write("smith_baker_1981_aw.csv", {
        "quantity": "absorption coefficient of the clearest natural waters",
        "citation": "R. C. Smith and K. S. Baker, 'Optical properties of the clearest natural "
                    "waters (200-800 nm)', Appl. Opt. 20(2), 177-184 (1981), Table I",
        "doi": "10.1364/AO.20.000177",
        "conditions": "natural waters; no temperature stated",
        "units": "wavelength_nm in nm; a_per_m in 1/m",
        "provenance": "NASA GIOP pureH2O_iop.mat (kelseybisson/GIOP), whose NOTES attribute "
                      "300-380 nm to Smith & Baker (1981); the 10 nm table rows only",
    }, ["wavelength_nm", "a_per_m"], [(r[0], r[1]) for r in sb])

    def roettgers(name):
        rows = np.array(numeric_rows(src / name))
        rows[:, 0] *= 1e9  # metres -> nm
        return rows[(rows[:, 0] >= 300) & (rows[:, 0] <= 900)]

    psi_t = roettgers("roettgers_2014_PsiT_temperature_per_K_flickRT_wavelength_m.txt")
    citation_r = ("R. Roettgers, D. McKee and C. Utschig, 'Temperature and salinity correction "
                  "coefficients for light absorption by water in the visible to infrared "
                  "spectral region', Opt. Express 22(21), 25093-25108 (2014)")
    write("roettgers_2014_psi_t.csv", {
        "quantity": "temperature coefficient of pure-water absorption, Psi_T = da/dT",
        "citation": citation_r + ", Fig. 5 combined with their ref. [19]",
        "doi": "10.1364/OE.22.025093",
        "units": "wavelength_nm in nm; psi_t_per_m_per_k in 1/(m K)",
        "provenance": "Flick-RT material/water/temperature_correction.txt (boergeh/Flick-RT), "
                      "wavelength in metres there; converted to nm here",
    }, ["wavelength_nm", "psi_t_per_m_per_k"], [(round(r[0], 3), r[1]) for r in psi_t])

    psi_s = roettgers("roettgers_2014_PsiS_salinity_per_gL_flickRT_wavelength_m.txt")
    write("roettgers_2014_psi_s.csv", {
        "quantity": "salinity coefficient of sea-water absorption, Psi_S = da/dC_S",
        "citation": citation_r + ", Fig. 8 (NaCl values below 500 nm) combined with their ref. [21]",
        "doi": "10.1364/OE.22.025093",
        "units": "wavelength_nm in nm; psi_s_per_m_per_g_l in 1/m per (g/L) of sea salt",
        "provenance": "Flick-RT material/water/salinity_correction.txt (boergeh/Flick-RT), "
                      "wavelength in metres there; converted to nm here",
    }, ["wavelength_nm", "psi_s_per_m_per_g_l"], [(round(r[0], 3), r[1]) for r in psi_s])

    br = []
    for line in (src / "bricaud_1998_Ap_Ep_Aph_Eph_400-700nm.csv").read_text().splitlines():
        parts = line.split(",")
        try:
            br.append([float(p) for p in parts])
        except ValueError:
            continue
    write("bricaud_1998_aph.csv", {
        "quantity": "chlorophyll-specific absorption of phytoplankton (a_ph) and of all "
                    "particles (a_p): a_x = A_x * Chl**E_x, Chl in mg/m3",
        "citation": "A. Bricaud, A. Morel, M. Babin, K. Allali and H. Claustre, 'Variations of "
                    "light absorption by suspended particles with chlorophyll a concentration in "
                    "oceanic (case 1) waters: analysis and implications for bio-optical models', "
                    "J. Geophys. Res. 103(C13), 31033-31044 (1998)",
        "doi": "10.1029/98JC02712",
        "units": "wavelength_nm in nm; A_p and A_ph in m2/mg (1/m at Chl = 1 mg/m3); "
                 "E_p, E_ph dimensionless",
        "provenance": "NASA GIOP bricaud_1998_aph.txt (kelseybisson/GIOP)",
    }, ["wavelength_nm", "A_p", "E_p", "A_ph", "E_ph"], [tuple(r[:5]) for r in br])


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python scripts/import_reference_tables.py RAW_TABLES_DIR")
    main(Path(sys.argv[1]))
