"""Optics of water: absorption, scattering and phase functions over 360-830 nm.

The public entry point is :func:`water_body`, which returns a :class:`WaterBody` for a named
water type ("pure", the Jerlov types I ... 9C, or "custom" constituents) at a temperature and
salinity. The modules below it each implement one published model, named after its source.
"""

__all__ = ["WATER_TYPES", "WaterBody", "water_body"]


def __getattr__(name):
    # Lazy (PEP 562): importing one light module of this package (e.g. the constituents' defaults
    # the scene schema reads) must not load every optical data set behind water_body.
    if name in __all__:
        from colorshift.sim.water import body

        return getattr(body, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
