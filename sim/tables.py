"""Reading the published tables that ship in ``sim/data``.

Each CSV starts with ``# key: value`` lines (quantity, citation, doi, units, provenance), then a
header row and numbers. :func:`load` returns them as read-only arrays so that no caller can
change a table for every later caller in the process.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np

from colorshift.errors import InputError


@dataclass(frozen=True, eq=False)
class Table:
    """One published table: its metadata and its columns (read-only float arrays)."""

    name: str
    meta: dict[str, str]
    columns: dict[str, np.ndarray]

    def __getitem__(self, column: str) -> np.ndarray:
        return self.columns[column]

    @property
    def citation(self) -> str:
        return self.meta.get("citation", "")

    @property
    def doi(self) -> str:
        return self.meta.get("doi", "")


@lru_cache(maxsize=None)
def load(name: str) -> Table:
    """Load ``sim/data/<name>.csv``."""
    text = resources.files("colorshift.sim").joinpath("data", f"{name}.csv").read_text()
    meta: dict[str, str] = {}
    body = []
    for line in text.splitlines():
        if line.startswith("#"):
            key, _, value = line[1:].partition(":")
            meta[key.strip()] = value.strip()
        elif line.strip():
            body.append(line)
    reader = csv.reader(body)
    header = next(reader)
    rows = [[float(v) for v in row] for row in reader]
    data = np.array(rows, dtype=float)
    columns = {}
    for i, col in enumerate(header):
        arr = np.ascontiguousarray(data[:, i])
        arr.setflags(write=False)
        columns[col] = arr
    return Table(name=name, meta=meta, columns=columns)


def interpolate(table: Table, column: str, wavelength_nm, *, x: str = "wavelength_nm") -> np.ndarray:
    """Linear interpolation of ``column`` at ``wavelength_nm``; refuses to extrapolate."""
    wl = np.asarray(wavelength_nm, dtype=float)
    grid = table[x]
    if np.any(~np.isfinite(wl)) or np.any(wl < grid[0]) or np.any(wl > grid[-1]):
        raise InputError(f"wavelength outside the {table.name} table ({grid[0]:g}-{grid[-1]:g} nm); "
                         "values are not extrapolated")
    return np.interp(wl, grid, table[column])
