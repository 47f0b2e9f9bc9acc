"""Benchmark datasets of paired images with ground truth: generate, verify, read.

See :mod:`.reader` for the three entry points (:func:`generate`, :func:`verify`, :func:`open_dataset`,
also importable as ``colorshift.validation.datasets.open``); the folder layout and what the checksums
cover are in :mod:`.manifest`.
"""

from .reader import *  # noqa: F401,F403
from .reader import __all__  # noqa: F401
