"""colorshift: a spectral simulator of underwater photo pairs and a harness for colour-shift ranging.

The pipeline, one sub-package per step (``docs/design.md`` has the picture and the import rules):

* :mod:`colorshift.sim`: scenes, water, light, camera, the analytic model and the Mitsuba renderer;
  writes image pairs with ground truth and their metadata (:mod:`colorshift.metadata`).
* :mod:`colorshift.estimator`: distance maps from a pair, given what the method assumes about the
  optics as data (:class:`colorshift.estimator.prior.OpticsPrior`); never imports the simulator.
* :mod:`colorshift.validation`: joins the two: cases, sweeps, metrics, D_max, datasets, reports.
* :mod:`colorshift.cli`: the ``colorshift`` command.

Shared plumbing, imported by all of them: :mod:`colorshift.errors` (the one input-error type and its
checks), :mod:`colorshift.files` (atomic writes), :mod:`colorshift.seeds` (seed derivation).
"""

__version__ = "0.2.0"


def scenes_dir():
    """The shipped ``scenes/`` folder (scene files, sweep and dataset specs), installed or in a checkout."""
    from importlib.resources import files
    from pathlib import Path

    return Path(str(files("colorshift.scenes")))
