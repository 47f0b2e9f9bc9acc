"""Choosing and activating a Mitsuba variant.

``auto`` picks ``cuda_ad_spectral`` when Dr.Jit finds a CUDA device, else ``llvm_ad_spectral``
when an LLVM >= 16 runtime exists (:mod:`colorshift.sim.llvm`). Otherwise rendering is refused with
one line that says what to install: the project's integrators (and its ground-truth AOVs) use
Dr.Jit's vectorised types (``mi.ShapePtr``), which ``scalar_spectral`` lacks, so the documented
scalar fallback crashed with an AttributeError; ``render.variant = "scalar_spectral"`` is refused
the same way.
"""

from __future__ import annotations

import os

from colorshift.sim import llvm
from colorshift.errors import InputError, check_choice

VARIANTS = ("auto", "llvm_ad_spectral", "cuda_ad_spectral", "scalar_spectral")
_ACTIVE: str | None = None


def _has_cuda() -> bool:
    try:
        import drjit as dr

        return bool(dr.has_backend(dr.JitBackend.CUDA))
    except Exception:  # no driver, no device: Dr.Jit raises various errors
        return False


def choose_variant(name: str = "auto") -> str:
    check_choice(name, VARIANTS, name="Mitsuba variant")
    status = llvm.status()
    if name == "auto":
        if not status.usable and not os.path.exists("/dev/nvidiactl"):
            # No GPU driver either: refuse before Dr.Jit is imported (it would print its own
            # "Unable to load libLLVM" lines on stderr).
            raise InputError(f"cannot render: {status.describe()}")
        if _has_cuda():
            return "cuda_ad_spectral"
        if status.usable:
            return "llvm_ad_spectral"
        raise InputError(f"cannot render: {status.describe()}")
    if name == "scalar_spectral":
        raise InputError("variant scalar_spectral cannot run the project's integrators (they need Dr.Jit's "
                         "vectorised LLVM or CUDA backend); use render.variant = \"auto\" with libLLVM >= 16 "
                         "installed (Debian 12: apt-get install libllvm19)")
    if name == "llvm_ad_spectral" and not status.usable:
        raise InputError(f"variant llvm_ad_spectral is unavailable: {status.describe()}")
    if name == "cuda_ad_spectral" and not _has_cuda():
        raise InputError("variant cuda_ad_spectral is unavailable: Dr.Jit finds no CUDA device")
    return name


def use_variant(name: str = "auto") -> str:
    """Activate a variant (and register the project's plugins for it); returns its name."""
    global _ACTIVE
    variant = choose_variant(name)
    import mitsuba as mi

    if _ACTIVE != variant:
        mi.set_variant(variant)
        from colorshift.sim.render.integrators import register

        register()
        _ACTIVE = variant
    return variant
