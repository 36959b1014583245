"""What ``cspr simulate --plant elastic`` prints beside the tracking summary:
the slack intervals of each of the eight cables, the largest tilt of the
end-effector and the lowest natural frequency met along the run.

The natural frequencies are those of ``Robot.natural_frequencies`` (the
six modes of the end-effector at the elastic equilibrium of a level pose,
drums locked) at the *reference* pose and payload of the run's control
rows every :data:`FREQUENCY_EVERY` s (row 0, row k, 2k, ... with
k = round(FREQUENCY_EVERY / dt)), at the last row, and at the waypoints
the core's elastic summary gives (each segment start and the end).
"""

from __future__ import annotations

from typing import Any, Dict, List, Tuple

import numpy as np

#: Time between the run's poses at which the natural frequencies are computed, s.
FREQUENCY_EVERY = 0.1

#: Slack intervals printed per cable; the others are counted.
SHOWN_PER_CABLE = 5


def tilt(roll_pitch: np.ndarray) -> np.ndarray:
    """Tilt (rad) of the end-effector at each row of `roll_pitch` (N, 2):
    the angle between its z axis and the vertical, ``arccos(cos(roll)
    cos(pitch))`` (the same for R_x R_y as for R_y R_x)."""
    rp = np.asarray(roll_pitch, dtype=float).reshape(-1, 2)
    c = np.clip(np.cos(rp[:, 0]) * np.cos(rp[:, 1]), -1.0, 1.0)
    return np.arccos(c)


def frequency_rows(result, every: float = FREQUENCY_EVERY) -> np.ndarray:
    """The control rows of `result` at which the natural frequencies are
    computed: every ``round(every / dt)`` rows from row 0, and the last."""
    n = len(result.t)
    if n == 0:
        return np.zeros(0, dtype=int)
    dt = float(result.summary()["dt"])
    k = max(1, int(round(every / dt)))
    rows = np.arange(0, n, k)
    if rows[-1] != n - 1:
        rows = np.append(rows, n - 1)
    return rows


def lowest_frequency(robot, result, every: float = FREQUENCY_EVERY) -> Dict[str, Any]:
    """The lowest natural frequency (Hz) met along the run: ``{"frequency",
    "time", "q", "payload", "samples"}`` over the sampled rows
    (:func:`frequency_rows`) and the summary's waypoints."""
    candidates: List[Tuple[float, float, List[float], float]] = []
    for r in frequency_rows(result, every):
        q = np.asarray(result.q_ref[r], dtype=float)
        m = float(result.payload[r])
        f = float(robot.natural_frequencies(q, payload=m)[0])
        candidates.append((f, float(result.t[r]), q.tolist(), m))
    for w in result.summary()["elastic"]["waypoint_frequencies"]:
        candidates.append((float(w["frequency"]), float(w["time"]), list(w["q"]), w["payload"]))
    f, t, q, m = min(candidates, key=lambda c: c[0])
    return {"frequency": f, "time": t, "q": q, "payload": m, "samples": len(candidates)}


def cable_name(pair: int, side: str) -> str:
    """``"pair 2 upper"`` for pair index 1 (0-based), side ``"upper"``."""
    return f"pair {pair + 1} {side}"


def report(robot, result) -> str:
    """The elastic lines of ``cspr simulate``: cable slack per cable, the
    largest tilt and the lowest natural frequency met."""
    el = result.summary()["elastic"]
    slack = el["cable_slack"]
    lines = [f"Cable slack intervals: {len(slack)}"]
    by_cable: Dict[Tuple[int, str], List[Dict[str, Any]]] = {}
    for iv in slack:
        by_cable.setdefault((iv["pair"], iv["side"]), []).append(iv)
    for (pair, side), ivs in sorted(by_cable.items(), key=lambda c: (c[0][0], c[0][1] != "upper")):
        total = sum(iv["end"] - iv["start"] for iv in ivs)
        low = min(iv["min_tension"] for iv in ivs)
        shown = ", ".join(
            f"{iv['start']:.4f}-{iv['end']:.4f} s" for iv in ivs[:SHOWN_PER_CABLE]
        )
        more = len(ivs) - SHOWN_PER_CABLE
        lines.append(
            f"  {cable_name(pair, side)}: {len(ivs)} ({total:.4f} s slack, lowest "
            f"{low:.4f} N): {shown}" + (f" and {more} more" if more > 0 else "")
        )
    rp = np.asarray(result.roll_pitch, dtype=float)
    if len(rp):
        th = tilt(rp)
        i = int(np.argmax(th))
        lines.append(
            f"Largest tilt: {np.degrees(th[i]):.3f} deg at t = {float(result.t[i]):.4f} s "
            f"(largest |roll| {np.degrees(el['max_roll']):.3f} deg, "
            f"|pitch| {np.degrees(el['max_pitch']):.3f} deg)"
        )
    low = lowest_frequency(robot, result)
    x, y, z, d = low["q"]
    lines.append(
        f"Lowest natural frequency met: {low['frequency']:.3f} Hz at t = {low['time']:.4f} s, "
        f"pose ({x:.3f}, {y:.3f}, {z:.3f}) m, {np.degrees(d):.2f} deg, payload "
        f"{low['payload']:.3f} kg (reference poses every {FREQUENCY_EVERY} s and at the "
        f"waypoints, {low['samples']} poses)"
    )
    return "\n".join(lines)
