"""The ``cspr`` command.

``cspr simulate`` runs a pick-and-place scenario in closed loop (the paper's
Table 3 by default), prints the plan's feasibility report and the tracking
summary, and writes the log and the plots of the paper's Figs 7-12 into an
output folder. ``cspr plan`` prints the plan and its feasibility only;
``cspr robot`` prints a robot description as TOML.

Exit codes: 0 success, 1 a cspr error (bad scenario file, infeasible plan,
refused output folder, ...), 2 bad command-line options.

``python -m cspr.cli`` is the same command.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import sys
import time
from typing import Any, Dict, List, Mapping, Optional, Sequence, TextIO

import numpy as np

import cspr

#: Name of the file, in the output folder, that lists what cspr wrote there.
MANIFEST = ".cspr-manifest.json"


class CliError(Exception):
    """A failure to report with its message and exit code 1."""


class UsageError(Exception):
    """A bad option found after parsing; exit code 2."""


# ---------------------------------------------------------------- options


def _number(kind: type, ok, requirement: str):
    """An argparse type: `kind(text)` that is finite and satisfies `ok`."""

    def parse(text: str):
        try:
            v = kind(text)
        except ValueError:
            what = "an integer" if kind is int else "a number"
            raise argparse.ArgumentTypeError(f"not {what}: {text!r}") from None
        if not (math.isfinite(v) and ok(v)):
            raise argparse.ArgumentTypeError(f"must be {requirement}, got {text}")
        return v

    return parse


_positive_float = _number(float, lambda v: v > 0.0, "a finite number > 0")
_finite_float = _number(float, lambda v: True, "finite")
_negative_float = _number(float, lambda v: v < 0.0, "a finite number < 0 (m/s^2)")
_positive_int = _number(int, lambda v: v >= 1, ">= 1")


def _add_model_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--scenario",
        metavar="FILE",
        help="scenario TOML file (docs/trajectory.md); default: the paper's Table 3",
    )
    p.add_argument(
        "--robot",
        metavar="FILE",
        help="robot description, .toml or .json; default: the paper's robot (Table 2)",
    )


def _add_planner_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("planner (each defaults to the scenario's value)")
    g.add_argument("--time-law", choices=("cubic", "quintic"), help="time law s(t)")
    g.add_argument(
        "--rule",
        choices=("az", "tension"),
        help="duration rule: reference z'' >= az-min (paper) or planned tensions >= tension-min",
    )
    g.add_argument(
        "--az-min",
        type=_negative_float,
        metavar="A",
        help="bound of rule az, m/s^2 (default -0.8 g)",
    )
    g.add_argument(
        "--tension-min",
        type=_finite_float,
        metavar="T",
        help="bound of rule tension, N (default 0); with simulate also the slack threshold "
        "(a pair at or below max(T, 0) is slack)",
    )


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="cspr",
        description="Cable-suspended parallel robots: pick-and-place simulation in closed loop.",
    )
    parser.add_argument("--version", action="version", version=f"cspr {cspr.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    sim = sub.add_parser(
        "simulate",
        help="run a scenario in closed loop, print the summary, write the log and plots",
        description="Runs a pick-and-place scenario (default: the paper's Table 3) in closed "
        "loop with the feedforward + cascade PD controller at the control rate, prints the "
        "feasibility report and the tracking summary, and writes the log and the plots of "
        "the paper's Figs 7-12 into the output folder.",
    )
    _add_model_options(sim)
    sim.add_argument(
        "--out",
        default="out",
        metavar="DIR",
        help="output folder (default ./out); cspr lists what it writes there in "
        f"{MANIFEST} and refuses a folder holding other files",
    )
    sim.add_argument(
        "--force",
        action="store_true",
        help="write into DIR even if it holds files cspr did not write",
    )
    ctl = sim.add_argument_group("controller (default: gains of eq (26) at 260 rad/s, 72 deg)")
    ctl.add_argument("--kp", type=_positive_float, help="proportional gain, N m/rad (with --kd)")
    ctl.add_argument("--kd", type=_finite_float, help="derivative gain, N m s/rad (with --kp)")
    ctl.add_argument(
        "--crossover", type=_positive_float, metavar="W", help="w_c for eq (26), rad/s"
    )
    ctl.add_argument(
        "--phase-margin", type=_finite_float, metavar="DEG", help="phi_m for eq (26), degrees"
    )
    ctl.add_argument("--feedforward", choices=("paper", "full"), help="feedforward term")
    ctl.add_argument("--damping", choices=("measured", "error"), help="damping mode")
    ctl.add_argument("--mass", choices=("known", "nominal"), help="controller's mass model")
    _add_planner_options(sim)
    run = sim.add_argument_group("simulation")
    run.add_argument(
        "--dt", type=_positive_float, default=1e-3, help="control period, s (default 1e-3)"
    )
    run.add_argument(
        "--substeps",
        type=_positive_int,
        help="RK4 substeps per control period (default: the library's)",
    )
    run.add_argument(
        "--on-slack",
        choices=("flag", "stop"),
        default="flag",
        help="on a slack pair: record it and go on (flag), or stop the run",
    )
    run.add_argument(
        "--plant", choices=("cspr", "mujoco"), default="cspr", help="plant model (default cspr)"
    )
    outp = sim.add_argument_group("output")
    outp.add_argument("--no-plots", action="store_true", help="do not write the PNG plots")
    outp.add_argument(
        "--format", choices=("csv", "npz", "both"), default="both", help="log format (default both)"
    )
    outp.add_argument("--quiet", action="store_true", help="print nothing but errors")

    plan = sub.add_parser(
        "plan",
        help="plan a scenario and print its segments and feasibility report",
        description="Plans a scenario (default: the paper's Table 3) and prints its "
        "feasibility report and segment durations.",
    )
    _add_model_options(plan)
    _add_planner_options(plan)

    rob = sub.add_parser("robot", help="print a robot description as TOML")
    rob.add_argument(
        "--robot", metavar="FILE", help="robot file, .toml or .json; default: the paper's robot"
    )
    rob.add_argument("--json", action="store_true", help="print JSON instead of TOML")
    return parser


# ---------------------------------------------------------------- model


def _load_robot(path: Optional[str]):
    if path is None:
        return cspr.Robot.paper()
    if path.lower().endswith(".json"):
        return cspr.Robot.from_json(path)
    return cspr.Robot.from_toml(path)


def _load_scenario(path: Optional[str]):
    return cspr.Scenario.paper() if path is None else cspr.Scenario.from_toml(path)


def _planner_options(args: argparse.Namespace) -> Dict[str, Any]:
    opts = {
        "time_law": args.time_law,
        "rule": args.rule,
        "az_min": args.az_min,
        "tension_min": args.tension_min,
    }
    return {k: v for k, v in opts.items() if v is not None}


def _check_controller_options(args: argparse.Namespace) -> None:
    """Usage errors among the controller options."""
    if (args.kp is None) != (args.kd is None):
        raise UsageError("--kp and --kd go together")
    if args.kp is not None and (args.crossover is not None or args.phase_margin is not None):
        raise UsageError("give either --kp/--kd or --crossover/--phase-margin, not both")
    if args.phase_margin is not None and not 0.0 < args.phase_margin < 90.0:
        raise UsageError(f"--phase-margin must lie in (0, 90) degrees, got {args.phase_margin}")


def _controller(args: argparse.Namespace, robot, scenario):
    """The controller the options ask for, on top of the scenario's own
    controller options."""
    _check_controller_options(args)
    given = args.kp is not None
    tuned = args.crossover is not None or args.phase_margin is not None
    modes = {
        k: v
        for k, v in (
            ("feedforward", args.feedforward),
            ("damping", args.damping),
            ("mass", args.mass),
        )
        if v is not None
    }
    base = dict(getattr(scenario, "controller", None) or {})
    if given:
        base.update(kp=args.kp, kd=args.kd)
    if tuned:
        base.update(kp=None, kd=None)
        if args.crossover is not None:
            base["crossover"] = args.crossover
        if args.phase_margin is not None:
            base["phase_margin_deg"] = args.phase_margin
    for k in ("feedforward", "damping", "mass"):
        if k in base and base[k] is not None:
            modes.setdefault(k, base[k])
    if base.get("kp") is not None:
        return cspr.CascadePD(base["kp"], base["kd"], **modes)
    tune = {k: base[k] for k in ("crossover", "phase_margin_deg") if base.get(k) is not None}
    return cspr.CascadePD.tuned(robot, **tune, **modes)


# ---------------------------------------------------------------- output folder


def _digest(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class OutputDir:
    """An output folder that cspr writes into without overwriting anyone
    else's files: a manifest lists what cspr wrote (name and SHA-256), and
    a folder holding any other file, or a listed file changed since, is
    refused unless forced."""

    def __init__(self, path: str, force: bool = False):
        self.path = path
        self.written: Dict[str, str] = {}
        if os.path.exists(path) and not os.path.isdir(path):
            raise CliError(f"--out {path}: exists and is not a folder")
        known = self._read_manifest()
        if os.path.isdir(path) and not force:
            foreign = sorted(
                name
                for name in os.listdir(path)
                if name != MANIFEST
                and (
                    name not in known
                    or not os.path.isfile(os.path.join(path, name))
                    or _digest(os.path.join(path, name)) != known[name]
                )
            )
            if foreign:
                shown = ", ".join(foreign[:5]) + (", ..." if len(foreign) > 5 else "")
                raise CliError(
                    f"--out {path}: the folder holds files cspr did not write ({shown}); "
                    "choose another folder or pass --force to write into it anyway"
                )
        self.known = known

    def _read_manifest(self) -> Dict[str, str]:
        try:
            with open(os.path.join(self.path, MANIFEST), encoding="utf-8") as f:
                files = json.load(f).get("files", {})
            return {str(k): str(v) for k, v in files.items()}
        except (OSError, ValueError, AttributeError):
            return {}

    def file(self, name: str) -> str:
        """The path to write `name` to (the folder is made on first use)."""
        os.makedirs(self.path, exist_ok=True)
        return os.path.join(self.path, name)

    def record(self, path: str) -> None:
        """Records a written file in the manifest."""
        self.written[os.path.basename(path)] = _digest(path)
        self._write_manifest({**self.known, **self.written})

    def finish(self) -> List[str]:
        """Removes the files an earlier run wrote that this one did not
        (stale plots, say), if they are unchanged, and returns their names.
        Changed ones are left in place and dropped from the manifest."""
        removed = []
        for name, digest in self.known.items():
            path = os.path.join(self.path, name)
            if name in self.written or not os.path.isfile(path):
                continue
            if _digest(path) == digest:
                os.remove(path)
                removed.append(name)
        self.known = {}
        self._write_manifest(self.written)
        return removed

    def _write_manifest(self, files: Mapping[str, str]) -> None:
        tmp = self.file(MANIFEST + ".tmp")
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump({"written_by": f"cspr {cspr.__version__}", "files": dict(files)}, f, indent=1)
        os.replace(tmp, self.file(MANIFEST))


# ---------------------------------------------------------------- the run


#: Log columns: (name in the run mapping, column names, unit).
_POSE = ("x", "y", "z", "delta")
_PAIRS = ("1", "2", "3", "4")


def _columns(run: Mapping[str, np.ndarray]) -> List[tuple]:
    cols = [("t", ["t"], "s")]
    specs = [
        ("q", [f"{a}" for a in _POSE], ("m", "m", "m", "rad")),
        ("q_ref", [f"{a}_ref" for a in _POSE], ("m", "m", "m", "rad")),
        ("qd", [f"{a}d" for a in _POSE], ("m/s", "m/s", "m/s", "rad/s")),
        ("qdd_ref", [f"{a}dd_ref" for a in _POSE], ("m/s^2", "m/s^2", "m/s^2", "rad/s^2")),
        ("alpha", [f"alpha{i}" for i in _PAIRS], ("rad",) * 4),
        ("alpha_ref", [f"alpha{i}_ref" for i in _PAIRS], ("rad",) * 4),
        ("tau", [f"tau{i}" for i in _PAIRS], ("N m",) * 4),
        ("tau_ff", [f"tau{i}_ff" for i in _PAIRS], ("N m",) * 4),
        ("tau_fb", [f"tau{i}_fb" for i in _PAIRS], ("N m",) * 4),
        ("tension", [f"T{i}" for i in _PAIRS], ("N",) * 4),
    ]
    for key, names, units in specs:
        if key in run:
            cols.append((key, names, units))
    cols.append(("payload", ["payload"], "kg"))
    if "segment" in run:
        cols.append(("segment", ["segment"], "-"))
    return cols


def csv_header(run: Mapping[str, np.ndarray]) -> List[str]:
    """The CSV column names with units, e.g. ``t [s]``, ``x_ref [m]``, ``T1 [N]``."""
    out = []
    for _key, names, units in _columns(run):
        units = units if isinstance(units, tuple) else (units,)
        out += [f"{n} [{u}]" for n, u in zip(names, units)]
    return out


def csv_matrix(run: Mapping[str, np.ndarray]) -> np.ndarray:
    """The CSV rows: one per control step, columns as :func:`csv_header`."""
    parts = []
    for key, _names, _units in _columns(run):
        a = np.asarray(run[key], dtype=float)
        parts.append(a.reshape(len(a), -1))
    return np.hstack(parts)


def write_csv(path: str, run: Mapping[str, np.ndarray]) -> None:
    """Writes the log as CSV: a header row of names with units, then each
    value as the shortest decimal that reads back to the same float64."""
    with open(path, "w", encoding="utf-8", newline="") as f:
        f.write(",".join(csv_header(run)) + "\n")
        for row in csv_matrix(run).tolist():
            f.write(",".join(map(repr, row)) + "\n")


def write_npz(path: str, run: Mapping[str, np.ndarray]) -> None:
    """Writes the log as NPZ: one array per quantity and ``units``, a JSON
    object of each array's unit(s)."""
    units = {}
    for key, _names, u in _columns(run):
        units[key] = list(u) if isinstance(u, tuple) else u
    with open(path, "wb") as f:
        np.savez(f, **{k: np.asarray(run[k]) for k in units}, units=json.dumps(units))


def run_arrays(result, plan=None, dt: float = 1e-3) -> Dict[str, np.ndarray]:
    """The per-step arrays of a simulation result, plus the reference
    acceleration ``qdd_ref`` (from the result or, failing that, from
    ``plan.sample(dt)`` on the same control instants)."""
    run: Dict[str, np.ndarray] = {}
    for key in (
        "t",
        "q",
        "qd",
        "q_ref",
        "qd_ref",
        "qdd_ref",
        "alpha",
        "alpha_ref",
        "tau",
        "tau_ff",
        "tau_fb",
        "tension",
        "payload",
        "segment",
    ):
        v = getattr(result, key, None)
        if v is not None:
            run[key] = np.asarray(v)
    n = len(run["t"])
    if "qdd_ref" not in run and plan is not None:
        ref = plan.sample(dt)
        qdd = np.asarray(ref["qdd"], dtype=float)
        if len(qdd) < n:  # the run went on after the plan's end: held at rest
            qdd = np.vstack([qdd, np.zeros((n - len(qdd), 4))])
        run["qdd_ref"] = qdd[:n]
    return run


# ---------------------------------------------------------------- printing


def _fmt(v: Optional[float], scale: float = 1.0, spec: str = ".3f") -> str:
    return "-" if v is None else format(v * scale, spec)


def summary_table(summary: Mapping, names: Optional[Sequence[str]] = None) -> str:
    """The per-segment and overall summary as a text table."""
    head = (
        f"  {'segment':<14} {'T [s]':>7} {'|ex| mm':>8} {'|ey| mm':>8} {'|ez| mm':>8} "
        f"{'|ed| deg':>8} {'3D mm':>7} {'Tmin N':>8} {'Tmax N':>8} {'slack s':>8} "
        f"{'min z* m/s2':>11}"
    )
    lines = ["Tracking summary (errors Q - Q* at the control instants)", head]

    def row(label: str, s: Mapping) -> str:
        return (
            f"  {label:<14} {s['duration']:>7.3f} {_fmt(s['max_error_x'], 1e3):>8} "
            f"{_fmt(s['max_error_y'], 1e3):>8} {_fmt(s['max_error_z'], 1e3):>8} "
            f"{_fmt(s['max_error_delta'], 180 / math.pi):>8} {_fmt(s['max_error_3d'], 1e3):>7} "
            f"{_fmt(s['min_tension']):>8} {_fmt(s['max_tension']):>8} "
            f"{s['slack_time']:>8.3f} {_fmt(s['min_ref_accel_z']):>11}"
        )

    for k, s in enumerate(summary["segments"]):
        label = f"{k}: {names[k]} -> {names[k + 1]}" if names and len(names) > k + 1 else f"{k}"
        lines.append(row(label, s))
    lines.append(row("overall", summary["overall"]))
    slack = summary["overall"]["slack_intervals"]
    if slack:
        lines.append(
            f"Slack intervals (tension <= {summary.get('tension_min', 0.0):g} N): {len(slack)}, "
            f"{summary['overall']['slack_time']:.4f} s with a pair slack"
        )
        lines.append(f"  {'pair':>4} {'start [s]':>10} {'end [s]':>10} {'min T [N]':>10} segment")
        for iv in slack:
            lines.append(
                f"  {iv['pair'] + 1:>4} {iv['start']:>10.4f} {iv['end']:>10.4f} "
                f"{iv['min_tension']:>10.4f} {iv['segment']}"
            )
    else:
        lines.append("No slack: every pair tension stayed above the threshold.")
    stopped = summary.get("stopped")
    if stopped:
        lines.append(
            f"Stopped on slack at t = {stopped['time']:.4f} s: pair {stopped['pair'] + 1}, "
            f"T = {stopped['tension']:.4f} N, segment {stopped['segment']}"
        )
    return "\n".join(lines)


def waypoint_names(plan) -> Optional[List[str]]:
    """The plan's waypoint names, if the bindings give them."""
    names = getattr(plan, "names", None)
    if callable(names):
        names = names()
    return list(names) if names else None


def waypoints(plan) -> Optional[np.ndarray]:
    """The plan's waypoint poses (n, 4), if the bindings give them."""
    w = getattr(plan, "waypoints", None)
    if callable(w):
        w = w()
    return None if w is None else np.asarray(w, dtype=float)


#: A run shows its progress line once it has taken this long, s.
PROGRESS_AFTER = 0.5


class Progress:
    """A progress line on a terminal's stderr, shown once the run has taken
    `after` s (default :data:`PROGRESS_AFTER`)."""

    def __init__(self, stream: TextIO, label: str, after: Optional[float] = None):
        self.stream, self.label = stream, label
        self.after = PROGRESS_AFTER if after is None else after
        self.start = time.monotonic()
        self.shown = False
        self.enabled = bool(getattr(stream, "isatty", lambda: False)())

    def __call__(self, fraction: float) -> None:
        if not self.enabled or time.monotonic() - self.start < self.after:
            return
        self.shown = True
        self.stream.write(f"\r{self.label} {100.0 * fraction:5.1f} %")
        self.stream.flush()

    def done(self) -> None:
        if self.shown:
            self.stream.write("\r" + " " * (len(self.label) + 8) + "\r")
            self.stream.flush()


def _simulate(robot, plan, controller, args, progress):
    kwargs: Dict[str, Any] = dict(
        controller=controller, dt=args.dt, on_slack=args.on_slack, progress=progress
    )
    if args.substeps is not None:
        kwargs["substeps"] = args.substeps
    if args.tension_min is not None:
        kwargs["tension_min"] = max(args.tension_min, 0.0)
    if args.plant != "cspr":
        kwargs["plant"] = args.plant
    try:
        return cspr.simulate(robot, plan, **kwargs)
    except ImportError as e:
        raise CliError(str(e)) from None


# ---------------------------------------------------------------- commands


def cmd_simulate(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    say = (lambda *a: None) if args.quiet else (lambda *a: print(*a, file=stdout))
    _check_controller_options(args)
    robot = _load_robot(args.robot)
    scenario = _load_scenario(args.scenario)
    controller = _controller(args, robot, scenario)
    planner = _planner_options(args)
    out = OutputDir(args.out, args.force)

    plan = scenario.plan(robot, **planner)
    say(str(plan.feasibility(robot)))
    say("")
    progress = Progress(stderr, "simulating") if not args.quiet else None
    try:
        result = _simulate(robot, plan, controller, args, progress)
    finally:
        if progress is not None:
            progress.done()
    summary = result.summary()
    names = waypoint_names(plan)
    say(summary_table(summary, names))

    run = run_arrays(result, plan, args.dt)
    written = []
    if args.format in ("csv", "both"):
        path = out.file("log.csv")
        write_csv(path, run)
        out.record(path)
        written.append(path)
    if args.format in ("npz", "both"):
        path = out.file("log.npz")
        write_npz(path, run)
        out.record(path)
        written.append(path)
    path = out.file("summary.json")
    with open(path, "w", encoding="utf-8") as f:
        json.dump(summary, f, indent=1)
    out.record(path)
    written.append(path)
    if not args.no_plots:
        from . import plots

        for p in plots.save_figures(
            run,
            out.path,
            slack=summary["overall"]["slack_intervals"],
            waypoints=waypoints(plan),
        ):
            out.record(p)
            written.append(p)
    removed = out.finish()
    say("")
    say(
        f"Wrote {len(written)} files to {out.path}: "
        + ", ".join(os.path.basename(p) for p in written)
    )
    if removed:
        say("Removed what an earlier run wrote there: " + ", ".join(sorted(removed)))
    return 0


def cmd_plan(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    robot = _load_robot(args.robot)
    scenario = _load_scenario(args.scenario)
    plan = scenario.plan(robot, **_planner_options(args))
    print(str(plan.feasibility(robot)), file=stdout)
    print(f"\nTotal duration {plan.duration:.3f} s", file=stdout)
    return 0


def cmd_robot(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    robot = _load_robot(args.robot)
    print(robot.to_json() if args.json else robot.to_toml(), file=stdout)
    return 0


COMMANDS = {"simulate": cmd_simulate, "plan": cmd_plan, "robot": cmd_robot}


def main(argv: Optional[Sequence[str]] = None, stdout: TextIO = None, stderr: TextIO = None) -> int:
    """Runs the command with `argv` (default ``sys.argv[1:]``); returns the exit code."""
    stdout = sys.stdout if stdout is None else stdout
    stderr = sys.stderr if stderr is None else stderr
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help, --version, or a usage error (code 2)
        return int(e.code or 0)
    try:
        return COMMANDS[args.command](args, stdout, stderr)
    except UsageError as e:
        print(f"cspr {args.command}: error: {e}", file=stderr)
        return 2
    except (cspr.CsprError, CliError, OSError) as e:
        print(f"cspr {args.command}: error: {e}", file=stderr)
        return 1
    except KeyboardInterrupt:
        print("cspr: interrupted", file=stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
