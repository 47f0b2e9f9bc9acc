"""A body of water: a(l), b(l), c(l) over 360-830 nm and its phase function.

:func:`water_body` is the registry of water types (colour-science's habit: a name selects the
model, unknown names are refused with the list of valid ones):

``pure``      pure water (salinity 0) or pure sea water (salinity > 0): absorption of
              :mod:`colorshift.sim.water.pure_water`, scattering of :mod:`colorshift.sim.water.seawater_scattering`.
``I`` ... ``9C``  the Jerlov types (:mod:`colorshift.sim.water.jerlov_types`) in that pure sea water.
``custom``    pure sea water plus CDOM, phytoplankton and particles (:mod:`colorshift.sim.water.constituents`).

All coefficients are in 1/m on :data:`colorshift.sim.spectral.GRID_NM` (1 nm, 360-830 nm).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from colorshift.errors import InputError, check_choice
from colorshift.sim.spectral import GRID_NM, as_wavelengths_nm
from colorshift.sim.water import constituents
from colorshift.sim.water import jerlov_types
from colorshift.sim.water import pure_water
from colorshift.sim.water import seawater_scattering
from colorshift.sim.water.phase_functions import PhaseFunction, phase_function
from colorshift.sim.water.seawater_density import check_salinity_psu, check_temperature_c, sea_salt_g_per_l

WATER_TYPES = ("pure",) + jerlov_types.JERLOV_TYPES + ("custom",)

from colorshift.sim.water.constituents import CUSTOM_DEFAULTS  # noqa: E402,F401  (one place)


@dataclass(frozen=True, eq=False)
class WaterBody:
    """Inherent optical properties of one water body (arrays on ``wavelength_nm``, 1/m)."""

    water_type: str
    temperature_c: float
    salinity_psu: float
    wavelength_nm: np.ndarray
    absorption_per_m: np.ndarray
    water_scattering_per_m: np.ndarray
    particle_scattering_per_m: np.ndarray
    particle_phase: PhaseFunction | None
    source: str
    citations: tuple[str, ...]
    notes: tuple[str, ...] = ()
    parameters: dict = field(default_factory=dict)

    def __post_init__(self):
        for name in ("wavelength_nm", "absorption_per_m", "water_scattering_per_m",
                     "particle_scattering_per_m"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def scattering_per_m(self) -> np.ndarray:
        return self.water_scattering_per_m + self.particle_scattering_per_m

    @property
    def attenuation_per_m(self) -> np.ndarray:
        return self.absorption_per_m + self.scattering_per_m

    def _at(self, values, wavelength_nm):
        wl = as_wavelengths_nm(wavelength_nm)
        return np.interp(wl, self.wavelength_nm, values)

    def a(self, wavelength_nm):
        """Absorption coefficient, 1/m."""
        return self._at(self.absorption_per_m, wavelength_nm)

    def b(self, wavelength_nm):
        """Scattering coefficient, 1/m."""
        return self._at(self.scattering_per_m, wavelength_nm)

    def c(self, wavelength_nm):
        """Beam attenuation coefficient a + b, 1/m."""
        return self._at(self.attenuation_per_m, wavelength_nm)

    @property
    def scatters(self) -> bool:
        return bool(np.any(self.scattering_per_m > 0))

    def phase_function(self, cos_theta, wavelength_nm: float = 550.0) -> np.ndarray:
        """The mixture of water and particle phase functions at one wavelength, 1/sr."""
        bw = float(self._at(self.water_scattering_per_m, wavelength_nm))
        bp = float(self._at(self.particle_scattering_per_m, wavelength_nm))
        if bw + bp == 0:
            raise InputError("this water does not scatter, so it has no phase function")
        p = bw * seawater_scattering.phase_function_per_sr(cos_theta)
        if bp > 0:
            p = p + bp * self.particle_phase.evaluate(cos_theta)
        return p / (bw + bp)

    def without_scattering(self) -> "WaterBody":
        """The same absorption with b = 0 (the analytic model's exact case)."""
        zero = np.zeros_like(self.absorption_per_m)
        return replace(self, water_scattering_per_m=zero, particle_scattering_per_m=zero,
                       notes=self.notes + ("scattering switched off (b = 0)",),
                       parameters={**self.parameters, "scattering": False})

    def describe(self) -> dict:
        """JSON-ready summary for meta.json and the CLI."""
        return {
            "type": self.water_type,
            "temperature_c": self.temperature_c,
            "salinity_psu": self.salinity_psu,
            "source": self.source,
            "parameters": self.parameters,
            "particle_phase": None if self.particle_phase is None else self.particle_phase.describe(),
            "citations": list(self.citations),
            "notes": list(self.notes),
        }


def water_body(water_type: str = "pure", *, temperature_c: float = 20.0,
               salinity_psu: float = 35.0, source: str = "auto", phase: str = "fournier-forand",
               phase_g: float | None = None, backscatter_fraction: float | None = None,
               scattering: bool = True, kd_calibration: str = "jerlov1976", **custom) -> WaterBody:
    """Build the water body ``water_type`` at ``temperature_c`` (C) and ``salinity_psu`` (PSU).

    ``custom`` keyword arguments (only for ``water_type="custom"``): see :data:`CUSTOM_DEFAULTS`.
    ``source`` picks the Jerlov data set (``auto``, ``williamson2022``, ``solonenko2015``).
    ``phase`` and its parameter (``phase_g`` or ``backscatter_fraction``) set the particle phase
    function. ``scattering=False`` returns the same water with b = 0. ``kd_calibration``
    (``jerlov1976`` or ``none``) applies, to a Jerlov type with ``source="auto"``, the absorption
    correction that makes its Kd Jerlov's (:mod:`colorshift.sim.water.jerlov_kd`).
    """
    check_choice(water_type, WATER_TYPES, name="water type")
    from colorshift.sim.water.jerlov_kd import KD_CALIBRATIONS

    check_choice(kd_calibration, KD_CALIBRATIONS, name="kd_calibration")
    t = check_temperature_c(temperature_c)
    s = check_salinity_psu(salinity_psu)
    wl = GRID_NM
    if custom and water_type != "custom":
        raise InputError(f"{', '.join(sorted(custom))}: constituent keys are only for "
                         f"water type 'custom', not {water_type!r}")
    unknown = sorted(set(custom) - set(CUSTOM_DEFAULTS))
    if unknown:
        raise InputError(f"unknown custom water key(s) {', '.join(unknown)}; allowed: "
                         + ", ".join(CUSTOM_DEFAULTS))

    a_w = pure_water.absorption_per_m(wl, temperature_c=t, salinity_psu=s)
    b_w = seawater_scattering.scattering_per_m(wl, t, s)
    citations = list(pure_water.CITATIONS) + [seawater_scattering.CITATION]
    notes: list[str] = []
    from colorshift.sim.water.refractive_index import in_fit_range
    notes.append("pure-water scattering uses Quan & Fry's (1995) refractive index beyond its "
                 "400-700 nm fit" + ("" if in_fit_range(550.0, t, s) else
                                     " and beyond its 0-30 C / 0-35 PSU fit"))
    params: dict = {"sea_salt_g_per_l": round(sea_salt_g_per_l(t, s), 4), "scattering": bool(scattering)}

    if water_type == "pure":
        zero = np.zeros_like(wl)
        body = WaterBody("pure", t, s, wl, a_w, b_w, zero, None, "pure water" if s == 0 else "pure sea water",
                         tuple(citations), tuple(notes), params)
        return body if scattering else body.without_scattering()

    particle_phase = phase_function(phase, g=phase_g, backscatter_fraction=backscatter_fraction)
    if water_type == "custom":
        opts = {**CUSTOM_DEFAULTS, **custom}
        chl = float(opts["chlorophyll_mg_m3"])
        a_x = (constituents.cdom_absorption_per_m(wl, a440_per_m=opts["cdom_a440_per_m"],
                                                  slope_per_nm=opts["cdom_slope_per_nm"])
               + constituents.phytoplankton_absorption_bricaud_1998(wl, chlorophyll_mg_m3=chl))
        if opts["particle_scattering_550_per_m"] is None:
            b_p = constituents.particle_scattering_gordon_morel_1983(
                wl, chlorophyll_mg_m3=chl, exponent=opts["particle_scattering_exponent"])
        else:
            from colorshift.errors import check_range
            b550 = check_range(opts["particle_scattering_550_per_m"], 0.0, 50.0,
                               name="particle_scattering_550_per_m", unit="1/m")
            b_p = b550 * (550.0 / wl) ** float(opts["particle_scattering_exponent"])
        if chl > 0:
            notes.append("phytoplankton absorption: Bricaud et al. (1998) 400 nm value held "
                         "below 400 nm, 0 above 700 nm")
        citations += ["Bricaud, Morel & Prieur (1981) DOI 10.4319/lo.1981.26.1.0043 (CDOM)",
                      "Bricaud et al. (1998) DOI 10.1029/98JC02712 (phytoplankton)",
                      "Gordon & Morel (1983) / Morel (1988) DOI 10.1029/JC093iC09p10749 "
                      "(particle scattering)"]
        params.update({k: v for k, v in opts.items() if v is not None})
        src = "custom constituents"
    else:
        jc = jerlov_types.jerlov_constituents(water_type, wl, source=source)
        a_x, b_p = jc.absorption_per_m, jc.scattering_per_m
        citations.append(jc.citation)
        notes.extend(jc.notes)
        src = jc.source
        a_x = _kd_calibrated(a_x, a_w, wl, water_type, source, src, kd_calibration, params, citations, notes)
    body = WaterBody(water_type, t, s, wl, a_w + a_x, b_w, b_p, particle_phase, src,
                     tuple(citations), tuple(notes), params)
    return body if scattering else body.without_scattering()


def _kd_calibrated(a_x, a_w, wl, water_type, source, src, kd_calibration, params, citations, notes):
    """Constituent absorption with the Jerlov Kd calibration added, if it applies."""
    params["kd_calibration"] = "none"
    if kd_calibration != "jerlov1976":
        return a_x
    if source != "auto":
        notes.append(f"kd_calibration: not applied (it was fitted for source = 'auto', not {source!r})")
        return a_x
    from colorshift.sim.water.jerlov_kd import absorption_correction

    da, fitted_for = absorption_correction(water_type, wl)
    if fitted_for != src:
        notes.append(f"kd_calibration: not applied (fitted for {fitted_for}, the source is {src})")
        return a_x
    a_x = np.maximum(a_x + da, -0.98 * a_w)
    params["kd_calibration"] = "jerlov1976"
    citations.append("Jerlov (1976) Marine Optics, Table XXVII (the Kd calibration, "
                     "sim/data/jerlov_kd_calibration.csv)")
    below = wl[(a_x < 0) & (wl >= 400) & (wl <= 750)]
    notes.append("kd_calibration jerlov1976: absorption corrected so that Kd by radiative transfer matches "
                 "Jerlov (1976) Table XXVII" + (f"; a is below pure water's at {below.min():g}-{below.max():g} nm"
                                                if len(below) else ""))
    return a_x
