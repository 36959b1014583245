#!/usr/bin/env python3
"""Wall time of the paper scenario on the elastic-cable plant and on the
rigid plant, 10 substeps each, from Python (median of repeats; the machine
may be shared, so compare medians of the same run)."""

from __future__ import annotations

import statistics
import sys
import time

import cspr


def main(repeats: int = 5) -> int:
    robot, scenario = cspr.Robot.paper(), cspr.Scenario.paper()
    for plant in ("elastic", "cspr"):
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            cspr.simulate(robot, scenario, substeps=10, plant=plant)
            times.append(time.perf_counter() - t)
        print(f"{plant:8s} median {statistics.median(times):.3f} s  (min {min(times):.3f}, max {max(times):.3f}, {repeats} runs)")
    return 0


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 5))
