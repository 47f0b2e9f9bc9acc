"""The water's phase function per wavelength, in the one form every integrator reads.

A water body scatters with b(l) p(l, mu) = b_w(l) p_w(mu) + b_p(l) p_p(mu): pure sea water
(Zhang, Hu & He 2009, :mod:`colorshift.sim.water.seawater_scattering`) plus particles (the body's
particle phase function, :mod:`colorshift.sim.water.phase_functions`). The mixture p(l, mu) changes
with wavelength because b_w/b does (b_w ~ l^-4.3, b_p ~ l^-1 or flatter).

Form. Each component is stored as POINT SAMPLES v_k at ``PHASE_NODES`` equally spaced nodes of
cos(theta) in [-1, 1] (theta the scattering angle, mu = +1 forward) and is read by LINEAR
INTERPOLATION between nodes - what Mitsuba's ``tabphase`` and ``mi.ContinuousDistribution`` do.
The node values are the "hat averages" of the component, v_k = int p phi_k dmu / int phi_k dmu
with phi_k the linear-interpolation hat of node k: the interpolant then holds exactly the mass of
p (normalised so that 2 pi times its integral is 1) and its first moment (mean cosine) up to the
two end nodes' half-hats (a relative error below 1e-4 for these nodes); point values of p itself
would lose the forward peak between the last two nodes. Below the node spacing (about 1.3 degrees
at mu = 1 for 8193 nodes) the peak's shape is not resolved; its mass and moments are.

Per wavelength. Nothing is fixed at one wavelength: every integrator weights the components by
b_w(l)/b(l) and b_p(l)/b(l) at the wavelengths it carries.

* ``volpath``/``volpathmis`` get the phase plugin ``colorshift_water_phase``
  (:mod:`colorshift.sim.render.water_phase`): Mitsuba 3.9's ``PhaseFunction.eval_pdf`` returns a
  Spectrum value and a Float pdf, so the value is the mixture at each of the path's sampled
  wavelengths while directions are drawn from one fixed mixture (the band-weighted one, below),
  weight value/pdf. ``tabphase`` takes one table for all wavelengths, so it is not used.
* ``beer-lambert`` carries its spectral integrals in tables (:mod:`colorshift.sim.render.light_tables`),
  and keeps one table per component (b_w(l) and b_p(l) inside the spectral sums), so the same
  per-wavelength mixture comes out exactly.

The sampling mixture q_k = sum_l S(l) b_k(l) / sum_l S(l) b(l), with S the sum of the sensor
responses, is the band-weighted share of each component. It only sets the noise, not the mean.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from colorshift.errors import InputError

#: Nodes of cos(theta) in [-1, 1], odd so that mu = 0 is a node (b_b/b is then exact).
PHASE_NODES = 8193
COMPONENTS = ("water", "particles")


def node_cosines(n: int = PHASE_NODES) -> np.ndarray:
    return np.linspace(-1.0, 1.0, n)


def hat_averages(mu_fine: np.ndarray, p_fine: np.ndarray, mu_nodes: np.ndarray) -> np.ndarray:
    """Node values whose linear interpolant keeps the mass and first moment of p.

    ``mu_fine``/``p_fine``: p on an increasing grid that resolves it (dense where it peaks).
    Returns v_k = int p phi_k / int phi_k, normalised so that 2 pi int (interpolant) = 1.
    """
    mu = np.asarray(mu_fine, float)
    p = np.asarray(p_fine, float)
    seg = np.diff(mu)
    m0 = np.concatenate([[0.0], np.cumsum(seg * (p[1:] + p[:-1]) / 2)])
    m1 = np.concatenate([[0.0], np.cumsum(seg * (p[1:] * mu[1:] + p[:-1] * mu[:-1]) / 2)])
    x = np.asarray(mu_nodes, float)
    c0, c1 = np.interp(x, mu, m0), np.interp(x, mu, m1)
    h = np.diff(x)
    d0, d1 = np.diff(c0), np.diff(c1)
    rising = (d1 - x[:-1] * d0) / h      # int over [x_k, x_k+1] of p (mu - x_k) / h
    falling = d0 - rising                 # int of p (x_k+1 - mu) / h
    weight = np.zeros_like(x)
    mass = np.zeros_like(x)
    mass[:-1] += falling
    mass[1:] += rising
    weight[:-1] += h / 2
    weight[1:] += h / 2
    v = mass / weight
    return v / (2 * np.pi * interpolant_integral(x, v))


def interpolant_integral(mu_nodes, values, lo: float = -1.0, hi: float = 1.0) -> float:
    """Integral over mu in [lo, hi] of the linear interpolant (lo, hi must be nodes)."""
    x, v = np.asarray(mu_nodes, float), np.asarray(values, float)
    sel = (x >= lo - 1e-12) & (x <= hi + 1e-12)
    return float(np.trapezoid(v[sel], x[sel]))


def interpolant_mean_cosine(mu_nodes, values) -> float:
    """Mean cosine of the linear interpolant, exact (segment by segment)."""
    x, v = np.asarray(mu_nodes, float), np.asarray(values, float)
    a, b = x[:-1], x[1:]
    va, vb = v[:-1], v[1:]
    h = b - a
    # int_a^b mu (va (b - mu) + vb (mu - a)) / h dmu
    first = h * (va * (2 * a + b) + vb * (a + 2 * b)) / 6
    return float(first.sum() / np.trapezoid(v, x))


def interpolant_backscatter_fraction(mu_nodes, values) -> float:
    return interpolant_integral(mu_nodes, values, -1.0, 0.0) / interpolant_integral(mu_nodes, values)


@dataclass(frozen=True, eq=False)
class WaterPhase:
    """Component node tables and their scattering coefficients (see the module docstring).

    ``nodes_per_sr`` (n_components, PHASE_NODES): each row's interpolant integrates to 1 over the
    sphere. ``scattering_per_m`` (n_components, len(wavelength_nm)): b_k(l), 1/m.
    """

    mu_nodes: np.ndarray
    components: tuple[str, ...]
    nodes_per_sr: np.ndarray
    wavelength_nm: np.ndarray
    scattering_per_m: np.ndarray

    def fractions(self, wavelength_nm) -> np.ndarray:
        """b_k(l) / b(l) at the given wavelengths, (n_components, n)."""
        wl = np.atleast_1d(np.asarray(wavelength_nm, float))
        b = np.array([np.interp(wl, self.wavelength_nm, bk) for bk in self.scattering_per_m])
        total = b.sum(axis=0)
        if np.any(total <= 0):
            raise InputError("this water does not scatter at the asked wavelengths, so it has no phase function")
        return b / total

    def mixture_nodes(self, wavelength_nm: float) -> np.ndarray:
        """Node values of the mixture at one wavelength (1/sr)."""
        return self.fractions([wavelength_nm])[:, 0] @ self.nodes_per_sr

    def evaluate(self, cos_theta, wavelength_nm: float) -> np.ndarray:
        """The interpolated mixture at one wavelength, 1/sr."""
        return np.interp(np.asarray(cos_theta, float), self.mu_nodes, self.mixture_nodes(wavelength_nm))

    def sampling_weights(self, spectral_weight=None) -> np.ndarray:
        """q_k: the share of each component, weighted over wavelength by ``spectral_weight``
        (on ``wavelength_nm``; default flat over 400-700 nm)."""
        if spectral_weight is None:
            spectral_weight = ((self.wavelength_nm >= 400) & (self.wavelength_nm <= 700)).astype(float)
        s = self.scattering_per_m @ np.asarray(spectral_weight, float)
        if s.sum() <= 0:
            s = self.scattering_per_m.sum(axis=1)
        if s.sum() <= 0:  # water without scattering: the choice never matters
            s = np.ones(len(self.components))
        return s / s.sum()

    def mean_cosine(self, wavelength_nm: float) -> float:
        return interpolant_mean_cosine(self.mu_nodes, self.mixture_nodes(wavelength_nm))

    def backscatter_fraction(self, wavelength_nm: float) -> float:
        return interpolant_backscatter_fraction(self.mu_nodes, self.mixture_nodes(wavelength_nm))

    def sample_cosines(self, rng: np.random.Generator, n: int, spectral_weight=None):
        """Draw n cosines from the sampling mixture (numpy); returns (mu, pdf per unit mu)."""
        q = self.sampling_weights(spectral_weight)
        comp = rng.choice(len(q), size=n, p=q)
        mu = np.empty(n)
        for k in range(len(q)):
            sel = comp == k
            mu[sel] = sample_linear(self.mu_nodes, self.nodes_per_sr[k], rng.random(sel.sum()))
        pdf = 2 * np.pi * (q @ np.array([np.interp(mu, self.mu_nodes, v) for v in self.nodes_per_sr]))
        return mu, pdf


def sample_linear(x: np.ndarray, v: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Inverse-CDF samples of the piecewise-linear density v on nodes x (exact, numpy)."""
    h = np.diff(x)
    cell = h * (v[:-1] + v[1:]) / 2
    cdf = np.concatenate([[0.0], np.cumsum(cell)])
    t = np.asarray(u, float) * cdf[-1]
    k = np.clip(np.searchsorted(cdf, t, side="right") - 1, 0, len(h) - 1)
    r = t - cdf[k]
    a, slope = v[k], (v[k + 1] - v[k]) / h[k]
    # solve a s + slope s^2 / 2 = r for s in [0, h]
    disc = np.sqrt(np.maximum(a * a + 2 * slope * r, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(np.abs(slope) > 1e-12 * np.maximum(a, 1e-300), 2 * r / (a + disc), r / np.maximum(a, 1e-300))
    return np.clip(x[k] + np.clip(s, 0.0, h[k]), -1.0, 1.0)


def water_phase(water, *, n_nodes: int = PHASE_NODES) -> WaterPhase:
    """The node tables of a :class:`colorshift.sim.water.body.WaterBody` (pure water has one
    component, a Jerlov or custom water two)."""
    from colorshift.sim.water import seawater_scattering

    x = node_cosines(n_nodes)
    dense = np.linspace(-1.0, 1.0, 4 * (n_nodes - 1) + 1)
    rows = [hat_averages(dense, seawater_scattering.phase_function_per_sr(dense), x)]
    names = ["water"]
    bs = [np.asarray(water.water_scattering_per_m, float)]
    if water.particle_phase is not None and np.any(water.particle_scattering_per_m > 0):
        mu_f, p_f = water.particle_phase._fine_grid()
        # add the nodes to the fine grid so the cumulative integral is exact at them
        grid = np.union1d(mu_f, x)
        rows.append(hat_averages(grid, water.particle_phase.evaluate(grid), x))
        names.append("particles")
        bs.append(np.asarray(water.particle_scattering_per_m, float))
    return WaterPhase(mu_nodes=x, components=tuple(names), nodes_per_sr=np.array(rows),
                      wavelength_nm=np.asarray(water.wavelength_nm, float), scattering_per_m=np.array(bs))


def model_moments(water, wavelength_nm: float) -> tuple[float, float]:
    """(mean cosine, b_b/b) of the water model's own mixture at one wavelength (fine-grid
    integrals of the continuous phase functions), for comparison with the node tables."""
    bw = float(np.interp(wavelength_nm, water.wavelength_nm, water.water_scattering_per_m))
    bp = float(np.interp(wavelength_nm, water.wavelength_nm, water.particle_scattering_per_m))
    g_p, bb_p = ((water.particle_phase.mean_cosine, water.particle_phase.backscatter_fraction)
                 if bp > 0 else (0.0, 0.0))
    # pure sea water's phase function is symmetric: mean cosine 0, b_b/b = 1/2
    return (bp * g_p) / (bw + bp), (0.5 * bw + bp * bb_p) / (bw + bp)


def _grid():
    from colorshift.sim.spectral import GRID_NM

    return GRID_NM


def mitsuba_phase_dict(water_phase, spectral_weight) -> dict:
    """The ``phase`` entry of a Mitsuba medium for a :class:`phase_tables.WaterPhase`."""
    q = water_phase.sampling_weights(spectral_weight)
    fmt = lambda a: ", ".join(f"{x:.9g}" for x in a)  # noqa: E731
    d = {"type": "colorshift_water_phase", "values_water": fmt(water_phase.nodes_per_sr[0])}
    if len(water_phase.components) == 2:
        frac = np.interp(_grid(), water_phase.wavelength_nm, water_phase.fractions(water_phase.wavelength_nm)[1])
        d.update({"values_particles": fmt(water_phase.nodes_per_sr[1]), "particle_fraction": fmt(frac),
                  "sample_particles": float(q[1])})
    return d
