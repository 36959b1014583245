#!/usr/bin/env python3
"""Measures how fast Ctrl-C stops each long call of cspr.

    python scripts/interrupt_latency.py            # measure and print a table
    python scripts/interrupt_latency.py --record   # also append to docs/data/interrupt.tsv
    python scripts/interrupt_latency.py --group python --record
                                                   # the calls written in Python (MujocoPlant),
                                                   # to docs/data/interrupt_python.tsv

Each call of :data:`CALLS` runs for many seconds in a child process. The
parent sends SIGINT ``--delay`` s after the child says "ready"; the child
catches the KeyboardInterrupt and prints the time it caught it on the
system's monotonic clock (which is shared between processes on Linux). The
latency is that time minus the time the signal was sent: the time the core
takes to reach its next interrupt check (every ``interrupt::EVERY`` steps
or units of work) plus the time Python's signal handler takes. The process's
exit is not counted.

``--record`` appends one line per call to docs/data/interrupt.tsv (date,
commit, call, repeats, median and largest latency), or, with ``--group
python``, the calls of :data:`PYTHON_CALLS` to docs/data/interrupt_python.tsv;
docs/robustness.md shows those files through ``scripts/robustness_table.py``.

The calls of :data:`ONCE_HUNG` once never returned (an elastic equilibrium
that looped forever on NaN; a read that blocked with the GIL held). Those
that can still block (a FIFO nobody writes) are in :data:`CALLS`; the others
now return at once with an error, and ``--record`` (group core) also appends
the time each takes to return (median of ``--repeats`` runs, and the error's
class) to docs/data/once_hung.tsv. The test suite
(python/tests/test_hardening.py) runs the same calls and checks that each
stops with KeyboardInterrupt, without asserting a time.
"""

from __future__ import annotations

import argparse
import datetime
import os
import signal
import statistics
import subprocess
import sys
import textwrap
import time
from typing import Dict, List, Optional, Sequence, Tuple

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RECORD = os.path.join(ROOT, "docs", "data", "interrupt.tsv")
RECORD_PYTHON = os.path.join(ROOT, "docs", "data", "interrupt_python.tsv")
ONCE_HUNG_RECORD = os.path.join(ROOT, "docs", "data", "once_hung.tsv")

# name -> a call that runs for many seconds (the names are the table's rows);
# the arrays they use are made before the signal can come (CHILD).
CALLS: Dict[str, str] = {
    # The first simulate of the process (numpy's API loaded at import).
    "track, 200 substeps": (
        "cspr.track(robot, q, zeros, zeros, 0.0, None, substeps=200)"
    ),
    "simulate, dt = 2e-5 s": "cspr.simulate(robot, cspr.Scenario.paper(), dt=2e-5, substeps=10)",
    "simulate, elastic plant": "cspr.simulate(robot, cspr.Scenario.paper(), plant='elastic', dt=1e-5)",
    "forward_kinematics": "robot.forward_kinematics(alpha)",
    "simulate_batch": "cspr.simulate_batch(robot, [{'dt': 2e-5, 'substeps': 10}], threads=1, progress=False)",
    "plan, rule tension": (
        "cspr.Scenario.paper().repaired(robot)[0].plan("
        "robot, rule='tension', grid=1e-8, samples=100_000)"
    ),
    "workspace": "cspr.workspace(robot, np.linspace(0.1, 1.1, 150), np.linspace(0.1, 1.1, 150), [0.3, 0.5])",
    # Once held the GIL while the read blocked.
    "Robot.from_toml of a FIFO nobody writes": "cspr.Robot.from_toml(fifo)",
    "Scenario.from_toml of a FIFO nobody writes": "cspr.Scenario.from_toml(fifo)",
}

# name -> a call that once never returned; now it raises at once.
ONCE_HUNG: Dict[str, str] = {
    "ElasticPlant, yaw 1e300": "cspr.ElasticPlant(robot, [0.6, 0.6, 0.6, 1e300])",
    "ElasticPlant, payload 1e300": "cspr.ElasticPlant(robot, robot.home, payload=1e300)",
    "ElasticPlant, EA = 1e-300 N": "cspr.ElasticPlant(soft, soft.home)",
    "simulate, elastic plant, EA = 1e-300 N": "cspr.simulate(soft, cspr.Scenario.paper(), plant='elastic')",
    "simulate_batch, elastic plant, EA = 1e-300 N": (
        "cspr.simulate_batch(soft, [{'plant': 'elastic'}], progress=False)"
    ),
}

# The calls of the modules written in Python: name -> (set-up run before
# "ready", the call). MujocoPlant.step gives MuJoCo its steps in slices.
PYTHON_CALLS: Dict[str, Tuple[str, str]] = {
    "MujocoPlant.step, 10^8 steps": (
        "import cspr.mujoco; plant = cspr.mujoco.MujocoPlant(robot, [0.6, 0.6, 0.5, 0.0]); "
        "tau = robot.holding_torques(np.array([0.6, 0.6, 0.5, 0.0]))",
        "plant.step(tau, 10**8)",
    ),
}

#: The groups of calls of ``--group``: (name -> (set-up, call), the record file).
GROUPS = {
    "core": ({name: ("", call) for name, call in CALLS.items()}, RECORD),
    "python": (PYTHON_CALLS, RECORD_PYTHON),
}

CHILD = """
import cspr, numpy as np, time, sys
robot = cspr.Robot.paper()
n = 2_000_000
q = np.tile([0.6, 0.6, 0.6, 0.0], (n, 1))
alpha = robot.motor_angles(q * [0.5, 4 / 3, 2 / 3, 1] + [0, 0, 0, 0.2])
zeros = np.zeros((n, 4))
import os, tempfile
fifo = os.path.join(tempfile.mkdtemp(), "never_written.toml")
os.mkfifo(fifo)
{setup}
print("ready", flush=True)
try:
    {call}
    print("finished")
except KeyboardInterrupt as e:
    print("interrupted", type(e).__name__, repr(time.monotonic()))
except BaseException as e:
    print("wrong", type(e).__name__, e)
"""


def interrupt_after(call: str, delay: float, setup: str = "") -> Tuple[str, Optional[float]]:
    """Runs `call` in a child (after `setup`), sends SIGINT `delay` s after
    "ready", and returns the child's last line and the latency (s), or None
    if the child did not stop with KeyboardInterrupt."""
    script = textwrap.dedent(CHILD).format(call=call, setup=setup)
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    assert p.stdout is not None
    first = p.stdout.readline().strip()
    if first != "ready":
        out, err = p.communicate(timeout=60)
        return f"no ready: {first} {out} {err}", None
    time.sleep(delay)
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    try:
        out, err = p.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        return "did not stop within 120 s of SIGINT (killed)", None
    lines = out.strip().splitlines()
    last = lines[-1] if lines else f"(no output; exit {p.returncode}; {err.strip()})"
    if p.returncode != 0 or not last.startswith("interrupted KeyboardInterrupt"):
        return last, None
    return last, float(last.split()[-1]) - sent


def measure(repeats: int, delay: float, group: str = "core") -> List[Tuple[str, float, float]]:
    rows = []
    for name, (setup, call) in GROUPS[group][0].items():
        took = []
        for _ in range(repeats):
            last, t = interrupt_after(call, delay, setup)
            if t is None:
                raise SystemExit(f"{name}: did not stop with KeyboardInterrupt: {last}")
            took.append(t)
        rows.append((name, statistics.median(took), max(took)))
    return rows


RETURN_CHILD = """
import cspr, time
robot = cspr.Robot.paper()
d = robot.to_dict(); d["cables"] = {{"ea": 1e-300}}
soft = cspr.Robot.from_dict(d)
start = time.monotonic()
try:
    out = {call}
    failed = isinstance(out, dict) and "error" in out and out["error"][0]
    what = "the run's error in its row" if failed else "returned"
except Exception as e:
    what = type(e).__name__
print(what, repr(time.monotonic() - start), sep="\t")
"""


def time_to_return(repeats: int) -> List[Tuple[str, float, str]]:
    """Median time (s) each call of ONCE_HUNG takes to return, with what it
    raised; a call that runs past 60 s is reported as a hang."""
    rows = []
    for name, call in ONCE_HUNG.items():
        took, what = [], ""
        for _ in range(repeats):
            script = textwrap.dedent(RETURN_CHILD).format(call=call)
            try:
                p = subprocess.run([sys.executable, "-c", script], capture_output=True,
                                   text=True, timeout=60)
            except subprocess.TimeoutExpired:
                raise SystemExit(f"{name}: still hangs (no return within 60 s)")
            what, t = p.stdout.strip().split("\t")
            took.append(float(t))
        rows.append((name, statistics.median(took), what))
    return rows


def commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, text=True,
                              capture_output=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="signals per call")
    ap.add_argument("--delay", type=float, default=1.0, help="s from ready to the signal")
    ap.add_argument("--group", choices=sorted(GROUPS), default="core",
                    help="the calls of the bindings (core) or those written in Python (python)")
    ap.add_argument("--record", action="store_true",
                    help=f"append to {os.path.relpath(RECORD, ROOT)} (core) or "
                    f"{os.path.relpath(RECORD_PYTHON, ROOT)} (python)")
    args = ap.parse_args(argv)
    record = GROUPS[args.group][1]
    rows = measure(args.repeats, args.delay, args.group)
    returns = time_to_return(args.repeats) if args.group == "core" else []
    load = os.getloadavg()[0]
    print(f"load average {load:.1f}; latency from SIGINT to KeyboardInterrupt, {args.repeats} signals each")
    for name, med, worst in rows:
        print(f"{name:44s} median {med * 1e3:7.2f} ms   largest {worst * 1e3:7.2f} ms")
    if returns:
        print("calls that once hung: time to return")
    for name, med, what in returns:
        print(f"{name:44s} median {med * 1e3:7.2f} ms   {what}")
    if args.record:
        os.makedirs(os.path.dirname(record), exist_ok=True)
        new = not os.path.exists(record)
        when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M")
        with open(record, "a", encoding="utf-8") as f:
            if new:
                f.write("date\tcommit\tload\tcall\trepeats\tmedian_ms\tlargest_ms\n")
            for name, med, worst in rows:
                f.write(f"{when}\t{commit()}\t{load:.1f}\t{name}\t{args.repeats}\t"
                        f"{med * 1e3:.2f}\t{worst * 1e3:.2f}\n")
        if returns:
            new = not os.path.exists(ONCE_HUNG_RECORD)
            with open(ONCE_HUNG_RECORD, "a", encoding="utf-8") as f:
                if new:
                    f.write("date\tcommit\tload\tcall\trepeats\tmedian_ms\traises\n")
                for name, med, what in returns:
                    f.write(f"{when}\t{commit()}\t{load:.1f}\t{name}\t{args.repeats}\t"
                            f"{med * 1e3:.2f}\t{what}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
