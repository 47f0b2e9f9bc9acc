"""The spectral tables the ``beer-lambert`` integrator looks up (see :mod:`colorshift.sim.path_tables`).

For C = (images x 3) channels, M materials and the path grid ``PATH_GRID_M``:

=================  ==========  ===========================================================
``f_sun``          (C, M, N)   sum_l W rho_m / pi E_w(l) exp(-c P): lit surface, sun
``f_sky``          (C, M, N)   sum_l W rho_m / pi L_sky(l) exp(-c P): lit surface, sky
``g_sky``          (C, N)      sum_l W L_sky(l) exp(-c P): the window seen through water
``g_sun``          (C, N)      sum_l W E_w(l) exp(-c P): the sun disk seen through water (times
                               1 / its solid angle in the integrator)
``h_sun``          (C, N)      sum_l W b(l) E_w(l) exp(-c P): sunlight scattered once
``h_sky``          (C, N)      sum_l W b(l) L_sky(l) exp(-c P): skylight scattered once
``fb_sun``         (C, M, N)   sum_l W b(l) rho_m / pi E_w(l) exp(-c P): scattered once and
                               reflected once (in either order), sun
``fb_sky``         (C, M, N)   the same for the sky
``ff_sun``         (C, M, M,   sum_l W rho_m rho_n / pi E_w(l) exp(-c P): reflected by object
                   N2)         n, then by m (one interreflection), sun; N2 = 1024 nodes
``ff_sky``         (C, M, M,   the same for the sky
                   N2)
=================  ==========  ===========================================================

E_w is the refracted sun's normal irradiance, L_sky the sky radiance above the water (the
window factor T n^2 and the phase function are applied per direction in the integrator).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from colorshift.sim import path_tables
from colorshift.sim.scene.resolve import ResolvedScene

PHASE_BINS = 2048
#: Nodes of the path grid of the interreflection tables (their size grows with materials^2).
INTERREFLECTION_NODES = 1024
PHASE_WAVELENGTH_NM = 550.0


@dataclass(frozen=True, eq=False)
class LightTables:
    f_sun: np.ndarray
    f_sky: np.ndarray
    g_sky: np.ndarray
    h_sun: np.ndarray
    h_sky: np.ndarray
    fb_sun: np.ndarray
    fb_sky: np.ndarray
    ff_sun: np.ndarray
    ff_sky: np.ndarray
    phase_per_sr: np.ndarray       # bin averages over cos(theta) in [-1, 1], PHASE_BINS bins
    sampling_rate_per_m: float     # rate for sampling scattering distances
    g_sun: np.ndarray | None = None

    @property
    def n_channels(self) -> int:
        return self.f_sun.shape[0]

    @property
    def n_materials(self) -> int:
        return self.f_sun.shape[1]


def phase_table(resolved: ResolvedScene) -> np.ndarray:
    """Bin-averaged phase function of the water (mixture at 550 nm), for both integrators."""
    edges = np.linspace(-1.0, 1.0, PHASE_BINS + 1)
    water = resolved.water
    if not water.scatters:
        return np.full(PHASE_BINS, 1.0 / (4 * np.pi))
    from colorshift.sim.water import seawater_scattering

    bw = float(np.interp(PHASE_WAVELENGTH_NM, water.wavelength_nm, water.water_scattering_per_m))
    bp = float(np.interp(PHASE_WAVELENGTH_NM, water.wavelength_nm, water.particle_scattering_per_m))
    mids = 0.5 * (edges[1:] + edges[:-1])
    table = bw * seawater_scattering.phase_function_per_sr(mids)  # smooth: midpoint suffices
    if bp > 0:
        table = table + bp * water.particle_phase.bin_averages(edges)
    return table / (bw + bp)


def light_tables(resolved: ResolvedScene) -> LightTables:
    r = resolved
    W = r.responses.weights.reshape(-1, r.responses.weights.shape[-1])   # (C, n_l)
    c = r.water.attenuation_per_m
    b = r.water.scattering_per_m
    e_w = r.illumination.sun_underwater_irradiance_w_m2_nm
    l_sky = r.illumination.sky_radiance_w_m2_sr_nm
    rho = r.reflectance
    f_sun = path_tables.path_integrals(W, c, rho * e_w / np.pi)
    f_sky = path_tables.path_integrals(W, c, rho * l_sky / np.pi)
    g = path_tables.path_integrals(W, c, np.stack([l_sky, b * e_w, b * l_sky, e_w]))
    fb_sun = path_tables.path_integrals(W, c, rho * (b * e_w) / np.pi)
    fb_sky = path_tables.path_integrals(W, c, rho * (b * l_sky) / np.pi)
    pairs = (rho[:, None, :] * rho[None, :, :]).reshape(-1, rho.shape[1])      # (m * M + n, l)
    ff_sun = path_tables.path_integrals(W, c, pairs * e_w / np.pi, nodes=INTERREFLECTION_NODES)
    ff_sky = path_tables.path_integrals(W, c, pairs * l_sky / np.pi, nodes=INTERREFLECTION_NODES)
    m = rho.shape[0]
    ff_sun = ff_sun.reshape(W.shape[0], m, m, INTERREFLECTION_NODES)
    ff_sky = ff_sky.reshape(W.shape[0], m, m, INTERREFLECTION_NODES)
    used = np.any(W > 0, axis=0)
    rate = float(np.min(c[used]))
    f32 = lambda a: np.ascontiguousarray(a, dtype=np.float32)  # noqa: E731
    return LightTables(f32(f_sun), f32(f_sky), f32(g[:, 0]), f32(g[:, 1]), f32(g[:, 2]), f32(fb_sun),
                       f32(fb_sky), f32(ff_sun), f32(ff_sky), f32(phase_table(r)), rate, g_sun=f32(g[:, 3]))
