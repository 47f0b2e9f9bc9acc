"""colorshift.sim: the physics of underwater photographs, spectrally.

Optics of water (``sim.water``), light (``sim.light``), camera, filters and ISP (``sim.camera``),
the closed-form forward model (``sim.analytic``) and, in ``sim.render``, the Mitsuba renderer.

Importing ``sim`` never imports Mitsuba or Dr.Jit; it only makes sure that, when they are
imported later, Dr.Jit finds an LLVM >= 16 runtime (see :mod:`sim.llvm`).
"""

from . import llvm as _llvm

_llvm.configure()

__version__ = "0.1.0"
