"""The log of a closed-loop run as files: CSV and NPZ, written and read back.

A run is a mapping of numpy arrays, one row per control step (the
attributes of a ``cspr.SimResult``, see :func:`run_arrays`). The CSV has a
header row of names with units (``t [s]``, ``x_ref [m]``, ``T1 [N]``) and
each value as the shortest decimal that reads back to the same float64; the
NPZ has one array per quantity and ``units``, a JSON object of each array's
unit(s).
"""

from __future__ import annotations

import json
from typing import IO, Any, Dict, List, Mapping, Optional

import numpy as np

_POSE = ("x", "y", "z", "delta")
_PAIRS = ("1", "2", "3", "4")
#: The per-step arrays of a result that a log keeps, in log order.
KEYS = (
    "t",
    "q",
    "qd",
    "q_ref",
    "qd_ref",
    "qdd_ref",
    "alpha",
    "alpha_ref",
    "tau",
    "tau_ff",
    "tau_fb",
    "tension",
    "roll_pitch",
    "cable_tension",
    "payload",
    "segment",
)


def _columns(run: Mapping[str, np.ndarray]) -> List[tuple]:
    """(key, column names, unit or units) of each array of `run` in the log."""
    cols: List[tuple] = [("t", ["t"], "s")]
    specs = [
        ("q", list(_POSE), ("m", "m", "m", "rad")),
        ("q_ref", [f"{a}_ref" for a in _POSE], ("m", "m", "m", "rad")),
        ("qd", [f"{a}d" for a in _POSE], ("m/s", "m/s", "m/s", "rad/s")),
        ("qdd_ref", [f"{a}dd_ref" for a in _POSE], ("m/s^2", "m/s^2", "m/s^2", "rad/s^2")),
        ("alpha", [f"alpha{i}" for i in _PAIRS], ("rad",) * 4),
        ("alpha_ref", [f"alpha{i}_ref" for i in _PAIRS], ("rad",) * 4),
        ("tau", [f"tau{i}" for i in _PAIRS], ("N m",) * 4),
        ("tau_ff", [f"tau{i}_ff" for i in _PAIRS], ("N m",) * 4),
        ("tau_fb", [f"tau{i}_fb" for i in _PAIRS], ("N m",) * 4),
        ("tension", [f"T{i}" for i in _PAIRS], ("N",) * 4),
        ("roll_pitch", ["roll", "pitch"], ("rad", "rad")),
        ("cable_tension", [f"T{i}{c}" for i in _PAIRS for c in "ul"], ("N",) * 8),
    ]
    for key, names, units in specs:
        if key in run:
            cols.append((key, names, units))
    cols.append(("payload", ["payload"], "kg"))
    if "segment" in run:
        cols.append(("segment", ["segment"], "-"))
    return cols


def csv_header(run: Mapping[str, np.ndarray]) -> List[str]:
    """The CSV column names with units, e.g. ``t [s]``, ``x_ref [m]``, ``T1 [N]``."""
    out = []
    for _key, names, units in _columns(run):
        units = units if isinstance(units, tuple) else (units,)
        out += [f"{n} [{u}]" for n, u in zip(names, units)]
    return out


def csv_matrix(run: Mapping[str, np.ndarray]) -> np.ndarray:
    """The CSV rows: one per control step, columns as :func:`csv_header`."""
    parts = []
    for key, _names, _units in _columns(run):
        a = np.asarray(run[key], dtype=float)
        parts.append(a.reshape(len(a), -1))
    return np.hstack(parts)


def write_csv(f: IO[str], run: Mapping[str, np.ndarray]) -> None:
    """Writes the log as CSV to the text file `f`."""
    f.write(",".join(csv_header(run)) + "\n")
    for row in csv_matrix(run).tolist():
        f.write(",".join(map(repr, row)) + "\n")


#: Arrays of an NPZ log that are not per step: the robot (JSON text) and
#: the plan's waypoints (n, 4) with their names (n,).
EXTRAS = ("robot", "waypoints", "waypoint_names")


def write_npz(
    f: IO[bytes], run: Mapping[str, np.ndarray], extra: Optional[Mapping[str, Any]] = None
) -> None:
    """Writes the log as NPZ to the binary file `f`, with the arrays of
    `extra` (keys of :data:`EXTRAS`) beside it."""
    units: Dict[str, Any] = {}
    for key, _names, u in _columns(run):
        units[key] = list(u) if isinstance(u, tuple) else u
    more = {k: np.asarray(v) for k, v in (extra or {}).items() if v is not None}
    unknown = sorted(set(more) - set(EXTRAS))
    if unknown:
        raise ValueError(f"extra: unknown keys {unknown}; known: {list(EXTRAS)}")
    np.savez(f, **{k: np.asarray(run[k]) for k in units}, **more, units=json.dumps(units))


def read_npz(path: str) -> Dict[str, np.ndarray]:
    """The log written by :func:`write_npz`, as a dict of arrays (the
    extras included, ``units`` left out)."""
    with np.load(path, allow_pickle=False) as z:
        return {k: np.asarray(z[k]) for k in z.files if k != "units"}


def run_arrays(result, plan=None, dt: float = 1e-3) -> Dict[str, np.ndarray]:
    """The per-step arrays of a simulation result (those of :data:`KEYS` it
    has), plus the reference acceleration ``qdd_ref`` (from the result or,
    failing that, from ``plan.sample(dt)`` on the same control instants)."""
    run: Dict[str, np.ndarray] = {}
    for key in KEYS:
        v = getattr(result, key, None)
        if v is not None:
            run[key] = np.asarray(v)
    n = len(run["t"])
    if "qdd_ref" not in run and plan is not None:
        qdd = np.asarray(plan.sample(dt)["qdd"], dtype=float)
        if len(qdd) < n:  # the run went on after the plan's end: held at rest
            qdd = np.vstack([qdd, np.zeros((n - len(qdd), 4))])
        run["qdd_ref"] = qdd[:n]
    return run


def slack_threshold(summary: Mapping[str, Any]) -> float:
    """A run summary's slack threshold, N (``slack_threshold``, or
    ``tension_min`` in the summaries of earlier versions; 0 if neither)."""
    return float(summary.get("slack_threshold", summary.get("tension_min")) or 0.0)
