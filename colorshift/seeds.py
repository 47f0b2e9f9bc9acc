"""The one way seeds are derived: every random stream of the project comes from here.

A seed is derived from a root seed (an int >= 0 the user gives: a scene's ``render.seed``, a sweep's
``seed``, a dataset's ``seed``) and a *path* of labels that names the stream (e.g. ``("case",
case_id, "noise", 3)``)::

    derive(root, *labels) = int.from_bytes(SHA-256(canonical(root, labels))[:8], "little") >> 1

where ``canonical`` is the JSON text of ``[root, *labels]`` (no spaces; labels are str or int).
The result is a 63-bit non-negative int, so it fits an int64 column, Mitsuba's ``seed`` and
``numpy.random.default_rng``. The derivation depends only on the values, never on the process,
the platform, Python's string hashing or the order in which work runs, so the same root and
labels give the same stream in a resumed run, on another worker and on another machine.
:func:`rng` is the numpy generator for a derived seed.
"""

from __future__ import annotations

import hashlib
import json

import numpy as np

from colorshift.errors import InputError

MAX_SEED = 2**63 - 1


def derive(root: int, *labels: str | int) -> int:
    """The 63-bit seed of the stream ``labels`` under ``root`` (module docstring)."""
    if isinstance(root, bool) or not isinstance(root, (int, np.integer)) or not 0 <= int(root) <= MAX_SEED:
        raise InputError(f"seed must be an integer from 0 to {MAX_SEED}, not {root!r}")
    for label in labels:
        if isinstance(label, bool) or not isinstance(label, (str, int, np.integer)):
            raise TypeError(f"seed labels are str or int, not {type(label).__name__}")
    text = json.dumps([int(root), *[lab if isinstance(lab, str) else int(lab) for lab in labels]],
                      separators=(",", ":"))
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:8], "little") >> 1


def rng(root: int, *labels: str | int) -> np.random.Generator:
    """A numpy generator seeded with :func:`derive` ``(root, *labels)``."""
    return np.random.default_rng(derive(root, *labels))


def content_label(text: str | bytes) -> str:
    """A short stable label for a piece of content (a scene file's text, a spec): 16 hex digits of
    its SHA-256, for seeds that must follow what a case *is*, not where its file lies."""
    data = text.encode() if isinstance(text, str) else text
    return hashlib.sha256(data).hexdigest()[:16]
