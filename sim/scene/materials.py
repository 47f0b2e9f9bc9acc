"""Lambertian reflectance spectra of the scene's materials, on the 1 nm grid (values in [0, 1]).

Registry :data:`MATERIALS`:

``colorchecker:<patch>``  the 24 ColorChecker patches, ISO 17321-1:2012 spectral reflectances
                          (380-780 nm, 5 nm) as shipped by colour-science; held at the end values
                          outside 380-780 nm, where no camera here is sensitive.
``grey18``, ``grey50``, ``white``  spectrally flat 0.18, 0.50, 0.90.
``sand``        bright carbonate sand: 0.30 at 400 nm rising to 0.45 at 700 nm.
``coral``       brown (zooxanthellate) coral: low in the blue (0.04), a dip near 675 nm
                (chlorophyll a), rising to 0.35 in the red edge.
``algae``       turf algae: a green peak near 560 nm (0.12), 0.03 in the blue, a dip at 675 nm.
``rock``        reef rock / concrete: 0.15 at 400 nm to 0.25 at 700 nm.
``red-line``    a red measuring line: 0.05 below 580 nm, 0.60 above 620 nm.

The five materials of the sweeps' dive-wall scene (``colorshift.validation.cases.dive_wall``):

``grey25``      0.25, flat (concrete, grey rock)
``grey08``      0.08, flat
``dull-rock``   0.06 + 0.14 (l - 360) / 470, a dull brownish rock rising to the red
``red-coral``   0.04 + 0.36 / (1 + exp(-(l - 600) / 15)), pigmented coral or red algae
``bright-sand`` 0.45 - 0.30 exp(-(l - 360) / 120), bright carbonate sand rising to the red

The non-ColorChecker spectra are *modelled*: smooth shapes chosen after the class means of coral
reef bottom types in E. J. Hochberg, M. J. Atkinson and S. Andrefouet, 'Spectral reflectance of
coral reef bottom-types worldwide and implications for coral reef remote sensing', Remote Sens.
Environ. 85(2), 159-173 (2003), DOI 10.1016/S0034-4257(03)00159-7; they are not measurements.
A number in [0, 1] is a flat reflectance; a CSV path (``wavelength_nm,reflectance``) a user one.

*Measured* materials (``coral-inwater``, ``turf``, ``carbonate-sand``, ``volcanic-rock``,
``painted-metal``, ...): :mod:`colorshift.sim.scene.material_library`, one published spectrum
each, with its citation in the data file's header and in docs/materials.md. The modelled names
above keep their spectra (the thesis cases and the sweeps' references use them).
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from colorshift.sim.camera.sensitivities import read_rgb_csv
from colorshift.errors import InputError, check_range, suggest
from colorshift.sim.scene import material_library
from colorshift.sim.spectral import GRID_NM

_WL = GRID_NM


def _logistic(wl, mid, width):
    return 1.0 / (1.0 + np.exp(-(wl - mid) / width))


def _gauss(wl, mid, sigma):
    return np.exp(-0.5 * ((wl - mid) / sigma) ** 2)


def _modelled() -> dict[str, np.ndarray]:
    wl = _WL
    return {
        "grey18": np.full_like(wl, 0.18),
        "grey50": np.full_like(wl, 0.50),
        "white": np.full_like(wl, 0.90),
        "sand": np.clip(0.30 + 0.15 * (wl - 400.0) / 300.0, 0.25, 0.50),
        "coral": np.clip(0.04 + 0.31 * _logistic(wl, 640.0, 22.0) + 0.03 * _gauss(wl, 575.0, 15.0)
                         - 0.06 * _gauss(wl, 675.0, 10.0) * _logistic(wl, 640.0, 22.0), 0.02, 0.6),
        "algae": np.clip(0.03 + 0.09 * _gauss(wl, 560.0, 35.0) + 0.15 * _logistic(wl, 700.0, 12.0)
                         - 0.02 * _gauss(wl, 675.0, 10.0), 0.01, 0.5),
        "rock": np.clip(0.15 + 0.10 * (wl - 400.0) / 300.0, 0.12, 0.28),
        "red-line": 0.05 + 0.55 * _logistic(wl, 600.0, 8.0),
        "grey25": np.full_like(wl, 0.25),
        "grey08": np.full_like(wl, 0.08),
        "dull-rock": 0.06 + 0.14 * (wl - 360.0) / 470.0,
        "red-coral": 0.04 + 0.36 / (1.0 + np.exp(-(wl - 600.0) / 15.0)),
        "bright-sand": 0.45 - 0.30 * np.exp(-(wl - 360.0) / 120.0),
    }


@lru_cache(maxsize=1)
def _colorchecker() -> dict[str, np.ndarray]:
    import colour

    out = {}
    for name, sd in colour.SDS_COLOURCHECKERS["ISO 17321-1"].items():
        wl = np.asarray(sd.wavelengths, dtype=float)
        out[f"colorchecker:{name}"] = np.interp(_WL, wl, np.asarray(sd.values, dtype=float))
    return out


COLORCHECKER_PATCHES = (
    "dark skin", "light skin", "blue sky", "foliage", "blue flower", "bluish green",
    "orange", "purplish blue", "moderate red", "purple", "yellow green", "orange yellow",
    "blue", "green", "red", "yellow", "magenta", "cyan",
    "white 9.5 (.05 D)", "neutral 8 (.23 D)", "neutral 6.5 (.44 D)", "neutral 5 (.70 D)",
    "neutral 3.5 (1.05 D)", "black 2 (1.5 D)",
)
MATERIALS = (tuple(_modelled()) + material_library.MEASURED
             + tuple(f"colorchecker:{p}" for p in COLORCHECKER_PATCHES))


def describe(name: str) -> dict:
    """What ``colorshift materials`` prints: kind, group, source and caveat of a named material."""
    if name in material_library.BY_NAME:
        entry = material_library.BY_NAME[name]
        meta = material_library.table(name).meta
        wl = material_library.table(name)["wavelength_nm"]
        return {"name": name, "kind": "measured", "group": entry.group, "file": f"reflectance/{entry.stem}.csv",
                "measured_nm": [float(wl[0]), float(wl[-1])], "quantity": meta.get("quantity", ""),
                "citation": meta.get("citation", ""), "doi": meta.get("doi", ""),
                "caveat": "; ".join(x for x in (entry.note, meta.get("caveat", "")) if x)}
    if name in _modelled():
        return {"name": name, "kind": "modelled", "group": "", "file": "", "measured_nm": None,
                "quantity": "modelled reflectance (sim/scene/materials.py)",
                "citation": "shapes after Hochberg, Atkinson & Andrefouet, Remote Sens. Environ. 85, 159-173 (2003)"
                if name in ("sand", "coral", "algae", "rock") else "", "doi": "10.1016/S0034-4257(03)00159-7"
                if name in ("sand", "coral", "algae", "rock") else "", "caveat": "not a measurement"}
    if name.startswith("colorchecker:"):
        return {"name": name, "kind": "standard", "group": "", "file": "", "measured_nm": [380.0, 780.0],
                "quantity": "ColorChecker patch reflectance", "citation": "ISO 17321-1:2012 (colour-science)",
                "doi": "", "caveat": ""}
    raise InputError(f"unknown material {name!r}{suggest(name, MATERIALS)}")


def reflectance(material) -> np.ndarray:
    """The reflectance spectrum of ``material`` (name, number or CSV path) on GRID_NM."""
    if isinstance(material, (int, float)) and not isinstance(material, bool):
        return np.full_like(_WL, check_range(material, 0.0, 1.0, name="reflectance"))
    name = str(material)
    modelled = _modelled()
    if name in modelled:
        return modelled[name]
    if name in material_library.BY_NAME:
        return material_library.measured_reflectance(name).copy()
    if name.startswith("colorchecker:"):
        cc = _colorchecker()
        if name in cc:
            return cc[name]
    if name.lower().endswith(".csv"):
        wl, values = read_rgb_csv(Path(name), what="reflectance", columns=("reflectance",), lo=0.0, hi=1.0)
        return np.interp(_WL, wl, values[:, 0])  # held at the end values outside the file
    raise InputError(f"unknown material {name!r}{suggest(name, MATERIALS)}; choose one of: "
                     + ", ".join(tuple(modelled) + material_library.MEASURED + ("colorchecker:<patch>",))
                     + ", a number in [0, 1], or a CSV file with columns wavelength_nm,reflectance")
