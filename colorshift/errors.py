"""The one exception type for bad input.

Every check of user input raises :class:`InputError` with a one-line message that names what is
wrong and what is allowed. The CLI prints that line and exits non-zero, without a traceback.
It subclasses ``ValueError`` so that library callers can catch it the usual way.
"""


class InputError(ValueError):
    """Bad input: the message names the value, what is wrong, and what is allowed."""


def check_range(value, lo: float, hi: float, *, name: str, unit: str = "") -> float:
    """Return ``value`` as a float if ``lo <= value <= hi``, else raise :class:`InputError`."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, not {value!r}") from None
    suffix = f" {unit}" if unit else ""
    if not (lo <= x <= hi):  # also False for NaN
        raise InputError(f"{name} = {value!r}{suffix} is outside the allowed range "
                         f"{lo:g} to {hi:g}{suffix}")
    return x


def suggest(name, valid) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``valid`` to ``name``, or ``""``: the one
    did-you-mean hint of every message."""
    import difflib

    close = difflib.get_close_matches(str(name), [str(v) for v in valid], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def check_choice(value: str, choices, *, name: str) -> str:
    """Return ``value`` if it is one of ``choices``, else raise naming the valid ones."""
    choices = list(choices)
    if value not in choices:
        raise InputError(f"unknown {name} {value!r}{suggest(value, choices)}; choose one of: "
                         + ", ".join(str(c) for c in choices))
    return value
