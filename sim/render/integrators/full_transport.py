"""``colorshift_full_transport``: every light path in the water, with no wavelength sampled.

Homogeneous water of attenuation c(l) and scattering b(l) between the flat surface (z = 0, a
null boundary) and Lambertian (two-sided) objects, lit by the refracted, Fresnel-weighted sun
(a directional light) and the sky compressed into Snell's window: the scene of ``volpath`` /
``volpathmis`` (:mod:`colorshift.sim.render.mitsuba_scene`), estimated with any number of
scattering events and reflections by a path tracer that traces the geometry once and carries
the path's spectral throughput on the fixed wavelength quadrature of
:mod:`colorshift.sim.render.quadrature` (N nodes l_i; per node exp(-c_i d), b_i, rho_i):

* **distance sampling** with one rate per path, sigma = min c over the band: a free flight s
  ~ sigma exp(-sigma s); scattering at s < t_end (next object or surface) is weighted per node
  by b_i exp(-c_i s) / (sigma exp(-sigma s)), passing to the end of the segment by
  exp(-c_i t) / exp(-sigma t): exact per node, unbiased for every node;
* **next-event estimation** to the sun (a point drawn uniformly on its refracted disk,
  ``sun.angular_radius_deg``, or the point sun's direction where that is 0; shadow ray,
  exp(-c_i depth / cos theta_w)) and to the sky (one direction drawn in Snell's window in
  proportion to T(theta) n^2 sin(theta), with its shadow ray) at every vertex, on objects
  (rho_i / pi cos) and in the water (the phase function). The camera ray sees the window and the
  sun's disk (radiance E_w / Omega_disk);
* **multiple importance sampling in the water**: after a scattering event the phase-sampled
  continuation that leaves through the surface inside the window (or the disk) adds the sky (or
  the sun) too, and the two strategies are weighted by the balance heuristic (Veach & Guibas,
  SIGGRAPH 1995, DOI 10.1145/218380.218498) with the window's and the disk's densities
  (:meth:`common.SceneConstants.window_pdf`, 1 / Omega_disk). Without it a path heading into the
  forward peak of the particle phase function (10^3-10^4 per sr) towards the sun is one huge
  next-event sample: in 3C the disk with MIS has about a quarter of the point sun's MSE at equal
  time. After an object the cosine-sampled continuation adds no light source (next-event
  estimation alone, weight 1), nor does the last vertex before ``max_depth`` share its weight;
* **continuation**: cosine-weighted from objects (weight rho_i); from the water, a direction
  drawn from the band-weighted mixture of the phase components (:mod:`colorshift.sim.render.phase_tables`,
  node tables read by linear interpolation, the form volpath/volpathmis read too), each node
  weighted by p(l_i, mu) / p_s(mu), the water's phase function at that node's wavelength over
  the sampling pdf. A share ``sun_lobe`` (scene key ``render.sun_lobe``) of both is drawn from
  the phase function around the refracted sun instead, and the weight's pdf is that of the
  mixture (:func:`common.sample_object_direction`; the balance weights of the disk and the
  window use the mixture's pdf too): the next vertex's sunlight passes the forward peak, and a
  path must not meet that peak only by chance;
* **the sun lobe in clear water** (:func:`sun_lobe_share`): where the particles' scattering
  optical depth above the camera tau_p (below, "Where roulette starts") is below CLEAR_TAU_MAX,
  the share is min(sun_lobe, ``LOBE_CLEAR_SCALE`` (2) sqrt(tau_p)), 0 in pure water. There the
  forward peak holds little light (a share ~tau_p of the sunlight), and the lobe's directions,
  half of them at 0.5, were wasted on the light between objects, the first bounce that is most
  of a clear-water image's noise (thesis scene 8.3 m / 2 m, Jerlov I, 160 x 90, 16 spp: object
  MSE 2.45e-4 with direct light only, 1.15e-3 with one bounce). The square root: a firefly's
  size goes as b_p / share and its rate as b_p, so the best share grows like sqrt(b_p).
  Measured 2026-12-25 (160 x 90, 16 spp x 16 seeds, relative MSE against 8 x 128 spp of the
  same integrator; shares tried in the thesis scene: I 0.5 / 0.35 / 0.25 / 0.15 / 0.1 / 0.05
  / 0: 2.93 / 2.64 / 2.48 / 2.37 / 2.33 / 2.31 / 2.67e-3, the last with fireflies on the sand;
  IA 0.5 / 0.3 / 0.2 / 0.1: 3.44 / 3.03 / 4.9 (+-1.9, fireflies) / 3.64e-3; pure 0.5 / 0.02 /
  0: 2.89 / 2.14 / 2.11e-3). The rule against 0.5: thesis 8.3 m / 2 m I (share 0.079) 2.93 ->
  2.33e-3, IA (0.31) 3.44 -> 3.03e-3, pure (0) 2.89 -> 2.11e-3, thesis 5 m / 8.3 m I 1.71 ->
  1.64e-3, sandy bottom I 0.914 -> 0.908e-3. The price is time: the lobe's directions that
  point into the object (cosine 0) ended their paths at once, cosine-weighted ones go on
  (thesis scene, 160 x 90, 16 spp: 219 779 lanes at the second vertex against 178 794), so a
  render takes 5-15 % longer (480 x 270, 16 spp: relative MSE 2.92 -> 2.39e-3, 2.58-2.68 ->
  2.85-3.25 s). The share reaches the
  kernels opaque (one kernel for every water); ``render.sun_lobe`` = 0 still leaves the lobe
  out of the code;
* **Russian roulette** from vertex ``rr_depth`` (8) on, survival
  min(max_i beta_i / beta_1 * exp(sigma sec(theta_sun) (z_1 - z)), 0.95) with beta_i the
  throughput that reached the vertex (before the new direction's weight), beta_1 that of the
  first vertex, z and z_1 their depths, weight 1 / survival (unbiased for any survival). The
  exponential is the gain in direct sunlight between the two depths at the band's lowest
  attenuation sigma: in turbid water the light at depth comes down long chains of forward
  scattering from the surface, a path traced back from the camera has to climb them while its
  throughput falls, and roulette on the throughput alone ended most of the climbing paths
  (3C, thesis scene: 46 % of the light by paths of more than 8 segments; relative pixel
  variance 77 and 190 in two 16-seed batches, 26 and 46 with the gain, at the same time; Jerlov
  I unchanged, 0.014). The usual survival, max_i
  beta_i after the new direction, made fireflies: a direction drawn around the sun has a small
  weight that the next vertex's sunlight through the forward peak makes up for, and roulette
  lifted its survivors (and those of dark objects' paths) to a throughput near 1 (scene family
  'sloping reef', IB: 5x the noise of no roulette at all), and so did roulette from the third
  vertex (3C: twice the MSE at equal time);
  ``max_depth`` as Mitsuba counts it (2 = direct light only).
  **Where roulette starts** (:func:`roulette`): from vertex ``RR_DEPTH_CLEAR`` (2), with the
  survival capped at ``RR_MAX_SURVIVAL_CLEAR`` (0.25), where the particles' scattering optical
  depth above the camera, tau_p = b_p(l*) depth sec(theta_sun) at the band's least attenuated
  node l*, is below ``CLEAR_TAU_MAX`` (0.05); else from vertex ``RR_DEPTH`` (8) with the cap
  0.95. The plugin property ``rr_depth`` overrides the start. In water with almost no
  particles the light beyond the second bounce is small (thesis scene, Jerlov I, 960 x 540:
  0.12 % of the frame mean beyond max_depth 4), while the paths that carry it were most of the
  vertex kernels' lanes: 1 036 800 lanes at the first vertex, 797 742 at the second, 495 047 at
  the third, then 310 k, 209 k, 152 k, 118 k, 98 k. Measured (2026-12-24, thesis scene 160 x 90,
  16 spp, relative MSE against a 1024 spp reference, render time, both medians of 5):
  roulette from vertex 2 against 8 gave 1/(MSE t) 1.20x in Jerlov I (tau_p 0.003), 1.09x in
  pure water (0), 1.10x in IA (0.023; 1.22x at 1.5 m), and 0.28x in IB at 1.5 m (tau_p 0.10),
  0.13x in IB at 8.3 m (0.54), 0.14x in III, 0.53x in 3C: with particles, the survivors'
  weights 1 / q meet the forward peak of their phase function towards the sun as fireflies. The threshold lies between
  the measured 0.023 (IA at 8.3 m, rule: vertex 2) and 0.10; it is not resolved more finely.
  The cap: of 0.95, 0.5, 0.25 and 0.1, 0.25 had the best 1/(pixel variance x time) in the
  thesis scene (8.3 m / 2 m and 5 m / 8.3 m) and the sandy bottom, all Jerlov I, 160 x 90, 16 spp:
  the variance rose by 1-4 % against 0.95 (0.1: 4-20 %), and the 1920 x 1080 thesis render at
  16 spp fell from 49.0 s to 38.0 s (0.5: 43.6 s).

Each vertex's radiance per source and node is folded into the sensor channels at once,
value_k += sum_s sum_i Q_ski L_si (the quadrature's weights, the source spectrum inside them; the
fold is linear, so folding per vertex is folding the path's sum). The throughput is kept as amp_i
(products of b_i and rho_i), the camera side's length in water and a scalar weight, so each
vertex costs one exponential per node and source, computed by :func:`.fast_exp.exp_neg` (about
20 operations against Dr.Jit's 34, relative error <= 4e-6: the thesis scene's first vertex
kernel went from 12 547 to 11 007 operations, its kernels' time at 160 x 90 and 16 spp in I
from 0.31-0.34 s to 0.27-0.31 s, images equal to 1e-7; at 480 x 270 the render time did not
move measurably, 2.65 against 2.67 s, alternated in one process). The
sampler only ever draws geometry: no seed or sample of the render touches a wavelength, so the
images have no spectral noise (``tests/sim/test_full_transport.py`` shows that changing the
rays' wavelengths changes no output). The outputs are the channel AOVs and the ground truth of
:data:`common.GROUND_TRUTH`; the spectrum output is 0.

The loop runs in Dr.Jit's evaluated (wavefront) style, one kernel per vertex, until no lane is
alive or ``max_depth`` is reached. After a vertex that leaves fewer than half of its lanes
alive (``wavefront.COMPACT_BELOW``, where the measurements are) the wavefront is compacted to the live
paths (:class:`.wavefront.Lanes`): without it each vertex's kernel ran over every lane, dead or alive, and
in the thesis scene (Jerlov I, 240 x 135, 8 spp) the 21 vertex kernels over 259 200 lanes did
6.9x the work of the 0.79 M live lane-vertices. The random numbers are still drawn over the whole wavefront
(the sampler stratifies a pixel's samples) and gathered, so compaction changes no pixel
(``tests/sim/test_full_transport.py``); measured at 480 x 270, 16 spp, thesis scene, I: 29.6 s
before, 8.7 s after (compacting after every vertex; compacting only below half alive took
another 9-12 % off in I and 26 % in 3C).
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from colorshift.sim.render.integrators.common import (GROUND_TRUTH, SAMPLE_CHANNELS, SUN_LOBE, SceneConstants,
                                                      ground_truth, opaque_float, primary_hit, sample_object_direction,
                                                      segment_end, sun_lobe_pdf)
from colorshift.sim.render.integrators.fast_exp import exp_neg
from colorshift.sim.render.integrators.wavefront import Lanes, gather_state
from colorshift.sim.render.water_phase import DrJitPhase

RR_DEPTH = 8
#: Where the particles' scattering optical depth above the camera (along the refracted sun, at
#: the band's least attenuated node) is below CLEAR_TAU_MAX, roulette starts at vertex
#: RR_DEPTH_CLEAR instead (module docstring: a measured choice, not a derived one).
RR_DEPTH_CLEAR = 2
CLEAR_TAU_MAX = 0.05
#: ... and the survival probability is capped at RR_MAX_SURVIVAL_CLEAR instead of RR_MAX_SURVIVAL.
RR_MAX_SURVIVAL_CLEAR = 0.25
RR_MAX_SURVIVAL = 0.95


#: In clear water (particle_tau < CLEAR_TAU_MAX) the sun lobe's share is at most
#: LOBE_CLEAR_SCALE sqrt(particle_tau) (module docstring, "the sun lobe in clear water").
LOBE_CLEAR_SCALE = 2.0


def sun_lobe_share(sun_lobe: float, particle_tau: float) -> float:
    """The share of continuations drawn around the sun: ``sun_lobe`` (render.sun_lobe), or in
    clear water min(sun_lobe, LOBE_CLEAR_SCALE sqrt(particle_tau)), module docstring."""
    if particle_tau < CLEAR_TAU_MAX:
        return min(sun_lobe, LOBE_CLEAR_SCALE * float(np.sqrt(max(particle_tau, 0.0))))
    return sun_lobe


def roulette(particle_tau: float) -> tuple[int, float]:
    """(vertex from which Russian roulette runs, cap on its survival probability), module
    docstring: (RR_DEPTH_CLEAR, RR_MAX_SURVIVAL_CLEAR) where the particles' scattering optical
    depth above the camera is below CLEAR_TAU_MAX, else (RR_DEPTH, RR_MAX_SURVIVAL)."""
    if particle_tau < CLEAR_TAU_MAX:
        return RR_DEPTH_CLEAR, RR_MAX_SURVIVAL_CLEAR
    return RR_DEPTH, RR_MAX_SURVIVAL


class FullTransportIntegrator(mi.SamplingIntegrator):
    def __init__(self, props):
        super().__init__(props)
        self.channel_count = props.get("channel_count", 3)
        self.max_depth = int(props.get("max_depth", 64))
        # None: chosen from the water in configure() (roulette).
        self.rr_depth = int(props["rr_depth"]) if "rr_depth" in props else None
        # Share of continuations drawn around the sun from the phase function (common.SUN_LOBE).
        self.sun_lobe = float(props.get("sun_lobe", SUN_LOBE))
        self.ready = False

    def configure(self, consts: SceneConstants, *, quadrature, attenuation_per_m, scattering_per_m, reflectance,
                  water_phase, phase_sampling, sun: bool, sky: bool):
        """Hand over the scene's spectra (on GRID_NM; sampled here at the quadrature's nodes) and
        its phase function (:class:`colorshift.sim.render.phase_tables.WaterPhase`, drawn from the
        component mixture ``phase_sampling``)."""
        q = quadrature
        if q.weights.shape[1] != self.channel_count:
            raise ValueError("channel count of the quadrature and the integrator differ")
        self.consts = consts
        self.n = q.n_nodes
        self.c = [float(x) for x in q.at_nodes(attenuation_per_m)]
        self.b = [float(x) for x in q.at_nodes(scattering_per_m)]
        self.rho = mi.Float(np.ascontiguousarray(q.at_nodes(reflectance), dtype=np.float32).ravel())
        self.use_sun, self.use_sky = bool(sun), bool(sky)
        # Weights per source, in the order the quadrature folded them (sun first when lit).
        w = [np.asarray(x, dtype=float) for x in q.weights]
        self.q_sun = w.pop(0) if self.use_sun else None
        self.q_sky = w.pop(0) if self.use_sky else None
        self.scatters = any(x > 0 for x in self.b)
        self.phase = DrJitPhase(water_phase.nodes_per_sr, phase_sampling)
        # b_p(l_i) / b(l_i) per node: the phase at node i is p_w + f_i (p_p - p_w).
        if len(water_phase.components) == 2 and self.scatters:
            frac = water_phase.fractions(q.wavelength_nm)[1]
            self.particle_fraction = [float(x) for x in frac]
        else:
            self.particle_fraction = None
        # Without scattering no distance is sampled: every segment is passed with probability 1.
        self.rate = float(min(self.c)) if self.scatters else 0.0
        self.far = min(30.0 / max(self.rate, 1e-6), 2000.0)
        # The sun lobe only helps where a later vertex scatters sunlight (in the code where
        # render.sun_lobe > 0; its share, water-dependent, reaches the kernels opaque).
        self.lobe_on = self.sun_lobe > 0.0 and self.scatters and self.use_sun
        # Russian roulette's gain per metre climbed (module docstring): direct sunlight at the
        # band's lowest attenuation; the sky's window is near the zenith, sec ~ 1.
        self.rr_gain_per_m = self.rate * (consts.sun_sec_value if self.use_sun else 1.0)
        # Particle scattering optical depth above the camera along the refracted sun, at the
        # band's least attenuated node: where it is small, roulette can start early.
        i_min = int(np.argmin(self.c))
        b_particles = self.b[i_min] * (self.particle_fraction[i_min] if self.particle_fraction else 0.0)
        self.particle_tau = b_particles * consts.camera_depth_m * (consts.sun_sec_value if self.use_sun else 1.0)
        start, self.rr_cap = roulette(self.particle_tau)
        self.rr_start = self.rr_depth if self.rr_depth is not None else start
        self.lobe = sun_lobe_share(self.sun_lobe, self.particle_tau) if self.lobe_on else 0.0
        # What the kernels read, held opaque (common.opaque_float): a new water, filter, camera or
        # sun changes these values, not the kernels, so nothing is compiled again.
        k = opaque_float
        self.k_c = [k(x) for x in self.c]
        self.k_decay = [k(x - self.rate) for x in self.c]          # c_i - rate
        self.k_b_rate = [k(x / self.rate) for x in self.b] if self.scatters else None
        self.k_fraction = [k(x) for x in self.particle_fraction] if self.particle_fraction else None
        self.k_rate, self.k_far = k(self.rate), k(self.far)
        self.k_rr_gain_per_m, self.k_rr_cap = k(self.rr_gain_per_m), k(self.rr_cap)
        self.k_lobe, self.k_lobe_rest = k(self.lobe), k(1.0 - self.lobe)
        self.k_q = {source: [[k(x) for x in row] for row in weights]
                    for source, weights in (("sun", self.q_sun), ("sky", self.q_sky)) if weights is not None}
        self.ready = True

    def aov_names(self):
        return ([f"c{k}" for k in range(self.channel_count)] + [f"gt_{g}" for g in GROUND_TRUTH]
                + [f"gt_{g}" for g in SAMPLE_CHANNELS])

    def _phase_nodes(self, cos_theta, active):
        """The phase function at every node (1/sr) and the sampling pdf at cos_theta."""
        vals = self.phase.component_values(cos_theta, active)
        pdf = self.phase.pdf(vals)
        if self.particle_fraction is None:
            return [vals[0]] * self.n, pdf
        diff = vals[1] - vals[0]
        return [dr.fma(diff, f, vals[0]) for f in self.k_fraction], pdf

    def _water_pdf(self, pdf_path, direction, active):
        """The density (1/sr) of a continuation from a scattering event: the phase function around
        the path (pdf_path) mixed with the phase function around the sun (share self.lobe)."""
        if not self.lobe_on:
            return pdf_path
        around_sun = sun_lobe_pdf(self.phase, self.consts.to_sun, direction, active)
        return dr.fma(around_sun, self.k_lobe, self.k_lobe_rest * pdf_path)

    def _fold(self, lights):
        """Channel values sum_s sum_i Q_ski L_si of per-node radiances (Q opaque: every weight is
        read, zero or not, so that the kernel is the same for every camera and filter)."""
        out = [mi.Float(0.0) for _ in range(self.channel_count)]
        for source, radiance in lights.items():
            weights = self.k_q[source]
            for k in range(self.channel_count):
                v = out[k]
                for i in range(self.n):
                    v = dr.fma(radiance[i], weights[k][i], v)
                out[k] = v
        return out

    def _add_seen(self, radiance, seen, fac, amp, path):
        """A source met at the end of the segment (no next-event sample): radiance_i += amp_i
        exp(-(c_i - rate) path) fac on the lanes ``seen``."""
        for i in range(self.n):
            radiance[i] = dr.select(seen, dr.fma(amp[i] * exp_neg(-self.k_decay[i] * path), fac, radiance[i]),
                                    radiance[i])

    def _dims(self, depth, last):
        """The random numbers vertex ``depth`` takes, in order (1: next_1d, 2: next_2d): the free
        flight, next-event estimation per source (sun: a point on its disk; sky: two numbers in
        the window), the continuation (u2, component, mixture pick) and Russian roulette."""
        dims = [1] if self.scatters else []
        if self.max_depth >= 2:
            if self.q_sun is not None and self.consts.sun_disk:
                dims.append(2)
            if self.q_sky is not None:
                dims += [1, 1]
        if not last:
            dims += [2, 1, 1]
            if depth + 1 >= self.rr_start:
                dims.append(1)
        return dims

    def _nee(self, lights, scene, lanes, x, on_object, si, n, d, state, rho, active, final=False):
        """Sun and sky at a vertex x (object: normal n facing the viewer; water: phase towards
        -d), added to the per-node radiance of each source. ``final``: no continuation follows
        (max_depth), so the sun's disk gets no share of multiple importance sampling."""
        c = self.consts
        amp, path, weight = state
        depth = dr.maximum(-x.z, 0.0)
        node = [dr.select(on_object, rho[i] * amp[i], amp[i]) for i in range(self.n)]
        for source, radiance in lights.items():
            disk = source == "sun" and c.sun_disk
            if source == "sun":
                # A point drawn uniformly on the refracted disk (pdf 1 / Omega, radiance E_w / Omega:
                # factor * inv_pdf = 1), or the point sun's direction.
                omega = c.sample_sun(lanes.next_2d()) if disk else c.to_sun
                inv_pdf, factor = mi.Float(1.0), mi.Float(1.0)
            else:
                omega, inv_pdf = c.sample_window(lanes.next_1d(), lanes.next_1d())
                factor = c.sky_factor(omega.z)
            ok = active & (inv_pdf > 0)
            cos_n = dr.dot(n, omega)
            ok &= ~on_object | (cos_n > 0)
            ray_obj = si.spawn_ray(omega)
            shadow = mi.Ray3f(dr.select(on_object, ray_obj.o, x), omega)
            ok &= ~scene.ray_test(shadow, ok)
            ph, pdf_phase = self._phase_nodes(dr.dot(-omega, -d), ok & ~on_object)
            pdf_phase = self._water_pdf(pdf_phase, omega, ok & ~on_object)
            w = factor * inv_pdf * weight
            if (disk or source == "sky") and self.scatters and not final:
                # In the water the disk and the window are also found by the phase-sampled
                # continuation (sample()): balance heuristic between the two strategies, so a path
                # heading into the forward peak of the phase function towards the sun or the
                # window is no longer one huge next-event sample.
                pdf_light = (1.0 / c.sun_disk_solid_angle_sr) if disk else dr.select(inv_pdf > 0, 1.0 / inv_pdf, 0.0)
                w = dr.select(on_object, w, w * pdf_light / dr.maximum(pdf_light + pdf_phase, 1e-30))
            w_obj = cos_n * dr.inv_pi
            length = depth / dr.maximum(omega.z, 1e-6)
            for i in range(self.n):
                # exp(-c_i (path + length)) / exp(-rate path): the camera side's transmittance
                # over its sampling probability (no overflow: c_i >= rate).
                e = exp_neg(dr.fma(-self.k_decay[i], path, -self.k_c[i] * length))
                geom = dr.select(on_object, w_obj, ph[i])
                # select, not a zero weight: a lane that is not lit may hold inf or NaN.
                radiance[i] = dr.select(ok, dr.fma(node[i] * e, w * geom, radiance[i]), radiance[i])

    def sample(self, scene, sampler, ray, medium=None, active=True):
        if not self.ready:
            raise RuntimeError("colorshift_full_transport used before configure()")
        c = self.consts
        active = mi.Bool(active)
        size = max(dr.width(ray.o), dr.width(active))
        si0, sid0, hit0 = primary_hit(scene, ray, active, c)
        gt = ground_truth(ray, si0, sid0, hit0, c)
        acc = [dr.zeros(mi.Float, size) for _ in range(self.channel_count)]
        # The paths still alive, compacted after every vertex (wavefront.Lanes); the random numbers are
        # drawn for the whole wavefront and gathered, so each path sees the numbers it would see
        # uncompacted.
        lanes = Lanes(sampler)
        # Per-node throughput beta_i = amp_i exp(-(c_i - rate) path) weight: amp_i the product
        # of rho_i and b_i / rate, path the camera side's length in water, weight the scalar
        # rest (1 / survival of Russian roulette).
        amp = [mi.Float(1.0) for _ in range(self.n)]
        path, weight = mi.Float(0.0), mi.Float(1.0)
        cur = mi.Ray3f(ray.o, ray.d)
        alive = mi.Bool(active)
        from_water, last_pdf = mi.Bool(False), mi.Float(0.0)    # the last vertex: in water, its phase pdf
        reference, reference_depth = mi.Float(0.0), mi.Float(0.0)
        # Vertex k (1-based) lights its path with k + 1 segments: allowed while k + 1 <= max_depth.
        for depth in range(max(self.max_depth - 1, 1)):
            # This vertex's radiance per source and node, folded into the channels at the end of
            # the iteration (the fold is linear, so folding per vertex is folding the sum).
            lights = {}
            if self.q_sun is not None:
                lights["sun"] = [mi.Float(0.0) for _ in range(self.n)]
            if self.q_sky is not None:
                lights["sky"] = [mi.Float(0.0) for _ in range(self.n)]
            last = self.max_depth < 2 or depth + 2 >= self.max_depth
            lanes.draw(self._dims(depth, last))
            si, sid, hit, t_end, up = segment_end(scene, cur, alive, c, self.k_far,
                                                  first_hit=(si0, sid0, hit0) if depth == 0 else None)
            if self.scatters:
                u = lanes.next_1d()
                s = -dr.log(1.0 - u) / self.k_rate
                in_water = alive & (s < t_end)
            else:
                s = mi.Float(0.0)
                in_water = mi.Bool(False)
            on_object = alive & ~in_water & hit
            seg = dr.select(in_water, s, t_end)
            path = dr.select(alive, path + seg, path)
            if self.scatters:
                # b_i / rate, in amp: b_i <= c_i keeps it near 1 (no underflow on long paths).
                for i in range(self.n):
                    amp[i] = dr.select(in_water, amp[i] * self.k_b_rate[i], amp[i])
            if depth == 0 and self.q_sky is not None:
                # The window seen along the camera ray (not scattered, not blocked).
                window = alive & ~in_water & ~hit & up & (t_end < self.k_far)
                fac = dr.select(window, c.sky_factor(cur.d.z), 0.0)
                sky = lights["sky"]
                for i in range(self.n):
                    sky[i] = fac * exp_neg(-self.k_decay[i] * path)
            if depth > 0 and self.q_sky is not None and self.scatters:
                # The window seen after a phase-sampled scattering: the sky's share of the balance
                # heuristic (the other share is _nee's window sample).
                escaped = alive & from_water & ~in_water & ~hit & up & (t_end < self.k_far)
                pdf_light = c.window_pdf(cur.d)
                fac = dr.select(escaped, c.sky_factor(cur.d.z) * weight * last_pdf
                                / dr.maximum(last_pdf + pdf_light, 1e-30), 0.0)
                self._add_seen(lights["sky"], escaped, fac, amp, path)
            if self.q_sun is not None and c.sun_disk and (depth == 0 or self.scatters):
                # The sun's disk seen along the segment (radiance E_w / Omega): by the camera ray
                # (weight 1), or after a phase-sampled scattering, with the balance weight that
                # _nee's disk samples complement. After an object no disk is counted here: the
                # cosine-sampled continuation leaves the disk to next-event estimation alone.
                seen = alive & ~in_water & ~hit & up & (t_end < self.k_far)
                if depth == 0:
                    mis = mi.Float(1.0)
                else:
                    seen &= from_water
                    pdf_light = 1.0 / c.sun_disk_solid_angle_sr
                    mis = last_pdf / (last_pdf + pdf_light)
                fac = dr.select(seen, c.sun_disk_weight(cur.d) * mis * weight, 0.0)
                self._add_seen(lights["sun"], seen, fac, amp, path)
            vertex = in_water | on_object
            if self.max_depth >= 2:
                x = cur.o + seg * cur.d
                n = si.sh_frame.n
                n = dr.select(dr.dot(n, cur.d) > 0, -n, n)
                mat = dr.gather(mi.UInt32, c.material_of_shape, sid, on_object)
                rho = [dr.gather(mi.Float, self.rho, mat * self.n + i, on_object) for i in range(self.n)]
                x = dr.select(on_object, si.p, x)
                self._nee(lights, scene, lanes, x, on_object, si, n, cur.d, (amp, path, weight), rho, vertex,
                          final=last)
            lanes.add(acc, self._fold(lights))
            if last:
                break
            # Continue: cosine-weighted from objects, by the phase function in the water; a share
            # self.lobe of either is drawn around the sun instead (the mixture's pdf in the weight),
            # so that the next vertex's sunlight through the forward peak is not a rare huge sample.
            u2 = lanes.next_2d()
            u_component = lanes.next_1d()
            u_pick = lanes.next_1d()
            # One direction around the sun from these random numbers, for objects and water alike.
            d_sun = self.phase.sample_direction(c.to_sun, u_component, u2.x, u2.y, vertex)[0] if self.lobe_on else None
            d_obj, obj_factor = sample_object_direction(self.phase, n, c.to_sun, self.k_lobe if self.lobe_on else 0.0,
                                                        u_pick, u_component, u2, on_object, d_sun=d_sun)
            vertex &= ~on_object | (obj_factor > 0)
            if self.scatters:
                d_water, _ = self.phase.sample_direction(cur.d, u_component, u2.x, u2.y, vertex)
                if self.lobe_on:
                    d_water = dr.select(u_pick < self.k_lobe, d_sun, d_water)
                ph, pdf_path = self._phase_nodes(dr.dot(cur.d, d_water), in_water)
                pdf = self._water_pdf(pdf_path, d_water, in_water)
                inv_pdf = dr.select(pdf > 0, 1.0 / pdf, 0.0)
                last_pdf = dr.select(in_water, pdf, 0.0)
            else:
                d_water = d_obj
            from_water = vertex & in_water
            d_new = dr.select(on_object, d_obj, d_water)
            m = amp[0]
            for i in range(1, self.n):
                m = dr.maximum(m, amp[i])
            if depth == 0:
                # The throughput that reached the first vertex, the scale of the pixel's value.
                reference = dr.select(vertex, m * weight, 0.0)
                reference_depth = dr.maximum(-x.z, 0.0)
            for i in range(self.n):
                water_weight = ph[i] * inv_pdf if self.scatters else 1.0
                amp[i] = dr.select(on_object, amp[i] * (rho[i] * obj_factor), amp[i] * water_weight)
            if depth + 1 >= self.rr_start:
                # Survival from the throughput that reached this vertex (m, before the new
                # direction's weight) relative to the first vertex's, times the gain in direct
                # sunlight since the first vertex (the exponent clipped: q is capped anyway);
                # any survival probability keeps the estimate unbiased. Not max_i beta_i after
                # the new direction, as usual: a direction drawn around the sun has a small
                # weight that the next vertex's sunlight through the forward peak makes up for,
                # and roulette on it would turn the survivors into fireflies; likewise paths
                # from dark objects.
                climbed = reference_depth - dr.maximum(-x.z, 0.0)
                gain = dr.exp(dr.minimum(self.k_rr_gain_per_m * climbed, 30.0))
                q = dr.minimum(m * weight / dr.maximum(reference, 1e-30) * gain, self.k_rr_cap)
                survive = (lanes.next_1d() < q) & (q > 0)
                vertex &= survive
                weight = dr.select(vertex, weight / q, weight)
            origin = dr.select(on_object, si.spawn_ray(d_new).o, x)
            cur = mi.Ray3f(origin, d_new)
            alive = vertex
            sampler.schedule_state()
            dr.eval(acc, amp, path, weight, cur, alive, from_water, last_pdf, reference, reference_depth)
            keep = lanes.compact(alive)
            if keep is None:
                break
            if keep is not True:
                amp, path, weight, cur, from_water, last_pdf, reference, reference_depth = gather_state(
                    (amp, path, weight, cur, from_water, last_pdf, reference, reference_depth), keep)
                alive = mi.Bool(True)
        # The last vertex's scatters into acc are still pending: Mitsuba's film would read acc
        # without them (measured: 7 % of the light lost at max_depth 3).
        dr.eval(acc)
        return mi.Spectrum(0.0), active, acc + gt

    def to_string(self):
        return (f"FullTransportIntegrator[channels={self.channel_count}, nodes={getattr(self, 'n', '?')}, "
                f"max_depth={self.max_depth}, rr_depth={getattr(self, 'rr_start', self.rr_depth)}]")
