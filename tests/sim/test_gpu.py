"""full-transport on the GPU agrees with the CPU (benchmarks/gpu_check.py at a tiny size).
Skips without a CUDA device; scripts/gpu-check.sh is the full-size check."""

import sys
from pathlib import Path

import pytest


def _has_cuda():
    from colorshift.sim.render.variants import _has_cuda as has

    return has()


@pytest.mark.slow
@pytest.mark.skipif(not Path("/dev/nvidiactl").exists() or not _has_cuda(), reason="no CUDA device")
def test_gpu_render_agrees_with_cpu_render():
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from benchmarks.gpu_check import check

    result = check(width=32, height=18, spp=16, repeats=6)
    assert "missing" not in result, result
    assert result["ok"], result
