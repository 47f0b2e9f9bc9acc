"""colorshift.sim: the physics of underwater photographs, spectrally.

Optics of water (``colorshift.sim.water``), light (``colorshift.sim.light``), camera, filters and ISP (``colorshift.sim.camera``),
the closed-form forward model (``colorshift.sim.analytic``) and, in ``colorshift.sim.render``, the Mitsuba renderer.

Importing ``sim`` never imports Mitsuba or Dr.Jit; it only makes sure that, when they are
imported later, Dr.Jit finds an LLVM >= 16 runtime (see :mod:`colorshift.sim.llvm`).
"""

from colorshift.sim import llvm as _llvm

_llvm.configure()


