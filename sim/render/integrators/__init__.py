"""The project's Mitsuba integrator plugins, one per module (Mitsuba's habit).

``colorshift_beer_lambert``  analytic transmittance, sun, sky and single scattering, with the
                             spectral integral looked up per sample (no wavelength sampling).
``colorshift_full_transport``  every path (any number of scattering events and reflections),
                             path tracing with the spectrum carried on a fixed wavelength
                             quadrature (no wavelength sampling).
``colorshift_channels``      wraps Mitsuba's volpath/volpathmis: samples wavelengths from the
                             camera x filter responses and writes one AOV per image channel.

``colorshift_water_phase`` (a phase plugin, :mod:`colorshift.sim.render.water_phase`) is the
water's per-wavelength phase function for volpath/volpathmis.

Helpers, not plugins: :mod:`.common` (scene constants, sampling shared by the integrators) and
:mod:`.wavefront` (full-transport's compaction of the live paths).

All three integrators also write the ground-truth AOVs (:data:`common.GROUND_TRUTH`) from the same
primary rays.
"""

import mitsuba as mi


def register() -> None:
    from colorshift.sim.render.integrators.beer_lambert import BeerLambertIntegrator
    from colorshift.sim.render.integrators.channels import ChannelsIntegrator
    from colorshift.sim.render.integrators.full_transport import FullTransportIntegrator

    mi.register_integrator("colorshift_beer_lambert", lambda props: BeerLambertIntegrator(props))
    mi.register_integrator("colorshift_channels", lambda props: ChannelsIntegrator(props))
    mi.register_integrator("colorshift_full_transport", lambda props: FullTransportIntegrator(props))
    from colorshift.sim.render.water_phase import register as register_phase

    register_phase()
