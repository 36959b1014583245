"""Regenerates the tracking-error blocks of docs/planning.md: where rule
level (0.2 N, ZVD, verified on the elastic plant) misses the path on
scenarios/central5_level.toml, and what the controller options change.

    python scripts/level_tracking.py          # rewrite the blocks
    python scripts/level_tracking.py --check  # fail if the page is out of date

Every run: the elastic plant with the default cables, 10 RK4 substeps per
1 ms control period. The error is the end-effector's 3D position error
|p - p*| at the control instants.
"""

from __future__ import annotations

import os
import sys
from typing import Any, Dict, List

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import docblocks  # noqa: E402

import cspr  # noqa: E402

SCENARIO = os.path.join(docblocks.ROOT, "scenarios", "central5_level.toml")
#: The options of rule level as docs/planning.md recommends them.
LEVEL = dict(rule="level", tension_min=0.2, verify="elastic", verify_min=0.05, shaper="zvd")
SUBSTEPS = 10
#: Window after each segment start in which the payload step and the
#: shaped start act, s.
START_WINDOW = 0.1
#: The controllers tried: (label, CascadePD.tuned keywords).
CONTROLLERS = (
    ("260 rad/s, error, paper", dict(damping="error")),
    ("260 rad/s, measured, paper", dict(damping="measured")),
    ("150 rad/s, error, paper", dict(crossover=150.0, damping="error")),
    ("100 rad/s, error, paper", dict(crossover=100.0, damping="error")),
    ("400 rad/s, error, paper", dict(crossover=400.0, damping="error")),
    ("260 rad/s, error, full", dict(damping="error", feedforward="full")),
    ("280 rad/s, error, full", dict(crossover=280.0, damping="error", feedforward="full")),
    ("300 rad/s, error, full", dict(crossover=300.0, damping="error", feedforward="full")),
    ("320 rad/s, error, full", dict(crossover=320.0, damping="error", feedforward="full")),
    ("400 rad/s, error, full", dict(crossover=400.0, damping="error", feedforward="full")),
)
#: The targets of rule level on the elastic plant: tracking error (mm),
#: tilt (deg), and the cycle as a fraction of the baseline.
TARGET_ERROR, TARGET_TILT, TARGET_CYCLE = 1.5, 0.5, 0.8
#: The baseline of docs/planning.md (rule tension 0.5 N x 1.15, taut on
#: the elastic plant with the eq (26) gains and damping on the error), s:
#: examples/level_elastic.rs measures it.
BASELINE = 15.148


def error_3d(result) -> np.ndarray:
    """|p - p*| (m) at each control instant."""
    d = np.asarray(result.q)[:, :3] - np.asarray(result.q_ref)[:, :3]
    return np.linalg.norm(d, axis=1)


def measure(result) -> Dict[str, Any]:
    el = result.summary()["elastic"]
    rp = np.asarray(result.roll_pitch)
    tilt = np.degrees(np.arccos(np.clip(np.cos(rp[:, 0]) * np.cos(rp[:, 1]), -1, 1))).max()
    return {
        "slack": len(el["cable_slack"]),
        "min_cable": float(np.asarray(result.cable_tension).min()),
        "tilt": float(tilt),
        "error": float(error_3d(result).max() * 1e3),
    }


def segments_block(robot, plan, result) -> str:
    """Per segment: largest error, when (from the segment start), its axes,
    the largest error in the first START_WINDOW s and the error at its end."""
    e = error_3d(result)
    d = np.asarray(result.q)[:, :3] - np.asarray(result.q_ref)[:, :3]
    seg = np.asarray(result.segment)
    t = np.asarray(result.t)
    names = list(plan.names)
    pay = plan_payloads(plan)
    drum = np.abs(np.asarray(result.alpha) - np.asarray(result.alpha_ref)).mean(axis=1)
    rows = [
        "| segment | payload [kg] | duration [s] | max error [mm] | at [s from start] "
        f"| x, y, z there [mm] | drum error there [mrad] | max in first {START_WINDOW} s [mm] "
        "| at the end [mm] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for k in range(len(names) - 1):
        idx = np.flatnonzero(seg == k)
        if len(idx) == 0:
            continue
        i = idx[np.argmax(e[idx])]
        t0 = t[idx[0]]
        first = idx[t[idx] < t0 + START_WINDOW]
        dx, dy, dz = d[i] * 1e3
        before = pay[k - 1] if k > 0 else pay[0]
        step = f" ({before:.1f} before)" if before != pay[k] else ""
        rows.append(
            f"| {names[k]} -> {names[k + 1]} | {pay[k]:.1f}{step} | {t[idx[-1]] - t0 + 1e-3:.3f} "
            f"| {e[i] * 1e3:.3f} | {t[i] - t0:.3f} | {dx:+.3f}, {dy:+.3f}, {dz:+.3f} "
            f"| {drum[i] * 1e3:.2f} | {e[first].max() * 1e3:.3f} | {e[idx[-1]] * 1e3:.3f} |"
        )
    return "\n".join(rows)


def plan_payloads(plan) -> List[float]:
    return [float(s.payload) for s in plan.segments]


def controllers_block(robot, scenario, plan):
    rows = [
        "| controller: eq (26) crossover, damping, feedforward | plan | cycle [s] "
        "| cable slack intervals | min cable [N] | max tilt [deg] | max tracking error [mm] |",
        "|---|---|---|---|---|---|---|",
    ]
    best = None
    for label, kw in CONTROLLERS:
        ctl = cspr.CascadePD.tuned(robot, **kw)
        cases = [("the plan above", plan)]
        try:
            cases.append(("verified with it", scenario.plan(robot, ctl, **LEVEL)))
        except Exception as exc:  # noqa: BLE001 - the refusal is a measurement
            rows.append(f"| {label} | verified with it | refused: {exc} | | | | |")
        for what, p in cases:
            try:
                r = cspr.simulate(robot, p, ctl, plant="elastic", substeps=SUBSTEPS)
            except Exception as exc:  # noqa: BLE001 - e.g. an attachment leaves the frame
                rows.append(f"| {label} | {what} | {p.duration:.3f} | {exc} | | | |")
                continue
            m = measure(r)
            meets = (
                m["slack"] == 0
                and m["error"] <= TARGET_ERROR
                and m["tilt"] <= TARGET_TILT
                and p.duration <= TARGET_CYCLE * BASELINE
            )
            if what != "the plan above" and meets and (best is None or p.duration < best[1]):
                best = (label, p.duration, m)
            rows.append(
                f"| {label} | {what} | {p.duration:.3f} | {m['slack']} | {m['min_cable']:.3f} "
                f"| {m['tilt']:.3f} | {m['error']:.3f} |"
            )
    if best is None:
        verdict = (
            f"No controller tried meets every target (no slack, error <= {TARGET_ERROR} mm, "
            f"tilt <= {TARGET_TILT} deg, cycle <= {TARGET_CYCLE} x {BASELINE} s)."
        )
    else:
        label, cycle, m = best
        verdict = (
            f"The shortest plan that meets every target (no slack, error <= {TARGET_ERROR} mm, "
            f"tilt <= {TARGET_TILT} deg, cycle <= {TARGET_CYCLE} x the {BASELINE} s baseline): "
            f"{label}, verified with it: {cycle:.3f} s ({cycle / BASELINE:.2f} of the baseline), "
            f"{m['error']:.3f} mm, {m['tilt']:.3f} deg, lowest cable {m['min_cable']:.3f} N."
        )
    return "\n".join(rows), verdict


def build(args) -> Dict[str, str]:
    robot = cspr.Robot.paper()
    scenario = cspr.Scenario.from_toml(SCENARIO)
    ctl = cspr.CascadePD.tuned(robot, damping="error")
    plan = scenario.plan(robot, ctl, **LEVEL)
    result = cspr.simulate(robot, plan, ctl, plant="elastic", substeps=SUBSTEPS)
    table, verdict = controllers_block(robot, scenario, plan)
    return {
        "level_tracking_segments": segments_block(robot, plan, result),
        "level_tracking_controllers": table,
        "level_tracking_verdict": verdict,
    }


if __name__ == "__main__":
    sys.exit(docblocks.main("docs/planning.md", build, __doc__))
