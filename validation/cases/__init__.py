"""Cases: one scene imaged as a pair with ground truth, fast (the analytic model) or rendered (Mitsuba).

:mod:`.scene` turns a sweep case's keys into a scene dict (``scenes/README.md``), :mod:`.dive_wall`
is the default scene's geometry as scene objects, :mod:`.render` images a checked scene with the
integrator it names (``analytic`` or Mitsuba's), and :mod:`.thesis` holds the thesis's five cases
and what the thesis said of each.
"""
