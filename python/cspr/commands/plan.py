"""``cspr plan``: plan a scenario, print its feasibility report and duration."""

from __future__ import annotations

import argparse
from typing import TextIO

from .common import add_model_options, add_planner_options, load_robot, load_scenario
from .common import planner_options
from .controller import add_controller_options, check_controller_options, controller
from .repair import add_repair_option, feasibility_report, repaired


def register(sub) -> None:
    p = sub.add_parser(
        "plan",
        help="plan a scenario and print its segments and feasibility report",
        description="Plans a scenario (default: the paper's Table 3) and prints its "
        "feasibility report and segment durations.",
    )
    add_model_options(p)
    add_repair_option(p)
    add_controller_options(p)
    add_planner_options(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    check_controller_options(args)
    robot = load_robot(args.robot)
    say = lambda *a: print(*a, file=stdout)  # noqa: E731
    scenario = repaired(args, robot, load_scenario(args.scenario), say)
    ctl = controller(args, robot, scenario)
    options = planner_options(args)
    plan = scenario.plan(robot, controller=ctl, **options)
    say(feasibility_report(plan, robot, scenario, ctl, options))
    say(f"\nTotal duration {plan.duration:.3f} s")
    return 0
