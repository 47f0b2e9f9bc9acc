"""``colorshift_beer_lambert``: Beer-Lambert transmittance, sun, sky and single scattering.

Water of attenuation c(l) and scattering b(l) between a flat surface (z = 0) and Lambertian
(two-sided) objects. Every light path with at most one scattering event in the water and one
reflection on an object is estimated, each with one sample per camera sample:

=====  ======================================================================================
(a)    sun or sky -> object -> camera: shadow ray to the refracted sun; one sky direction in
       Snell's window, drawn in proportion to T(theta) n^2 sin(theta), with its shadow ray.
(a')   sky -> camera: a ray that leaves upwards sees the window, T n^2 L_sky, and, where it
       meets the refracted sun disk (``sun.angular_radius_deg`` > 0), the sun's radiance
       E_w / Omega_disk. Shadow rays in (a) go to a point drawn uniformly on that disk, so
       shadows have penumbrae of the disk's size (paths (b)-(d) use the disk's centre).
(b)    sun or sky -> water -> camera: one distance along the camera ray (truncated exponential).
(c)    sun or sky -> water -> object -> camera: one cosine-weighted direction from the object,
       one distance along it, then sun and sky at that point.
(d)    sun or sky -> object -> water -> camera: at the distance of (b), one direction drawn from
       the phase function; the object it meets is lit as in (a).
(e)    sun or sky -> object -> object -> camera: the direction of (c) meets another object,
       which is lit as in (a) (one interreflection: sand lighting a wall from below).
=====  ======================================================================================

The phase function is the water's, per wavelength (:mod:`colorshift.sim.render.phase_tables`):
one node table per component (pure sea water, particles) read by linear interpolation, each
multiplying its own spectral table (b_k(l) inside the sums), and directions for (d) drawn from
the fixed sampling mixture with weight p_k / pdf. Paths with more events are not
estimated: in very clear water, where b/c reaches 0.3 in the blue, multiple scattering is a few
percent of the blue light (``volpathmis`` has it all; see the renderer benchmark).

Every spectral integral is a lookup in :mod:`colorshift.sim.render.light_tables` by total path length, so
no wavelength is sampled and the noise is only geometric. The outputs are the (image x channel)
AOVs followed by the ground truth of :data:`common.GROUND_TRUTH`; the spectrum output is 0.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from colorshift.sim.render.light_tables import LightTables
from colorshift.sim.render.water_phase import DrJitPhase
from colorshift.sim.render.integrators.common import (GROUND_TRUTH, SAMPLE_CHANNELS, SUN_LOBE, SceneConstants, camera_distance,
                                                      ground_truth, lerp_table, path_index, primary_hit,
                                                      sample_distance, sample_object_direction)


class BeerLambertIntegrator(mi.SamplingIntegrator):
    def __init__(self, props):
        super().__init__(props)
        self.channel_count = props.get("channel_count", 3)
        self.sky_samples = props.get("sky_samples", 1)
        # Fraction of samples that estimate paths (c) and (d) (Russian roulette, weight 1/rate);
        # 0 leaves them out, which reproduces volpath/volpathmis with max_depth = 2.
        self.object_scattering = float(props.get("object_scattering", 0.25))
        # Path (e), one interreflection between objects.
        self.interreflection = bool(props.get("interreflection", True))
        # Share of the directions from the seen object drawn around the sun (common.SUN_LOBE).
        self.sun_lobe = float(props.get("sun_lobe", SUN_LOBE))
        self.ready = False
        self.caustics = None

    def configure(self, consts: SceneConstants, tables: LightTables, *, sun: bool, sky: bool, caustics=None):
        """Hand the integrator its tables (called after the scene is loaded); ``caustics``: a
        :class:`colorshift.sim.light.caustics.CausticPattern` multiplying the sun, or None."""
        from colorshift.sim.render.caustics import DrJitCaustics

        self.caustics = None if caustics is None else DrJitCaustics(caustics)
        if tables.n_channels != self.channel_count:
            raise ValueError("channel count of the tables and the integrator differ")
        self.consts = consts
        self.n_nodes = tables.f_sun.shape[-1]
        self.n_materials = tables.n_materials
        # Tables are laid out (material, path node, channel) so that one gather of a Color3f
        # fetches the three channels of an image.
        self.n_images = self.channel_count // 3
        for name in ("f_sun", "f_sky", "g_sky", "ff_sun", "ff_sky"):
            setattr(self, name, mi.Float(np.ravel(np.moveaxis(getattr(tables, name), 0, -1))))
        g_sun = np.zeros_like(tables.g_sky) if tables.g_sun is None else tables.g_sun
        self.g_sun = mi.Float(np.ravel(np.moveaxis(g_sun, 0, -1)))
        # one table per phase component (water, particles)
        for name in ("fb_sun", "fb_sky", "h_sun", "h_sky"):
            setattr(self, name, [mi.Float(np.ravel(np.moveaxis(t, 0, -1))) for t in getattr(tables, name)])
        self.ff_nodes = tables.ff_sun.shape[-1]
        self.phase = DrJitPhase(tables.phase_nodes_per_sr, tables.phase_sampling)
        self.rate = float(tables.sampling_rate_per_m)
        self.far = min(30.0 / max(self.rate, 1e-6), 2000.0)
        self.use_sun, self.use_sky = bool(sun), bool(sky)
        self.scatters = bool(np.any(tables.h_sun > 0) or np.any(tables.h_sky > 0))
        self.ready = True

    def aov_names(self):
        return ([f"c{k}" for k in range(self.channel_count)] + [f"gt_{g}" for g in GROUND_TRUTH]
                + [f"gt_{g}" for g in SAMPLE_CHANNELS])

    # -- helpers -----------------------------------------------------------------------------

    def _phase(self, cos_theta, active):
        """p_k(cos_theta) of each phase component, 1/sr (a list, one per component table)."""
        return self.phase.component_values(cos_theta, active)

    def _sample_phase(self, axis, u1, u2, u3, active):
        """A direction w with cos(w, axis) drawn from the sampling mixture of the phase
        components; returns (w, [p_k / pdf]): the weight of each component's table."""
        w, mu = self.phase.sample_direction(axis, u1, u2, u3, active)
        vals = self.phase.component_values(mu, active)
        pdf = self.phase.pdf(vals)
        return w, [dr.select(pdf > 0, v / pdf, 0.0) for v in vals]

    def _add(self, acc, table, weight, mat, path, active, *, per_material=True, pair=None):
        """acc += weight * table(path) for a per-material, material-free or per-pair table.
        ``table`` may be a list of component tables with ``weight`` a list of their weights."""
        if isinstance(table, list):
            for t, w in zip(table, weight):
                self._add(acc, t, w, mat, path, active, per_material=per_material, pair=pair)
            return
        if pair is not None:
            i, f = path_index(path, self.ff_nodes)
            row = (mat * self.n_materials + pair) * self.ff_nodes + i
        else:
            i, f = path_index(path)
            row = mat * self.n_nodes + i if per_material else i
        for img in range(self.n_images):
            lo = dr.gather(mi.Color3f, table, row * self.n_images + img, active)
            hi = dr.gather(mi.Color3f, table, (row + 1) * self.n_images + img, active)
            # inactive lanes may carry a garbage path or weight (NaN): they add exactly nothing
            v = dr.select(active, dr.fma(f, hi - lo, lo) * weight, 0.0)
            for ch in range(3):
                acc[3 * img + ch] += v[ch]

    def _segment_end(self, scene, origin, direction, active):
        """Distance along a ray in water to the next object, the surface, or 'far'."""
        pi = scene.ray_intersect_preliminary(mi.Ray3f(origin, direction), active=active)
        up = direction.z > 0
        to_surface = dr.select(up, -origin.z / dr.maximum(direction.z, 1e-9), self.far)
        return dr.select(pi.is_valid(), dr.minimum(pi.t, to_surface), dr.minimum(to_surface, self.far))

    def _sample_distance(self, t_end, u):
        return sample_distance(self.rate, t_end, u)

    def _light_object(self, acc, scene, sampler, si, n, mat, extra_path, weight, active, sun_table, sky_table,
                      pair=None, parts=None):
        """Sun and sky on an object point (si, normal n facing the viewer), reflected into a path
        that has ``extra_path`` more metres of water after the object. With ``pair`` (the
        material of this point), the tables are per pair (mat = the first object's material).
        With ``parts`` (a list of weights), the tables are lists of component tables."""
        c = self.consts
        scale = (lambda w: w) if parts is None else (lambda w: [w * p for p in parts])  # noqa: E731
        depth = dr.maximum(-si.p.z, 0.0)
        if self.use_sun:
            to_sun = c.sample_sun(sampler.next_2d(active)) if c.sun_disk else c.to_sun
            cos_i = dr.dot(n, to_sun)
            lit = active & (cos_i > 0)
            lit &= ~scene.ray_test(si.spawn_ray(to_sun), lit)
            if self.caustics is not None:
                cos_i = cos_i * self.caustics.factor(si.p, lit)
            self._add(acc, sun_table, scale(dr.select(lit, weight * cos_i, 0.0)), mat,
                      depth * c.sun_sec + extra_path, lit, pair=pair)
        if self.use_sky:
            for _ in range(self.sky_samples):
                omega, inv_pdf = c.sample_window(sampler.next_1d(active), sampler.next_1d(active))
                cos_n = dr.dot(n, omega)
                ok = active & (cos_n > 0) & (inv_pdf > 0)
                ok &= ~scene.ray_test(si.spawn_ray(omega), ok)
                w = dr.select(ok, weight * c.sky_factor(omega.z) * cos_n * inv_pdf / self.sky_samples, 0.0)
                self._add(acc, sky_table, scale(w), mat, depth / dr.maximum(omega.z, 1e-6) + extra_path, ok,
                          pair=pair)

    def _light_water(self, acc, scene, sampler, x, towards, extra_path, weight, mat, active, sun_table, sky_table,
                     per_material):
        """Sun and sky scattered at the water point x into direction ``towards`` (unit, the
        direction the scattered light then travels), followed by ``extra_path`` metres."""
        c = self.consts
        zx = dr.maximum(-x.z, 0.0)
        if self.use_sun:
            vis = active & ~scene.ray_test(mi.Ray3f(x, c.to_sun), active)
            ph = self._phase(dr.dot(c.sun_travel, towards), vis)
            if self.caustics is not None:
                f = self.caustics.factor(x, vis)
                ph = [p * f for p in ph]
            self._add(acc, sun_table, [dr.select(vis, weight * p, 0.0) for p in ph], mat, zx * c.sun_sec + extra_path,
                      vis, per_material=per_material)
        if self.use_sky:
            # Two strategies, combined by the balance heuristic: a direction from the window
            # (good when the phase function is broad over it) and one from the phase function
            # (good when the scattered light leaves towards the window: looking up, the forward
            # peak would otherwise make fireflies).
            omega, inv_pdf = c.sample_window(sampler.next_1d(active), sampler.next_1d(active))
            ok = active & (inv_pdf > 0)
            vis = ok & ~scene.ray_test(mi.Ray3f(x, omega), ok)
            ph = self._phase(dr.dot(-omega, towards), vis)
            p_w = dr.select(inv_pdf > 0, 1.0 / dr.maximum(inv_pdf, 1e-30), 0.0)
            w = dr.select(vis, weight * c.sky_factor(omega.z) / (p_w + self.phase.pdf(ph)), 0.0)
            self._add(acc, sky_table, [dr.select(vis, w * p, 0.0) for p in ph], mat, zx / dr.maximum(omega.z, 1e-6) + extra_path, vis,
                      per_material=per_material)
            d, _ = self.phase.sample_direction(towards, sampler.next_1d(active), sampler.next_1d(active),
                                               sampler.next_1d(active), active)
            omega2 = -d
            g2 = c.sky_factor(omega2.z)
            ok2 = active & (g2 > 0)
            vis2 = ok2 & ~scene.ray_test(mi.Ray3f(x, omega2), ok2)
            ph2 = self._phase(dr.dot(d, towards), vis2)
            w2 = dr.select(vis2, weight * g2 / (c.window_pdf(omega2) + self.phase.pdf(ph2)), 0.0)
            self._add(acc, sky_table, [dr.select(vis2, w2 * p, 0.0) for p in ph2], mat, zx / dr.maximum(omega2.z, 1e-6) + extra_path, vis2,
                      per_material=per_material)

    # -- the estimator -----------------------------------------------------------------------

    def sample(self, scene, sampler, ray, medium=None, active=True):
        if not self.ready:
            raise RuntimeError("colorshift_beer_lambert used before configure()")
        c = self.consts
        active = mi.Bool(active)
        si, sid, hit = primary_hit(scene, ray, active, c)
        acc = [mi.Float(0.0) for _ in range(self.channel_count)]
        t = camera_distance(si, hit, c)
        n = si.sh_frame.n
        n = dr.select(dr.dot(n, ray.d) > 0, -n, n)
        mat = dr.gather(mi.UInt32, c.material_of_shape, sid, hit)
        one = mi.Float(1.0)

        # (a) direct light on the object the camera sees.
        self._light_object(acc, scene, sampler, si, n, mat, t, one, hit, self.f_sun, self.f_sky)

        # (a') the window seen straight through the water.
        up = active & ~hit & (ray.d.z > 0)
        s_surface = dr.select(up, -ray.o.z / dr.maximum(ray.d.z, 1e-9), 0.0)
        if self.use_sky:
            self._add(acc, self.g_sky, dr.select(up, c.sky_factor(ray.d.z), 0.0), mat, s_surface, up,
                      per_material=False)
        if self.use_sun and c.sun_disk:
            # (a'') the refracted sun disk itself, radiance E_w / (its solid angle).
            w_sun = dr.select(up, c.sun_disk_weight(ray.d), 0.0)
            self._add(acc, self.g_sun, w_sun, mat, s_surface, up & (w_sun > 0), per_material=False)

        # One cosine-weighted direction from the object the camera sees, shared by (c) and (e).
        need_w = self.interreflection or (self.scatters and self.object_scattering > 0)
        if need_w:
            # Cosine-weighted, or (share sun_lobe, when (c) has sunlight to find) drawn around the
            # sun from the phase function: w_factor = cos / (pi pdf) is 1 for cosine sampling.
            lobe = self.sun_lobe if (self.scatters and self.use_sun and self.object_scattering > 0) else 0.0
            u_pick, u_comp = sampler.next_1d(hit), sampler.next_1d(hit)
            w, w_factor = sample_object_direction(self.phase, n, c.to_sun, lobe, u_pick, u_comp,
                                                  sampler.next_2d(hit), hit)
            ray_w = si.spawn_ray(w)
            si_w = scene.ray_intersect(ray_w, hit)
            sid_w = dr.reinterpret_array(mi.UInt32, si_w.shape)
            hit_w = hit & (w_factor > 0) & si_w.is_valid() & (si_w.p.z < 0)
            if c.surface_shape_id is not None:
                hit_w &= sid_w != c.surface_shape_id
            to_surface = dr.select(w.z > 0, -ray_w.o.z / dr.maximum(w.z, 1e-9), self.far)
            t_w = dr.select(hit_w, dr.minimum(si_w.t, to_surface), dr.minimum(to_surface, self.far))

        if self.interreflection:
            # (e) the object met along w, lit directly; rho_p rho_y / pi in the pair table, the
            # cosine and pdf of w cancel against pi (w_factor: what is left of them).
            n_w = si_w.sh_frame.n
            n_w = dr.select(dr.dot(n_w, w) > 0, -n_w, n_w)
            mat_w = dr.gather(mi.UInt32, c.material_of_shape, sid_w, hit_w)
            self._light_object(acc, scene, sampler, si_w, n_w, mat, si_w.t + t, w_factor, hit_w,
                               self.ff_sun, self.ff_sky, pair=mat_w)

        if self.scatters:
            # (b) scattered once along the camera ray.
            t_end = dr.select(hit, t, dr.select(up, s_surface, self.far))
            s, inv_pdf_s = self._sample_distance(t_end, sampler.next_1d(active))
            x = ray.o + s * ray.d
            ok = active & (t_end > 0)
            self._light_water(acc, scene, sampler, x, -ray.d, s, inv_pdf_s, mat, ok, self.h_sun, self.h_sky,
                              per_material=False)

            if self.object_scattering > 0:
                rr = sampler.next_1d(active) < self.object_scattering
                inv_rr = 1.0 / self.object_scattering
                # (c) the object lit by light scattered once in the water along w (weight pi
                # after dividing rho/pi cos by the pdf cos/pi).
                hit_c = hit & rr & (t_w > 0) & (w_factor > 0)
                s2, inv_pdf_s2 = self._sample_distance(t_w, sampler.next_1d(hit_c))
                x2 = ray_w.o + s2 * w
                self._light_water(acc, scene, sampler, x2, -w, s2 + t, dr.pi * w_factor * inv_pdf_s2 * inv_rr, mat,
                                  hit_c, self.fb_sun, self.fb_sky, per_material=True)

                # (d) light reflected by an object and scattered once into the camera ray at x.
                ok = ok & rr
                inv_pdf_s = inv_pdf_s * inv_rr
                w3, parts = self._sample_phase(-ray.d, sampler.next_1d(ok), sampler.next_1d(ok), sampler.next_1d(ok), ok)
                v = -w3
                si3 = scene.ray_intersect(mi.Ray3f(x, v), ok)
                sid3 = dr.reinterpret_array(mi.UInt32, si3.shape)
                hit3 = ok & si3.is_valid() & (si3.p.z < 0)
                if c.surface_shape_id is not None:
                    hit3 &= sid3 != c.surface_shape_id
                n3 = si3.sh_frame.n
                n3 = dr.select(dr.dot(n3, v) > 0, -n3, n3)
                mat3 = dr.gather(mi.UInt32, c.material_of_shape, sid3, hit3)
                self._light_object(acc, scene, sampler, si3, n3, mat3, s + si3.t, inv_pdf_s, hit3,
                                   self.fb_sun, self.fb_sky, parts=parts)

        gt = ground_truth(ray, si, sid, hit, c)
        return mi.Spectrum(0.0), active, acc + gt

    def to_string(self):
        return (f"BeerLambertIntegrator[channels={self.channel_count}, sky_samples={self.sky_samples}, "
                f"object_scattering={self.object_scattering}, interreflection={self.interreflection}]")
