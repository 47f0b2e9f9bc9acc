"""Sweeps: a grid of cases through every estimator against ground truth, resumable.

``colorshift validate SPEC.toml`` runs :func:`run_sweep`; the spec keys are in ``scenes/sweeps/README.md``.
"""

from .sweep import SweepResult, SweepSpec, load_spec, run_sweep

__all__ = ["SweepResult", "SweepSpec", "load_spec", "run_sweep"]
