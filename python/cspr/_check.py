"""Typed input errors of the modules written in Python: the
``cspr.InvalidInputError`` (a ValueError) of the bindings, with ``field``
naming the argument, so that a caller (the ``cspr`` command among them)
tells a refused input from a bug; and the one test of what counts as a
number there (:func:`real`, :func:`integer`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _cspr


def invalid(field: str, message: str) -> _cspr.InvalidInputError:
    """An ``InvalidInputError`` whose message starts with `field` and whose
    ``field`` attribute is `field` (to raise)."""
    e = _cspr.InvalidInputError(f"{field}: {message}")
    e.field = field
    return e


#: What counts as a number: int or float, numpy integer or float scalars;
#: never a bool (``numpy.bool_`` neither), a string or a complex number.
_REAL = (int, float, np.integer, np.floating)


def real(field: str, value: Any) -> float:
    """`value` as a float if it is a number (see :data:`_REAL`; it may be
    non-finite or huge, the caller checks the range); TypeError naming
    `field` otherwise. An int too large for a float is refused with
    ``InvalidInputError``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, _REAL):
        raise TypeError(f"{field}: expected a number, got {value!r:.60}")
    try:
        return float(value)
    except OverflowError:
        raise invalid(field, f"{show(value)}, too large for a float") from None


def integer(field: str, value: Any) -> int:
    """`value` as an int if it is an integer (int or numpy integer, not a
    bool); TypeError naming `field` otherwise."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{field}: expected an integer, got {value!r:.60}")
    return int(value)


def show(value: Any) -> str:
    """A number for a message, at most 6 significant digits: ``1e+300``,
    ``0.333333``; an integer too long for that as its digit count."""
    if isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_)):
        digits = len(str(abs(int(value))))
        sign = "negative " if value < 0 else ""
        return str(int(value)) if digits <= 6 else f"a {digits}-digit {sign}integer"
    try:
        return f"{float(value):.6g}"
    except (TypeError, ValueError, OverflowError):
        return f"{value!r:.60}"
