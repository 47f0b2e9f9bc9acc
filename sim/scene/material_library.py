"""The measured reflectance library: named benthic and man-made materials, one data file each.

Every entry names a file ``sim/data/reflectance/<stem>.csv`` whose header carries the quantity,
citation, DOI (or URL where the source has none), units, provenance (repository, commit, path,
licence) and a caveat (measured in water, in air, or not stated); docs/materials.md lists them.
The numbers are copied unchanged from the sources over the rows kept (360-830 nm, or 380-830 nm
where the source is unusable below 380 nm); :func:`measured_reflectance` interpolates them
linearly onto the renderer's 1 nm grid and holds the first and last measured values outside them
(the cameras here are sensitive only within 380-780 nm). A file that does not cover 400-700 nm,
or holds a value outside [0, 1], is refused.

Two names are documented *stand-ins*, not measurements of what they are called: no measured
spectrum of bleached coral or of coral rubble was found. ``bleached-coral`` is aragonite powder
(the mineral of the skeleton that a bleached colony shows through its clear tissue; a powder is
brighter than a skeleton), ``rubble`` is Nakamura's reef rock (dead coral rock).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from colorshift.errors import InputError
from colorshift.sim.spectral import GRID_NM

#: The wavelengths every material file must cover, nm.
REQUIRED_RANGE_NM = (400.0, 700.0)


@dataclass(frozen=True)
class Measured:
    name: str
    stem: str          # sim/data/reflectance/<stem>.csv
    group: str         # coral, algae, turf, seagrass, sand, rock, object
    note: str = ""     # what the name stands for, when it is a stand-in


LIBRARY: tuple[Measured, ...] = (
    Measured("coral-inwater", "asner_inwater_coral", "coral"),
    Measured("coral-acropora-muricata", "nakamura_01_acropora_muricata", "coral"),
    Measured("coral-acropora-pulchra", "nakamura_06_acropora_pulcra", "coral"),
    Measured("coral-acropora-dark", "sambuca_hi3_acropora", "coral"),
    Measured("coral-montipora", "nakamura_07_montipora_digitata", "coral"),
    Measured("coral-pavona", "nakamura_02_pavona_frondifera", "coral"),
    Measured("bleached-coral", "usgs_aragonite_GDS1073", "coral",
             "stand-in: aragonite powder; no measured bleached-coral spectrum was found"),
    Measured("coralline-algae", "asner_inwater_crustose_coralline_algae", "algae"),
    Measured("macroalgae-inwater", "asner_inwater_macroalgae", "algae"),
    Measured("brown-algae", "nakamura_04_brown_macroalgae", "algae"),
    Measured("brown-algae-moreton", "moretonbay_brown_algae", "algae"),
    Measured("padina", "nakamura_14_padina_spp", "algae"),
    Measured("sargassum", "nakamura_15_sargassum_sp1_akarui", "algae"),
    Measured("turbinaria", "nakamura_16_turbinaria_ornata", "algae"),
    Measured("green-algae", "nakamura_09_green_macroalgae", "algae"),
    Measured("ulva", "nakamura_13_ulva_spp", "algae"),
    Measured("red-algae", "nakamura_11_red_algae", "algae"),
    Measured("turf", "sambuca_hi3_turf_algae", "turf"),
    Measured("algal-lawn", "nakamura_05_algallawn", "turf"),
    Measured("seagrass", "nakamura_03_seagrass", "seagrass"),
    Measured("seagrass-zostera-muelleri", "moretonbay_zostera_muelleri", "seagrass"),
    Measured("seagrass-zostera-marina", "wasi6_seagrass_zostera_marina", "seagrass"),
    Measured("seagrass-halophila", "moretonbay_halophila_ovalis", "seagrass"),
    Measured("seagrass-syringodium", "moretonbay_syringodium_isoetifolium", "seagrass"),
    Measured("sand-inwater", "asner_inwater_sand", "sand"),
    Measured("carbonate-sand", "nakamura_12_sand", "sand"),
    Measured("white-sand", "moretonbay_white_sand", "sand"),
    Measured("sand-dark", "sambuca_hi3_sand", "sand"),
    Measured("mud", "moretonbay_brown_mud", "sand"),
    Measured("reef-rock", "nakamura_20_reef_rock", "rock"),
    Measured("rubble", "nakamura_20_reef_rock", "rock",
             "stand-in: reef rock (dead coral rock); no measured rubble spectrum was found"),
    Measured("volcanic-rock", "usgs_basalt_fresh_BR93-46B", "rock"),
    Measured("basalt-weathered", "usgs_basalt_weathered_BR93-43", "rock"),
    Measured("limestone", "usgs_limestone_CU02-11A", "rock"),
    Measured("aragonite", "usgs_aragonite_GDS1073", "rock"),
    Measured("painted-metal", "usgs_painted_aluminum_light_gray_GDS333", "object"),
    Measured("galvanized-metal", "usgs_galvanized_sheet_metal_GDS334", "object"),
    Measured("rusted-metal", "usgs_rusted_tin_can_GDS378", "object"),
    Measured("concrete", "usgs_concrete_road_light_gray_GDS375", "object"),
    Measured("cinder-block", "usgs_cinder_block_GDS356", "object"),
    Measured("webbing-olive", "usgs_nylon_webbing_olive_drab_GDS428", "object"),
    Measured("webbing-yellow", "usgs_nylon_webbing_fluorescent_yellow_GDS438", "object"),
    Measured("burlap", "usgs_burlap_jute_fabric_brown_GDS430", "object"),
    Measured("plastic-pipe-blue", "usgs_plastic_pipe_blue_GDS344", "object"),
)
BY_NAME = {m.name: m for m in LIBRARY}
MEASURED = tuple(BY_NAME)


def table(name: str):
    """The :class:`colorshift.sim.tables.Table` of measured material ``name``."""
    from colorshift.sim import tables

    return tables.load(f"reflectance/{BY_NAME[name].stem}")


def checked(tab) -> tuple[np.ndarray, np.ndarray]:
    """(wavelength_nm, reflectance) of a table, refused unless it covers 400-700 nm in [0, 1]."""
    wl, r = np.asarray(tab["wavelength_nm"]), np.asarray(tab["reflectance"])
    lo, hi = REQUIRED_RANGE_NM
    if wl[0] > lo or wl[-1] < hi or np.any(np.diff(wl) <= 0):
        raise InputError(f"reflectance table {tab.name}: wavelengths {wl[0]:g}-{wl[-1]:g} nm must increase "
                         f"and cover {lo:g}-{hi:g} nm")
    if np.any(~np.isfinite(r)) or r.min() < 0 or r.max() > 1:
        raise InputError(f"reflectance table {tab.name}: values must lie in [0, 1] "
                         f"(found {r.min():g} to {r.max():g})")
    return wl, r


@lru_cache(maxsize=None)
def measured_reflectance(name: str) -> np.ndarray:
    """Measured material ``name`` on GRID_NM: linear interpolation, end values held outside."""
    wl, r = checked(table(name))
    out = np.interp(GRID_NM, wl, r)
    out.setflags(write=False)
    return out
