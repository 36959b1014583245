"""Regenerates the generated blocks of docs/workspace.md: the level truth of
the paper's robot (the drum-given split of the eight cable tensions against
the elastic equilibrium, Table 3's waypoints at rest, the level region, the
best split's and the pair model's on the square [0.1, 1.1]^2 m, the level
repair) and its maps.

    python scripts/workspace_page.py          # rewrite the blocks and the maps
    python scripts/workspace_page.py --check  # fail if the page is out of date

Every figure on the page comes from here. The maps (docs/img/level_*.png)
are written only without --check.
"""

from __future__ import annotations

import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import docblocks  # noqa: E402

import cspr  # noqa: E402

#: The check of the split against the elastic equilibrium: pose, payload kg.
CHECK_POSE, CHECK_PAYLOAD = np.array([0.45, 0.7, 0.3, 0.0]), 0.15
#: Axial stiffnesses EA of the check, N.
CHECK_EA = (1e4, 1e5, 1e6)
#: The maps: payload kg, cable floor N, square side values m, heights m.
MAP_PAYLOAD, MAP_FLOOR, SQUARE, HEIGHTS = 0.25, 0.5, (0.1, 1.1), (0.25, 0.6)
#: Grid points per axis of the fractions (41: the default of `cspr workspace`).
GRIDS = (41, 101)
#: Floors of the level repair, N.
REPAIR_FLOORS = (0.2, 0.5)


def robot_with(robot, ea: float):
    p = json.loads(robot.to_json())
    p["cables"] = {"ea": ea, "ca": 0.0}
    return cspr.Robot.from_json_str(json.dumps(p))


def check_block(robot) -> str:
    rows = [
        "| EA [N] | weakest cable, split [N] | weakest cable, elastic [N] "
        "| largest gap [N] | gap ratio to the previous EA |",
        "|---|---|---|---|---|",
    ]
    prev = None
    for ea in CHECK_EA:
        r = robot_with(robot, ea)
        split = r.level_split(CHECK_POSE, payload=CHECK_PAYLOAD)
        eq = r.elastic_equilibrium(CHECK_POSE, payload=CHECK_PAYLOAD)
        gap = float(np.abs(split - eq.tensions).max())
        ratio = "" if prev is None else f"{prev / gap:.2f}"
        rows.append(f"| {ea:.0e} | {split.min():.4f} | {eq.tensions.min():.4f} "
                    f"| {gap:.2e} | {ratio} |")
        prev = gap
    return "\n".join(rows)


def waypoint_rows(robot):
    scen = cspr.Scenario.paper()
    wp, names = np.asarray(scen.waypoints), scen.names
    plan = scen.plan(robot)
    loads = [s.payload for s in plan.segments]
    out = []
    for i in range(len(names) - 1):  # the last waypoint is Q0 again
        payloads = sorted({loads[i - 1] if i > 0 else 0.0, loads[i]})
        margin = min(robot.level_margin(wp[i], payload=p) for p in payloads)
        capacity = min(robot.level_capacity(wp[i], payload=p) for p in payloads)
        pair = min(float((robot.holding_torques(wp[i], payload=p) / robot.drum_radius).min())
                   for p in payloads)
        tilt = max(float(np.degrees(np.abs(
            robot.elastic_equilibrium(wp[i], payload=p).roll_pitch).max())) for p in payloads)
        out.append((names[i], wp[i], payloads, pair, margin, capacity, tilt))
    return out


def waypoints_block(robot) -> str:
    rows = [
        "| waypoint | x, y, z [m], delta [deg] | payloads held [kg] | weakest pair [N] "
        "| weakest cable, drum split [N] | best split [N] | elastic tilt [deg] |",
        "|---|---|---|---|---|---|---|",
    ]
    rs = waypoint_rows(robot)
    for name, q, payloads, pair, margin, capacity, tilt in rs:
        loads = ", ".join(f"{p:g}" for p in payloads)
        mark = "" if margin > 0 else " (slack)"
        rows.append(
            f"| {name} | {q[0]:.2f}, {q[1]:.2f}, {q[2]:.2f}, {math.degrees(q[3]):.0f} "
            f"| {loads} | {pair:.3f} | {margin:.3f}{mark} | {capacity:.3f} | {tilt:.2f} |"
        )
    slack = [r[0] for r in rs if r[4] <= 0]
    spare = [r[0] for r in rs if r[4] >= MAP_FLOOR]
    fail = [r[0] for r in rs if r[5] <= 0]
    rows.append("")
    rows.append(
        f"{len(slack)} of the {len(rs)} waypoints have a slack cable at rest "
        f"({', '.join(slack)}; the worst {min(r[4] for r in rs):.2f} N); "
        f"{', '.join(r[0] for r in rs if r[4] > 0)} keep all 8 taut, "
        f"{', '.join(spare)} with {MAP_FLOOR} N to spare. Even the best split fails "
        f"(a cable <= 0 N) at {len(fail)}: {', '.join(fail)}."
    )
    return "\n".join(rows)


def fractions_block(robot, write: bool) -> str:
    rows = [
        "| grid | z [m] | pair model, yaw 0 | level (drum split) | best split (LP) |",
        "|---|---|---|---|---|",
    ]
    scen = cspr.Scenario.paper()
    wp = np.asarray(scen.waypoints)
    for n in GRIDS:
        x = np.linspace(*SQUARE, n)
        for z in HEIGHTS:
            w = cspr.workspace(robot, x, x, z, payload=MAP_PAYLOAD, tension_min=MAP_FLOOR,
                               search=(-1e-9, 1e-9), level=True)
            rows.append(
                f"| {n} x {n} | {z} | {np.mean(w['feasible_at_zero']) * 100:.1f} % "
                f"| {w['level_fraction'] * 100:.1f} % | {w['capacity_fraction'] * 100:.1f} % |"
            )
            if write and n == GRIDS[-1]:
                from cspr.workspace_plot import level_map

                fig = level_map(w, MAP_FLOOR, wp, scen.names,
                                title=f"z = {z} m, payload {MAP_PAYLOAD} kg, yaw 0")
                fig.savefig(os.path.join(docblocks.ROOT, "docs", "img", f"level_z{z:.2f}.png"),
                            dpi=100)
    return "\n".join(rows)


def repair_block(robot) -> str:
    out = []
    for floor in REPAIR_FLOORS:
        rows = [f"`scenario.repaired(robot, tension_min={floor}, level=True)`:", "",
                "| waypoint | field | old | new |", "|---|---|---|---|"]
        _, changes = cspr.Scenario.paper().repaired(robot, tension_min=floor, level=True)
        for c in changes:
            conv, unit = (math.degrees, "deg") if c["field"] == "delta" else ((lambda v: v), "m")
            rows.append(f"| {c['name']} | {c['field']} | {conv(c['old']):.3f} {unit} "
                        f"| {conv(c['new']):.3f} {unit} |")
        out.append("\n".join(rows))
    return "\n\n".join(out)


def build(args) -> dict:
    robot = cspr.Robot.paper()
    return {
        "check": check_block(robot),
        "waypoints": waypoints_block(robot),
        "fractions": fractions_block(robot, write=not args.check),
        "repair": repair_block(robot),
    }


if __name__ == "__main__":
    sys.exit(docblocks.main("docs/workspace.md", build, __doc__))
