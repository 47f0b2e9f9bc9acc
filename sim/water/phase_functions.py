"""Phase functions of marine particles, normalised to 1 over the sphere (units 1/sr).

Registry :data:`PHASE_FUNCTIONS` maps a name to its constructor:

``henyey-greenstein``  L. G. Henyey and J. L. Greenstein, 'Diffuse radiation in the galaxy',
                       Astrophys. J. 93, 70-83 (1941), DOI 10.1086/144246. Parameter ``g``.
``fournier-forand``    G. R. Fournier and J. L. Forand, 'Analytic phase function for ocean
                       water', Proc. SPIE 2258, 194-201 (1994), DOI 10.1117/12.190063, in the
                       form of Mobley, Sundman & Boss (2002), Appl. Opt. 41, 1035-1050, DOI
                       10.1364/AO.41.001035, Eq. (2), with their n-mu relation
                       n = 1.01 + 0.1542 (mu - 3). Parameter ``backscatter_fraction`` (bb/b);
                       0.0183 reproduces Petzold's average-particle phase function.
``petzold``            T. J. Petzold, 'Volume scattering functions for selected ocean waters',
                       SIO Ref. 72-78 (1972): the mean of the three San Diego Harbor stations'
                       VSF / b (NUC 2200, 2040, 2240, via the ``jerlov`` package), 0.1-180 deg.
                       Below 0.1 deg, where nothing was measured, the value at 0.1 deg is held
                       and the whole is renormalised to 1 (the report's power-law extension puts
                       3-15 % of b there; that share moves to 0-0.1 deg as a flat cap).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.optimize import brentq

from colorshift.errors import InputError, check_choice, check_range

#: bb/b of Petzold's average-particle phase function (Mobley et al. 2002).
PETZOLD_BACKSCATTER_FRACTION = 0.0183

#: Scattering angles below this are treated as this (the peak's mass below it is negligible, and
#: the Fournier-Forand function diverges, integrably, at zero).
MIN_ANGLE_RAD = 1e-6


def _sphere_integral(p, mu):
    """2 pi times the integral of p over mu in [-1, 1] (trapezoid on a given grid)."""
    return 2 * np.pi * np.trapezoid(p, mu)


class PhaseFunction:
    """Base class: subclasses implement :meth:`evaluate` (cos_theta -> 1/sr)."""

    name = "phase"

    def evaluate(self, cos_theta) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def describe(self) -> dict:
        return {"kind": self.name}

    def _fine_grid(self):
        # Dense near mu = 1, where particle phase functions peak by orders of magnitude.
        theta = np.concatenate([np.geomspace(MIN_ANGLE_RAD, np.pi / 2, 4000),
                                np.linspace(np.pi / 2, np.pi, 2001)[1:]])
        mu = np.cos(theta)[::-1]
        return mu, self.evaluate(mu)

    @cached_property
    def backscatter_fraction(self) -> float:
        mu, p = self._fine_grid()
        back = mu <= 0
        return float(_sphere_integral(p[back], mu[back]) / _sphere_integral(p, mu))

    @cached_property
    def mean_cosine(self) -> float:
        mu, p = self._fine_grid()
        return float(_sphere_integral(p * mu, mu) / _sphere_integral(p, mu))

    def bin_averages(self, mu_edges: np.ndarray) -> np.ndarray:
        """Mean of p over each bin of cos(theta), from the cumulative integral on a grid that
        resolves the forward peak, so a coarse table keeps the peak's mass."""
        mu, p = self._fine_grid()
        cdf = np.concatenate([[0.0], np.cumsum(np.diff(mu) * (p[1:] + p[:-1]) / 2)])
        edges = np.asarray(mu_edges, dtype=float)
        return np.diff(np.interp(edges, mu, cdf)) / np.diff(edges)


@dataclass(frozen=True, eq=False)
class HenyeyGreenstein(PhaseFunction):
    g: float
    name = "henyey-greenstein"

    def __post_init__(self):
        check_range(self.g, -0.999, 0.999, name="Henyey-Greenstein g")

    def evaluate(self, cos_theta):
        mu = np.asarray(cos_theta, dtype=float)
        g = self.g
        return (1 - g * g) / (4 * np.pi * (1 + g * g - 2 * g * mu) ** 1.5)

    def describe(self):
        return {"kind": self.name, "g": self.g}


@dataclass(frozen=True, eq=False)
class FournierForand(PhaseFunction):
    """Fournier-Forand phase function with real index ratio ``n`` and Junge slope ``mu_slope``."""

    n: float
    mu_slope: float
    name = "fournier-forand"

    def evaluate(self, cos_theta):
        c = np.clip(np.asarray(cos_theta, dtype=float), -1.0, 1.0)
        nu = (3.0 - self.mu_slope) / 2.0
        k = 4.0 / (3.0 * (self.n - 1.0) ** 2)
        s2 = np.clip((1.0 - c) / 2.0, np.sin(MIN_ANGLE_RAD / 2) ** 2, None)  # sin^2(psi/2)
        delta = k * s2
        d180 = k
        dnu = delta**nu
        term = (nu * (1 - delta) - (1 - dnu) + (delta * (1 - dnu) - nu * (1 - delta)) / s2)
        p = term / (4 * np.pi * (1 - delta) ** 2 * dnu)
        p += (1 - d180**nu) / (16 * np.pi * (d180 - 1) * d180**nu) * (3 * c * c - 1)
        return p

    @staticmethod
    def analytic_backscatter_fraction(n: float, mu_slope: float) -> float:
        """Mobley et al. (2002) Eq. (3)."""
        nu = (3.0 - mu_slope) / 2.0
        d90 = 4.0 / (3.0 * (n - 1.0) ** 2) * 0.5
        return 1 - (1 - d90 ** (nu + 1) - 0.5 * (1 - d90**nu)) / ((1 - d90) * d90**nu)

    @classmethod
    def from_backscatter_fraction(cls, backscatter_fraction: float) -> "FournierForand":
        """Solve Mobley et al.'s (2002) Eq. (3) with n = 1.01 + 0.1542 (mu - 3) for mu."""
        b = check_range(backscatter_fraction, 1e-4, 0.49, name="backscatter_fraction (bb/b)")

        def f(mu):
            return cls.analytic_backscatter_fraction(1.01 + 0.1542 * (mu - 3.0), mu) - b

        lo, hi = 3.0001, 5.0
        if f(lo) * f(hi) > 0:
            raise InputError(f"backscatter_fraction {b:g} cannot be reached by the Fournier-Forand "
                             f"model with n = 1.01 + 0.1542 (mu - 3); allowed about "
                             f"{f(lo) + b:.4f} to {f(hi) + b:.4f}")
        mu = brentq(f, lo, hi, xtol=1e-12)
        return cls(n=1.01 + 0.1542 * (mu - 3.0), mu_slope=mu)

    def describe(self):
        return {"kind": self.name, "n": self.n, "mu": self.mu_slope,
                "backscatter_fraction": self.analytic_backscatter_fraction(self.n, self.mu_slope)}


class PetzoldHarbor(PhaseFunction):
    """Mean phase function of Petzold's three San Diego Harbor stations (see module docstring)."""

    name = "petzold"
    STATIONS = ("NUC 2200", "NUC 2040", "NUC 2240")

    def __init__(self):
        import jerlov

        curves = [jerlov.petzold_scattering(s) for s in self.STATIONS]
        angles = curves[0].angles_deg
        p = np.mean([c.vsf / c.b for c in curves], axis=0)
        mu = np.cos(np.radians(angles))[::-1]
        p = p[::-1]
        # Hold the 0.1-degree value up to mu = 1, then renormalise.
        mu = np.append(mu, 1.0)
        p = np.append(p, p[-1])
        self._log_p_mu = (mu, np.log(p))
        self._norm = 1.0
        fine_mu, fine_p = self._fine_grid()
        self._norm = float(_sphere_integral(fine_p, fine_mu))

    def evaluate(self, cos_theta):
        mu_grid, logp = self._log_p_mu
        c = np.clip(np.asarray(cos_theta, dtype=float), -1.0, 1.0)
        return np.exp(np.interp(c, mu_grid, logp)) / self._norm


PHASE_FUNCTIONS = ("fournier-forand", "henyey-greenstein", "petzold")


def phase_function(kind: str = "fournier-forand", *, g: float | None = None,
                   backscatter_fraction: float | None = None) -> PhaseFunction:
    """Build a particle phase function by name (see the module docstring)."""
    check_choice(kind, PHASE_FUNCTIONS, name="phase function")
    if kind == "henyey-greenstein":
        if backscatter_fraction is not None:
            raise InputError("henyey-greenstein takes g, not backscatter_fraction")
        return HenyeyGreenstein(0.924 if g is None else float(g))
    if kind == "fournier-forand":
        if g is not None:
            raise InputError("fournier-forand takes backscatter_fraction, not g")
        return FournierForand.from_backscatter_fraction(
            PETZOLD_BACKSCATTER_FRACTION if backscatter_fraction is None else backscatter_fraction)
    if g is not None or backscatter_fraction is not None:
        raise InputError("petzold is a measured phase function and takes no parameters")
    return PetzoldHarbor()
