"""Finding LLVM >= 16 for Dr.Jit, and the scalar fallback when there is none."""

import pytest

from colorshift.sim import llvm
from colorshift.errors import InputError


@pytest.mark.parametrize("path, major", [
    ("/usr/lib/x86_64-linux-gnu/libLLVM-19.so", 19), ("/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1", 19),
    ("/usr/lib/llvm-17/lib/libLLVM.so", 17), ("/usr/lib/x86_64-linux-gnu/libLLVM-14.so.1", 14),
])
def test_version_from_file_name(path, major):
    assert llvm.llvm_major_version(path) == major


def test_find_prefers_the_newest_usable(tmp_path, monkeypatch):
    for name in ("libLLVM-14.so.1", "libLLVM-17.so", "libLLVM-19.so"):
        (tmp_path / name).write_bytes(b"")
    monkeypatch.setattr(llvm, "_CANDIDATE_GLOBS", (str(tmp_path / "libLLVM-*.so*"),))
    assert llvm.find_llvm() == (str(tmp_path / "libLLVM-19.so"), 19)
    (tmp_path / "libLLVM-19.so").unlink()
    (tmp_path / "libLLVM-17.so").unlink()
    assert llvm.find_llvm() is None  # only LLVM 14 is left: not usable


def test_status_says_what_to_do():
    missing = llvm.LLVMStatus(None, None, "missing")
    assert not missing.usable and "apt-get install libllvm19" in missing.describe()
    old = llvm.LLVMStatus("/x/libLLVM-15.so", 15, "environment")
    assert not old.usable and "older than 16" in old.describe()
    assert llvm.LLVMStatus("/x/libLLVM-19.so", 19, "found").usable


def test_without_llvm_rendering_is_refused_with_what_to_install(monkeypatch):
    """The scalar variant cannot run the project's integrators (mi.ShapePtr): refused, one line."""
    from colorshift.sim.render import variants

    monkeypatch.setattr(variants, "_has_cuda", lambda: False)
    monkeypatch.setattr(variants.llvm, "status", lambda: llvm.LLVMStatus(None, None, "missing"))
    with pytest.raises(InputError, match="apt-get install libllvm19"):
        variants.choose_variant("auto")
    with pytest.raises(InputError, match="scalar_spectral cannot run"):
        variants.choose_variant("scalar_spectral")
    missing = llvm.LLVMStatus("/nonexistent/libLLVM-19.so", 19, "not-a-file")
    assert not missing.usable and "is not a file" in missing.describe()
    with pytest.raises(InputError, match="llvm_ad_spectral is unavailable"):
        variants.choose_variant("llvm_ad_spectral")
    with pytest.raises(InputError, match="choose one of"):
        variants.choose_variant("gpu")


def test_the_package_points_drjit_at_llvm_19_here():
    import os

    status = llvm.status()
    assert status.usable and os.environ[llvm.ENV] == status.path
