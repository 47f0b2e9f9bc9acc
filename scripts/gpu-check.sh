#!/usr/bin/env bash
# The full-transport integrator on the GPU against the CPU: renders the thesis case 8.3 m / 2.0 m
# in cuda_ad_spectral and llvm_ad_spectral, compares the images statistically (Z-test on region
# means) and times both (benchmarks/gpu_check.py). Run from the repository root:
#
#   scripts/gpu-check.sh [--width 160 --height 90 --spp 64 --repeats 6 --water I --out out/gpu-check]
#
# Exit 0: they agree; 1: they differ; 2: no CUDA device (or no LLVM) to compare.
set -euo pipefail
cd "$(dirname "$0")/.."
python="${PYTHON:-.venv/bin/python}"
[ -x "$python" ] || python=python3
exec "$python" -m benchmarks.gpu_check "$@"
