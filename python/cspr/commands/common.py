"""What the commands share: errors, option types and tables, and loading a
robot and a scenario."""

from __future__ import annotations

import argparse
import math
from typing import Any, Dict, NamedTuple, Optional, Sequence

import cspr


class CliError(Exception):
    """A failure to report with its message and exit code 1."""


class UsageError(Exception):
    """A bad option found after parsing; exit code 2."""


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


positive_float = _number(float, lambda v: v > 0.0, "a finite number > 0")
finite_float = _number(float, lambda v: True, "finite")
negative_float = _number(float, lambda v: v < 0.0, "a finite number < 0 (m/s^2)")
non_negative_float = _number(float, lambda v: v >= 0.0, "a finite number >= 0")
positive_int = _number(int, lambda v: v >= 1, ">= 1")


class Option(NamedTuple):
    """A command-line option that passes its value on as a keyword argument.

    `flag` is the option (``--substeps``), `keyword` the keyword it reaches
    (``substeps``), `argparse` the keywords of ``add_argument``. A value left
    at None (not given, no default) is not passed on."""

    flag: str
    keyword: str
    argparse: Dict[str, Any]


def option(flag: str, keyword: str, **argparse_kwargs: Any) -> Option:
    """``Option(flag, keyword, argparse_kwargs)``, the dest being `keyword`."""
    return Option(flag, keyword, dict(argparse_kwargs, dest=keyword))


def add_options(group, options: Sequence[Option]) -> None:
    """Adds each of `options` to the parser or argument group `group`."""
    for o in options:
        group.add_argument(o.flag, **o.argparse)


def keywords(args: argparse.Namespace, options: Sequence[Option]) -> Dict[str, Any]:
    """{keyword: value} of those `options` whose value is not None."""
    out = {o.keyword: getattr(args, o.keyword) for o in options}
    return {k: v for k, v in out.items() if v is not None}


def add_model_options(p: argparse.ArgumentParser) -> None:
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


def choices(group: str, name: str) -> Sequence[str]:
    """The choices of option `name` of `group` ("planner", "controller",
    "simulation"), from the core's schema."""
    return tuple(cspr.option_schema()[group][name]["choices"])


#: Options of the planner (keywords of ``Scenario.plan``).
PLANNER = (
    option("--time-law", "time_law", choices=choices("planner", "time_law"), help="time law s(t)"),
    option(
        "--rule",
        "rule",
        choices=choices("planner", "rule"),
        help="duration rule: reference z'' >= az-min (paper), planned tensions >= tension-min, "
        "time-optimal under the tension bounds (optimal), or the shortest plan whose "
        "closed-loop tensions stay above tension-min (taut, docs/planning.md), or "
        "time-optimal under the 8 cable tensions of the rigid level motion (level)",
    ),
    option(
        "--az-min",
        "az_min",
        type=negative_float,
        metavar="A",
        help="bound of rule az, m/s^2 (default -0.8 g)",
    ),
    option(
        "--tension-min",
        "tension_min",
        type=finite_float,
        metavar="T",
        help="lower tension bound of rules tension, optimal and taut, N (default 0)",
    ),
    option(
        "--tension-max",
        "tension_max",
        type=positive_float,
        metavar="T",
        help="upper tension bound of rules optimal and taut, N (default 20)",
    ),
    option(
        "--torque-max",
        "torque_max",
        type=positive_float,
        metavar="TAU",
        help="drum torque bound of rules optimal and taut, N m (default none)",
    ),
)


def add_planner_options(p: argparse.ArgumentParser) -> None:
    add_options(p.add_argument_group("planner (each defaults to the scenario's value)"), PLANNER)


def planner_options(args: argparse.Namespace) -> Dict[str, Any]:
    """The keywords of ``Scenario.plan`` the options give."""
    return keywords(args, PLANNER)


def _named(path: str, load):
    """`load(path)`, its CsprError's message starting with `path` (a
    CliError) where the message does not name the file already."""
    try:
        return load(path)
    except cspr.CsprError as e:
        if path in str(e):
            raise
        raise CliError(f"{path}: {e}") from None


def load_robot(path: Optional[str]):
    if path is None:
        return cspr.Robot.paper()
    if path.lower().endswith(".json"):
        return _named(path, cspr.Robot.from_json)
    return _named(path, cspr.Robot.from_toml)


def load_scenario(path: Optional[str]):
    return cspr.Scenario.paper() if path is None else _named(path, cspr.Scenario.from_toml)
