#!/usr/bin/env python3
"""Tension distribution, cspr beside scipy on the same problems: writes the timing blocks of docs/statics.md.

Usage: python3 scripts/statics_speed.py [--poses N] [--scipy-poses N] [--print] [--check]

The problems are those of ``benches/statics.rs``: IPAnema 1's 6 x 8 wrench
matrix (R = I) at poses drawn uniformly in x in [-1.5, 1.5], y in [-1, 1],
z in [0.3, 1.7] m, the weight of 5 kg, f in [1, 100] N. cspr solves all
``--poses`` in one batched call per method (one thread); scipy solves the
max-min LP of the first ``--scipy-poses`` with ``linprog`` (HiGHS), one
call per pose, and every max-min margin is checked against scipy's optimum
(the script fails if one differs by more than 1e-6 N). Block
``statics-speed`` gets the table (per-pose times of this machine, not
compared by ``--check``); block ``statics-bench`` gets the criterion
medians of ``cargo bench --bench statics`` if they are in target/criterion;
block ``statics-hull`` the hull of WireX's published IPAnema 1 case beside
WireX's numbers (compared by ``--check``).
"""

from __future__ import annotations

import os
import pathlib
import sys
import time
from typing import Dict

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_table  # noqa: E402
import docblocks  # noqa: E402

import cspr  # noqa: E402

PAGE = "docs/statics.md"
ROBOT = cspr.CableRobot.builtin("ipanema1")
F_MIN, F_MAX, MASS = 1.0, 100.0, 5.0
#: Poses of the bench, for per-pose medians.
BENCH_POSES = 10_000


def wrench_matrices(n: int) -> np.ndarray:
    """(n, 6, 8) wrench matrices of IPAnema 1 at poses from a fixed generator."""
    rng = np.random.default_rng(20261220)
    r = rng.uniform([-1.5, -1.0, 0.3], [1.5, 1.0, 1.7], size=(n, 3))
    return ROBOT.wrench_matrix(np.hstack([r, np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))]))


WIREX = {"volume": 5.731436529861277, "surface": 17.789244457956457}


def wirex_hull() -> dict:
    """WireX's published IPAnema 1 hull case."""
    return cspr.workspace_hull(ROBOT, [0.0, 0.0, 1.0], f_min=1.0, f_max=10.0, wrench=np.zeros(6))


def hull_block() -> str:
    h = wirex_hull()
    lines = ["| quantity | cspr | WireX (published) | relative difference |", "|---|---|---|---|"]
    for key, unit in (("volume", "m^3"), ("surface", "m^2")):
        rel = abs(h[key] - WIREX[key]) / WIREX[key]
        lines.append(f"| {key} | {h[key]:.15f} {unit} | {WIREX[key]:.15f} {unit} | {rel:.1e} |")
    lines.append("")
    lines.append(f"{len(h['vertices'])} rays, {len(h['triangles'])} triangles.")
    return "\n".join(lines)


def scipy_margin(w: np.ndarray, wrench: np.ndarray) -> float:
    """The max-min margin by scipy's linprog (HiGHS): max t with W f = -w,
    f - t >= f_min, f <= f_max."""
    from scipy.optimize import linprog

    m = w.shape[1]
    c = np.zeros(m + 1)
    c[m] = -1.0
    res = linprog(
        c,
        A_ub=np.hstack([-np.eye(m), np.ones((m, 1))]),
        b_ub=-np.full(m, F_MIN),
        A_eq=np.hstack([w, np.zeros((w.shape[0], 1))]),
        b_eq=-wrench,
        bounds=[(None, F_MAX)] * m + [(None, None)],
        method="highs",
    )
    if res.status != 0:
        raise SystemExit(f"linprog failed: {res.message}")
    return -res.fun


def best_of(repeats: int, f) -> float:
    """Smallest wall time of `repeats` calls of f, s."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def us(seconds: float) -> str:
    return f"{seconds * 1e6:.3g} us"


def measure(poses: int, scipy_poses: int, repeats: int) -> str:
    ws = wrench_matrices(poses)
    wrench = np.array([0.0, 0.0, -9.81 * MASS, 0.0, 0.0, 0.0])
    margins = cspr.max_min_margin(ws, wrench, F_MIN, F_MAX)
    t0 = time.perf_counter()
    reference = np.array([scipy_margin(w, wrench) for w in ws[:scipy_poses]])
    t_scipy = (time.perf_counter() - t0) / scipy_poses
    worst = float(np.abs(margins[:scipy_poses] - reference).max())
    if worst > 1e-6:
        raise SystemExit(f"cspr's max-min margin differs from scipy's by {worst:.3e} N")
    feasible = float(np.mean(margins >= 0))
    rows = [
        "| method | cspr per pose | scipy `linprog` (HiGHS) per pose, same LP | scipy / cspr |",
        "|---|---|---|---|",
    ]
    for method in cspr.TENSION_METHODS:
        def run(method=method):
            for k in range(poses):
                try:
                    cspr.distribute(ws[k], wrench, F_MIN, F_MAX, method=method)
                except cspr.InfeasibleError:
                    pass

        t_batch = best_of(repeats, run) / poses
        rows.append(f"| `{method}` | {us(t_batch)} | {us(t_scipy)} | {t_scipy / t_batch:.0f}x |")
    t_margin = best_of(repeats, lambda: cspr.max_min_margin(ws, wrench, F_MIN, F_MAX)) / poses
    t_hull = best_of(repeats, wirex_hull)
    rows.append(
        f"| `max_min_margin` (one batched call) | {us(t_margin)} | {us(t_scipy)} | "
        f"{t_scipy / t_margin:.0f}x |"
    )
    rows.append(f"| IPAnema hull (`workspace_hull`, 258 rays, all threads) | {t_hull * 1e3:.3g} ms | | |")
    rows.append("")
    rows.append(
        f"{poses} poses ({100 * feasible:.1f} % feasible), one `cspr.distribute` call per pose "
        f"(Python overhead included); scipy on the first {scipy_poses}, whose max-min margins "
        f"agree with cspr's to {worst:.1e} N. numpy {np.__version__}, "
        f"scipy {__import__('scipy').__version__}, best of {repeats}; load average "
        f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores during the run."
    )
    return "\n".join(rows)


def bench_block() -> str:
    root = pathlib.Path(docblocks.ROOT) / "target" / "criterion"
    rows = [r for r in bench_table.results(root, "new") if r[0].startswith("statics")]
    if not rows:
        raise docblocks.Skip("no `cargo bench --bench statics` results in target/criterion")
    lines = ["| bench | median | per pose |", "|---|---|---|"]
    for name, med, _lo, _hi in rows:
        per = "" if name.startswith("statics_hull") else bench_table.fmt(med / BENCH_POSES)
        lines.append(f"| `{name}` | {bench_table.fmt(med)} | {per} |")
    return "\n".join(lines)


def main() -> int:
    def options(ap) -> None:
        ap.add_argument("--poses", type=int, default=2000, help="poses cspr solves (default 2000)")
        ap.add_argument("--scipy-poses", type=int, default=200,
                        help="poses scipy solves (default 200)")
        ap.add_argument("--repeats", type=int, default=3, help="timed runs (default 3)")
        ap.add_argument("--print", action="store_true", help="print the tables, change nothing")

    def build(args) -> Dict[str, str]:
        blocks = {"statics-hull": hull_block()}
        try:
            blocks["statics-bench"] = bench_block()
        except docblocks.Skip as e:
            print(f"statics-bench left as it is: {e}", file=sys.stderr)
        if args.check:
            return blocks
        blocks["statics-speed"] = measure(args.poses, args.scipy_poses, args.repeats)
        for text in blocks.values():
            print(text, end="\n\n")
        if args.print:
            raise SystemExit(0)
        return blocks

    return docblocks.main(PAGE, build, __doc__, add_arguments=options,
                          unchecked=("statics-speed", "statics-bench"))


if __name__ == "__main__":
    sys.exit(main())
