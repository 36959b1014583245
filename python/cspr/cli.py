"""The ``cspr`` command.

``cspr simulate`` runs a pick-and-place scenario in closed loop (the paper's
Table 3 by default), prints the plan's feasibility report and the tracking
summary, and writes the log and the plots of the paper's Figs 7-12 into an
output folder, with the 3D replay (replay.html). ``cspr plan`` prints the plan and its
feasibility only; ``cspr replay`` writes the replay of an existing output folder;
``cspr robot`` prints a robot description as TOML.

Exit codes: 0 success, 1 a cspr error (bad scenario file, infeasible plan,
refused output folder, ...), 2 bad command-line options, 130 interrupted
(Ctrl-C; the output folder is left consistent, see :mod:`cspr.outdir`).

``python -m cspr.cli`` is the same command. Each subcommand is a module of
:mod:`cspr.commands` with ``register(subparsers)``; :data:`COMMANDS` lists
them.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Optional, Sequence, TextIO

import cspr

from .commands.common import CliError, UsageError
from .outdir import MANIFEST, OutputDirError

__all__ = ["COMMANDS", "MANIFEST", "main"]

#: The subcommand modules of :mod:`cspr.commands`, in the order of ``cspr --help``.
COMMANDS = ("simulate", "plan", "robot", "replay", "workspace")


def parser() -> argparse.ArgumentParser:
    """The ``cspr`` argument parser, with every command of :data:`COMMANDS`."""
    p = argparse.ArgumentParser(
        prog="cspr",
        description="Cable-suspended parallel robots: pick-and-place simulation in closed loop.",
    )
    p.add_argument("--version", action="version", version=f"cspr {cspr.__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"cspr.commands.{name}").register(sub)
    return p


def main(argv: Optional[Sequence[str]] = None, stdout: TextIO = None, stderr: TextIO = None) -> int:
    """Runs the command with `argv` (default ``sys.argv[1:]``); returns the exit code."""
    stdout = sys.stdout if stdout is None else stdout
    stderr = sys.stderr if stderr is None else stderr
    try:
        try:
            args = parser().parse_args(argv)
        except SystemExit as e:  # --help, --version, or a usage error (code 2)
            return int(e.code or 0)
        try:
            return args.run(args, stdout, stderr)
        except UsageError as e:
            print(f"cspr {args.command}: error: {e}", file=stderr)
            return 2
        except (cspr.CsprError, CliError, OutputDirError, OSError) as e:
            print(f"cspr {args.command}: error: {e}", file=stderr)
            return 1
    except KeyboardInterrupt:
        print("cspr: interrupted", file=stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
