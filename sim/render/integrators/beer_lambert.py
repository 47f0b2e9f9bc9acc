"""``colorshift_beer_lambert``: Beer-Lambert transmittance, sun, sky and single scattering.

For each camera sample (all paths in water of attenuation c(l) and scattering b(l)):

* the first surface hit is Lambertian (two-sided), lit by the refracted sun (shadow ray) and by
  one or more sky directions sampled in Snell's window in proportion to T(theta) n^2 sin(theta)
  (shadow ray each); the light reaching it has crossed depth / cos(theta) of water;
* a ray that leaves upwards through the window sees the sky, T n^2 L_sky;
* with b > 0, light scattered once into the ray: one distance along the ray sampled from a
  truncated exponential, lit by the sun and one sky direction (shadow rays), weighted by the
  tabulated phase function (the water's mixture at 550 nm);
* multiple scattering is not modelled: the integrator is meant for clear water, where it is
  small (compare with ``volpathmis``, which has it all).

Every spectral integral is a lookup in :mod:`sim.render.light_tables` by total path length, so
no wavelength is sampled and the only noise left is geometric: pixel footprint, shadow and sky
directions, and the scattering distance. The outputs are the (image x channel) AOVs followed by
the ground truth of :data:`common.GROUND_TRUTH`; the spectrum output is 0 (unused).
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from ..light_tables import PHASE_BINS, LightTables
from .common import GROUND_TRUTH, SceneConstants, ground_truth, lerp_table, path_index, primary_hit


class BeerLambertIntegrator(mi.SamplingIntegrator):
    def __init__(self, props):
        super().__init__(props)
        self.channel_count = props.get("channel_count", 3)
        self.sky_samples = props.get("sky_samples", 1)
        self.ready = False

    def configure(self, consts: SceneConstants, tables: LightTables, *, sun: bool, sky: bool):
        """Hand the integrator its tables (called after the scene is loaded)."""
        if tables.n_channels != self.channel_count:
            raise ValueError("channel count of the tables and the integrator differ")
        self.consts = consts
        self.n_nodes = tables.f_sun.shape[-1]
        self.n_materials = tables.n_materials
        self.f_sun = mi.Float(np.ravel(tables.f_sun))
        self.f_sky = mi.Float(np.ravel(tables.f_sky))
        self.g_sky = mi.Float(np.ravel(tables.g_sky))
        self.h_sun = mi.Float(np.ravel(tables.h_sun))
        self.h_sky = mi.Float(np.ravel(tables.h_sky))
        self.phase = mi.Float(tables.phase_per_sr)
        self.rate = float(tables.sampling_rate_per_m)
        self.use_sun, self.use_sky = bool(sun), bool(sky)
        self.scatters = bool(np.any(tables.h_sun > 0) or np.any(tables.h_sky > 0))
        self.ready = True

    def aov_names(self):
        return [f"c{k}" for k in range(self.channel_count)] + [f"gt_{g}" for g in GROUND_TRUTH]

    def _phase(self, cos_theta, active):
        i = dr.minimum(mi.UInt32(dr.floor((cos_theta + 1.0) * (0.5 * PHASE_BINS))), PHASE_BINS - 1)
        return dr.gather(mi.Float, self.phase, i, active)

    def _add_surface(self, acc, table, weight, mat, path, active):
        i, f = path_index(path)
        for k in range(self.channel_count):
            base = (mi.UInt32(k * self.n_materials) + mat) * self.n_nodes
            acc[k] += weight * lerp_table(table, base, i, f, active)

    def _add_volume(self, acc, table, weight, path, active):
        i, f = path_index(path)
        for k in range(self.channel_count):
            acc[k] += weight * lerp_table(table, mi.UInt32(k * self.n_nodes), i, f, active)

    def sample(self, scene, sampler, ray, medium=None, active=True):
        if not self.ready:
            raise RuntimeError("colorshift_beer_lambert used before configure()")
        c = self.consts
        active = mi.Bool(active)
        si, sid, hit = primary_hit(scene, ray, active, c)
        acc = [mi.Float(0.0) for _ in range(self.channel_count)]
        t = dr.select(hit, si.t, 0.0)
        depth = dr.maximum(-si.p.z, 0.0)
        n = si.sh_frame.n
        n = dr.select(dr.dot(n, ray.d) > 0, -n, n)
        mat = dr.gather(mi.UInt32, c.material_of_shape, sid, hit)

        if self.use_sun:
            cos_i = dr.dot(n, c.to_sun)
            lit = hit & (cos_i > 0)
            lit &= ~scene.ray_test(si.spawn_ray(c.to_sun), lit)
            self._add_surface(acc, self.f_sun, dr.select(lit, cos_i, 0.0), mat, depth * c.sun_sec + t, lit)

        if self.use_sky:
            for _ in range(self.sky_samples):
                omega, inv_pdf = c.sample_window(sampler.next_1d(hit), sampler.next_1d(hit))
                cos_n = dr.dot(n, omega)
                ok = hit & (cos_n > 0) & (inv_pdf > 0)
                ok &= ~scene.ray_test(si.spawn_ray(omega), ok)
                w = dr.select(ok, c.sky_factor(omega.z) * cos_n * inv_pdf / self.sky_samples, 0.0)
                self._add_surface(acc, self.f_sky, w, mat, depth / dr.maximum(omega.z, 1e-6) + t, ok)

        # Rays that leave through the surface see the sky in Snell's window.
        up = active & ~hit & (ray.d.z > 0)
        s_surface = dr.select(up, -ray.o.z / dr.maximum(ray.d.z, 1e-9), 0.0)
        if self.use_sky:
            self._add_volume(acc, self.g_sky, dr.select(up, c.sky_factor(ray.d.z), 0.0), s_surface, up)

        if self.scatters:
            far = min(30.0 / max(self.rate, 1e-6), 2000.0)
            t_end = dr.select(hit, t, dr.select(up, s_surface, far))
            norm = 1.0 - dr.exp(-self.rate * t_end)
            u = sampler.next_1d(active)
            s = -dr.log(1.0 - u * norm) / self.rate
            inv_pdf_s = norm / (self.rate * dr.exp(-self.rate * s))
            x = ray.o + s * ray.d
            zx = dr.maximum(-x.z, 0.0)
            ok = active & (t_end > 0)
            if self.use_sun:
                vis = ok & ~scene.ray_test(mi.Ray3f(x, c.to_sun), ok)
                ph = self._phase(dr.dot(c.sun_travel, -ray.d), vis)
                self._add_volume(acc, self.h_sun, dr.select(vis, ph * inv_pdf_s, 0.0), s + zx * c.sun_sec, vis)
            if self.use_sky:
                omega, inv_pdf = c.sample_window(sampler.next_1d(ok), sampler.next_1d(ok))
                vis = ok & (inv_pdf > 0) & ~scene.ray_test(mi.Ray3f(x, omega), ok & (inv_pdf > 0))
                ph = self._phase(dr.dot(omega, ray.d), vis)
                w = dr.select(vis, c.sky_factor(omega.z) * ph * inv_pdf * inv_pdf_s, 0.0)
                self._add_volume(acc, self.h_sky, w, s + zx / dr.maximum(omega.z, 1e-6), vis)

        gt = ground_truth(ray, si, sid, hit, c)
        return mi.Spectrum(0.0), active, acc + gt

    def to_string(self):
        return f"BeerLambertIntegrator[channels={self.channel_count}, sky_samples={self.sky_samples}]"
