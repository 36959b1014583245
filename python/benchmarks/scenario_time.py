"""Time the paper's pick-and-place scenario from Python.

Best of N runs (default 10) of:
- plan:     ``Scenario.paper().plan(robot)``;
- simulate: ``cspr.simulate(robot, scenario, substeps=10)`` minus its own
  planning (measured as plan + simulate, the call plans internally);
- total:    the same ``cspr.simulate`` call, log returned as numpy arrays.

Usage: ``python python/benchmarks/scenario_time.py [N]``
"""

import sys
import time

import cspr


def best_of(n, f):
    best = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    robot = cspr.Robot.paper()
    scenario = cspr.Scenario.paper()
    plan = best_of(n, lambda: scenario.plan(robot))
    total = best_of(n, lambda: cspr.simulate(robot, scenario, substeps=10).q)
    result = cspr.simulate(robot, scenario, substeps=10)
    print(f"best of {n}, substeps=10, {len(result.t)} control steps")
    print(f"plan      {plan * 1e3:7.2f} ms")
    print(f"simulate  {(total - plan) * 1e3:7.2f} ms  (total minus plan)")
    print(f"total     {total * 1e3:7.2f} ms")


if __name__ == "__main__":
    main()
