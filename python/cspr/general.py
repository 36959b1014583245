"""The result of a closed-loop run of any cable robot (``cspr.track`` with a
:class:`cspr.CableRobot`).

A :class:`TrackResult` holds one row per control instant ``t_k = k dt``:
the plant's pose and twist that the controller read there, the cable
tensions, the winch angles and the torques held over the next period, and
the tracking errors against the reference. It is a plain Python object, so
it pickles, and its arrays are numpy arrays.

>>> import numpy as np
>>> r = TrackResult(
...     t=np.array([0.0, 0.001]), q=np.zeros((2, 3)), q_ref=np.zeros((2, 3)),
...     qd=np.zeros((2, 3)), cable_tension=np.ones((2, 4)), winch_angle=np.zeros((2, 4)),
...     winch_torque=np.zeros((2, 4)), position_error=np.zeros(2),
...     orientation_error=np.zeros(2), slack=[], robot="point4", dt=0.001, substeps=10,
...     payload=0.0, min_tension=1.0, min_tension_cable=0)
>>> r.summary()["slack_intervals"]
[]
>>> len(r)
2
"""

from dataclasses import dataclass, field
from typing import Any, Dict, List

import numpy as np

__all__ = ["TrackResult"]


@dataclass
class TrackResult:
    """A closed-loop run of a CableRobot on its elastic plant (SI units).

    - t (N,) s: the control instants.
    - q (N, P): the plant pose (7: x, y, z, qw, qx, qy, qz; 3: point;
      2: x, z); q_ref (N, P) the reference.
    - qd (N, n): the twist, v (m/s) and omega (rad/s), world axes.
    - cable_tension (N, m) N; winch_angle (N, k) rad (> 0 pays out);
      winch_torque (N, k) N m (> 0 reels in), held over the next period.
    - position_error (N,) m, |p* - p|; orientation_error (N,) rad,
      |log(R* R^T)| (0 for a point or planar platform).
    - slack: the intervals in which a cable was below its f_min, as dicts
      of cable (0-based), start and end (s) and min_tension (N).
    - robot (its name), dt (s), substeps, payload (kg), and the lowest
      tension of the run over the plant's substeps (min_tension, N, on
      cable min_tension_cable).
    """

    t: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    qd: np.ndarray
    cable_tension: np.ndarray
    winch_angle: np.ndarray
    winch_torque: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    slack: List[Dict[str, Any]]
    robot: str
    dt: float
    substeps: int
    payload: float
    min_tension: float
    min_tension_cable: int
    extra: Dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.t)

    def summary(self) -> Dict[str, Any]:
        """steps, duration (s), max_position_error (m),
        max_orientation_error (rad), min_tension (N) and min_tension_cable,
        max_tension (N), slack_intervals (the list of ``slack``),
        slack_time (s, summed over the cables), dt, substeps, payload."""
        return {
            "robot": self.robot,
            "steps": len(self.t),
            "duration": float(self.t[-1] - self.t[0]) if len(self.t) else 0.0,
            "max_position_error": float(np.max(self.position_error, initial=0.0)),
            "max_orientation_error": float(np.max(self.orientation_error, initial=0.0)),
            "min_tension": float(self.min_tension),
            "min_tension_cable": int(self.min_tension_cable),
            "max_tension": float(np.max(self.cable_tension, initial=0.0)),
            "slack_intervals": [dict(s) for s in self.slack],
            "slack_time": float(sum(s["end"] - s["start"] for s in self.slack)),
            "dt": self.dt,
            "substeps": self.substeps,
            "payload": self.payload,
        }

    def report(self) -> str:
        """The summary as text: errors in mm and degrees, tensions in N, one
        line per slack interval."""
        s = self.summary()
        lines = [
            f"{s['robot'] or 'cable robot'}: {s['steps']} steps, {s['duration']:.3f} s, payload {s['payload']} kg",
            f"max position error {1e3 * s['max_position_error']:.4f} mm, "
            f"max orientation error {np.degrees(s['max_orientation_error']):.4f} deg",
            f"tension {s['min_tension']:.3f} N (cable {s['min_tension_cable']}) to "
            f"{s['max_tension']:.3f} N",
        ]
        if self.slack:
            lines.append(f"{len(self.slack)} slack interval(s), {s['slack_time']:.4f} s in all:")
            lines += [
                f"  cable {i['cable']}: {i['start']:.4f}-{i['end']:.4f} s, "
                f"min {i['min_tension']:.3f} N"
                for i in self.slack
            ]
        else:
            lines.append("no cable below its f_min")
        return "\n".join(lines)
