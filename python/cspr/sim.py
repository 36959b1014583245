"""Pure-Python helpers of the closed-loop functions (cspr.simulate,
cspr.track, cspr.simulate_batch).

The progress callback of all three is ``progress(fraction)``, the fraction
done from 0 to 1, the last call 1.0. ``cspr.simulate_batch``, locally and
with a Dask client alike, also calls a callable that requires two
positional arguments as ``progress(finished, total)`` (runs finished, runs
in all): :func:`takes_counts` decides, :func:`progress_reporter` calls."""

import inspect
import sys
from typing import Any, Callable

__all__ = ["text_progress", "takes_counts", "progress_reporter"]


def text_progress(fraction: float, label: str = "simulating") -> None:
    """Shows the fraction done (0 to 1) of a run or a batch on stderr, in
    place, after ``label``; the line ends at 1. This is what
    ``progress=True`` uses."""
    sys.stderr.write(f"\r{label}: {100.0 * fraction:5.1f} %")
    if fraction >= 1.0:
        sys.stderr.write("\n")
    sys.stderr.flush()


def takes_counts(progress: Any) -> bool:
    """True if the callable `progress` requires exactly two positional
    arguments (``progress(finished, total)``); False for any other callable
    (``progress(fraction)``), including one whose signature Python cannot
    read."""
    try:
        params = inspect.signature(progress).parameters.values()
    except (TypeError, ValueError):
        return False
    positional = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    required = [p for p in params if p.kind in positional and p.default is p.empty]
    return len(required) == 2


def progress_reporter(progress: Callable, total: int) -> Callable[[int], Any]:
    """``report(finished)`` for a batch of `total` runs: calls `progress`
    with ``(finished, total)`` or with the fraction ``finished / total``
    (1.0 for an empty batch), by :func:`takes_counts`."""
    if takes_counts(progress):
        return lambda finished: progress(finished, total)
    return lambda finished: progress(finished / total if total else 1.0)
