"""Jerlov water types as constituents added to this project's pure sea water.

The IOPs come from the ``jerlov`` package: Williamson & Hollins (2022), Appl. Opt. 61, 9951,
DOI 10.1364/AO.470464 (measured; types IB, II, III, 1C, 3C, 5C; 300-800 nm) and Solonenko &
Mobley (2015), Appl. Opt. 54, 5392, DOI 10.1364/AO.54.005392 (inverted from Kd; all ten types;
300-700 nm every 25 nm). ``source="auto"`` picks per type the set whose Kd, computed from it by
radiative transfer (:mod:`colorshift.sim.water.kd_monte_carlo`), is closer to Jerlov's own Kd
(rms log ratio over 400-700 nm, before calibration; :mod:`colorshift.sim.water.jerlov_kd`):
Williamson & Hollins for II, III, 1C, 3C, 5C (rms 0.07-0.36 against 0.20-0.36 for Solonenko &
Mobley, who have no a for 3C and 5C), Solonenko & Mobley for I, IA, 7C, 9C (the only set) and
IB (0.12 against 0.17: Williamson & Hollins's IB has a(450) above Jerlov's Kd(450)).

A type's a and b are pure water plus what is in it. We keep what is in it and add our own pure
sea water (:mod:`colorshift.sim.water.pure_water`, :mod:`colorshift.sim.water.seawater_scattering`) at the requested
temperature and salinity, so that the fine structure of water absorption is Pope & Fry's at 1 nm
rather than a 25 nm interpolation, and temperature and salinity act on it:

* constituent absorption = a_source - a_w: for Williamson & Hollins with their own published a_w
  (exact); for Solonenko & Mobley, who publish none, with our a_w at 22 C. Where that difference
  is negative (the source's water baseline differs from ours) it is set to 0 and the notes say
  where and by how much.
* particle scattering = b_source - b_w, with b_w the source's own pure-water term of Haltrin's
  model (bw_coeff (400/l)**bw_exponent, constants from the ``jerlov`` package).

Beyond the source's wavelengths (to 830 nm) the constituents are modelled, and the notes say so:
absorption tapers linearly to 0 at 720 nm (Williamson & Hollins's model gives the contents no
absorption from 720 nm) and particle scattering follows a power law fitted to the source's last
100 nm.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from colorshift.errors import InputError, check_choice
from colorshift.sim.water.pure_water import absorption_22c_per_m, smith_baker_1981

JERLOV_TYPES = ("I", "IA", "IB", "II", "III", "1C", "3C", "5C", "7C", "9C")
SOURCES = ("auto", "williamson2022", "solonenko2015")
_MEASURED = ("IB", "II", "III", "1C", "3C", "5C")
#: what source="auto" takes (module docstring says why)
AUTO_SOURCE = {t: ("williamson2022" if t in ("II", "III", "1C", "3C", "5C") else "solonenko2015")
               for t in JERLOV_TYPES}
CONSTITUENT_ABSORPTION_END_NM = 720.0


@dataclass(frozen=True, eq=False)
class JerlovConstituents:
    water_type: str
    source: str
    citation: str
    absorption_per_m: np.ndarray  # on the requested grid
    scattering_per_m: np.ndarray
    notes: tuple[str, ...]


def _ranges(values) -> str:
    """'340-411, 716-800' for a sorted list of wavelengths on a regular grid."""
    if not values:
        return ""
    step = min((b - a for a, b in zip(values, values[1:])), default=1.0)
    out, start, prev = [], values[0], values[0]
    for v in values[1:]:
        if v - prev > step * 1.5:
            out.append(f"{start:g}" if start == prev else f"{start:g}-{prev:g}")
            start = v
        prev = v
    out.append(f"{start:g}" if start == prev else f"{start:g}-{prev:g}")
    return ", ".join(out)


def _summarise_provenance(message: str, water_type: str) -> str:
    """The jerlov package's ProvenanceWarning lists every flagged wavelength; keep the ranges."""
    import re

    quantity = message.split(" ", 1)[0]
    flagged: dict[str, list[float]] = {}
    for status, wl in re.findall(r"([A-Za-z_]+) at ([0-9.]+) nm", message):
        flagged.setdefault(status, []).append(float(wl))
    if not flagged:
        return f"jerlov: {message}"
    parts = [f"{status} at {_ranges(sorted(set(wls)))} nm" for status, wls in flagged.items()]
    return f"jerlov: {quantity} of Jerlov {water_type} rests on values flagged " + "; ".join(parts)


def resolve_source(water_type: str, source: str = "auto") -> str:
    check_choice(water_type, JERLOV_TYPES, name="Jerlov water type")
    check_choice(source, SOURCES, name="Jerlov source")
    if source == "auto":
        return AUTO_SOURCE[water_type]
    return source


def jerlov_constituents(water_type: str, wavelength_nm: np.ndarray, *,
                        source: str = "auto") -> JerlovConstituents:
    import jerlov

    src_key = resolve_source(water_type, source)
    src = jerlov.get_source(src_key)
    if water_type not in src.water_types:
        raise InputError(f"source {src_key} does not cover Jerlov {water_type}; it covers "
                         + ", ".join(src.water_types))
    notes: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        w = jerlov.water(water_type, src_key)
        nodes = w.wavelengths[(w.wavelengths >= 340.0)]
        a_src = np.asarray(w.a(nodes), dtype=float)
        b_src = np.asarray(w.b(nodes), dtype=float)
        if src_key == "williamson2022":
            aw_src = np.asarray(jerlov.pure_water_absorption(nodes), dtype=float)
        else:
            # Smith & Baker's table reaches 340 nm, so the node below 360 nm is anchored too.
            aw_src = np.where(nodes < 360.0, smith_baker_1981(np.clip(nodes, 340.0, 370.0)),
                              absorption_22c_per_m(np.clip(nodes, 360.0, None)))
    for warning in caught:
        if issubclass(warning.category, jerlov.ProvenanceWarning):
            notes.append(_summarise_provenance(str(warning.message), water_type))

    missing = ~np.isfinite(a_src) | ~np.isfinite(b_src)
    if missing.any():
        gap = nodes[missing]
        raise InputError(f"{src.citation.split(',')[0]} publishes no a or b for Jerlov {water_type} "
                         f"at {gap.min():g}-{gap.max():g} nm; use water.source = 'williamson2022'"
                         if water_type in _MEASURED else
                         f"Jerlov {water_type} has no a or b at {gap.min():g}-{gap.max():g} nm")

    excess = a_src - aw_src
    negative = excess < 0
    if np.any(negative & (nodes >= 360.0)):
        sel = negative & (nodes >= 360.0)
        notes.append(f"{src_key}: a below our pure water at {int(sel.sum())} wavelength(s) "
                     f"({nodes[sel].min():g}-{nodes[sel].max():g} nm, up to "
                     f"{-excess[sel].min():.4f} 1/m); constituent absorption set to 0 there")
    excess = np.clip(excess, 0.0, None)

    consts = src.scattering
    b_water_src = consts.bw_coeff * (400.0 / nodes) ** consts.bw_exponent
    bp = np.clip(b_src - b_water_src, 0.0, None)

    wl = np.asarray(wavelength_nm, dtype=float)
    top = float(nodes[-1])
    a_out = np.interp(wl, nodes, excess)
    beyond = wl > top
    if beyond.any():
        end = CONSTITUENT_ABSORPTION_END_NM
        a_top = float(excess[-1])
        taper = np.where(wl >= end, 0.0, a_top * (end - wl) / max(end - top, 1e-9)) if top < end else 0.0
        a_out = np.where(beyond, taper, a_out)
        fit = nodes >= top - 100.0
        slope, intercept = np.polyfit(np.log(nodes[fit]), np.log(np.maximum(bp[fit], 1e-12)), 1)
        b_ext = np.exp(intercept) * wl**slope
        b_out = np.where(beyond, b_ext, np.interp(wl, nodes, bp))
        absorption = (f"absorption tapers to 0 at {end:g} nm" if top < end else
                      f"absorption 0, as Williamson & Hollins's model has none from {end:g} nm")
        notes.append(f"{src_key}: above {top:g} nm constituents are modelled ({absorption}; particle "
                     f"scattering ~ lambda^{slope:.2f} fitted to {top - 100:g}-{top:g} nm)")
    else:
        b_out = np.interp(wl, nodes, bp)
    return JerlovConstituents(water_type=water_type, source=src_key,
                              citation=f"{src.citation}, DOI {src.doi}",
                              absorption_per_m=a_out, scattering_per_m=b_out, notes=tuple(notes))
