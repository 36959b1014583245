"""``cspr replay``: the 3D replay (an HTML file) of an existing output
folder or NPZ log."""

from __future__ import annotations

import argparse
import json
import os
from typing import TextIO

import cspr

from .. import logfile
from ..outdir import MANIFEST, OutputDir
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
    p.add_argument("--fps", type=positive_float, default=30.0, help="frames per second of run time")
    p.add_argument(
        "--robot",
        metavar="FILE",
        help="robot file, .toml or .json (default: the robot stored in the log, else the paper's)",
    )
    p.add_argument("--force", action="store_true", help="replace an existing file")
    p.set_defaults(run=run)


def run(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    from ..replay import PLOTLY_HINT, have_plotly, html, replay

    if not have_plotly():
        raise CliError(PLOTLY_HINT)
    src = args.source
    log_path = os.path.join(src, "log.npz") if os.path.isdir(src) else src
    folder = os.path.dirname(os.path.abspath(log_path))
    if not os.path.isfile(log_path):
        hint = " (cspr simulate writes it with --format npz or both)" if os.path.isdir(src) else ""
        raise CliError(f"{log_path}: no such file{hint}")
    try:
        log = logfile.read_npz(log_path)
    except (OSError, ValueError) as e:
        raise CliError(f"{log_path}: not an NPZ log of cspr simulate ({e})") from None
    missing = [k for k in ("t", "q", "tension") if k not in log]
    if missing:
        raise CliError(f"{log_path}: not a log of cspr simulate (no {', '.join(missing)})")
    if args.robot is not None:
        robot = load_robot(args.robot)
    elif "robot" in log:
        robot = cspr.Robot.from_json_str(str(log["robot"]))
    else:
        robot = cspr.Robot.paper()
    summary = None
    summary_path = os.path.join(folder, "summary.json")
    if os.path.isfile(summary_path):
        with open(summary_path, encoding="utf-8") as f:
            summary = json.load(f)
    plan = None
    if "waypoints" in log and "waypoint_names" in log:
        plan = ([str(n) for n in log["waypoint_names"]], log["waypoints"])
    run_log = {k: v for k, v in log.items() if k not in logfile.EXTRAS}
    if args.out is None and os.path.isfile(os.path.join(folder, MANIFEST)):
        out = OutputDir(folder, args.force)
        with out.open(REPLAY, "w") as f:
            f.write(html(robot, run_log, args.fps, plan=plan, summary=summary))
        dest = os.path.join(folder, REPLAY)
    else:
        dest = args.out or os.path.join(folder, REPLAY)
        if os.path.lexists(dest) and not args.force:
            raise CliError(f"{dest} exists; pass --force to replace it")
        replay(robot, run_log, dest, args.fps, plan=plan, summary=summary, overwrite=True)
    size = os.path.getsize(dest)
    print(f"Wrote {dest} ({size / 1e6:.1f} MB, {len(log['t'])} log rows)", file=stdout)
    return 0
