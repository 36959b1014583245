"""``cspr simulate``: run a scenario in closed loop, print the feasibility
report and the tracking summary, write the log, the summary and the plots
into an output folder (:mod:`cspr.outdir`).

Options that pass straight on to ``cspr.simulate`` are lines of
:data:`SIMULATION`: one more line there adds one more option.
"""

from __future__ import annotations

import argparse
import json
from typing import Any, Dict, List, TextIO

import cspr

from .. import logfile
from ..outdir import MANIFEST, OutputDir
from . import elastic as _elastic
from . import progress as _progress
from .common import (
    CliError,
    add_model_options,
    add_options,
    add_planner_options,
    choices,
    keywords,
    load_robot,
    load_scenario,
    option,
    planner_options,
    non_negative_float,
    positive_float,
    positive_int,
)
from .controller import add_controller_options, check_controller_options, controller
from .repair import add_repair_option, feasibility_report, repaired
from .summary import report, waypoint_names, waypoints

#: File name of the 3D replay in the output folder.
REPLAY = "replay.html"

#: Options passed on to ``cspr.simulate`` as keywords.
SIMULATION = (
    option(
        "--dt", "dt", type=positive_float, default=1e-3, help="control period, s (default 1e-3)"
    ),
    option(
        "--substeps",
        "substeps",
        type=positive_int,
        help="RK4 substeps per control period (default: the library's)",
    ),
    option(
        "--on-slack",
        "on_slack",
        choices=choices("simulation", "on_slack"),
        default="flag",
        help="on a slack pair: record it and go on (flag), or stop the run",
    ),
    option(
        "--slack-threshold",
        "slack_threshold",
        type=non_negative_float,
        metavar="T",
        help="a pair at or below T N is slack (default 0)",
    ),
    option(
        "--plant",
        "plant",
        choices=("cspr", "mujoco", "elastic"),
        default="cspr",
        help="plant model: cspr (rigid cables, the default), mujoco, or elastic (6-DOF, "
        "elastic tension-only cables; prints the slack intervals of each cable, the largest "
        "tilt and the lowest natural frequency met, and adds the roll/pitch, cable-tension "
        "and spectrum figures)",
    ),
)


def register(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="run a scenario in closed loop, print the summary, write the log and plots",
        description="Runs a pick-and-place scenario (default: the paper's Table 3) in closed "
        "loop with the feedforward + cascade PD controller at the control rate, prints the "
        "feasibility report and the tracking summary, and writes the log and the plots of "
        "the paper's Figs 7-12 into the output folder.",
    )
    add_model_options(p)
    p.add_argument(
        "--out",
        default="out",
        metavar="DIR",
        help="output folder (default ./out); cspr lists what it writes there in "
        f"{MANIFEST} and refuses a folder holding other files",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="write into DIR even if it holds files cspr did not write (those with an "
        "output's name are replaced, the others left alone)",
    )
    add_repair_option(p)
    add_controller_options(p)
    add_planner_options(p)
    add_options(p.add_argument_group("simulation"), SIMULATION)
    outp = p.add_argument_group("output")
    outp.add_argument("--no-plots", action="store_true", help="do not write the PNG plots")
    outp.add_argument(
        "--no-replay",
        action="store_true",
        help="do not write replay.html, the 3D replay (needs plotly: pip install 'cspr[viz]')",
    )
    outp.add_argument(
        "--format", choices=("csv", "npz", "both"), default="both", help="log format (default both)"
    )
    outp.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(run=run)


def simulation_options(args: argparse.Namespace) -> Dict[str, Any]:
    """The keywords of ``cspr.simulate`` the options give (controller and
    progress apart)."""
    return keywords(args, SIMULATION)


def write_outputs(
    out: OutputDir, args: argparse.Namespace, robot, run_log, summary, plan, note
) -> List[str]:
    """Writes the log, the summary, the plots and the replay; returns the
    names written. `note(text)` tells what was not written and why."""
    names = []
    if args.format in ("csv", "both"):
        with out.open("log.csv", "w") as f:
            logfile.write_csv(f, run_log)
        names.append("log.csv")
    if args.format in ("npz", "both"):
        wp = waypoints(plan)
        extra = {
            "robot": robot.to_json(),
            "waypoints": wp,
            "waypoint_names": waypoint_names(plan) if wp is not None else None,
        }
        with out.open("log.npz") as f:
            logfile.write_npz(f, run_log, extra)
        names.append("log.npz")
    with out.open("summary.json", "w") as f:
        json.dump(summary, f, indent=1)
    names.append("summary.json")
    if not args.no_plots:
        from .. import plots

        def save(name, fig, **kw):
            with out.open(name) as f:
                fig.savefig(f, format="png", **kw)
            names.append(name)

        plots.save_figures(
            run_log,
            save,
            slack=summary["overall"]["slack_intervals"],
            waypoints=waypoints(plan),
        )
        if "roll_pitch" in run_log and "cable_tension" in run_log:
            from .. import plots_elastic

            start = run_log["q_ref"][0]
            frequencies = robot.natural_frequencies(start, payload=float(run_log["payload"][0]))
            plots_elastic.save_figures(run_log, save, frequencies=frequencies)
    if not args.no_replay:
        from ..replay import PLOTLY_HINT, frame_note, have_plotly, html

        if have_plotly():
            text = html(robot, run_log, plan=plan, summary=summary)
            with out.open(REPLAY, "w") as f:
                f.write(text)
            names.append(REPLAY)
            if frame_note(run_log):
                note(f"Note: {frame_note(run_log)}")
        else:
            note(f"No {REPLAY}: {PLOTLY_HINT}")
    return names


def run(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    say = (lambda *a: None) if args.quiet else (lambda *a: print(*a, file=stdout))
    check_controller_options(args)
    robot = load_robot(args.robot)
    scenario = repaired(args, robot, load_scenario(args.scenario), say)
    ctl = controller(args, robot, scenario)
    out = OutputDir(args.out, args.force)

    options = planner_options(args)
    plan = scenario.plan(robot, controller=ctl, **options)
    if not args.quiet:  # the rule table plans every segment again: only when printed
        say(feasibility_report(plan, robot, scenario, ctl, options))
        say("")
    progress = _progress.Progress(stderr, "simulating") if not args.quiet else None
    try:
        result = cspr.simulate(
            robot, plan, controller=ctl, progress=progress, **simulation_options(args)
        )
    except ImportError as e:
        raise CliError(str(e)) from None
    finally:
        if progress is not None:
            progress.done()
    summary = result.summary()
    say(report(result, waypoint_names(plan)))
    if result.roll_pitch is not None:
        say(_elastic.report(robot, result))

    run_log = logfile.run_arrays(result, plan, args.dt)
    written = write_outputs(out, args, robot, run_log, summary, plan, say)
    removed = out.finish()
    say("")
    say(f"Wrote {len(written)} files to {out.path}: " + ", ".join(written))
    if removed:
        say("Removed what an earlier run wrote there: " + ", ".join(sorted(removed)))
    return 0
