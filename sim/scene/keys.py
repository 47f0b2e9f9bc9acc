"""One documented key of a scene file: its kind, default, meaning and allowed values.

Kept apart from :mod:`colorshift.sim.scene.spec` so that the geometry generators
(:mod:`colorshift.sim.scene.shapes`) can declare their own keys without importing the loader.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Key:
    kind: str                 # float, int, bool, str, list, vec2, vec3, ev, wb, mix, any
    default: Any
    doc: str
    lo: float | None = None
    hi: float | None = None
    choices: tuple | None = None
    required: bool = False


#: The default of a key that must be given.
REQUIRED = object()
