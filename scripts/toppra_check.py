"""Rule "optimal" against toppra (PyPI) on the same path and bounds.

The path is a cspr segment's geometric path (``Segment.path(s)``); the
constraint is the reference pair tension of EE inverse dynamics,
``T = A(Q)^-1 (M Q'' - w_g)``, computed here in numpy from
``Robot.structure_matrix``, bounded to [tension_min, tension_max] at the
same grid points, at both ends of every interval (toppra's
``Interpolation`` discretisation, as cspr). Prints both durations, their relative gap
and the planning times (median of repeated runs).

    python scripts/toppra_check.py [--samples 200 500] [--bench]

``--bench`` also runs the criterion bench of the core
(``cargo bench --bench optimal``). Needs ``pip install toppra``.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

import numpy as np

import cspr

#: The move timed: Q0 to waypoint 2a of the paper's Table 3, empty.
QA = np.array([0.6, 0.6, 0.6, 0.0])
QB = np.array([0.38, 0.63, 0.25, np.radians(8.0)])
TENSION_MIN = 0.5
TENSION_MAX = 20.0


class SegmentPath:
    """A cspr segment's geometric path as a toppra path."""

    def __init__(self, seg):
        self.seg = seg

    def __call__(self, s, order=0):
        return self.seg.path(np.asarray(s, dtype=float))[order]

    @property
    def dof(self):
        return 4

    @property
    def path_interval(self):
        return np.array([0.0, self.seg.length])

    @property
    def waypoints(self):
        return None


def tension_of(robot, payload=0.0):
    """inv_dyn(q, qd, qdd) -> pair tensions of EE inverse dynamics (N)."""
    m = robot.mass + payload
    mass = np.array([m, m, m, robot.inertia_z])
    weight = np.array([0.0, 0.0, m * robot.gravity, 0.0])

    def inv_dyn(q, qd, qdd):
        return np.linalg.solve(robot.structure_matrix(q), mass * qdd + weight)

    return inv_dyn


def toppra_duration(robot, seg, samples, repeat=3):
    """(duration, median seconds) of toppra's TOPP-RA on `samples` intervals."""
    import toppra
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    toppra.setup_logging("WARNING")
    F = np.vstack([np.eye(4), -np.eye(4)])
    g = np.hstack([np.full(4, TENSION_MAX), np.full(4, -TENSION_MIN)])
    pc = constraint.SecondOrderConstraint(
        tension_of(robot),
        lambda q: F,
        lambda q: g,
        dof=4,
        discretization_scheme=constraint.DiscretizationType.Interpolation,
    )
    path = SegmentPath(seg)
    grid = np.linspace(0.0, seg.length, samples + 1)
    times, duration = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        inst = algo.TOPPRA([pc], path, gridpoints=grid, solver_wrapper="seidel")
        out = inst.compute_parameterization(0.0, 0.0)
        times.append(time.perf_counter() - t0)
        sd = np.asarray(out[1])
        duration = float(np.sum(2.0 * np.diff(grid) / (sd[:-1] + sd[1:])))
    return duration, statistics.median(times)


def cspr_duration(robot, samples, repeat=20):
    """(segment, median seconds) of rule optimal on `samples` intervals."""
    times, seg = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        seg = cspr.plan_pick_place(
            robot, QA, QB, rule="optimal", samples=samples,
            tension_min=TENSION_MIN, tension_max=TENSION_MAX,
        )
        times.append(time.perf_counter() - t0)
    return seg, statistics.median(times)


def compare(samples: int):
    """Durations and times of cspr and toppra on `samples` intervals."""
    robot = cspr.Robot.paper()
    seg, t_cspr = cspr_duration(robot, samples)
    d_toppra, t_toppra = toppra_duration(robot, seg, samples)
    return dict(
        samples=samples,
        cspr=seg.duration,
        toppra=d_toppra,
        gap=abs(seg.duration - d_toppra) / d_toppra,
        cspr_s=t_cspr,
        toppra_s=t_toppra,
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, nargs="+", default=[200, 500])
    ap.add_argument("--bench", action="store_true", help="also run cargo bench --bench optimal")
    args = ap.parse_args(argv)
    print(f"{'samples':>8} {'cspr [s]':>10} {'toppra [s]':>10} {'gap':>8} "
          f"{'cspr plan':>10} {'toppra plan':>12} {'speed-up':>9}")
    for n in args.samples:
        r = compare(n)
        print(f"{n:>8} {r['cspr']:>10.4f} {r['toppra']:>10.4f} {r['gap']:>8.2e} "
              f"{r['cspr_s'] * 1e3:>8.2f}ms {r['toppra_s'] * 1e3:>10.1f}ms "
              f"{r['toppra_s'] / r['cspr_s']:>8.0f}x")
    if args.bench:
        return subprocess.call(["cargo", "bench", "--bench", "optimal"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
