"""Regenerates the generated blocks of docs/planning.md: the waypoint
repair of the paper's scenario, the comparison of the duration rules in
closed loop, rule taut's per-segment choices, the workspace maps and the
comparison with toppra.

    python scripts/planning_page.py          # rewrite the blocks and the maps
    python scripts/planning_page.py --check  # fail if the page is out of date

Every figure on the page comes from here. The maps (docs/img/planning_*.png)
are written only without --check; the toppra timings depend on the machine
and are not checked.
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import docblocks  # noqa: E402

import cspr  # noqa: E402

#: Static tension bound of the repair, N.
REPAIR_TENSION = 0.5
#: The maps: (slice height m, payload kg, static tension bound N).
MAPS = ((0.25, 0.25, REPAIR_TENSION), (0.35, 0.25, REPAIR_TENSION))


def repair_block(robot) -> str:
    _, changes = cspr.Scenario.paper().repaired(robot, tension_min=REPAIR_TENSION)
    rows = ["| waypoint | field | old | new | why |", "|---|---|---|---|---|"]
    for c in changes:
        conv = math.degrees if c["field"] == "delta" else (lambda v: v)
        unit = "deg" if c["field"] == "delta" else "m"
        rows.append(
            f"| {c['name']} | {c['field']} | {conv(c['old']):.3f} {unit} | "
            f"{conv(c['new']):.3f} {unit} | {c['reason']} |"
        )
    return "\n".join(rows)


def rules_block(robot):
    scen, _ = cspr.Scenario.paper().repaired(robot, tension_min=REPAIR_TENSION)
    ctl = cspr.CascadePD.tuned(robot, damping="error")
    cases = [
        ("a_z (paper)", dict(rule="az")),
        ("tension, 0 N", dict(rule="tension", tension_min=0.0)),
        ("optimal, 0.5 N floor", dict(rule="optimal", tension_min=0.5)),
        ("optimal, 0 N floor", dict(rule="optimal", tension_min=0.0)),
        ("taut, 0 N", dict(rule="taut", tension_min=0.0)),
    ]
    rows = [
        "| rule | cycle time [s] | closed-loop min tension [N] | slack intervals "
        "| max tracking error [mm] |",
        "|---|---|---|---|---|",
    ]
    taut_plan = None
    for label, kw in cases:
        plan = scen.plan(robot, controller=ctl, **kw)
        s = cspr.simulate(robot, plan, controller=ctl).summary()["overall"]
        rows.append(
            f"| {label} | {plan.duration:.3f} | {s['min_tension']:.3f} | "
            f"{len(s['slack_intervals'])} | {s['max_error_3d'] * 1e3:.3f} |"
        )
        if kw["rule"] == "taut":
            taut_plan = plan
    return "\n".join(rows), taut_plan


def taut_block(plan) -> str:
    rows = [
        "| # | move | optimal [s] | taut [s] | floor cap [N] | window [ms] "
        "| closed-loop min alone [N] |",
        "|---|---|---|---|---|---|---|",
    ]
    names = plan.names
    for k, seg in enumerate(plan.segments):
        t = seg.taut
        rows.append(
            f"| {k} | {names[k]} -> {names[k + 1]} | {t['optimal_duration']:.3f} | "
            f"{seg.duration:.3f} | {t['floor_cap']:.2f} | {t['window'] * 1e3:.0f} | "
            f"{t['closed_loop_min']:.3f} |"
        )
    rows.append("")
    rows.append(
        f"Whole plan, verified in closed loop: {plan.duration:.3f} s, lowest pair tension "
        f"{plan.verified_min_tension:.4f} N."
    )
    return "\n".join(rows)


def maps_block(robot, write: bool) -> str:
    scen = cspr.Scenario.paper()
    wp = np.asarray(scen.waypoints)
    x = np.linspace(0.02, robot.frame_width - 0.02, 57)
    y = np.linspace(0.02, robot.frame_length - 0.02, 57)
    lines = []
    for z, payload, tmin in MAPS:
        w = cspr.workspace(robot, x, y, z, payload=payload, tension_min=tmin)
        name = f"planning_workspace_z{z:.2f}.png"
        if write:
            from cspr.workspace_plot import workspace_map

            fig = workspace_map(
                w, wp, scen.names,
                title=f"z = {z} m, {payload} kg, T >= {tmin} N",
            )
            fig.savefig(os.path.join(docblocks.ROOT, "docs", "img", name), dpi=100)
        lines.append(
            f"- z = {z} m, payload {payload} kg, static tensions >= {tmin} N: some yaw in "
            f"[-45, 45] deg is feasible at {w['feasible_fraction'] * 100:.1f} % of the "
            f"{x.size} x {y.size} grid, yaw 0 at "
            f"{np.mean(w['feasible_at_zero']) * 100:.1f} %.\n\n"
            f"  ![yaw-range width at z = {z} m](img/{name})"
        )
    return "\n".join(lines)


def toppra_block() -> str:
    try:
        import toppra  # noqa: F401
    except ImportError:
        return "toppra is not installed here (`pip install toppra`): no comparison run."
    import toppra_check

    rows = [
        "| intervals | cspr [s] | toppra [s] | relative gap | cspr plan | toppra plan |",
        "|---|---|---|---|---|---|",
    ]
    for n in (200, 500):
        r = toppra_check.compare(n)
        rows.append(
            f"| {n} | {r['cspr']:.5f} | {r['toppra']:.5f} | {r['gap']:.1e} | "
            f"{r['cspr_s'] * 1e3:.2f} ms | {r['toppra_s'] * 1e3:.1f} ms |"
        )
    return "\n".join(rows)


def elastic_block() -> str:
    """The headline plan on the elastic plant (examples/planning_elastic.rs)."""
    import subprocess

    try:
        out = subprocess.run(
            ["cargo", "run", "--release", "--quiet", "--example", "planning_elastic"],
            cwd=docblocks.ROOT, check=True, capture_output=True, text=True,
        ).stdout.split()
    except (OSError, subprocess.CalledProcessError) as e:
        raise docblocks.Skip(f"cargo run --example planning_elastic failed: {e}") from None
    v = dict(zip(out[::2], out[1::2]))
    return (
        "| plant | cycle time [s] | pair slack intervals | cable slack intervals "
        "| closed-loop min pair tension [N] | max tracking error [mm] "
        "| max roll [deg] | max pitch [deg] |\n|---|---|---|---|---|---|---|---|\n"
        f"| elastic (EA = 1e4 N, 10 substeps) | {v['cycle']} | {v['pair_slack']} | "
        f"{v['cable_slack']} | {v['min_pair_tension']} | {v['max_error_mm']} | "
        f"{v['max_roll_deg']} | {v['max_pitch_deg']} |"
    )


def build(args) -> dict:
    robot = cspr.Robot.paper()
    rules, taut_plan = rules_block(robot)
    return {
        "repair": repair_block(robot),
        "rules": rules,
        "taut": taut_block(taut_plan),
        "maps": maps_block(robot, write=not args.check),
        "toppra": toppra_block(),
        "elastic": elastic_block(),
    }


if __name__ == "__main__":
    sys.exit(docblocks.main("docs/planning.md", build, __doc__, unchecked=("toppra",)))
