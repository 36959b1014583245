"""The tracking summary of a run as a text table, and the plan's waypoints."""

from __future__ import annotations

import math
from typing import List, Mapping, Optional, Sequence

import numpy as np

from ..logfile import slack_threshold


def _fmt(v: Optional[float], scale: float = 1.0, spec: str = ".3f") -> str:
    return "-" if v is None else format(v * scale, spec)


def summary_table(summary: Mapping, names: Optional[Sequence[str]] = None) -> str:
    """The per-segment and overall summary as a text table."""
    head = (
        f"  {'segment':<14} {'T [s]':>7} {'|ex| mm':>8} {'|ey| mm':>8} {'|ez| mm':>8} "
        f"{'|ed| deg':>8} {'3D mm':>7} {'Tmin N':>8} {'Tmax N':>8} {'slack s':>8} "
        f"{'min z* m/s2':>11}"
    )
    lines = ["Tracking summary (errors Q - Q* at the control instants)", head]

    def row(label: str, s: Mapping) -> str:
        return (
            f"  {label:<14} {s['duration']:>7.3f} {_fmt(s['max_error_x'], 1e3):>8} "
            f"{_fmt(s['max_error_y'], 1e3):>8} {_fmt(s['max_error_z'], 1e3):>8} "
            f"{_fmt(s['max_error_delta'], 180 / math.pi):>8} {_fmt(s['max_error_3d'], 1e3):>7} "
            f"{_fmt(s['min_tension']):>8} {_fmt(s['max_tension']):>8} "
            f"{s['slack_time']:>8.3f} {_fmt(s['min_ref_accel_z']):>11}"
        )

    for k, s in enumerate(summary["segments"]):
        label = f"{k}: {names[k]} -> {names[k + 1]}" if names and len(names) > k + 1 else f"{k}"
        lines.append(row(label, s))
    lines.append(row("overall", summary["overall"]))
    slack = summary["overall"]["slack_intervals"]
    if slack:
        lines.append(
            f"Slack intervals (tension <= {slack_threshold(summary):g} N): {len(slack)}, "
            f"{summary['overall']['slack_time']:.4f} s with a pair slack"
        )
        lines.append(f"  {'pair':>4} {'start [s]':>10} {'end [s]':>10} {'min T [N]':>10} segment")
        for iv in slack:
            lines.append(
                f"  {iv['pair'] + 1:>4} {iv['start']:>10.4f} {iv['end']:>10.4f} "
                f"{iv['min_tension']:>10.4f} {iv['segment']}"
            )
    else:
        lines.append("No slack: every pair tension stayed above the threshold.")
    stopped = summary.get("stopped")
    if stopped:
        lines.append(
            f"Stopped on slack at t = {stopped['time']:.4f} s: pair {stopped['pair'] + 1}, "
            f"T = {stopped['tension']:.4f} N, segment {stopped['segment']}"
        )
    return "\n".join(lines)


def report(result, summary: Mapping, names: Optional[Sequence[str]] = None) -> str:
    """The summary table of `result`: the core's (``SimResult.report``, the
    ``Display`` of the Rust ``Summary``) where the bindings have it, else
    :func:`summary_table` of the same `summary` (the same layout)."""
    own = getattr(result, "report", None)
    if callable(own):
        return own(list(names) if names else None).rstrip("\n")
    return summary_table(summary, names)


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
