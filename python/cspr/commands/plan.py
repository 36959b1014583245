"""``cspr plan``: plan a scenario, print its feasibility report and duration."""

from __future__ import annotations

import argparse
from typing import TextIO

from .common import add_model_options, add_planner_options, load_robot, load_scenario
from .common import planner_options


def register(sub) -> None:
    p = sub.add_parser(
        "plan",
        help="plan a scenario and print its segments and feasibility report",
        description="Plans a scenario (default: the paper's Table 3) and prints its "
        "feasibility report and segment durations.",
    )
    add_model_options(p)
    add_planner_options(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    robot = load_robot(args.robot)
    plan = load_scenario(args.scenario).plan(robot, **planner_options(args))
    print(str(plan.feasibility(robot)), file=stdout)
    print(f"\nTotal duration {plan.duration:.3f} s", file=stdout)
    return 0
