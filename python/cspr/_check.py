"""Typed input errors of the modules written in Python: the
``cspr.InvalidInputError`` (a ValueError) of the bindings, with ``field``
naming the argument, so that a caller (the ``cspr`` command among them)
tells a refused input from a bug."""

from __future__ import annotations

from . import _cspr


def invalid(field: str, message: str) -> _cspr.InvalidInputError:
    """An ``InvalidInputError`` whose message starts with `field` and whose
    ``field`` attribute is `field` (to raise)."""
    e = _cspr.InvalidInputError(f"{field}: {message}")
    e.field = field
    return e
