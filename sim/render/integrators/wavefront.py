"""The wavefront's live lanes for ``full-transport`` (:mod:`.full_transport`): compaction of
the paths still alive after each vertex, with the random numbers each path would have drawn
uncompacted (its sampler is asked over the whole wavefront and the values gathered)."""

from __future__ import annotations

import drjit as dr
import mitsuba as mi


def gather_state(state, index):
    """Every Dr.Jit array in a (nested) tuple or list of them, gathered at ``index``."""
    if isinstance(state, (tuple, list)):
        return type(state)(gather_state(x, index) for x in state)
    if dr.width(state) == 1:        # a literal, the same on every lane
        return state
    return dr.gather(type(state), state, index)


#: Compact only when fewer than this share of the lanes are alive. Gathering a path's state
#: (about 80 floats) costs more than carrying a few dead lanes through a vertex: in Jerlov I 95 %
#: of the paths go on after the first vertex, and compacting them anyway made the second vertex
#: twice as dear per lane as the first. Thesis scene, full-transport, 16 spp, medians of 3
#: renders alternated in one process (2026-12-25): Jerlov I at 480 x 270 2.57 / 2.32 / 2.25 s
#: (always / below 0.9 / below 0.7), again 2.40 / 2.10 / 2.18 / 2.19 s (always / 0.7 / 0.5 /
#: 0.3); 3C at 240 x 135 1.96 / 1.60 / 1.45 s (always / 0.7 / 0.5). Images identical.
COMPACT_BELOW = 0.5


class Lanes:
    """The wavefront's lanes whose paths are still alive, and their random numbers.

    A wavefront loop without compaction runs every vertex's kernel over the whole wavefront, dead
    lanes included: in the thesis scene (Jerlov I) 8 % of the paths reach the eighth vertex and
    fewer than 0.1 % the ninth, so most of the work was done for dead lanes (measured at 240 x 135,
    8 spp: 21 kernels over 259 200 lanes for 0.79 M live lane-vertices). ``compact`` keeps the indices of the live
    lanes, and the caller gathers its state at them. The sampler is still asked for every
    dimension over the whole wavefront (its samples depend on the lane: stratification of a
    pixel's samples) and the values are gathered at the live lanes, so a path draws the same
    numbers as it would without compaction and the image is the same."""

    def __init__(self, sampler):
        self.sampler = sampler
        self.index = None        # None: every lane of the wavefront, in order
        self.queue = []

    def draw(self, dims):
        """Draw one vertex's random numbers (``dims``: 1 or 2 per call of next_1d / next_2d, in
        the order they will be taken) in one kernel, before any of the vertex's work: a gather
        from an unevaluated sample would evaluate the pending scatters of :meth:`add` with it and
        split the vertex's kernel in two."""
        u = [self.sampler.next_1d() if k == 1 else self.sampler.next_2d() for k in dims]
        if self.index is not None:
            dr.eval(u)
            u = [dr.gather(type(x), x, self.index) for x in u]
        self.queue = list(zip(dims, u))

    def _take(self, dim):
        got, u = self.queue.pop(0)
        assert got == dim, "random numbers taken in another order than drawn"
        return u

    def next_1d(self):
        return self._take(1)

    def next_2d(self):
        return self._take(2)

    def add(self, acc, values):
        """acc_k (whole wavefront) += values_k (live lanes)."""
        for k, v in enumerate(values):
            if self.index is None:
                acc[k] += v
            else:
                dr.scatter_add(acc[k], v, self.index)

    def compact(self, alive):
        """None when no lane is alive; True when at least COMPACT_BELOW of them are (nothing to
        gather: the dead lanes ride along, masked by ``alive``); else the indices of the live
        lanes into the current arrays, which become the lanes."""
        count = dr.count(alive)
        count = int(count[0]) if hasattr(count, "__len__") else int(count)
        if count == 0:
            return None
        if count >= COMPACT_BELOW * dr.width(alive):
            return True
        keep = dr.compress(alive)
        self.index = keep if self.index is None else dr.gather(mi.UInt32, self.index, keep)
        return keep
