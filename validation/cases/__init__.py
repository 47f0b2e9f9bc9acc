"""Cases: one scene imaged as a pair with ground truth, fast (the analytic model) or rendered (Mitsuba).

:mod:`.fast` images a case with the closed-form model, :mod:`.render` renders it with Mitsuba and
:mod:`.thesis` holds the thesis's five cases and what the thesis said of each.
"""
