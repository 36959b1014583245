"""``cspr robot``: print a robot description as TOML (or JSON); ``cspr robot
show FILE``: a summary of any cable robot; ``cspr robot import FILE
[CABLES_FILE] --out robot.toml``: a CASPR or WireX model as a cspr file."""

from __future__ import annotations

import argparse
import pathlib
import re
from typing import Optional, TextIO

import numpy as np

import cspr

from .common import CliError, load_robot

#: The root elements that tell the formats apart.
_XML_ROOTS = {"models": "wirex", "bodies_system": "caspr-bodies", "cables": "caspr-cables"}


def register(sub) -> None:
    p = sub.add_parser(
        "robot",
        help="print a robot description as TOML; show or import any cable robot",
        description="Without an action: print the paper robot's (or --robot FILE's) "
        "description as TOML or JSON. `show FILE`: a summary of any cable robot "
        "(cspr TOML/JSON, CASPR XML or WireX .wcrfx). `import FILE [CABLES_FILE] --out "
        "robot.toml`: a CASPR or WireX model as a cspr file.",
    )
    p.add_argument(
        "--robot", metavar="FILE", help="robot file, .toml or .json; default: the paper's robot"
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of TOML")
    p.set_defaults(run=run)
    actions = p.add_subparsers(dest="action", metavar="ACTION")
    show = actions.add_parser("show", help="summary of a cable robot file")
    _files(show)
    show.set_defaults(run=run_show)
    imp = actions.add_parser("import", help="convert a CASPR or WireX model to a cspr file")
    _files(imp)
    imp.add_argument("--out", required=True, metavar="FILE", help="cspr file to write (.toml or .json)")
    imp.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    imp.set_defaults(run=run_import)


def _files(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="FILE", help="cspr .toml/.json, CASPR *_bodies.xml or WireX .wcrfx")
    p.add_argument(
        "cables_file",
        metavar="CABLES_FILE",
        nargs="?",
        help="CASPR *_cables.xml (default: FILE with _bodies replaced by _cables)",
    )
    p.add_argument("--cable-set", metavar="NAME", help="CASPR cable set (default: the file's default)")


def run(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    robot = load_robot(args.robot)
    print(robot.to_json() if args.json else robot.to_toml(), file=stdout)
    return 0


def _format(path: pathlib.Path) -> str:
    """The format of `path`, by content: an XML root element, or cspr text."""
    try:
        head = path.read_text(encoding="utf-8", errors="replace")[:4096]
    except OSError as e:
        raise CliError(f"{path}: {e.strerror or e}") from None
    for m in re.finditer(r"<([A-Za-z_][\w.-]*)", head):
        return _XML_ROOTS.get(m.group(1), f"XML <{m.group(1)}>")
    return "json" if path.suffix == ".json" else "toml"


def load_cable_robot(
    file: str, cables_file: Optional[str] = None, cable_set: Optional[str] = None
) -> cspr.CableRobot:
    """Any cable robot file: cspr TOML/JSON (either form: a CableRobot or
    today's 8-cable robot), CASPR bodies + cables XML (in either order), or
    WireX .wcrfx."""
    path = pathlib.Path(file)
    kind = _format(path)
    if kind == "wirex":
        return cspr.CableRobot.from_wirex(path)
    if kind in ("caspr-bodies", "caspr-cables"):
        if cables_file is None:
            stem, other = ("_bodies", "_cables") if kind == "caspr-bodies" else ("_cables", "_bodies")
            if stem not in path.name:
                raise CliError(f"{path}: give the CASPR {other[1:]} file as CABLES_FILE")
            cables_file = str(path.with_name(path.name.replace(stem, other)))
        pair = [path, pathlib.Path(cables_file)]
        if kind == "caspr-cables":
            pair.reverse()
        return cspr.CableRobot.from_caspr(pair[0], pair[1], cable_set=cable_set)
    if kind.startswith("XML"):
        raise CliError(f"{path}: {kind} is neither a CASPR nor a WireX model")
    try:
        return cspr.CableRobot.from_file(path)
    except cspr.ParseError as e:
        # Today's 8-cable robot format.
        try:
            return cspr.CableRobot.from_robot(load_robot(str(path)))
        except (cspr.ParseError, CliError):
            raise e from None


def run_show(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    r = load_cable_robot(args.file, args.cables_file, args.cable_set)
    lengths = r.home_lengths
    with np.printoptions(precision=6, suppress=True):
        lines = [
            f"name:        {r.name or '-'}",
            f"kind:        {r.kind}",
            f"DOF:         {r.dof}",
            f"cables:      {r.cable_count}",
            f"winches:     {r.winch_count}",
            f"redundancy:  {r.redundancy}",
            f"mass:        {r.mass:g} kg",
            f"gravity:     {r.gravity:g} m/s^2",
            f"home:        {np.array2string(r.home, separator=', ')}",
            f"home lengths (m): {np.array2string(lengths, separator=', ')}",
            f"force limits (N): {np.array2string(np.stack([r.f_min, r.f_max], 1), separator=', ')}",
        ]
    if r.redundancy < 0:
        lines.append(f"note: {r.cable_count} cables cannot hold {r.dof} DOF in every direction")
    print("\n".join(lines), file=stdout)
    return 0


def run_import(args: argparse.Namespace, stdout: TextIO, stderr: TextIO) -> int:
    out = pathlib.Path(args.out)
    if out.suffix not in (".toml", ".json"):
        raise CliError(f"--out {out}: the file name must end in .toml or .json")
    r = load_cable_robot(args.file, args.cables_file, args.cable_set)
    text = r.to_json() if out.suffix == ".json" else r.to_toml()
    try:
        with open(out, "w" if args.force else "x", encoding="utf-8") as f:
            f.write(text)
    except FileExistsError:
        raise CliError(f"--out {out} exists; pass --force to overwrite it") from None
    except OSError as e:
        raise CliError(f"--out {out}: {e.strerror or e}") from None
    print(
        f"wrote {out}: {r.kind}, {r.dof} DOF, {r.cable_count} cables, {r.winch_count} winches",
        file=stdout,
    )
    return 0
