"""Sweeps: a grid of cases, every estimator method on each, metrics against ground truth, D_max.

:func:`run_sweep` is the one entry point (``colorshift validate SWEEP.toml --out DIR`` calls it).
A sweep spec (TOML, documented key by key in ``scenes/sweeps/README.md``) names a grid over case
parameters, the estimator methods and the D_max criteria. The modules, one job each:

:mod:`.spec`      the spec's keys read and checked (:func:`load_spec`, :func:`parse_spec`, :class:`SweepSpec`)
:mod:`.grid`      the grid expanded into cases, each with its id and seed (:func:`expand`, :class:`Case`)
:mod:`.runners`   a case imaged as a pair with ground truth: ``fast = true`` by the analytic model,
                  ``fast = false`` by the Mitsuba renderer (:class:`CaseData`)
:mod:`.backend`   the estimator the methods run through (:class:`EstimatorBackend`, :func:`default_backend`)
:mod:`.evaluate`  one method on one case judged against the truth (:func:`evaluate_method`)
:mod:`.run`       the loop: resume, samples, results.csv, dmax.csv, report (:func:`run_sweep`)

Output in DIR:

``cases/<case_id>.json``  one file per finished case (every method's row), written atomically;
                          the case id is a hash of the case's full definition, so a rerun skips
                          finished cases (resume) and never duplicates one
``samples/<case_id>.npz`` image pairs, truth and maps of a few cases, for the report
``results.csv``           rebuilt from ``cases/`` after every run: one row per case x method
``dmax.csv``              :mod:`colorshift.validation.dmax` per setting and criterion
``report.html``           :mod:`colorshift.validation.report`
``sweep.json``            the spec as parsed, with its hash

Results are a pure function of the spec: every noise seed derives from ``seed`` and the case's
definition. A resumed run reuses finished cases as they are; after changing code, rerun with
``resume=False`` (or delete ``cases/``).
"""

from .backend import EstimatorBackend, default_backend
from .evaluate import case_columns, evaluate_method
from .grid import Case, expand
from .run import SweepResult, result_columns, run_sweep
from .runners import RUNNERS, CaseData, FastRunner, Realisation, RenderRunner, SceneRunner, runner_for
from .spec import CASE_KEYS, SweepSpec, load_spec, parse_spec

__all__ = ["CASE_KEYS", "Case", "CaseData", "EstimatorBackend", "FastRunner", "RUNNERS", "Realisation",
           "RenderRunner", "SceneRunner", "SweepResult", "SweepSpec", "case_columns", "default_backend",
           "evaluate_method", "expand", "load_spec", "parse_spec", "result_columns", "run_sweep",
           "runner_for"]
