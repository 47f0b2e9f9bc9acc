"""The estimator behind a sweep: ``estimate(method, unfiltered, filtered, *, meta=None, **options)``
and the methods it knows, and the check that its results keep the ``EstimateResult`` interface.

Method names are resolved by :func:`resolve_method`, in this order:

1. the built-in methods and baselines (``colorshift.estimator.METHODS`` and ``BASELINES``);
2. ``"package.module:function"``, imported;
3. a name registered in the entry-point group :data:`ENTRY_POINT_GROUP` (``colorshift.estimators``)
   by an installed package (``[project.entry-points."colorshift.estimators"]`` in its
   pyproject.toml; example: ``docs/examples/colorshift-plugin-example``).

A plug-in is a function ``f(unfiltered, filtered, *, prior=None, **options) -> EstimateResult``,
exactly like a built-in method: H x W x 3 images in, an
:class:`~colorshift.estimator.result.EstimateResult` out (``quantity`` and ``sense`` declare what its
primary map is, see :mod:`colorshift.validation.quantities`); ``prior`` is the exact
:class:`~colorshift.estimator.prior.OpticsPrior` of the pair (built from its metadata), and
``options`` come from the sweep's ``[estimator.NAME]`` table.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from colorshift.errors import InputError

from colorshift.validation.sweeps.spec import QUANTITIES


@dataclass(frozen=True)
class EstimatorBackend:
    """``estimate(method, unfiltered, filtered, *, meta=None, **options) -> EstimateResult`` and
    the methods it knows."""

    estimate: Callable
    methods: tuple
    name: str = "estimator"


ENTRY_POINT_GROUP = "colorshift.estimators"


def plugin_names() -> tuple:
    """Names registered in the entry-point group ``colorshift.estimators``, sorted."""
    from importlib.metadata import entry_points

    return tuple(sorted({ep.name for ep in entry_points(group=ENTRY_POINT_GROUP)}))


def builtin_methods() -> tuple:
    from colorshift.estimator.options import BASELINES, METHODS

    return tuple(METHODS) + tuple(BASELINES)


def resolve_method(name: str) -> Callable | None:
    """The plug-in function behind ``name`` (``module:function`` or an entry-point name); None for
    a built-in method; an InputError naming what is allowed otherwise."""
    from importlib import import_module
    from importlib.metadata import entry_points

    from colorshift.errors import suggest

    if name in builtin_methods():
        return None
    if ":" in name:
        mod, _, attr = name.partition(":")
        try:
            fn = getattr(import_module(mod), attr)
        except ImportError as exc:
            raise InputError(f"estimator {name!r}: cannot import module {mod!r} ({exc})") from None
        except AttributeError:
            raise InputError(f"estimator {name!r}: module {mod!r} has no {attr!r}") from None
    else:
        eps = [ep for ep in entry_points(group=ENTRY_POINT_GROUP) if ep.name == name]
        if not eps:
            known = builtin_methods() + plugin_names()
            raise InputError(f"unknown estimator method {name!r}{suggest(name, known)}; choose one of: "
                             f"{', '.join(known)}, a plug-in 'module:function', or a name registered "
                             f"in the entry-point group {ENTRY_POINT_GROUP!r}")
        try:
            fn = eps[0].load()
        except Exception as exc:   # a broken plug-in: say which, in one line
            raise InputError(f"estimator {name!r}: cannot load entry point {eps[0].value!r} "
                             f"({type(exc).__name__}: {exc})") from None
    if not callable(fn):
        raise InputError(f"estimator {name!r} is not a function but a {type(fn).__name__}")
    return fn


def default_backend(methods=()) -> EstimatorBackend:
    """The project's ``estimator`` package, imported only now, plus the plug-ins named in
    ``methods`` (resolved now, so that a bad name is refused before any case runs). Its
    ``methods`` (what a sweep without ``methods`` runs) are ``colorshift.estimator.METHODS`` and
    those plug-ins."""
    try:
        import colorshift.estimator
        from colorshift.validation.priors import estimate_pair, prior_from_meta   # meta -> the exact prior
        base = tuple(colorshift.estimator.METHODS)
    except (ImportError, AttributeError) as exc:
        raise InputError(f"colorshift.estimator.estimate is not available ({exc}); the estimator branch is "
                         "not merged, or pass estimate=EstimatorBackend(...)") from None
    plugins = {m: fn for m in methods if (fn := resolve_method(m)) is not None}
    known = tuple(dict.fromkeys(base + tuple(m for m in methods if m in builtin_methods()) + tuple(plugins)))

    def fn(method, unfiltered, filtered, meta=None, prior=None, **options):
        # prior: a sweep's named prior ([priors.NAME], colorshift.validation.mismatch), else exact
        if method in plugins:
            if prior is None:
                prior = prior_from_meta(meta) if meta is not None else None
            return plugins[method](unfiltered, filtered, prior=prior, **options)
        if prior is not None:
            needs = method != "thesis" or options.get("coefficients") == "corrected"
            return colorshift.estimator.estimate(method, unfiltered, filtered,
                                                 prior=prior if needs else None, **options)
        return estimate_pair(method, unfiltered, filtered, meta, **options)

    return EstimatorBackend(fn, known, "estimator" + (" + plug-ins " + ", ".join(plugins) if plugins else ""))


def _check_result(res, method: str, shape) -> None:
    for attr in ("maps", "primary", "sense", "valid", "quantity"):
        if not hasattr(res, attr):
            raise InputError(f"estimator method {method!r} returned a result without {attr!r}")
    if res.primary not in res.maps:
        raise InputError(f"estimator method {method!r}: primary map {res.primary!r} is not among "
                         f"its maps ({', '.join(res.maps)})")
    if res.quantity not in QUANTITIES:
        raise InputError(f"estimator method {method!r}: quantity {res.quantity!r} is not one of "
                         + ", ".join(QUANTITIES))
    if res.sense not in (1, -1):
        raise InputError(f"estimator method {method!r}: sense must be +1 or -1, not {res.sense!r}")
    for name, m in res.maps.items():
        if np.shape(m) != shape:
            raise InputError(f"estimator method {method!r}: map {name!r} has shape {np.shape(m)}, "
                             f"the image is {shape}")
    if np.shape(res.valid) != shape:
        raise InputError(f"estimator method {method!r}: valid has shape {np.shape(res.valid)}")
