"""The tracking summary of a run as a text table (the core's), and the plan's waypoints."""

from __future__ import annotations

from typing import List, Optional, Sequence

import numpy as np



def report(result, names: Optional[Sequence[str]] = None) -> str:
    """The run's summary table, the core's (``SimResult.report``, the
    ``Display`` of the Rust ``Summary``), segments named by `names`."""
    return result.report(list(names) if names else None).rstrip("\n")


def waypoint_names(plan) -> Optional[List[str]]:
    """The plan's waypoint names, if the bindings give them."""
    names = getattr(plan, "names", None)
    if callable(names):
        names = names()
    return list(names) if names else None


def waypoints(plan) -> Optional[np.ndarray]:
    """The plan's waypoint poses (n, 4), if the bindings give them."""
    w = getattr(plan, "waypoints", None)
    if callable(w):
        w = w()
    return None if w is None else np.asarray(w, dtype=float)
