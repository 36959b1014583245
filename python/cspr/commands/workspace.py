"""``cspr workspace``: heat maps of the static workspace (yaw-range width
on x-y slices) and, beside them, the level region (every one of the 8
cables taut with the drum-given split at yaw 0, docs/workspace.md), with a
scenario's waypoints marked and checked."""

from __future__ import annotations

import argparse
import math
from typing import TextIO

import numpy as np

import cspr

from ..outdir import OutputDir
from ..workspace_plot import MIN_GRID, level_map, workspace_map
from .common import CliError, finite_float, load_robot, load_scenario, positive_int


def map_name(z: float) -> str:
    """File name of the map at height `z` (m): three decimals where they
    give `z` exactly (``workspace_z0.250.png``), else the shortest decimal
    that reads back to `z` (``workspace_z0.2504.png``), so that two heights
    never share a name.

    >>> map_name(0.25), map_name(0.2504)
    ('workspace_z0.250.png', 'workspace_z0.2504.png')
    """
    z = float(z) + 0.0  # -0.0 is 0.0
    text = f"{z:.3f}"
    return f"workspace_z{text if float(text) == z else repr(z)}.png"


def register(sub) -> None:
    p = sub.add_parser(
        "workspace",
        help="heat maps of the yaw range where every static tension is within bounds",
        description="Evaluates the static workspace of the robot (cspr.workspace) on x-y "
        "slices at the given heights and writes one heat map of the feasible yaw-range "
        "width per slice and, beside it, the level region (where the drum-given split "
        "of the 8 cable tensions at yaw 0 keeps every cable >= the tension floor) with "
        "the best split's and the pair model's, with the scenario's waypoints marked; "
        "prints each waypoint's yaw ranges and level margin.",
    )
    p.add_argument("--robot", metavar="FILE", help="robot .toml or .json (default: the paper's)")
    p.add_argument(
        "--scenario",
        metavar="FILE",
        help="scenario whose waypoints are marked and checked (default: the paper's Table 3)",
    )
    p.add_argument(
        "--z", type=finite_float, nargs="+", default=[0.25], help="slice heights, m (default 0.25)"
    )
    p.add_argument("--payload", type=finite_float, default=0.0, help="payload held, kg")
    p.add_argument(
        "--tension-min", type=finite_float, default=0.0, help="lowest static tension, N"
    )
    p.add_argument(
        "--tension-max", type=float, default=math.inf, help="highest static tension, N"
    )
    p.add_argument(
        "--n", type=positive_int, default=41, help=f"grid points per axis, at least {MIN_GRID}"
    )
    p.add_argument("--out", default="out_workspace", metavar="DIR", help="output folder")
    p.add_argument("--force", action="store_true", help="as in cspr simulate")
    p.set_defaults(run=run)


def run(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    if args.n < MIN_GRID:
        raise CliError(f"--n: a map needs at least {MIN_GRID} grid points per axis, got {args.n}")
    names = [map_name(z) for z in args.z]
    twice = sorted({z for z, name in zip(args.z, names) if names.count(name) > 1})
    if twice:
        raise CliError(f"--z: height {twice[0]} m given more than once")
    robot = load_robot(args.robot)
    scenario = load_scenario(args.scenario)
    out = OutputDir(args.out, args.force)
    bounds = dict(
        payload=args.payload, tension_min=args.tension_min, tension_max=args.tension_max
    )
    wp = np.asarray(scenario.waypoints)
    labels = scenario.names
    print(
        f"Waypoints: feasible yaw ranges, deg (payload {args.payload} kg, "
        f"tensions in [{args.tension_min}, {args.tension_max}] N)",
        file=stdout,
    )
    ranges = robot.yaw_range(wp[:, :3], **bounds)
    level = np.atleast_1d(robot.level_margin(wp, payload=args.payload))
    for label, q, r, m in zip(labels, wp, ranges, level):
        inside = any(lo <= q[3] <= hi for lo, hi in r)
        text = ", ".join(f"[{math.degrees(lo):.2f}, {math.degrees(hi):.2f}]" for lo, hi in r)
        print(
            f"  {label:<4} delta {math.degrees(q[3]):6.2f}: {text or 'none'}"
            f"{'' if inside else '  NOT FEASIBLE'}; weakest cable held level {m:.3f} N"
            f"{'  SLACK CABLE' if m < args.tension_min or m <= 0 else ''}",
            file=stdout,
        )

    width, height = robot.frame_width, robot.frame_length
    margin = 0.02
    x = np.linspace(margin, width - margin, args.n)
    y = np.linspace(margin, height - margin, args.n)
    written = []
    for z, name in zip(args.z, names):
        w = cspr.workspace(robot, x, y, z, **bounds, level=True)
        title = f"z = {z} m, payload {args.payload} kg"
        for fname, fig in (
            (name, workspace_map(w, wp, labels, title=title)),
            ("level_" + name[len("workspace_"):],
             level_map(w, args.tension_min, wp, labels, title=title)),
        ):
            with out.open(fname) as f:
                fig.savefig(f, format="png", dpi=110)
            written.append(fname)
        print(
            f"z = {z} m: feasible fraction {w['feasible_fraction']:.3f} (some yaw, pairs); "
            f"at yaw 0 pairs {np.mean(w['feasible_at_zero']):.3f}, level "
            f"{w['level_fraction']:.3f}, best split {w['capacity_fraction']:.3f}",
            file=stdout,
        )
    out.finish()
    print(f"Wrote {', '.join(written)} to {out.path}", file=stdout)
    return 0
