"""Finding an LLVM >= 16 runtime for Dr.Jit's LLVM (CPU) backend.

Dr.Jit 1.5's LLVM backend needs libLLVM >= 16 on x86-64; with Debian 12's default LLVM 14 or 15
it aborts the whole process with ``LLVM ERROR: Cannot select ... fmaximum`` (docs/design.md section 4),
which no ``try`` can catch. So before Dr.Jit is imported we look for a suitable library and point
``DRJIT_LIBLLVM_PATH`` at it. When none exists (or the variable names no file), :func:`status`
says so and rendering is refused with one line that says what to install, instead of ever
starting the LLVM backend (the scalar variant cannot run the project's integrators).

This module only inspects files and sets one environment variable; it never imports Dr.Jit.
"""

from __future__ import annotations

import glob
import os
import re
from dataclasses import dataclass

MIN_LLVM_MAJOR = 16
ENV = "DRJIT_LIBLLVM_PATH"

_CANDIDATE_GLOBS = (
    "/usr/lib/x86_64-linux-gnu/libLLVM-*.so*",
    "/usr/lib/aarch64-linux-gnu/libLLVM-*.so*",
    "/usr/lib/x86_64-linux-gnu/libLLVM.so.*",
    "/usr/lib/aarch64-linux-gnu/libLLVM.so.*",
    "/usr/lib/llvm-*/lib/libLLVM*.so*",
    "/usr/lib64/libLLVM*.so*",
    "/usr/local/lib/libLLVM*.so*",
)


@dataclass(frozen=True)
class LLVMStatus:
    """Which libLLVM Dr.Jit will use, and whether it is new enough."""

    path: str | None
    major: int | None
    source: str  # "environment", "found", or "missing"

    @property
    def usable(self) -> bool:
        return (self.path is not None and self.source != "not-a-file"
                and (self.major is None or self.major >= MIN_LLVM_MAJOR))

    def describe(self) -> str:
        if self.path is None:
            return (f"no libLLVM >= {MIN_LLVM_MAJOR} found for Dr.Jit's CPU backend; install one "
                    f"(Debian 12: apt-get install libllvm19) or set {ENV} to it")
        if self.source == "not-a-file":
            return (f"{ENV}={self.path} is not a file; install libLLVM >= {MIN_LLVM_MAJOR} (Debian 12: "
                    f"apt-get install libllvm19) and point {ENV} at it, or unset it")
        version = f"LLVM {self.major}" if self.major else "LLVM of unknown version"
        if not self.usable:
            return (f"{ENV}={self.path} is {version}, older than {MIN_LLVM_MAJOR}: Dr.Jit's LLVM "
                    f"backend would abort; install libLLVM >= {MIN_LLVM_MAJOR} (Debian 12: apt-get install "
                    f"libllvm19) and point {ENV} at it")
        return f"{version} at {self.path} ({self.source})"


def llvm_major_version(path: str) -> int | None:
    """The LLVM major version encoded in a library's file name (libLLVM-19.so, libLLVM.so.19.1)."""
    name = os.path.basename(os.path.realpath(path)) + " " + os.path.basename(path)
    for pattern in (r"libLLVM-(\d+)", r"libLLVM\.so\.(\d+)", r"llvm-(\d+)"):
        m = re.search(pattern, name) or re.search(pattern, path)
        if m:
            return int(m.group(1))
    return None


def find_llvm() -> tuple[str, int] | None:
    """The newest libLLVM >= 16 on this machine, as (path, major), or None."""
    best: tuple[str, int] | None = None
    for pattern in _CANDIDATE_GLOBS:
        for path in sorted(glob.glob(pattern)):
            major = llvm_major_version(path)
            if major is None or major < MIN_LLVM_MAJOR or not os.path.isfile(path):
                continue
            if best is None or major > best[1]:
                best = (path, major)
    return best


_STATUS: LLVMStatus | None = None


def configure() -> LLVMStatus:
    """Point ``DRJIT_LIBLLVM_PATH`` at a usable libLLVM (once) and return what was chosen.

    A value the user set is respected, and only judged.
    """
    global _STATUS
    if _STATUS is not None:
        return _STATUS
    preset = os.environ.get(ENV)
    if preset:
        source = "environment" if os.path.isfile(preset) else "not-a-file"
        _STATUS = LLVMStatus(preset, llvm_major_version(preset), source)
    else:
        found = find_llvm()
        if found is None:
            _STATUS = LLVMStatus(None, None, "missing")
        else:
            os.environ[ENV] = found[0]
            _STATUS = LLVMStatus(found[0], found[1], "found")
    return _STATUS


def status() -> LLVMStatus:
    return configure()
