"""Pieces both integrators share: ground truth, Snell's window, table lookups (Dr.Jit)."""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from colorshift.sim import path_tables

#: Ground-truth AOVs, in order: range (m, along the ray), z (m, along the camera axis), depth (m
#: below the surface of the seen point), sun_path (m of water along the refracted sun), path
#: (sun_path + range), normal (unit, facing the camera), object_id (1-based, 0 = nothing),
#: material (0-based index into meta.json's materials, -1 = nothing), valid (1 where the ray hit
#: an object). The integrator's values are averages over each pixel's samples; the renderer
#: turns ``valid`` into 1 only where every sample hit one and the same object (see
#: :data:`SAMPLE_CHANNELS`), so mixed pixels at edges are marked invalid.
GROUND_TRUTH = ("range", "z", "depth", "sun_path", "path", "normal.X", "normal.Y", "normal.Z",
                "object_id", "material", "valid")
#: Extra per-sample channel, used to find mixed pixels: the mean of (object_id)^2.
SAMPLE_CHANNELS = ("object_id_sq",)

WINDOW_BINS = 512
#: The sun's mean apparent angular radius, degrees (959.63 arcsec at 1 au; IAU nominal solar
#: radius 695 700 km, Prsa et al., Astron. J. 152, 41 (2016), DOI 10.3847/0004-6256/152/2/41).
SUN_ANGULAR_RADIUS_DEG = 0.2666


def refracted_sun_disk(*, to_sun, half_angle_air_rad: float, refractive_index: float):
    """The sun's disk as seen under a flat surface: an ellipse about the refracted direction.

    Snell's law n sin(theta_w) = sin(theta_a) compresses the disk radially by
    d theta_w / d theta_a = cos(theta_a) / (n cos(theta_w)) and azimuthally by 1 / n (the arc
    sin(theta) d phi scales with sin(theta_w) / sin(theta_a)). Returns ``(e_r, e_phi, a_r, a_phi,
    solid_angle_sr)``: unit vectors along increasing zenith angle and along azimuth, the two
    semi-axes (rad) and the disk's solid angle pi a_r a_phi (small-angle; at 0.27 deg the error is
    < 1e-5). ``to_sun`` is the unit direction towards the refracted sun (z up).
    """
    s0 = np.asarray(to_sun, dtype=float)
    s0 = s0 / np.linalg.norm(s0)
    n = float(refractive_index)
    cos_w = float(np.clip(s0[2], -1.0, 1.0))
    sin_w = float(np.sqrt(max(0.0, 1.0 - cos_w * cos_w)))
    sin_a = min(1.0, n * sin_w)
    cos_a = float(np.sqrt(max(0.0, 1.0 - sin_a * sin_a)))
    h = (s0 - cos_w * np.array([0.0, 0.0, 1.0])) / sin_w if sin_w > 1e-9 else np.array([1.0, 0.0, 0.0])
    h = h / np.linalg.norm(h)
    e_r = cos_w * h - sin_w * np.array([0.0, 0.0, 1.0])
    e_phi = np.cross(s0, e_r)
    a_r = half_angle_air_rad * cos_a / (n * max(cos_w, 1e-9))
    a_phi = half_angle_air_rad / n
    return e_r, e_phi, a_r, a_phi, float(np.pi * a_r * a_phi)


def opaque_float(value: float):
    """A width-1 Float held in memory, not as a literal (:func:`drjit.opaque`).

    Why: a Python float in Dr.Jit arithmetic becomes a literal in the kernel's code, so every new
    value (another sun zenith, water type, depth or filter) is a new kernel to compile. The
    full-transport vertex kernels took 3.4-3.8 s to compile for each new sun or water at 96 x 54
    (against 0.23 s for the render itself), once per dataset sample whose sun or water is drawn
    at random. Held opaque, the values change and the kernels stay the same."""
    return dr.opaque(mi.Float, float(value))


def opaque_vector(values):
    """A width-1 Vector3f held in memory (:func:`opaque_float`)."""
    v = mi.Vector3f(*[float(x) for x in values])
    dr.make_opaque(v)
    return v


class SceneConstants:
    """Dr.Jit copies of what an integrator needs to know about the scene. The per-scene numbers
    the kernels read are opaque (:func:`opaque_float`), so kernels are reused from scene to
    scene; ``sun_sec_value`` and ``camera_depth_m`` are the host's copies, for decisions made
    before tracing."""

    def __init__(self, *, shape_ids, material_of_shape, object_of_shape, origin, forward, to_sun, sun_travel,
                 sun_sec, refractive_index, window_half_angle, surface_shape_id=None,
                 sun_angular_radius_deg: float = 0.0):
        size = int(max(shape_ids) + 1) if len(shape_ids) else 1
        mat = np.zeros(size, np.uint32)
        obj = np.zeros(size, np.uint32)
        for sid, m, o in zip(shape_ids, material_of_shape, object_of_shape):
            mat[sid], obj[sid] = m, o
        self.material_of_shape = mi.UInt32(mat)
        self.object_of_shape = mi.UInt32(obj)
        self.surface_shape_id = surface_shape_id
        # Mitsuba starts camera rays at the near clipping plane, so distances are measured from
        # the camera's centre of projection instead of from ray.o.
        self.origin = mi.Point3f(opaque_vector(origin))
        self.camera_depth_m = max(-float(origin[2]), 0.0)
        self.forward = opaque_vector(forward)
        self.to_sun = opaque_vector(to_sun)
        self.sun_travel = opaque_vector(sun_travel)
        self.sun_sec_value = float(sun_sec)
        self.sun_sec = opaque_float(sun_sec)
        n_value = float(refractive_index)
        self.n = opaque_float(n_value)
        self.window_half_angle = opaque_float(window_half_angle)
        # The sun's disk (0 = a point sun): jittered shadow rays and the disk seen in the window.
        self.sun_disk = float(sun_angular_radius_deg) > 0
        e_r, e_phi, a_r, a_phi, omega = refracted_sun_disk(
            to_sun=to_sun, half_angle_air_rad=np.radians(float(sun_angular_radius_deg)), refractive_index=n_value)
        self.sun_e_r = opaque_vector(e_r)
        self.sun_e_phi = opaque_vector(e_phi)
        self.sun_a_r, self.sun_a_phi = opaque_float(a_r), opaque_float(a_phi)
        self.sun_disk_solid_angle_sr = opaque_float(omega)
        # Snell's window, sampled in theta with probability proportional to g(theta) sin(theta).
        edges = np.linspace(0.0, float(window_half_angle), WINDOW_BINS + 1)
        fine = np.linspace(0.0, float(window_half_angle), WINDOW_BINS * 16 + 1)
        from colorshift.sim.light.surface import underwater_sky_radiance_factor

        dens = underwater_sky_radiance_factor(fine, n_value) * np.sin(fine)
        cdf = np.concatenate([[0.0], np.cumsum((dens[1:] + dens[:-1]) / 2 * np.diff(fine))])
        mass = np.diff(np.interp(edges, fine, cdf))
        self.window_bin_width = opaque_float(edges[1] - edges[0])
        self.window = mi.DiscreteDistribution(mi.Float(mass.astype(np.float32)))
        self.window_solid_angle_integral = float(2 * np.pi * cdf[-1])  # integral of g over the window

    def sky_factor(self, cos_theta):
        """T(theta_air) n^2 for a direction at cos(theta) from the zenith, 0 outside the window."""
        n = self.n
        sin_w = dr.safe_sqrt(1.0 - cos_theta * cos_theta)
        sin_a = n * sin_w
        inside = (cos_theta > 0) & (sin_a < 1.0)
        cos_a = dr.safe_sqrt(1.0 - sin_a * sin_a)
        cos_w = cos_theta
        # Fresnel for air (1) -> water (n), incidence angle theta_air, transmitted theta_water.
        rs = dr.square((cos_a - n * cos_w) / (cos_a + n * cos_w))
        rp = dr.square((cos_w - n * cos_a) / (cos_w + n * cos_a))
        t = 1.0 - 0.5 * (rs + rp)
        return dr.select(inside, t * n * n, 0.0)

    def sample_sun(self, u):
        """A direction towards a point drawn uniformly on the refracted sun disk (u: Point2f);
        the point sun's direction where the disk has no size. Shadow rays along it make soft
        shadows (penumbrae of the disk's angular size)."""
        if not self.sun_disk:
            return self.to_sun
        r = dr.sqrt(u.x)
        phi = 2 * dr.pi * u.y
        d = (self.to_sun + (r * dr.cos(phi) * self.sun_a_r) * self.sun_e_r
             + (r * dr.sin(phi) * self.sun_a_phi) * self.sun_e_phi)
        return dr.normalize(d)

    def sun_disk_weight(self, direction):
        """1 / (disk solid angle) where ``direction`` (unit, pointing away from the viewer) lies in
        the refracted sun disk, else 0: the sun's radiance is E_w times this."""
        if not self.sun_disk:
            return mi.Float(0.0)
        x = dr.dot(direction, self.sun_e_r) / self.sun_a_r
        y = dr.dot(direction, self.sun_e_phi) / self.sun_a_phi
        inside = (dr.dot(direction, self.to_sun) > 0) & (x * x + y * y <= 1.0)
        return dr.select(inside, 1.0 / self.sun_disk_solid_angle_sr, 0.0)

    def window_pdf(self, omega):
        """The density (per steradian) with which :meth:`sample_window` draws ``omega`` (unit,
        z up); 0 outside the window. For multiple importance sampling against another strategy."""
        theta = dr.acos(dr.clip(omega.z, -1.0, 1.0))
        inside = (omega.z > 0) & (theta < self.window_half_angle)
        index = dr.minimum(mi.UInt32(dr.floor(theta / self.window_bin_width)), WINDOW_BINS - 1)
        pmf = self.window.eval_pmf_normalized(index, inside)
        pdf = pmf / self.window_bin_width / (2 * dr.pi * dr.maximum(dr.sin(theta), 1e-7))
        return dr.select(inside, pdf, 0.0)

    def sample_window(self, u1, u2):
        """A direction in Snell's window (z up) and 1 / pdf (per steradian)."""
        index, u_rest, pmf = self.window.sample_reuse_pmf(u1)
        theta = (mi.Float(index) + u_rest) * self.window_bin_width
        phi = 2 * dr.pi * u2
        s, c = dr.sin(theta), dr.cos(theta)
        omega = mi.Vector3f(s * dr.cos(phi), s * dr.sin(phi), c)
        pdf = pmf / self.window_bin_width / (2 * dr.pi * dr.maximum(s, 1e-7))
        return omega, dr.select(pmf > 0, 1.0 / pdf, 0.0)


def path_index(path_m, nodes: int = path_tables.PATH_NODES):
    """Grid index and interpolation weight on the path grid of ``nodes`` nodes."""
    p = dr.clip(path_m, 0.0, path_tables.PATH_MAX_M)
    u = dr.log(1.0 + p / path_tables.PATH_SCALE_M) * ((nodes - 1) / path_tables.U_MAX)
    i = dr.minimum(mi.UInt32(dr.floor(u)), nodes - 2)
    return i, u - mi.Float(i)


def lerp_table(table, base, i, f, active):
    lo = dr.gather(mi.Float, table, base + i, active)
    hi = dr.gather(mi.Float, table, base + i + 1, active)
    return dr.fma(f, hi - lo, lo)


def primary_hit(scene, ray, active, consts: SceneConstants):
    """First intersection with an object (the water's boundary box, if any, does not count)."""
    si = scene.ray_intersect(ray, active)
    sid = dr.reinterpret_array(mi.UInt32, si.shape)
    hit = active & si.is_valid()
    if consts.surface_shape_id is not None:
        hit &= sid != consts.surface_shape_id
    return si, sid, hit


def camera_distance(si, hit, consts: SceneConstants):
    """Distance from the camera's centre of projection to the hit point (0 where nothing is hit)."""
    return dr.select(hit, dr.norm(si.p - consts.origin), 0.0)


def ground_truth(ray, si, sid, hit, consts: SceneConstants):
    """The ground-truth AOVs of :data:`GROUND_TRUTH` for primary rays (0 where nothing is hit)."""
    offset = si.p - consts.origin
    t = dr.select(hit, dr.norm(offset), 0.0)
    depth = dr.select(hit, dr.maximum(-si.p.z, 0.0), 0.0)
    n = si.sh_frame.n
    n = dr.select(dr.dot(n, ray.d) > 0, -n, n)
    sun_path = depth * consts.sun_sec
    obj = mi.Float(dr.gather(mi.UInt32, consts.object_of_shape, sid, hit))
    mat = dr.select(hit, mi.Float(dr.gather(mi.UInt32, consts.material_of_shape, sid, hit)), -1.0)
    return [t, dr.select(hit, dr.dot(offset, consts.forward), 0.0), depth, sun_path, sun_path + t,
            dr.select(hit, n.x, 0.0), dr.select(hit, n.y, 0.0), dr.select(hit, n.z, 0.0),
            obj, mat, dr.select(hit, 1.0, 0.0), obj * obj]


def segment_end(scene, ray, active, consts: SceneConstants, far: float, first_hit=None):
    """The next object along a ray in water: (si, sid, hit, t_end, up). ``t_end`` is the distance
    to that object, or to the surface z = 0 for a ray that rises, or ``far``; ``hit`` is true only
    for an object before the surface (the water's boundary box, if any, does not count).
    ``first_hit``: :func:`primary_hit` of this very ray, where the caller has it already (an
    intersection is not merged by Dr.Jit's common-subexpression elimination: tracing the camera
    ray twice cost a ray per sample)."""
    si, sid, hit = primary_hit(scene, ray, active, consts) if first_hit is None else first_hit
    up = ray.d.z > 0
    to_surface = dr.select(up, -ray.o.z / dr.maximum(ray.d.z, 1e-9), far)
    hit &= si.t <= to_surface
    t_end = dr.minimum(dr.select(hit, si.t, to_surface), far)
    return si, sid, hit, t_end, up


def sample_distance(rate: float, t_end, u):
    """A distance s in [0, t_end) with density rate e^(-rate s) / (1 - e^(-rate t_end)) from a
    uniform u; returns (s, 1 / pdf(s)). Finite for every u in [0, 1] (u = 1 included): Mitsuba's
    multijitter sampler can return exactly 1.0 (float32 rounding of its stratum offsets; seen in a
    480 x 270, 128 spp render), where -log(1 - u) is infinite, so u is clamped to the largest
    float32 below 1."""
    norm = 1.0 - dr.exp(-rate * t_end)
    s = -dr.log(1.0 - dr.minimum(u, dr.one_minus_epsilon(mi.Float)) * norm) / rate
    return s, norm / (rate * dr.exp(-rate * s))


#: Default share of the directions leaving an object (both integrators) or a scattering event
#: (full-transport) that are drawn around the refracted sun from the phase function
#: (``render.sun_lobe``; see :func:`sample_object_direction`).
SUN_LOBE = 0.5


def sun_lobe_pdf(phase, to_sun, direction, active):
    """The density (1/sr) of :meth:`DrJitPhase.sample_direction` around ``to_sun`` at ``direction``."""
    return phase.pdf(phase.component_values(dr.dot(to_sun, direction), active))


def sample_object_direction(phase, n, to_sun, lobe: float, u_pick, u_component, u2, active, d_sun=None):
    """A direction leaving a Lambertian point of normal ``n``: cosine-weighted with probability
    1 - ``lobe``, else drawn from the phase function's sampling mixture around ``to_sun`` (one
    sample of the mixture of the two densities; Veach & Guibas, SIGGRAPH 1995, DOI
    10.1145/218380.218498, one-sample model).

    Why: light that reaches the object after scattering once near the sun's direction is
    weighted by the forward peak of the particle phase function (10^3-10^4 per sr), so cosine
    directions that happen to point near the sun are rare, huge samples (fireflies); the second
    density draws them in proportion to that peak, and the mixture's pdf keeps the estimate
    unbiased. Returns (direction, cos(n, d) / (pi pdf)): the factor that replaces 1 (cosine
    sampling) in front of rho; 0 where the direction is below the surface. ``d_sun``: the
    direction around the sun already drawn from the same random numbers, if the caller has it."""
    d_cos = mi.Frame3f(n).to_world(mi.warp.square_to_cosine_hemisphere(u2))
    if isinstance(lobe, (int, float)) and lobe <= 0.0:
        return d_cos, mi.Float(1.0)
    if d_sun is None:
        d_sun, _ = phase.sample_direction(to_sun, u_component, u2.x, u2.y, active)
    d = dr.select(u_pick < lobe, d_sun, d_cos)
    cos_n = dr.dot(n, d)
    pdf = (1.0 - lobe) * dr.maximum(cos_n, 0.0) * dr.inv_pi + lobe * sun_lobe_pdf(phase, to_sun, d, active)
    return d, dr.select((cos_n > 0) & (pdf > 0), cos_n * dr.inv_pi / dr.maximum(pdf, 1e-30), 0.0)
