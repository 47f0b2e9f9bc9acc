"""Optics of water: absorption, scattering and phase functions over 360-830 nm.

The public entry point is :func:`water_body`, which returns a :class:`WaterBody` for a named
water type ("pure", the Jerlov types I ... 9C, or "custom" constituents) at a temperature and
salinity. The modules below it each implement one published model, named after its source.
"""

from colorshift.sim.water.body import WATER_TYPES, WaterBody, water_body

__all__ = ["WATER_TYPES", "WaterBody", "water_body"]
