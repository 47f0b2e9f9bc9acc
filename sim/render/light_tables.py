"""The spectral tables the ``beer-lambert`` integrator looks up (see :mod:`colorshift.sim.path_tables`).

For C = (images x 3) channels, M materials and the path grid ``PATH_GRID_M``:

=================  ==========  ===========================================================
``f_sun``          (C, M, N)   sum_l W rho_m / pi E_w(l) exp(-c P): lit surface, sun
``f_sky``          (C, M, N)   sum_l W rho_m / pi L_sky(l) exp(-c P): lit surface, sky
``g_sky``          (C, N)      sum_l W L_sky(l) exp(-c P): the window seen through water
``h_sun``          (K, C, N)   sum_l W b_k(l) E_w(l) exp(-c P): sunlight scattered once
``h_sky``          (K, C, N)   sum_l W b_k(l) L_sky(l) exp(-c P): skylight scattered once
``fb_sun``         (K, C, M,   sum_l W b_k(l) rho_m / pi E_w(l) exp(-c P): scattered once and
                   N)          reflected once (in either order), sun
``fb_sky``         (K, C, M,   the same for the sky
                   N)
``ff_sun``         (C, M, M,   sum_l W rho_m rho_n / pi E_w(l) exp(-c P): reflected by object
                   N2)         n, then by m (one interreflection), sun; N2 = 1024 nodes
``ff_sky``         (C, M, M,   the same for the sky
                   N2)
=================  ==========  ===========================================================

E_w is the refracted sun's normal irradiance, L_sky the sky radiance above the water (the
window factor T n^2 and the phase function are applied per direction in the integrator).

K is the number of phase components (:mod:`colorshift.sim.render.phase_tables`: pure sea water, and
particles when the water has them). b(l) p(l, mu) = sum_k b_k(l) p_k(mu), so a table per
component, multiplied by that component's p_k(mu) in the integrator, gives the phase function at
every wavelength exactly (no single wavelength's mixture).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from colorshift.sim import path_tables
from colorshift.sim.render.phase_tables import water_phase
from colorshift.sim.scene.resolve import ResolvedScene

#: Nodes of the path grid of the interreflection tables (their size grows with materials^2).
INTERREFLECTION_NODES = 1024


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
    phase_nodes_per_sr: np.ndarray  # (K, PHASE_NODES) point samples, read by linear interpolation
    phase_sampling: np.ndarray      # (K,) probability of drawing a direction from component k
    sampling_rate_per_m: float     # rate for sampling scattering distances

    @property
    def n_channels(self) -> int:
        return self.f_sun.shape[0]

    @property
    def n_materials(self) -> int:
        return self.f_sun.shape[1]


def light_tables(resolved: ResolvedScene) -> LightTables:
    r = resolved
    W = r.responses.weights.reshape(-1, r.responses.weights.shape[-1])   # (C, n_l)
    c = r.water.attenuation_per_m
    phase = water_phase(r.water)
    bk = phase.scattering_per_m                                            # (K, n_l)
    e_w = r.illumination.sun_underwater_irradiance_w_m2_nm
    l_sky = r.illumination.sky_radiance_w_m2_sr_nm
    rho = r.reflectance
    f_sun = path_tables.path_integrals(W, c, rho * e_w / np.pi)
    f_sky = path_tables.path_integrals(W, c, rho * l_sky / np.pi)
    k = len(bk)
    g_all = path_tables.path_integrals(W, c, np.concatenate([l_sky[None, :], bk * e_w, bk * l_sky]))
    g = g_all[:, 0]
    h_sun = np.moveaxis(g_all[:, 1:1 + k], 1, 0)
    h_sky = np.moveaxis(g_all[:, 1 + k:], 1, 0)
    fb_sun = np.stack([path_tables.path_integrals(W, c, rho * (b * e_w) / np.pi) for b in bk])
    fb_sky = np.stack([path_tables.path_integrals(W, c, rho * (b * l_sky) / np.pi) for b in bk])
    pairs = (rho[:, None, :] * rho[None, :, :]).reshape(-1, rho.shape[1])      # (m * M + n, l)
    ff_sun = path_tables.path_integrals(W, c, pairs * e_w / np.pi, nodes=INTERREFLECTION_NODES)
    ff_sky = path_tables.path_integrals(W, c, pairs * l_sky / np.pi, nodes=INTERREFLECTION_NODES)
    m = rho.shape[0]
    ff_sun = ff_sun.reshape(W.shape[0], m, m, INTERREFLECTION_NODES)
    ff_sky = ff_sky.reshape(W.shape[0], m, m, INTERREFLECTION_NODES)
    used = np.any(W > 0, axis=0)
    rate = float(np.min(c[used]))
    f32 = lambda a: np.ascontiguousarray(a, dtype=np.float32)  # noqa: E731
    q = phase.sampling_weights(W.sum(axis=0))
    return LightTables(f32(f_sun), f32(f_sky), f32(g), f32(h_sun), f32(h_sky), f32(fb_sun),
                       f32(fb_sky), f32(ff_sun), f32(ff_sky), f32(phase.nodes_per_sr), q, rate)
