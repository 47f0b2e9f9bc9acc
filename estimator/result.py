"""The one result type every estimator returns (:func:`colorshift.estimator.estimate`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

QUANTITIES = ("relative", "path", "range")


@dataclass(frozen=True, eq=False)
class EstimateResult:
    """Distance maps from one image pair.

    ``maps``     named H x W float64 maps (``primary`` names the main one)
    ``sense``    +1 if a larger value of the primary map means farther from the camera, -1 if
                 nearer. For ``thesis`` this is what the thesis *claims* for its maps; the
                 physics may disagree, which is what the validation harness measures.
    ``valid``    H x W bool: pixels where the primary map is meaningful
    ``masked``   reason -> number of pixels (or pixel-channels, for keys ``channel.reason``)
    ``quantity`` ``"relative"`` (arbitrary offset and scale), ``"path"`` (metres of water the
                 light travelled, surface -> object -> camera) or ``"range"`` (metres from the
                 camera along the ray)
    ``notes``    what was assumed, in words
    ``info``     method-specific extras (limits, coefficients, model summaries), JSON-ready
    ``extras``   other arrays (e.g. the thesis's difference image, H x W x 3; segment labels)
    """

    method: str
    maps: dict[str, np.ndarray]
    primary: str
    sense: int
    valid: np.ndarray
    masked: dict[str, int]
    quantity: str
    notes: tuple[str, ...] = ()
    info: dict = field(default_factory=dict)
    extras: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.primary not in self.maps:
            raise ValueError(f"primary map {self.primary!r} is not among {sorted(self.maps)}")
        if self.sense not in (1, -1):
            raise ValueError("sense must be +1 or -1")
        if self.quantity not in QUANTITIES:
            raise ValueError(f"quantity must be one of {QUANTITIES}")

    @property
    def primary_map(self) -> np.ndarray:
        return self.maps[self.primary]

    def summary(self) -> dict:
        """JSON-ready description (no arrays)."""
        prim = self.primary_map
        v = prim[self.valid]
        stats = ({"min": float(v.min()), "median": float(np.median(v)), "max": float(v.max())}
                 if v.size else {})
        return {"method": self.method, "primary": self.primary, "sense": self.sense,
                "quantity": self.quantity, "maps": sorted(self.maps),
                "shape": list(prim.shape), "valid_pixels": int(np.count_nonzero(self.valid)),
                "masked": {k: int(n) for k, n in self.masked.items()},
                "primary_stats": stats, "notes": list(self.notes), "info": self.info}
