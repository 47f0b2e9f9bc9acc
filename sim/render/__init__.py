"""Rendering with Mitsuba 3: scene building, the project's integrators, and output files.

Importing this package does not import Mitsuba; :func:`colorshift.sim.render.variants.use_variant` does,
once, and registers the project's plugins for the chosen variant.
"""
