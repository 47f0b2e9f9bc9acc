"""exp(x) for x <= 0 in fewer operations than Dr.Jit's ``dr.exp``, for ``full-transport``'s
per-node transmittances.

Why: a vertex of :mod:`.full_transport` takes about 190 exponentials per path (one per
wavelength node for the sun's and the sky's shadow rays and for the camera side), and Dr.Jit's
``dr.exp`` is about 34 operations in the LLVM backend (measured with the kernel history: a
kernel of one ``dr.exp`` 40 operations, of one multiply-add 6), over half of the thesis scene's
11 500-operation vertex kernel. ``exp_neg`` is about 20.

How: exp(x) = 2^y, y = x log2(e), split into n = floor(y) and f = y - n in [0, 1); 2^n is built
from its IEEE-754 exponent bits ((n + 127) << 23) and 2^f is a degree-5 polynomial, fitted here
by least squares in relative error on 200 Chebyshev points of [0, 1] (the classic range
reduction, e.g. Muller, *Elementary Functions*, 3rd ed., Birkhaeuser 2016, DOI
10.1007/978-1-4899-7983-4, ch. 11). y is clamped at -126 (the smallest normal exponent), so an
argument below -87.3 returns about 1.2e-38 instead of a denormal or 0: a transmittance of 1e-38
is no light. Relative error: at most 4e-6 over [-87, 0] (``tests/sim/test_fast_exp.py``), set by
float32 rounding of x log2(e) for large |x| (Dr.Jit's exp: 1.2e-7), against the wavelength
quadrature's 2-3e-3. Only for x <= 0: above 0 it is not tested (the transmittances' exponents
are never positive).
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

DEGREE = 5
LOG2_E = 1.4426950408889634


def _fit_exp2(degree: int = DEGREE, points: int = 200) -> tuple[float, ...]:
    """Coefficients (constant first) of the polynomial p(f) ~ 2^f on [0, 1], least squares in
    relative error on Chebyshev points."""
    f = 0.5 - 0.5 * np.cos(np.pi * (np.arange(points) + 0.5) / points)
    vander = np.vander(f, degree + 1, increasing=True) / 2.0 ** f[:, None]
    coef = np.linalg.lstsq(vander, np.ones(points), rcond=None)[0]
    return tuple(float(c) for c in coef)


EXP2_COEFFICIENTS = _fit_exp2()


def exp_neg(x):
    """exp(x) of a Dr.Jit Float x <= 0 (module docstring: relative error <= 4e-6)."""
    y = dr.maximum(x * LOG2_E, -126.0)
    n = dr.floor(y)
    f = y - n
    p = mi.Float(EXP2_COEFFICIENTS[-1])
    for c in EXP2_COEFFICIENTS[-2::-1]:
        p = dr.fma(p, f, c)
    return p * dr.reinterpret_array(mi.Float, (mi.Int32(n) + 127) << 23)
