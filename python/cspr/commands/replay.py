"""``cspr replay``: the 3D replay (an HTML file) of an existing output
folder or NPZ log."""

from __future__ import annotations

import argparse
import os
from typing import TextIO

import cspr

from .. import logfile
from ..outdir import MANIFEST, OutputDir
from ..replay_frames import DEFAULT_FPS, MAX_FPS, MAX_FRAMES
from .common import CliError, load_robot, positive_float
from .simulate import REPLAY


def register(sub) -> None:
    p = sub.add_parser(
        "replay",
        help="write the 3D replay (HTML) of an output folder or NPZ log",
        description="Writes the interactive 3D replay of a run that cspr simulate wrote: "
        "one self-contained HTML file (plotly.js embedded; opens offline). SOURCE is the "
        "output folder (it needs log.npz: --format npz or both) or the log.npz itself; "
        "summary.json beside it gives the slack intervals. Needs plotly: "
        "pip install 'cspr[viz]'.",
    )
    p.add_argument("source", metavar="SOURCE", help="output folder of cspr simulate, or a log.npz")
    p.add_argument(
        "--out",
        metavar="FILE",
        help=f"HTML file to write (default: {REPLAY} beside the log, through the folder's "
        f"{MANIFEST} when it has one)",
    )
    p.add_argument(
        "--fps",
        type=positive_float,
        default=DEFAULT_FPS,
        help=f"frames per second of run time (default {DEFAULT_FPS:g}, at most {MAX_FPS:g}; "
        f"a run longer than {MAX_FRAMES} frames is shown at a lower rate, with a note)",
    )
    p.add_argument(
        "--robot",
        metavar="FILE",
        help="robot file, .toml or .json (default: the robot stored in the log, else the paper's)",
    )
    p.add_argument("--force", action="store_true", help="replace an existing file")
    p.set_defaults(run=run)


def run(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    from ..replay import PLOTLY_HINT, frame_note, have_plotly, html, replay

    if not have_plotly():
        raise CliError(PLOTLY_HINT)
    src = args.source
    log_path = os.path.join(src, "log.npz") if os.path.isdir(src) else src
    folder = os.path.dirname(os.path.abspath(log_path))
    if not os.path.isfile(log_path):
        hint = " (cspr simulate writes it with --format npz or both)" if os.path.isdir(src) else ""
        raise CliError(f"{log_path}: no such file{hint}")
    log = logfile.read_npz(log_path)
    if args.robot is not None:
        robot = load_robot(args.robot)
    elif "robot" in log:
        try:
            robot = cspr.Robot.from_json_str(str(log["robot"]))
        except cspr.CsprError as e:
            raise CliError(f"{log_path}: the robot stored in the log: {e}") from None
    else:
        robot = cspr.Robot.paper()
    summary = None
    summary_path = os.path.join(folder, "summary.json")
    if os.path.isfile(summary_path):
        summary = logfile.read_summary(summary_path)
    plan = None
    if "waypoints" in log and "waypoint_names" in log:
        plan = (log["waypoint_names"], log["waypoints"])
    run_log = {k: v for k, v in log.items() if k not in logfile.EXTRAS}
    if args.out is None and os.path.isfile(os.path.join(folder, MANIFEST)):
        out = OutputDir(folder, args.force)
        text = html(robot, run_log, args.fps, plan=plan, summary=summary)
        with out.open(REPLAY, "w") as f:
            f.write(text)
        dest = os.path.join(folder, REPLAY)
        note = frame_note(run_log, args.fps)
    else:
        dest = args.out or os.path.join(folder, REPLAY)
        if os.path.lexists(dest) and not args.force:
            raise CliError(f"{dest} exists; pass --force to replace it")
        note = replay(robot, run_log, dest, args.fps, plan=plan, summary=summary, overwrite=True)
    if note:
        print(f"Note: {note}", file=stdout)
    size = os.path.getsize(dest)
    print(f"Wrote {dest} ({size / 1e6:.1f} MB, {len(log['t'])} log rows)", file=stdout)
    return 0
