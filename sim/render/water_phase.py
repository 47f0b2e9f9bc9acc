"""Dr.Jit side of :mod:`colorshift.sim.render.phase_tables`: evaluation and sampling of the water's
per-wavelength phase function, and the Mitsuba phase plugin ``colorshift_water_phase``.

:class:`DrJitPhase` holds one ``mi.ContinuousDistribution`` per component (water, particles) over
mu in [-1, 1]; ``eval_pdf_normalized`` is the linear interpolant of the node table, and
``sample_pdf`` draws from that same interpolant, so evaluation and sampling read one function.
Directions are drawn from the fixed mixture q_k (band-weighted, see phase_tables); the value at a
wavelength is sum_k f_k(l) p_k(mu), f_k = b_k(l)/b(l).

``colorshift_water_phase`` (registered by :func:`register`) takes the properties

``values_water``, ``values_particles``  the node tables (comma-separated, PHASE_NODES each;
                                        ``values_particles`` may be absent for pure water)
``particle_fraction``                   b_p(l)/b(l) on 360-830 nm every 1 nm (comma-separated)
``sample_particles``                    q_p, the probability of drawing from the particle table

and returns, in ``eval_pdf``, the Spectrum of the mixture at the ray's wavelengths with the pdf
of the sampling mixture; ``sample`` returns weight = value / pdf. Its cosine convention is
Mitsuba's (``wi`` points back along the incoming ray): cos(theta) = dot(-wi, wo).
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from colorshift.sim.spectral import GRID_NM

INV_TWO_PI = 1.0 / (2.0 * np.pi)


class DrJitPhase:
    """Per-component node tables on the device (see the module docstring)."""

    def __init__(self, nodes_per_sr: np.ndarray, sample_weights: np.ndarray):
        nodes = np.atleast_2d(np.asarray(nodes_per_sr, float))
        q = np.asarray(sample_weights, float)
        if len(q) != len(nodes):
            raise ValueError("one sampling weight per component")
        self.n_components = len(nodes)
        self.dists = [mi.ContinuousDistribution(mi.ScalarVector2f(-1.0, 1.0), mi.Float(row.astype(np.float32)))
                      for row in nodes]
        # The components' sampling weights, opaque: a new water reuses the kernels
        # (colorshift.sim.render.integrators.common.opaque_float).
        self.q = [dr.opaque(mi.Float, float(x)) for x in q / q.sum()]

    def component_values(self, cos_theta, active=True):
        """p_k(mu) for every component, 1/sr (list of Float)."""
        mu = dr.clip(cos_theta, -1.0, 1.0)
        return [d.eval_pdf_normalized(mu, active) * INV_TWO_PI for d in self.dists]

    def pdf(self, values):
        """The sampling mixture's pdf (1/sr) from :meth:`component_values`."""
        out = values[0] * self.q[0]
        for v, qk in zip(values[1:], self.q[1:]):
            out = dr.fma(v, qk, out)
        return out

    def sample_cosine(self, u_component, u_mu, active=True):
        """mu drawn from the sampling mixture (u_component picks the component)."""
        mu = self.dists[0].sample(u_mu, active)
        if self.n_components == 2:
            mu = dr.select(u_component < self.q[1], self.dists[1].sample(u_mu, active), mu)
        return mu

    def sample_direction(self, axis, u_component, u_mu, u_phi, active=True):
        """A direction at cos(theta) ~ sampling mixture from ``axis``; returns (w, mu)."""
        mu = self.sample_cosine(u_component, u_mu, active)
        sin_t = dr.safe_sqrt(1.0 - mu * mu)
        phi = 2 * dr.pi * u_phi
        local = mi.Vector3f(sin_t * dr.cos(phi), sin_t * dr.sin(phi), mu)
        return mi.Frame3f(axis).to_world(local), mu


def _floats(props, name):
    return np.array([float(x) for x in str(props[name]).split(",")], dtype=float)


def _plugin_class():
    """The plugin class, defined once a variant is set (mi.PhaseFunction depends on it)."""

    class WaterPhasePlugin(mi.PhaseFunction):
        def __init__(self, props):
            mi.PhaseFunction.__init__(self, props)
            rows = [_floats(props, "values_water")]
            if "values_particles" in props:
                rows.append(_floats(props, "values_particles"))
            q_p = float(props.get("sample_particles", 0.0)) if len(rows) == 2 else 0.0
            q = [1.0 - q_p, q_p] if len(rows) == 2 else [1.0]
            self.phase = DrJitPhase(np.array(rows), np.array(q))
            frac = _floats(props, "particle_fraction") if "particle_fraction" in props else np.zeros(len(GRID_NM))
            if len(frac) != len(GRID_NM):
                raise ValueError(f"particle_fraction needs {len(GRID_NM)} values (360-830 nm, 1 nm)")
            self.fraction = mi.Float(frac.astype(np.float32))
            self.m_flags = int(mi.PhaseFunctionFlags.Anisotropic)

        def _particle_fraction(self, wavelengths):
            x = dr.clip(wavelengths - float(GRID_NM[0]), 0.0, float(len(GRID_NM) - 1) - 1e-3)
            i = mi.UInt32(dr.floor(x))
            f = x - mi.Float(i)
            lo = dr.gather(mi.Float, self.fraction, i)
            hi = dr.gather(mi.Float, self.fraction, i + 1)
            return dr.fma(f, hi - lo, lo)

        def _value_pdf(self, mei, cos_theta, active):
            vals = self.phase.component_values(cos_theta, active)
            pdf = self.phase.pdf(vals)
            if len(vals) == 1:
                return mi.Spectrum(vals[0]), pdf
            wl = mei.wavelengths
            value = mi.Spectrum(0.0)
            for j in range(dr.size_v(mi.Spectrum)):
                fp = self._particle_fraction(wl[j])
                value[j] = dr.fma(fp, vals[1] - vals[0], vals[0])
            return value, pdf

        def sample(self, ctx, mei, sample1, sample2, active=True):
            wo, mu = self.phase.sample_direction(-mei.wi, sample1, sample2.x, sample2.y, active)
            value, pdf = self._value_pdf(mei, mu, active)
            weight = dr.select(pdf > 0, value / pdf, 0.0)
            return wo, weight, pdf

        def eval_pdf(self, ctx, mei, wo, active=True):
            return self._value_pdf(mei, dr.dot(-mei.wi, wo), active)

        def to_string(self):
            return f"WaterPhasePlugin[components={self.phase.n_components}, q={self.phase.q}]"

    return WaterPhasePlugin


def register() -> None:
    cls = _plugin_class()
    mi.register_phase("colorshift_water_phase", lambda props: cls(props))
