"""Pure-Python helpers of the closed-loop functions (cspr.simulate,
cspr.track, cspr.simulate_batch)."""

import sys

__all__ = ["text_progress"]


def text_progress(fraction: float, label: str = "simulating") -> None:
    """Shows the fraction done (0 to 1) of a run or a batch on stderr, in
    place, after ``label``; the line ends at 1. This is what
    ``progress=True`` uses."""
    sys.stderr.write(f"\r{label}: {100.0 * fraction:5.1f} %")
    if fraction >= 1.0:
        sys.stderr.write("\n")
    sys.stderr.flush()
