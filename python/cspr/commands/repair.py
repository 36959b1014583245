"""``--repair`` of ``cspr plan`` and ``cspr simulate``, and the planner's
feasibility report with the duration of every rule."""

from __future__ import annotations

import argparse
from typing import Any, Callable, Dict

#: Static tension bound of ``--repair`` when no value is given, N.
DEFAULT_REPAIR_TENSION = 0.5


def add_repair_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--repair",
        nargs="?",
        const=DEFAULT_REPAIR_TENSION,
        default=None,
        type=float,
        metavar="T",
        help="move each waypoint that cannot be held at rest with static tensions >= T "
        f"(default {DEFAULT_REPAIR_TENSION} N) to the nearest feasible yaw, or raise it "
        "(Scenario.repaired), and print the changes",
    )


def repaired(args: argparse.Namespace, robot, scenario, say: Callable[[str], None]):
    """The scenario, repaired when ``--repair`` is given (the changes are
    printed); else the suggested repair is printed and the scenario kept."""
    bound = DEFAULT_REPAIR_TENSION if args.repair is None else args.repair
    fixed, changes = scenario.repaired(robot, tension_min=bound)
    if args.repair is None:
        if changes:
            say(f"Suggested repair (cspr ... --repair, static tensions >= {bound} N):")
            for c in changes:
                say("  " + c["text"])
            say("")
        return scenario
    say(f"Repaired waypoints (static tensions >= {bound} N):")
    for c in changes or [{"text": "none needed"}]:
        say("  " + c["text"])
    say("")
    return fixed


def feasibility_report(plan, robot, scenario, controller, options: Dict[str, Any]) -> str:
    """The plan's feasibility report with the duration of each rule per
    segment (taut verified with `controller`)."""
    kw = dict(scenario.planner)
    kw.update(options)
    return str(plan.feasibility(robot, rules=True, controller=controller, **kw))
