"""Statics of the eight cables at a pose, from cspr's public API: the best
split of the gravity load over eight taut cables with the end-effector held
level (the rigid model's assumption), and the tilt of the elastic
equilibrium. Used by scripts/elastic_page.py (docs/elastic.md) and
python/tests/test_elastic_statics.py.

The best split: at pose q = (x, y, z, yaw) with roll = pitch = 0, cable j
(pair i, upper or lower) runs from its attachment a_j = p + R_z b_j to its
exit f_j with unit vector u_j; eight tensions t balance gravity when
W t = (0, 0, m g, 0, 0, 0), W = [u_j; (R_z b_j) x u_j] (6 x 8). The pair
sums t_iu + t_il are the rigid model's pair tensions (its four equations
are four of these six); the two others, the roll and pitch moments, fix
two more combinations and leave a two-parameter family of splits. The
best split maximises the lowest of the eight tensions over that family, a
linear program with as many unknowns as the null space of W plus one,
solved here by visiting its vertices (numpy only).
"""

from __future__ import annotations

import itertools
import math
from typing import Dict, List, NamedTuple, Sequence

import numpy as np

#: Cable order of the elastic plant: pair 1 upper, pair 1 lower, pair 2 upper, ...
SIDES = ("upper", "lower")


def yaw_rotation(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def wrench_matrix(robot, q: Sequence[float]) -> np.ndarray:
    """W (6, 8): column j is the wrench (force; moment about the centre)
    of a unit tension in cable j at pose q with roll = pitch = 0."""
    rz = yaw_rotation(float(q[3]))
    p = np.asarray(q[:3], dtype=float)
    cols = []
    for pair in robot.pairs:
        for side in SIDES:
            rb = rz @ np.asarray(pair["attach_" + side])
            v = np.asarray(pair["exit_" + side]) - (p + rb)
            u = v / np.linalg.norm(v)
            cols.append(np.concatenate([u, np.cross(rb, u)]))
    return np.array(cols).T


class Split(NamedTuple):
    """The best split at a pose: tensions (4, 2) N (pair, [upper, lower]),
    their lowest value (N) and the residual |W t - w| (N and N m)."""

    tensions: np.ndarray
    lowest: float
    residual: float


def best_taut_split(robot, q: Sequence[float], payload: float = 0.0) -> Split:
    """The eight tensions that hold the end-effector level at q with the
    largest lowest tension (module doc). A negative `lowest` means that no
    split with every cable taut exists there."""
    w_mat = wrench_matrix(robot, q)
    load = np.array([0.0, 0.0, (robot.mass + payload) * robot.gravity, 0.0, 0.0, 0.0])
    t0 = np.linalg.lstsq(w_mat, load, rcond=None)[0]
    _, sv, vt = np.linalg.svd(w_mat)
    rank = int(np.sum(sv > sv[0] * 1e-12))
    null = vt[rank:].T  # (8, k): the splits t0 + null z
    k = null.shape[1]
    best = None
    # maximise m subject to t0 + null z >= m: a vertex has k + 1 active cables
    for active in itertools.combinations(range(8), k + 1):
        rows = list(active)
        a = np.hstack([null[rows], -np.ones((k + 1, 1))])
        if abs(np.linalg.det(a)) < 1e-12:
            continue
        sol = np.linalg.solve(a, -t0[rows])
        t = t0 + null @ sol[:k]
        if np.all(t >= sol[k] - 1e-9) and (best is None or sol[k] > best[1]):
            best = (t, float(sol[k]))
    assert best is not None, "the split LP is bounded (m <= t_iu + t_il over 2) and has a vertex"
    t, lowest = best
    return Split(t.reshape(4, 2), lowest, float(np.linalg.norm(w_mat @ t - load)))


def tilt(rotation: np.ndarray) -> float:
    """Angle (rad) between the end-effector's z axis and the world's z axis."""
    r = np.asarray(rotation)
    return math.atan2(math.hypot(r[0, 2], r[1, 2]), r[2, 2])


def cable_names(mask: np.ndarray) -> List[str]:
    """Names ("2u", "3l", pairs numbered 1-4) of the cables where the (4, 2)
    `mask` is true."""
    return [f"{i + 1}{SIDES[c][0]}" for i in range(4) for c in range(2) if mask[i, c]]


def statics(robot, q: Sequence[float], payload: float = 0.0) -> Dict[str, object]:
    """At pose q with the payload: the best level split (`split`), the
    elastic equilibrium (`equilibrium`), its tilt (rad), the offset of its
    position from q's (m), its slack cables (names) and the lowest natural
    frequency (Hz)."""
    q = np.asarray(q, dtype=float)
    eq = robot.elastic_equilibrium(q, payload=payload)
    return {
        "split": best_taut_split(robot, q, payload),
        "equilibrium": eq,
        "tilt": tilt(eq.rotation),
        "offset": float(np.linalg.norm(np.asarray(eq.position) - q[:3])),
        "slack": cable_names(np.asarray(eq.tensions) <= 0.0),
        "lowest_frequency": float(robot.natural_frequencies(q, payload=payload)[0]),
    }
