#!/usr/bin/env python3
"""Regenerates the tables of docs/robustness.md from their sources.

    python scripts/robustness_table.py            # rewrite the generated blocks
    python scripts/robustness_table.py --check    # exit 1 if the page is not up to date

The bounds come from crates/cspr-core/src/limits.rs (and the interrupt
interval from crates/cspr-core/src/interrupt.rs, the MuJoCo time steps from
python/cspr/mujoco.py), read as source text; the fuzzing record from
fuzz/runs.tsv, one line per measured run of a target (written by
``scripts/fuzz.sh --record``); the Ctrl-C latencies from
docs/data/interrupt.tsv and docs/data/once_hung.tsv (written by
``scripts/interrupt_latency.py --record``) and, for the calls written in
Python, docs/data/interrupt_python.tsv (``scripts/interrupt_latency.py
--group python --record``). Only the blocks between
``<!-- generated:NAME -->`` and ``<!-- /generated:NAME -->`` are rewritten.
"""

from __future__ import annotations

import argparse
import ast
import csv
import os
import re
import sys
from typing import Dict, List, Sequence

import docblocks

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOC = os.path.join(ROOT, "docs", "robustness.md")
LIMITS = os.path.join(ROOT, "crates", "cspr-core", "src", "limits.rs")
INTERRUPT = os.path.join(ROOT, "crates", "cspr-core", "src", "interrupt.rs")
MUJOCO = os.path.join(ROOT, "python", "cspr", "mujoco.py")
RUNS = os.path.join(ROOT, "fuzz", "runs.tsv")
LATENCY = os.path.join(ROOT, "docs", "data", "interrupt.tsv")
ONCE_HUNG = os.path.join(ROOT, "docs", "data", "once_hung.tsv")
LATENCY_PYTHON = os.path.join(ROOT, "docs", "data", "interrupt_python.tsv")


def rust_constants(path: str) -> Dict[str, float]:
    """`pub const NAME: T = EXPR;` of a Rust file, EXPR evaluated (integer
    literals with `_`, shifts, floats)."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    out = {}
    for name, expr in re.findall(r"pub const (\w+): \w+ = ([^;]+);", text):
        out[name] = eval(compile(ast.parse(expr.replace("_", ""), mode="eval"), path, "eval"), {})
    return out


def mujoco_range() -> tuple:
    with open(MUJOCO, encoding="utf-8") as f:
        m = re.search(r"^TIMESTEP_RANGE = (\(.*\))$", f.read(), re.M)
    if not m:
        raise SystemExit("python/cspr/mujoco.py has no TIMESTEP_RANGE")
    return ast.literal_eval(m.group(1))


def sci(x: float) -> str:
    return f"{x:g}".replace("e-0", "e-").replace("e+0", "e+")


def size(n: float) -> str:
    for unit, k in (("GiB", 1 << 30), ("MiB", 1 << 20)):
        if n >= k and n % k == 0:
            return f"{int(n // k)} {unit}"
    return f"{int(n)}"


def count(n: float) -> str:
    n = int(n)
    if n >= 1 << 20 and (n & (n - 1)) == 0:
        return f"2^{n.bit_length() - 1} ({n:,})".replace(",", " ")
    return f"{n:,}".replace(",", " ")


def table(head: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def bounds() -> str:
    c = rust_constants(LIMITS)
    every = rust_constants(INTERRUPT)["EVERY"]
    lo, hi = mujoco_range()
    rows = [
        ["`dt` (with the reference duration) of `simulate`, `track`, `simulate_batch`, "
         "`cspr simulate --dt`", f"at most {count(c['MAX_STEPS'])} control steps "
         "(`MAX_STEPS`), counted in floating point before any cast",
         "`TooLarge` (InvalidInputError, `field='dt'`)"],
        ["the log of one run", f"at most {size(c['MAX_LOG_BYTES'])} (`MAX_LOG_BYTES`), "
         "38 floats and an index a row (10 floats more on the elastic plant: roll, pitch and "
         "the eight cable tensions), checked before it is reserved",
         "`TooLarge` (InvalidInputError, `field='dt'`)"],
        ["the logs of `simulate_batch(logs=True)`", f"{size(c['MAX_LOG_BYTES'])} shared: "
         "each of n logged runs may use 1/n", "`TooLarge` as that run's error"],
        ["`substeps`", f"1 to {count(c['MAX_SUBSTEPS'])} (`MAX_SUBSTEPS`)",
         "`TooLarge` / `InvalidArgument` (InvalidInputError)"],
        ["`threads` of `simulate_batch`", f"1 to {count(c['MAX_THREADS'])} (`MAX_THREADS`)",
         "`TooLarge` (InvalidInputError)"],
        ["`max_iter` of `forward_kinematics`", f"1 to {count(c['MAX_FK_ITERATIONS'])} "
         "(`MAX_FK_ITERATIONS`)", "`TooLarge` / `InvalidArgument` (InvalidInputError)"],
        ["robot and scenario files read from disk", f"at most {size(c['MAX_FILE_BYTES'])} "
         "(`MAX_FILE_BYTES`), read no further", "`TooLarge` (InvalidInputError, `field='path'`)"],
        ["cables and winches of a `CableRobot` (a file or an import)", f"at most "
         f"{count(c['MAX_CABLES'])} each (`MAX_CABLES`), counted before the robot is built",
         "`TooLarge` (InvalidInputError, `field='cables'`)"],
        ["cable lengths of a `CableRobot` where the directions are used (wrench matrix, its "
         "rate, forward kinematics)", "at least 1e-6 m (`MIN_CABLE_LENGTH`); not overflowing",
         "`CableTooShort` (SingularError) / `InvalidArgument` naming `pose` (InvalidInputError)"],
        ["text of `Robot.from_toml_str`, `Robot.from_json_str`, `Robot.from_dict`, "
         "`Scenario.from_toml_str` and of an unpickled `Scenario`",
         f"at most {size(c['MAX_FILE_BYTES'])} (`MAX_FILE_BYTES`, as a file), refused before "
         "it is copied or parsed", "`TooLarge` (InvalidInputError, `field='text'`)"],
        ["`track(segment=...)`", "integers (a list or an integer array; no floats or bools), "
         "N of them (checked from the shape), each >= 0, non-decreasing, < N",
         "TypeError / `InvalidArgument` naming `segment` or `segment[k]` (InvalidInputError)"],
        ["array arguments and results (copies of the rows, the result arrays)",
         "reserved with `try_reserve` or allocated by numpy before they are filled; results "
         "are written straight into the numpy arrays", "MemoryError naming the argument "
         "(never an abort)"],
        ["axes `x`, `y`, `z` of `workspace`", "at most 10^6 values each (the point limit), "
         "from the shape before they are copied", "`TooLarge` (InvalidInputError, `field='x'`...)"],
        ["`search` of `yaw_range` and `workspace`", "at most one period, 2 pi rad "
         "(`statics::workspace::MAX_YAW_SEARCH`); scanned in cells of at most pi/1024 rad; yaws where "
         "the structure matrix is singular count as infeasible",
         "`InvalidArgument` (InvalidInputError, `field='search'`)"],
        ["`cables.ea` of a robot", f"at most {sci(c['MAX_CABLE_EA'])} N (`MAX_CABLE_EA`; a "
         "10 mm steel wire rope is about 1.6e7 N)",
         "`InvalidArgument` (InvalidInputError, `field='cables.ea'`)"],
        ["the elastic equilibrium (`elastic_equilibrium`, `natural_frequencies`, "
         "`ElasticPlant`, elastic runs)", "finite, every cable attachment inside the frame box, "
         "the cable forces resolved to 1e-3 of the weight (`MAX_FORCE_ROUNDING`); Newton, the "
         "rotation extraction and the eigensolver have iteration caps",
         "`InvalidArgument` naming `payload` (when there is an equilibrium without it), "
         "`cables.ea` (when there is one with the default cables), else `q` / `q0` "
         "(InvalidInputError)"],
        ["`ElasticPlant` states (`set_state`, `set_payload`)", "a finite energy",
         "`InvalidArgument` naming `state` or `payload` (InvalidInputError)"],
        ["height of a waypoint raised by `Scenario.repaired`", "below the frame's top and "
         "below the plane where the cables turn horizontal (static pair tensions at most 10 "
         "times the weight, `REPAIR_MAX_TENSION_RATIO`)",
         "`InvalidArgument` (InvalidInputError, `field='tension_min'`)"],
        ["a plant object passed as `plant=`", "its `timestep` (or `model.opt.timestep`) "
         "equal to `dt / substeps` within a relative 1e-9",
         "`InvalidArgument` (InvalidInputError, `field='plant.timestep'`)"],
        ["one `ElasticPlant` used by two threads", "one call at a time (a lock)",
         "BusyError (CsprError, RuntimeError)"],
        ["structure matrix A(q) in inverse dynamics and holding torques",
         f"reciprocal condition number (1-norm) at least {sci(c['MIN_RCOND'])} (`MIN_RCOND`): "
         "every cable horizontal is below", "`IllConditioned` (SingularError)"],
        ["cable lengths where the cable directions are used (structure matrix, its rate, "
         "drum rates, energy, forward dynamics, tensions, inverse dynamics)",
         f"at least {sci(c['MIN_CABLE_LENGTH'])} m (`MIN_CABLE_LENGTH`)",
         "`ZeroLengthCable` (SingularError)"],
        ["pose `q` of every `Robot` method", "inside the frame box [0, W] x [0, L] x [0, H]",
         "`OutsideFrame` (InvalidInputError, `field='q'`, `row` in a batch)"],
        ["the plant during a run", "inside the frame box at every control instant",
         "`LeftFrame` with the time and the pose (CsprError)"],
        ["results of forward and inverse dynamics, tensions, an RK4 step",
         "finite when the inputs are", "`NonFiniteResult` (InvalidInputError)"],
        ["gains of `tune_cascade_pd`", "normal floating-point numbers (no overflow to inf, "
         "no underflow to 0)", "`InvalidArgument` naming `crossover` (InvalidInputError)"],
        ["`MujocoPlant(timestep=...)`", f"{sci(lo)} s to {sci(hi)} s (`TIMESTEP_RANGE`)",
         "ValueError naming `timestep`"],
        ["numbers (poses, payloads, options, `threads`, the run key `payloads`)",
         "int or float, numpy integer or float dtypes; no str, bytes, bool, complex, datetime, "
         "object or masked arrays; an int beyond the float range (or 64 bits for counts) is a "
         "value error", "TypeError naming the argument; InvalidInputError naming it for a "
         "huge int"],
        ["Ctrl-C during `simulate`, `track` (rigid and elastic plants), FK and batches of "
         "rows, each run of `simulate_batch`, `ElasticPlant.step`, the planner, the "
         "workspace map and the waypoint repair", f"checked every {count(every)} steps or "
         "units of work (`interrupt::EVERY`), and once per candidate duration of the planner",
         "KeyboardInterrupt"],
        ["Ctrl-C while a robot or scenario file is read (a FIFO included) or a document "
         "parsed", "the read or the parse runs on a thread of its own, without the GIL; the "
         "caller asks for signals every 5 ms", "KeyboardInterrupt (the abandoned read ends "
         "when its file does)"],
        ["a Rust panic (a bug)", "caught at the boundary of the bindings",
         "InternalError (CsprError): \"internal error, please report\""],
    ]
    return table(["input", "bound", "error"], rows)


PYTHON = os.path.join(ROOT, "python", "cspr")


def python_constants(path: str) -> Dict[str, object]:
    """The module-level constants `NAME = EXPR` of a Python file whose EXPR
    is made of literals and earlier such names, read as source text."""
    with open(path, encoding="utf-8") as f:
        tree = ast.parse(f.read(), path)
    out: Dict[str, object] = {}
    for node in tree.body:
        target = node.target if isinstance(node, ast.AnnAssign) else (
            node.targets[0] if isinstance(node, ast.Assign) and len(node.targets) == 1 else None)
        if not isinstance(target, ast.Name) or node.value is None:
            continue
        try:
            out[target.id] = eval(compile(ast.Expression(node.value), path, "eval"),
                                  {"__builtins__": {}}, dict(out))
        except Exception:  # not a constant expression (a call, a class): not a bound
            continue
    return out


def python_bounds() -> str:
    """The bounds of the modules written in Python, from their source."""
    def const(module: str, name: str):
        values = python_constants(os.path.join(PYTHON, *module.split("/")) + ".py")
        if name not in values:
            raise SystemExit(f"python/cspr/{module}.py has no constant {name}")
        return values[name]

    torque = const("mujoco", "MAX_TORQUE")
    rows = [
        ["drum torques `tau` of `MujocoPlant.step`, `tensions`, `cable_tensions`, "
         "`pair_tensions` and the controller output of `run`",
         f"\\|tau\\| < {sci(torque)} N m (`MAX_TORQUE`, MuJoCo's `mjMAXVAL`: MuJoCo zeroes a "
         "larger control)", "InvalidInputError naming `tau`"],
        ["`MujocoPlant.reset(q0, qd0)`", f"every MuJoCo velocity it gives below "
         f"{sci(const('mujoco', 'MJ_MAXVAL'))} (`MJ_MAXVAL`); the plant unchanged when refused",
         "InvalidInputError naming `qd0`"],
        ["MuJoCo's warnings BADQPOS, BADQVEL, BADQACC, BADCTRL during a step or a read-out",
         "none", "`MujocoUnstableError` (CsprError, RuntimeError)"],
        ["Ctrl-C during `MujocoPlant.step(tau, n)`", f"acted on between slices of about "
         f"{const('mujoco', 'STEP_SLICE') * 1e3:g} ms of wall time (`STEP_SLICE`)",
         "KeyboardInterrupt"],
        ["frames of a replay (`cspr.replay`, `cspr replay`, the replay of `cspr simulate`)",
         f"at most {const('replay_frames', 'MAX_FRAMES')} (`MAX_FRAMES`): the frame rate is "
         "lowered for a longer run, with a note", "a note, not an error"],
        ["`fps` of a replay", f"(0, {const('replay_frames', 'MAX_FPS'):g}] frames per second "
         "(`MAX_FPS`)", "InvalidInputError naming `fps`"],
        ["points of one curve of a replay (paths, tension panel)",
         f"at most {const('replay', 'MAX_POINTS'):,} (`MAX_POINTS`; the panel keeps each "
         "bucket's extremes)".replace(",", " "), "-"],
        ["slack intervals drawn in a replay", f"at most {const('replay', 'MAX_SLACK_SHAPES')} "
         "per pair (`MAX_SLACK_SHAPES`): closer ones are drawn as one", "-"],
        ["grid points per axis of a workspace map (`cspr workspace --n`)",
         f"at least {const('workspace_plot', 'MIN_GRID')} (`MIN_GRID`)",
         "InvalidInputError / one error line"],
    ]
    return table(["input", "bound", "error"], rows)


def fuzz_runs() -> str:
    if not os.path.exists(RUNS):
        return "No run recorded yet."
    with open(RUNS, encoding="utf-8", newline="") as f:
        runs = list(csv.DictReader(f, delimiter="\t"))
    totals: Dict[str, List[float]] = {}
    for r in runs:
        t = totals.setdefault(r["target"], [0.0, 0.0, 0.0, 0.0])
        t[0] += float(r["seconds"])
        t[1] += 0.0 if r["executions"] == "-" else float(r["executions"])
        t[2] += 1
        # Seconds without a crash since the last crash (fixed since).
        t[3] = t[3] + float(r["seconds"]) if r["result"] == "no crash" else 0.0
    rows = [[f"`{r['target']}`", r["commit"], r["seconds"],
             "-" if r["executions"] == "-" else f"{int(r['executions']):,}".replace(",", " "),
             r["result"]] for r in runs]
    summary = table(
        ["target", "runs", "seconds in all", "inputs in all", "seconds without a crash since the last one"],
        [[f"`{k}`", f"{int(v[2])}", f"{v[0]:.0f}", f"{int(v[1]):,}".replace(",", " "), f"{v[3]:.0f}"]
         for k, v in sorted(totals.items())],
    )
    return summary + "\n\nEach run:\n\n" + table(["target", "commit", "seconds", "inputs", "result"], rows)


def latency(path: str = LATENCY) -> str:
    if not os.path.exists(path):
        return "No measurement recorded yet."
    with open(path, encoding="utf-8", newline="") as f:
        rows = list(csv.DictReader(f, delimiter="\t"))
    last = max(r["date"] for r in rows)
    rows = [r for r in rows if r["date"] == last]
    head = (f"Measured {last} UTC at commit {rows[0]['commit']}, load average "
            f"{rows[0]['load']} on this machine, {rows[0]['repeats']} signals per call:\n\n")
    return head + table(
        ["call", "median latency", "largest latency"],
        [[r["call"], f"{float(r['median_ms']):.1f} ms", f"{float(r['largest_ms']):.1f} ms"]
         for r in rows],
    )


def once_hung() -> str:
    if not os.path.exists(ONCE_HUNG):
        return "No measurement recorded yet."
    with open(ONCE_HUNG, encoding="utf-8", newline="") as f:
        rows = list(csv.DictReader(f, delimiter="\t"))
    last = max(r["date"] for r in rows)
    rows = [r for r in rows if r["date"] == last]
    head = (f"Measured {last} UTC at commit {rows[0]['commit']}, load average "
            f"{rows[0]['load']} on this machine, median of {rows[0]['repeats']} runs "
            f"(in a fresh process each):\n\n")
    return head + table(
        ["call (once never returned)", "time to return", "raises"],
        [[r["call"], f"{float(r['median_ms']):.1f} ms", r["raises"]] for r in rows],
    )


def build(args: argparse.Namespace) -> Dict[str, str]:
    return {"bounds": bounds(), "fuzz": fuzz_runs(), "interrupt": latency(),
            "python_bounds": python_bounds(), "interrupt_python": latency(LATENCY_PYTHON),
            "once_hung": once_hung()}


if __name__ == "__main__":
    sys.exit(docblocks.main("docs/robustness.md", build, __doc__))
