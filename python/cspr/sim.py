"""Pure-Python helpers of the closed-loop functions (cspr.simulate, cspr.track)."""

import sys

__all__ = ["text_progress"]


def text_progress(fraction: float) -> None:
    """Shows the fraction done of a run on stderr, in place; the line ends
    at 1. This is what ``progress=True`` uses."""
    sys.stderr.write(f"\rsimulating: {100.0 * fraction:5.1f} %")
    if fraction >= 1.0:
        sys.stderr.write("\n")
    sys.stderr.flush()
