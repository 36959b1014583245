#!/usr/bin/env python3
"""Time the paper's pick-and-place scenario from Python (rigid plant).

Best of N runs (default 10) of:
- plan:     ``Scenario.paper().plan(robot)``;
- simulate: ``cspr.simulate(robot, scenario, substeps=10)`` minus its own
  planning (measured as plan + simulate, the call plans internally);
- total:    the same ``cspr.simulate`` call, log returned as numpy arrays.

Usage: ``python python/benchmarks/scenario_time.py [--repeats N] [--print]``

Prints the table and writes it, with the machine and its load average, into
the block ``scenario-python`` of docs/performance.md (``--print``: print
only). The block holds timings of this machine: ``--check`` does not
compare it.
"""

from __future__ import annotations

import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))

import docblocks  # noqa: E402

import cspr  # noqa: E402
from cspr import machine  # noqa: E402

#: The target of issue 11 for the whole scenario from Python, s.
TARGET = 0.060


def best_of(n, f):
    best = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def measure(n: int) -> str:
    robot = cspr.Robot.paper()
    scenario = cspr.Scenario.paper()
    before = machine.describe()
    plan = best_of(n, lambda: scenario.plan(robot))
    total = best_of(n, lambda: cspr.simulate(robot, scenario, substeps=10).q)
    steps = len(cspr.simulate(robot, scenario, substeps=10).t)
    after = machine.describe()
    verdict = "met" if total <= TARGET else "not met"
    return "\n".join([
        f"Best of {n}, substeps = 10, {steps} control steps; {machine.sentence(before)}; "
        f"load average (1 min) {before['load']} before, {after['load']} after.",
        "",
        "| | best |",
        "|---|---|",
        f"| plan | {plan * 1e3:.2f} ms |",
        f"| simulate (total minus plan) | {(total - plan) * 1e3:.2f} ms |",
        f"| total | {total * 1e3:.2f} ms |",
        "",
        f"Total {total * 1e3:.1f} ms against the target <= {TARGET * 1e3:.0f} ms: **{verdict}**.",
    ])


if __name__ == "__main__":
    sys.exit(docblocks.timing_main("docs/performance.md", "scenario-python", measure, __doc__, 10))
