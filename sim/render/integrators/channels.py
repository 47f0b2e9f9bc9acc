"""``colorshift_channels``: Mitsuba's volpath/volpathmis, one AOV per image channel.

Mitsuba's ``specfilm`` cannot be combined with AOVs here (the ``aov`` integrator fails with it
in Mitsuba 3.9), so this wrapper does what specfilm does itself: it draws the ray's four
wavelengths from the density proportional to the sum of all (camera channel x filter)
responses, calls the wrapped integrator, and turns the returned spectral radiance into channel
values, value_ik = mean_j L(l_j) w_ik(l_j) / p(l_j), an unbiased estimate of
integral w_ik(l) L(l) dl. All images share the same samples, and the ground-truth AOVs come from
the same primary rays.

The four wavelengths are stratified by a *cyclic shift*, u_j = (u + j/4) mod 1, as Mitsuba's
own sensors do, not as (u + j)/4: volpathmis takes channel 0 as the hero wavelength for its
spectral MIS and is unbiased only if that channel is uniformly random among the four. With
(u + j)/4 the hero is always the shortest wavelength and volpathmis comes out 1.55x too bright
in pure water (measured; ``tests/sim/test_render.py`` keeps the comparison).
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from colorshift.sim.spectral import GRID_NM
from colorshift.sim.render.integrators.common import GROUND_TRUTH, SAMPLE_CHANNELS, SceneConstants, ground_truth, primary_hit


class ChannelsIntegrator(mi.SamplingIntegrator):
    def __init__(self, props):
        super().__init__(props)
        self.inner = props["inner"]
        self.channel_count = props.get("channel_count", 3)
        self.ready = False

    def configure(self, consts: SceneConstants, density_per_nm: np.ndarray):
        """``density_per_nm``: (channels, len(GRID_NM)) response densities w_ik(l), 1/nm."""
        dens = np.asarray(density_per_nm, dtype=np.float64)
        if dens.shape != (self.channel_count, len(GRID_NM)):
            raise ValueError("response density has the wrong shape")
        total = dens.sum(axis=0)
        # Piecewise-constant sampling density over 1 nm bins centred on the grid nodes.
        self.lo_nm = float(GRID_NM[0]) - 0.5
        self.distribution = mi.DiscreteDistribution(mi.Float(total.astype(np.float32)))
        self.pmf_sum = float(total.sum())
        self.density = mi.Float(dens.ravel().astype(np.float32))
        self.n_wl = len(GRID_NM)
        self.consts = consts
        self.ready = True

    def aov_names(self):
        return ([f"c{k}" for k in range(self.channel_count)] + [f"gt_{g}" for g in GROUND_TRUTH]
                + [f"gt_{g}" for g in SAMPLE_CHANNELS])

    def sample(self, scene, sampler, ray, medium=None, active=True):
        if not self.ready:
            raise RuntimeError("colorshift_channels used before configure()")
        active = mi.Bool(active)
        u = sampler.next_1d(active)
        lams, inv_pdfs, bins = [], [], []
        for j in range(4):
            uj = u + j / 4.0
            uj = dr.select(uj >= 1.0, uj - 1.0, uj)
            index, u_rest, pmf = self.distribution.sample_reuse_pmf(uj)
            lams.append(mi.Float(self.lo_nm) + mi.Float(index) + u_rest)
            inv_pdfs.append(dr.select(pmf > 0, 1.0 / pmf, 0.0))  # bins are 1 nm wide
            bins.append(index)
        ray = mi.RayDifferential3f(ray)
        ray.wavelengths = mi.Spectrum(lams[0], lams[1], lams[2], lams[3])
        spec, valid, _ = self.inner.sample(scene, sampler, ray, medium, active)
        acc = []
        for k in range(self.channel_count):
            v = mi.Float(0.0)
            for j in range(4):
                w = dr.gather(mi.Float, self.density, bins[j] + k * self.n_wl, active)
                v += spec[j] * w * inv_pdfs[j]
            acc.append(dr.select(active, v * 0.25, 0.0))
        si, sid, hit = primary_hit(scene, ray, active, self.consts)
        return mi.Spectrum(0.0), active, acc + ground_truth(ray, si, sid, hit, self.consts)

    def to_string(self):
        return f"ChannelsIntegrator[channels={self.channel_count}, inner={self.inner}]"
