"""``cspr robot``: print a robot description as TOML (or JSON)."""

from __future__ import annotations

import argparse
from typing import TextIO

from .common import load_robot


def register(sub) -> None:
    p = sub.add_parser("robot", help="print a robot description as TOML")
    p.add_argument(
        "--robot", metavar="FILE", help="robot file, .toml or .json; default: the paper's robot"
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of TOML")
    p.set_defaults(run=run)


def run(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    robot = load_robot(args.robot)
    print(robot.to_json() if args.json else robot.to_toml(), file=stdout)
    return 0
