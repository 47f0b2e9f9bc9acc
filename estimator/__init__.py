"""colorshift.estimator: distance maps from filtered/unfiltered image pairs.

Pure functions on arrays. This package never imports Mitsuba or Dr.Jit.
"""
