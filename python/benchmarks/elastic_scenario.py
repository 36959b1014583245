#!/usr/bin/env python3
"""Wall time of the paper scenario on the elastic-cable plant and on the
rigid plant, 10 substeps each, from Python (median of repeats; the machine
may be shared, so compare medians of the same run).

Usage: python python/benchmarks/elastic_scenario.py [--repeats N] [--print]

Prints the table and writes it, with the load average, into the block
``elastic-python`` of docs/performance.md (``--print``: print only). The
block holds timings of this machine: ``--check`` does not compare it.
"""

from __future__ import annotations

import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))

import docblocks  # noqa: E402

import cspr  # noqa: E402

#: The target of issue 8 for the elastic plant, s.
TARGET = 0.25


def measure(repeats: int) -> str:
    robot, scenario = cspr.Robot.paper(), cspr.Scenario.paper()
    load = os.getloadavg()
    rows = []
    for plant in ("elastic", "cspr"):
        cspr.simulate(robot, scenario, substeps=10, plant=plant)  # warm-up
        times, cpu = [], []
        for _ in range(repeats):
            t, c = time.perf_counter(), time.thread_time()
            cspr.simulate(robot, scenario, substeps=10, plant=plant)
            times.append(time.perf_counter() - t)
            cpu.append(time.thread_time() - c)
        rows.append((plant, statistics.median(times), min(times), max(times),
                     statistics.median(cpu)))
    load_after = os.getloadavg()
    lines = [
        f"`cspr.simulate(robot, Scenario.paper(), substeps=10, plant=...)`, {repeats} runs "
        f"each after one warm-up (the run is on the calling thread, so its CPU clock "
        f"counts it); load average (1 min) {load[0]:.1f} before, {load_after[0]:.1f} after, "
        f"on {os.cpu_count()} CPUs.",
        "",
        "| plant | wall median | wall min | wall max | thread CPU median |",
        "|---|---|---|---|---|",
    ]
    lines += [f"| `{p}` | {m:.3f} s | {lo:.3f} s | {hi:.3f} s | {c:.3f} s |"
              for p, m, lo, hi, c in rows]
    elastic = rows[0][1]
    verdict = "met" if elastic < TARGET else "not met"
    lines += ["", f"Elastic plant: {elastic:.3f} s (wall median) against the target < {TARGET} s: "
              f"**{verdict}**."]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(docblocks.timing_main("docs/performance.md", "elastic-python", measure, __doc__, 7))
