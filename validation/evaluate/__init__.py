"""Scoring any estimator on any dataset (``colorshift evaluate``).

* :func:`evaluate_dataset` — a dataset folder (``colorshift dataset generate``) scored against the
  built-in methods, plug-ins (``module:function`` or an entry-point name, see
  :mod:`colorshift.validation.sweeps.backend`) or a folder of predicted maps
  (:mod:`.predictions`); writes ``results.csv`` (one row per sample x method), ``dmax.csv`` and
  ``report.html`` like ``colorshift validate``.
* :func:`score_map` — one predicted map against one sample's ground truth, by its declared
  :class:`~colorshift.validation.quantities.Quantity`.
"""

from colorshift.validation.evaluate.predictions import PNG_SCALE_M, read_prediction, read_quantity
from colorshift.validation.evaluate.score import (DEFAULT_METHODS, EvaluateResult, evaluate_dataset,
                                                  score_map)

__all__ = ["DEFAULT_METHODS", "EvaluateResult", "PNG_SCALE_M", "evaluate_dataset", "read_prediction",
           "read_quantity", "score_map"]
