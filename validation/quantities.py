"""The quantity contract: what a prediction says it is, and how it is judged.

A prediction (a built-in method's primary map, a plug-in's, or a file in a prediction folder)
declares a :class:`Quantity`:

=============  ===========================================================================
``kind``       ``"range"`` (m along the pixel's ray from the centre of projection), ``"z"``
               (m along the optical axis: a computer-vision depth map) or ``"path"`` (m of water
               the light travelled: sun path + range, what colour shift measures)
``scale``      ``"absolute"`` (metres, judged as they are) or ``"relative"`` (any offset and
               scale: judged after alignment)
``sense``      +1 if a larger value means farther, −1 if nearer
=============  ===========================================================================

and is compared with the ground-truth map of the same name (``docs/datasets.md``: ``range``,
``z``, ``path``), unaligned when absolute and after :data:`RELATIVE_ALIGN` (a signed least-squares
scale and shift, :func:`colorshift.validation.metrics.compute`) when relative. Spearman and
Pearson are computed on ``sense * p`` before any alignment.

An estimator's :class:`~colorshift.estimator.result.EstimateResult` says ``quantity`` =
``"relative"`` / ``"path"`` / ``"range"`` and ``sense``; :func:`from_result` turns that into a
:class:`Quantity` (a relative result is judged against ``relative_truth``, range by default, as in
the sweeps). :func:`check_declared` looks for a mis-declared quantity (a path map declared as
range, a reversed sense) and says so in words.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from colorshift.errors import InputError, check_choice

KINDS = ("range", "z", "path")
SCALES = ("absolute", "relative")
#: The alignment of relative predictions (metrics.ALIGNMENTS).
RELATIVE_ALIGN = "scale_shift"
#: An absolute map whose AbsRel against another truth map is below this fraction of its AbsRel
#: against the declared one, and below :data:`MISDECLARED_FIT`, is reported as probably
#: mis-declared (a merely poor estimate that overshoots is not).
MISDECLARED_RATIO = 0.5
MISDECLARED_FIT = 0.25


@dataclass(frozen=True)
class Quantity:
    """What a prediction is: ``kind`` (range, z, path), ``scale`` (absolute, relative), ``sense``."""

    kind: str = "range"
    scale: str = "relative"
    sense: int = 1

    def __post_init__(self):
        check_choice(self.kind, KINDS, name="quantity kind")
        check_choice(self.scale, SCALES, name="quantity scale")
        if self.sense not in (1, -1):
            raise InputError(f"quantity sense must be +1 or -1, not {self.sense!r}")

    @property
    def truth_key(self) -> str:
        """The ground-truth map the prediction is compared with."""
        return self.kind

    @property
    def align(self) -> str:
        """The alignment before the error metrics (metrics.compute's ``align``)."""
        return RELATIVE_ALIGN if self.scale == "relative" else "none"

    def label(self) -> str:
        return f"{self.kind}/{self.scale}/{'+' if self.sense > 0 else '-'}"


def parse(text: str) -> Quantity:
    """``"range"``, ``"z,absolute"``, ``"path,relative,-1"`` (kind[,scale[,sense]]) as a Quantity."""
    parts = [p.strip() for p in str(text).split(",") if p.strip()]
    if not 1 <= len(parts) <= 3:
        raise InputError(f"quantity {text!r}: give kind[,scale[,sense]], e.g. 'range,absolute' or "
                         "'z,relative,-1'")
    kind = parts[0]
    scale = parts[1] if len(parts) > 1 else "absolute"
    sense = 1
    if len(parts) > 2:
        if parts[2] not in ("1", "+1", "-1"):
            raise InputError(f"quantity {text!r}: sense must be +1 or -1, not {parts[2]!r}")
        sense = int(parts[2])
    return Quantity(kind, scale, sense)


def from_result(res, *, relative_truth: str = "range") -> Quantity:
    """The Quantity of an estimator's result (``res.quantity``, ``res.sense``)."""
    if res.quantity == "relative":
        return Quantity(check_choice(relative_truth, KINDS, name="relative_truth"), "relative",
                        int(res.sense))
    return Quantity(res.quantity, "absolute", int(res.sense))


def check_declared(pred, truth: dict, mask, q: Quantity) -> str:
    """A warning in words when the prediction looks mis-declared, else ``""``.

    Absolute: if another truth map (range, z, path) fits ``pred`` much better (AbsRel below
    
    :data:`MISDECLARED_RATIO` of the declared one's, and below :data:`MISDECLARED_FIT`), the prediction is probably that quantity.
    Any scale: a Spearman of ``sense * pred`` with the declared truth below −0.5 says the sense is
    probably reversed.
    """
    from colorshift.validation.metrics import spearman

    mask = np.asarray(mask, bool) & np.isfinite(pred)
    if mask.sum() < 3:
        return ""
    p = np.asarray(pred, float)[mask]
    notes = []
    if q.scale == "absolute":
        def abs_rel(k):
            g = np.asarray(truth[k], float)[mask]
            ok = g > 0
            return float(np.mean(np.abs(p[ok] - g[ok]) / g[ok])) if ok.any() else np.inf
        own = abs_rel(q.kind)
        for k in KINDS:
            if k != q.kind and k in truth:
                other = abs_rel(k)
                if other < MISDECLARED_RATIO * own and other < MISDECLARED_FIT:
                    notes.append(f"declared {q.kind} but it matches the true {k} map far better "
                                 f"(AbsRel {other:.3g} vs {own:.3g}): is it a {k} map?")
    rho = spearman(q.sense * p, np.asarray(truth[q.kind], float)[mask])
    if np.isfinite(rho) and rho < -0.5:
        notes.append(f"Spearman of sense * prediction with the true {q.kind} is {rho:.2f}: the "
                     "declared sense looks reversed")
    return "; ".join(notes)
