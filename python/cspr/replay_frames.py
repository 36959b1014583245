"""The frames of a 3D replay: what each frame shows, computed from a run's
log and the robot's geometry (no plotting; :mod:`cspr.replay` draws them).

- One frame every ``1/fps`` s of run time; each shows the log row nearest
  its time. A replay has at most :data:`MAX_FRAMES` frames, whatever the
  run's duration: for a longer run the frame rate is lowered to fit
  (:func:`frame_rate`), and :attr:`Frames.note` says so.
- Cable ends: the exit (world frame) and the attachment ``p + R a`` with
  R = R_z(delta), or R = R_z(yaw) R_y(pitch) R_x(roll) where the run has
  ``roll_pitch`` (N, 2).
- Tension and slack per cable with ``cable_tension`` (N, 4, 2) in the run,
  else the pair's for both its cables (slack at or below the run's slack
  threshold); a cable is slack in a frame if it was slack at any control step
  within half a frame period of the frame time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Optional, Tuple

import numpy as np

from . import _cspr
from ._check import invalid, real, show
from .logfile import check_run

#: Cable order in a frame: cable 2 i is pair i's upper cable, 2 i + 1 its lower one.
CABLE_NAMES = tuple(f"cable {i + 1}{c}" for i in range(4) for c in ("u", "l"))


#: Most frames of one replay (about 2.6 kB of HTML each): 100 s of run at
#: 30 frames per second. A longer run is shown at a lower frame rate.
MAX_FRAMES = 3000
#: Highest frame rate, frames per second of run time.
MAX_FPS = 1000.0
#: Frame rate of a replay unless one is asked for, frames per second.
DEFAULT_FPS = 30.0


def _frame_count(duration: float, fps: float) -> int:
    return int(math.floor(duration * fps + 1e-9)) + 1


def frame_rate(duration: float, fps: float) -> Tuple[float, str]:
    """The frame rate a replay of a run of `duration` s uses when
    `fps` is asked for, and a note (empty if it is `fps`): `fps` itself,
    or, where that would give more than :data:`MAX_FRAMES` frames, the
    rate that gives :data:`MAX_FRAMES`.

    >>> frame_rate(10.0, 30.0)
    (30.0, '')
    >>> frame_rate(7200.0, 30.0)[0] == (MAX_FRAMES - 1) / 7200.0
    True
    """
    duration, fps = real("duration", duration), real("fps", fps)
    if not (math.isfinite(duration) and duration >= 0):
        raise invalid("duration", f"expected a finite number of seconds >= 0, got {duration:.6g}")
    if not (math.isfinite(fps) and 0 < fps <= MAX_FPS):
        raise invalid("fps", f"expected a number in (0, {MAX_FPS:g}] frames per second, got {fps:.6g}")
    # floor(duration fps + 1e-9) + 1 <= MAX_FRAMES, in floating point (no overflow).
    if duration * fps + 1e-9 < MAX_FRAMES:
        return fps, ""
    lower = (MAX_FRAMES - 1) / duration
    return lower, (
        f"replay at {lower:.3g} frames per second instead of {fps:g}: a {duration:.6g} s run "
        f"at {fps:g} would need {duration * fps + 1:.6g} frames, more than "
        f"the {MAX_FRAMES} of a replay (MAX_FRAMES)"
    )


def rotation(q: np.ndarray, roll_pitch: Optional[np.ndarray] = None) -> np.ndarray:
    """(N, 3, 3) rotations R = R_z(delta) R_y(pitch) R_x(roll) of the poses
    q (N, 4); roll = pitch = 0 without `roll_pitch` (N, 2)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    n = len(q)
    rp = np.zeros((n, 2)) if roll_pitch is None else np.atleast_2d(np.asarray(roll_pitch, float))
    cz, sz = np.cos(q[:, 3]), np.sin(q[:, 3])
    cy, sy = np.cos(rp[:, 1]), np.sin(rp[:, 1])
    cx, sx = np.cos(rp[:, 0]), np.sin(rp[:, 0])
    r = np.empty((n, 3, 3))
    r[:, 0, 0] = cz * cy
    r[:, 0, 1] = cz * sy * sx - sz * cx
    r[:, 0, 2] = cz * sy * cx + sz * sx
    r[:, 1, 0] = sz * cy
    r[:, 1, 1] = sz * sy * sx + cz * cx
    r[:, 1, 2] = sz * sy * cx - cz * sx
    r[:, 2, 0] = -sy
    r[:, 2, 1] = cy * sx
    r[:, 2, 2] = cy * cx
    return r


def exits_and_attachments(robot) -> Tuple[np.ndarray, np.ndarray]:
    """(8, 3) cable exits in the world frame and (8, 3) attachments in the
    end-effector frame, m, in :data:`CABLE_NAMES` order."""
    ex, at = [], []
    for p in robot.pairs:
        ex += [p["exit_upper"], p["exit_lower"]]
        at += [p["attach_upper"], p["attach_lower"]]
    return np.asarray(ex, dtype=float), np.asarray(at, dtype=float)


def box_corners_at(centre, size) -> np.ndarray:
    """(8, 3) corners of the axis-aligned box of `size` around `centre`,
    x fastest, then y, then z."""
    h = np.asarray(size, dtype=float) / 2
    signs = np.array([[sx, sy, sz] for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)])
    return np.asarray(centre, dtype=float) + signs * h


def box_corners(robot) -> np.ndarray:
    """(8, 3) corners of the end-effector box in its own frame, m (width
    along x, length along y, height along z)."""
    return box_corners_at((0, 0, 0), (robot.ee_width, robot.ee_length, robot.ee_height))


def frame_times(t: np.ndarray, fps: float) -> Tuple[float, str, np.ndarray, np.ndarray]:
    """The frames of a run logged at times `t` (N,), s, increasing, at
    `fps` frames per second: ``(fps, note, times, rows)``, the frame rate
    used and its note (see :func:`frame_rate`), the frame times (F,) =
    ``t[0] + j / fps``, s, and the log row nearest each (F,) int."""
    t = np.asarray(t, dtype=float)
    fps, note = frame_rate(float(t[-1] - t[0]), fps)
    n_frames = _frame_count(float(t[-1] - t[0]), fps)
    ft = t[0] + np.arange(n_frames) / fps
    k = np.clip(np.searchsorted(t, ft), 1, len(t) - 1) if len(t) > 1 else np.zeros(n_frames, int)
    if len(t) > 1:
        k = np.where(np.abs(t[k - 1] - ft) <= np.abs(t[k] - ft), k - 1, k)
    return fps, note, ft, k


def any_within_frame(t: np.ndarray, ft: np.ndarray, fps: float, flags: np.ndarray) -> np.ndarray:
    """(F, m) bool: `flags` (N, m), one row per log time `t` (N,) s, true at
    any log row within half a frame period (``0.5 / fps`` s) of each frame
    time `ft` (F,) s, or, where no row is that close, at the first row after
    (so that an interval shorter than a frame still shows)."""
    t = np.asarray(t, dtype=float)
    flags = np.asarray(flags, dtype=bool)
    lo = np.searchsorted(t, ft - 0.5 / fps, side="left")
    hi = np.searchsorted(t, ft + 0.5 / fps, side="left")
    hi = np.maximum(hi, lo + 1)
    csum = np.vstack([np.zeros((1, flags.shape[1]), int), np.cumsum(flags, axis=0)])
    return (csum[np.minimum(hi, len(t))] - csum[lo]) > 0


@dataclass
class Frames:
    """The frames of a replay, one per 1/fps s of the run.

    Arrays: ``t`` (F,) frame times, s; ``index`` (F,) log row shown;
    ``q`` (F, 4); ``roll_pitch`` (F, 2), rad; ``exits`` (8, 3) and
    ``attachments`` (F, 8, 3), the two ends of each cable, m (world);
    ``box`` (F, 8, 3) the box corners, m; ``tension`` (F, 8) the tension
    each cable shows, N; ``slack`` (F, 8) bool; ``per_cable``: True if the
    tensions are per cable, False if pair tensions. ``fps`` is the frame
    rate used, ``note`` why it is lower than the one asked for (see
    :func:`frame_rate`; empty if it is not)."""

    fps: float
    t: np.ndarray
    index: np.ndarray
    q: np.ndarray
    roll_pitch: np.ndarray
    exits: np.ndarray
    attachments: np.ndarray
    box: np.ndarray
    tension: np.ndarray
    slack: np.ndarray
    per_cable: bool
    note: str = ""

    def __len__(self) -> int:
        return len(self.t)


def log_slack(run: Mapping[str, np.ndarray], slack_threshold: float = 0.0) -> np.ndarray:
    """(N, 8) bool: cable c slack at log row k. Per cable (``cable_tension``
    <= 0) where the run has cable tensions, else by pair (``tension`` <=
    `slack_threshold`, N), the rule of the summary's slack intervals."""
    if "cable_tension" in run:
        return np.asarray(run["cable_tension"], dtype=float).reshape(-1, 8) <= 0.0
    pair = np.asarray(run["tension"], dtype=float) <= float(slack_threshold)
    return np.repeat(pair, 2, axis=1)


def frames(
    robot, run: Mapping[str, np.ndarray], fps: float = DEFAULT_FPS, slack_threshold: float = 0.0
) -> Frames:
    """The replay's frames of `run` (arrays ``t``, ``q``, ``tension``, and
    ``roll_pitch``, ``cable_tension`` where the plant has them) at `fps`
    frames per second of run time: frame j is at ``t[0] + j / fps``, at
    most :data:`MAX_FRAMES` frames (see :func:`frame_rate`). The arrays are
    checked by :func:`cspr.logfile.check_run` (``cspr.InvalidInputError``
    naming the key)."""
    if not isinstance(robot, _cspr.Robot):
        raise TypeError(f"robot: expected a cspr.Robot, got {type(robot).__name__}")
    check_run(run)
    slack_threshold = real("slack_threshold", slack_threshold)
    if not (math.isfinite(slack_threshold) and slack_threshold >= 0):
        raise invalid("slack_threshold", f"expected a finite number of N >= 0, got {show(slack_threshold)}")
    t = np.asarray(run["t"], dtype=float)
    fps, note, ft, k = frame_times(t, fps)
    n_frames = len(ft)
    q_all = np.asarray(run["q"], dtype=float)
    q = q_all[k]
    rp = run.get("roll_pitch")
    rp = np.zeros((n_frames, 2)) if rp is None else np.asarray(rp, dtype=float)[k]
    rot = rotation(q, rp)
    exits, attach = exits_and_attachments(robot)
    world = q[:, None, :3] + np.einsum("fij,cj->fci", rot, attach)
    box = q[:, None, :3] + np.einsum("fij,cj->fci", rot, box_corners(robot))
    per_cable = "cable_tension" in run
    if per_cable:
        tension = np.asarray(run["cable_tension"], dtype=float).reshape(-1, 8)[k]
    else:
        tension = np.repeat(np.asarray(run["tension"], dtype=float)[k], 2, axis=1)
    slack = any_within_frame(t, ft, fps, log_slack(run, slack_threshold))
    return Frames(fps, ft, k, q, rp, exits, world, box, tension, slack, per_cable, note)
