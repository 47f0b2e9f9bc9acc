"""The caustic pattern (:mod:`colorshift.sim.light.caustics`) looked up in Dr.Jit, per sample."""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from colorshift.sim.light.caustics import DEPTHS_M, CausticPattern


class DrJitCaustics:
    """``factor(p, active)``: the pattern at points p (mi.Point3f), as :meth:`CausticPattern.factor`
    (linear in depth, bilinear and periodic in x and y)."""

    def __init__(self, pat: CausticPattern):
        self.res = int(pat.pattern.shape[1])
        self.n_depths = len(DEPTHS_M)
        self.table = mi.Float(np.ravel(pat.pattern).astype(np.float32))
        self.depths = mi.Float(DEPTHS_M.astype(np.float32))
        self.depth_list = [float(d) for d in DEPTHS_M]
        self.scale = float(self.res / pat.tile_m)
        self.offset = [float(pat.offset_per_m[0]), float(pat.offset_per_m[1])]

    def factor(self, p, active):
        d = dr.maximum(-p.z, 0.0)
        # Depth bin: count the tabulated depths at or below d (a short unrolled loop).
        k = mi.UInt32(0)
        for dk in self.depth_list[1:-1]:
            k += mi.UInt32(d >= dk)
        d0 = dr.gather(mi.Float, self.depths, k, active)
        d1 = dr.gather(mi.Float, self.depths, k + 1, active)
        fk = dr.clip((d - d0) / (d1 - d0), 0.0, 1.0)
        u = (p.x - d * self.offset[0]) * self.scale
        v = (p.y - d * self.offset[1]) * self.scale
        fu_floor, fv_floor = dr.floor(u), dr.floor(v)
        fu, fv = u - fu_floor, v - fv_floor
        res = self.res
        i0 = mi.Int32(fu_floor)
        j0 = mi.Int32(fv_floor)
        i0 = mi.UInt32(((i0 % res) + res) % res)
        j0 = mi.UInt32(((j0 % res) + res) % res)
        i1, j1 = (i0 + 1) % res, (j0 + 1) % res
        out = mi.Float(0.0)
        for kk, wk in ((k, 1.0 - fk), (k + 1, fk)):
            base = kk * (res * res)
            for jj, wj in ((j0, 1.0 - fv), (j1, fv)):
                for ii, wi in ((i0, 1.0 - fu), (i1, fu)):
                    out += wk * wj * wi * dr.gather(mi.Float, self.table, base + jj * res + ii, active)
        return dr.select(active, out, 0.0)
