"""colorshift.validation: joins the simulator and the estimators.

Metrics, sweeps, D_max, regression references, datasets, reports, and the ``colorshift`` CLI.
"""
