#!/usr/bin/env python3
"""Regenerates the tables of docs/paper.md from one run of the cspr tools.

    python scripts/paper_table.py            # rewrite the generated blocks of docs/paper.md
    python scripts/paper_table.py --check    # exit 1 if docs/paper.md is not up to date

docs/paper.md is hand-written prose with generated blocks between
``<!-- generated:NAME -->`` and ``<!-- /generated:NAME -->``; only those
blocks are rewritten. The script also draws two of the paper-scenario figures
into docs/img/ (``--no-images`` skips them).
"""

from __future__ import annotations

import math
import os
import sys
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

import docblocks

import cspr
from cspr import plots

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOC = os.path.join(ROOT, "docs", "paper.md")
IMG = os.path.join(ROOT, "docs", "img")
G = 9.81
#: Gains printed in the paper as eq (30), N m/rad and N m s/rad.
PAPER_GAINS = (cspr.paper.EQ30_KP, cspr.paper.EQ30_KD)
#: The paper's tuning: gain crossover (rad/s) and phase margin (deg).
PAPER_TUNING = (cspr.paper.CROSSOVER, cspr.paper.PHASE_MARGIN_DEG)


def mm(v: Optional[float]) -> str:
    return "-" if v is None else f"{1e3 * v:.3f}"


def deg(v: float) -> str:
    return f"{math.degrees(v):.3f}"


def num(v: Optional[float], spec: str = ".3f") -> str:
    return "-" if v is None else format(v, spec)


def table(head: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


# ---------------------------------------------------------------- runs


def variants(robot) -> List[Tuple[str, object]]:
    """The controllers compared on the paper scenario: (label, controller)."""
    kp30, kd30 = PAPER_GAINS
    tuned = cspr.CascadePD.tuned
    return [
        ("gains (26), feedforward paper, damping measured, mass known (default)", tuned(robot)),
        ("gains (30), feedforward paper, damping measured, mass known", cspr.CascadePD(kp30, kd30)),
        ("gains (26), mass nominal", tuned(robot, mass="nominal")),
        ("gains (30), mass nominal", cspr.CascadePD(kp30, kd30, mass="nominal")),
        ("gains (26), damping error", tuned(robot, damping="error")),
        ("gains (26), feedforward full", tuned(robot, feedforward="full")),
        (
            "gains (26), feedforward full, damping error (exact inverse dynamics)",
            tuned(robot, feedforward="full", damping="error"),
        ),
        (
            "gains (26), feedforward full, damping error, mass nominal",
            tuned(robot, feedforward="full", damping="error", mass="nominal"),
        ),
    ]


def row_of(label: str, s: Dict) -> List[str]:
    o = s["overall"]
    return [
        label,
        mm(o["max_error_x"]),
        mm(o["max_error_y"]),
        mm(o["max_error_z"]),
        mm(o["max_error_3d"]),
        deg(o["max_error_delta"]),
        num(o["min_tension"]),
        f"{o['slack_time']:.3f}",
        str(len(o["slack_intervals"])),
    ]


VARIANT_HEAD = [
    "controller",
    "max \\|e_x\\| [mm]",
    "max \\|e_y\\| [mm]",
    "max \\|e_z\\| [mm]",
    "max e_Q [mm]",
    "max \\|e_delta\\| [deg]",
    "min T [N]",
    "slack time [s]",
    "slack intervals",
]


def lag_table(robot, ctls, runs) -> str:
    """Drum-angle error of each run against the lag the controller law
    predicts from the reference alone.

    With the `paper` feedforward, which supplies the end-effector's share
    r T* of the torque, the drum equation J a'' + nu a' = r T - tau and the
    law tau = tau_ff - Kp (a* - a) + Kd a' leave, on the reference,
    Kp (a* - a) = (nu + Kd) a*' + J a*'' (measured damping) or
    nu a*' + J a*'' (error damping); feedforward `full` removes the nu and J
    terms. The reference drum rates are central differences of the logged
    a* (a diagnostic only)."""
    j, nu, r = (float(v[0]) for v in (robot.drum_inertia, robot.drum_friction, robot.drum_radius))
    rows = []
    for (label, ctl), (_, _, res) in zip(ctls, runs):
        kp, kd = float(ctl.kp[0]), float(ctl.kd[0])
        a_ref, t = np.asarray(res.alpha_ref), np.asarray(res.t)
        ad = np.gradient(a_ref, t, axis=0)
        add = np.gradient(ad, t, axis=0)
        c_rate = (kd if ctl.damping == "measured" else 0.0) + (
            nu if ctl.feedforward == "paper" else 0.0
        )
        c_acc = j if ctl.feedforward == "paper" else 0.0
        pred = (c_rate * ad + c_acc * add) / kp
        err = a_ref - np.asarray(res.alpha)
        rows.append(
            [
                label,
                f"{1e3 * np.abs(err).max():.2f}",
                f"{1e3 * np.abs(pred).max():.2f}",
                f"{1e3 * np.abs(err - pred).max():.2f}",
                f"{1e3 * r * np.abs(err).max():.3f}",
            ]
        )
    return table(
        [
            "controller",
            "max \\|a* - a\\| [mrad]",
            "max predicted lag [mrad]",
            "max \\|error - prediction\\| [mrad]",
            "cable length error r max \\|a* - a\\| [mm]",
        ],
        rows,
    )


def feasible_subset_toml() -> str:
    """The paper scenario without object 1 (whose pick pose is statically infeasible)."""
    s = cspr.Scenario.paper()
    q = np.asarray(s.waypoints, dtype=float)
    names, masses = s.names, s.payloads

    def pose(p: np.ndarray) -> str:
        x, y, z, d = (repr(float(v)) for v in (p[0], p[1], p[2], math.degrees(p[3])))
        return f"x = {x}, y = {y}, z = {z}, delta_deg = {d}"

    lines = [
        "# Table 3 without object 1 (its pick pose 1a is statically infeasible).",
        f'start = {{ name = "{names[0]}", {pose(q[0])} }}',
    ]
    # Waypoints Q0, 1a, 1b, 2a, 2b, ...: move 2j + 1 carries object j + 1.
    for j in range(1, (len(names) - 1) // 2):
        lines += [
            "",
            "[[objects]]",
            f'name = "{names[2 * j + 1][:-1]}"',
            f"mass = {float(masses[2 * j + 1])!r}",
            f"pick = {{ {pose(q[2 * j + 1])} }}",
            f"place = {{ {pose(q[2 * j + 2])} }}",
        ]
    return "\n".join(lines) + "\n"


def uniform_gains(robot, crossover: float, phase_margin_deg: float) -> Tuple[float, float]:
    """`cspr.tune_cascade_pd` for a robot whose four drums are equal: (Kp, Kd)."""
    kp, kd = cspr.tune_cascade_pd(robot, crossover=crossover, phase_margin_deg=phase_margin_deg)
    assert np.ptp(kp) == 0.0 and np.ptp(kd) == 0.0, "the drums differ"
    return float(kp[0]), float(kd[0])


def invert_26(robot, kp: float, kd: float) -> Tuple[float, float]:
    """(w_c, phi_m deg) for which eq (26) gives (kp, kd) on `robot`'s drum:
    Kp cos(phi) = w^2 J and (Kd + nu) = w J tan(phi) give
    sin(phi) = w (Kd + nu) / Kp, then w^2 from sin^2 + cos^2 = 1."""
    j, nu = float(robot.drum_inertia[0]), float(robot.drum_friction[0])
    a = ((kd + nu) / kp) ** 2  # coefficient of w^2 in sin^2
    b = (j / kp) ** 2  # coefficient of w^4 in cos^2
    w2 = (-a + math.sqrt(a * a + 4 * b)) / (2 * b)
    w = math.sqrt(w2)
    phi = math.degrees(math.atan2(w * (kd + nu) / kp, w2 * j / kp))
    return w, phi


# ---------------------------------------------------------------- blocks


def build(images: bool) -> Dict[str, str]:
    robot = cspr.Robot.paper()
    paper = cspr.Scenario.paper()
    blocks: Dict[str, str] = {}

    # Default run, and the variants.
    runs = []
    for label, ctl in variants(robot):
        result = cspr.simulate(robot, paper, controller=ctl)
        runs.append((label, result.summary(), result))
    base_label, base, base_result = runs[0]
    o = base["overall"]
    worst_seg = max(range(len(base["segments"])), key=lambda k: base["segments"][k]["max_error_3d"])
    plan = paper.plan(robot)
    names = plan.names
    kp26, kd26 = uniform_gains(robot, *PAPER_TUNING)
    w30, phi30 = invert_26(robot, *PAPER_GAINS)
    kp_back, kd_back = uniform_gains(robot, w30, phi30)
    slack = o["slack_intervals"]
    max_axis = max(o["max_error_x"], o["max_error_y"], o["max_error_z"])
    blocks["paper-vs-ours"] = table(
        ["paper's figure", "paper", "cspr (same scenario, default options)"],
        [
            [
                "max tracking error per axis (Fig. 10)",
                "< 2e-3 m in x, y and z; about 1.5e-3 m",
                f"x {mm(o['max_error_x'])} mm, y {mm(o['max_error_y'])} mm, "
                f"z {mm(o['max_error_z'])} mm (largest {mm(max_axis)} mm)",
            ],
            [
                "max 3D error e_Q (Fig. 10)",
                "not stated (about 1.5e-3 m)",
                f"{mm(o['max_error_3d'])} mm, in segment {worst_seg} "
                f"({names[worst_seg]} -> {names[worst_seg + 1]})",
            ],
            ["max orientation error (Fig. 10)", "< 0.5 deg", f"{deg(o['max_error_delta'])} deg"],
            [
                "cable tensions (Fig. 12)",
                "positive during the entire simulation",
                f"min {num(o['min_tension'])} N; {len(slack)} slack intervals, "
                f"{o['slack_time']:.3f} s with a pair slack",
            ],
            [
                "reference Z acceleration (Fig. 8)",
                ">= -0.8 g = -7.85 m/s^2",
                f"min {num(o['min_ref_accel_z'])} m/s^2",
            ],
            [
                "model vs MSC-ADAMS (Fig. 6)",
                "agree within 2e-4",
                "no ADAMS model here; the Fig. 6 step is reproduced and checked in "
                "[validation.md](validation.md)",
            ],
            [
                "gains (30) from (26) at 260 rad/s, 72 deg",
                f"Kp = {PAPER_GAINS[0]}, Kd = {PAPER_GAINS[1]}",
                f"Kp = {kp26:.3f} N m/rad, Kd = {kd26:.5f} N m s/rad",
            ],
            [
                "total scenario time",
                "not stated",
                f"{plan.duration:.3f} s, 11 segments",
            ],
        ],
    )

    blocks["variants"] = table(VARIANT_HEAD, [row_of(label, s) for label, s, _ in runs])
    blocks["lag"] = lag_table(robot, variants(robot), runs)
    by = {label: s["overall"] for label, s, _ in runs}
    labels = [label for label, _, _ in runs]
    blocks["error-claim"] = (
        f"The paper's controller as written (first row) reaches {mm(o['max_error_3d'])} mm "
        f"(largest axis {mm(max_axis)} mm) against the paper's < 2 mm; with the gains (30) "
        f"{mm(by[labels[1]]['max_error_3d'])} mm. With damping on the rate error it is "
        f"{mm(by[labels[4]]['max_error_3d'])} mm, with exact inverse dynamics "
        f"{mm(by[labels[6]]['max_error_3d'])} mm."
    )

    # The slack intervals of the default run.
    if slack:
        blocks["slack"] = table(
            ["pair", "start [s]", "end [s]", "min T [N]", "segment"],
            [
                [
                    str(iv["pair"] + 1),
                    f"{iv['start']:.3f}",
                    f"{iv['end']:.3f}",
                    f"{iv['min_tension']:.3f}",
                    f"{iv['segment']} ({names[iv['segment']]} -> {names[iv['segment'] + 1]})",
                ]
                for iv in slack
            ],
        )
    else:
        blocks["slack"] = "No slack interval."

    blocks["gains"] = "\n".join(
        [
            f"- eq (26) with Table 2 (J = {robot.drum_inertia[0]:g} kg m^2, "
            f"nu = {robot.drum_friction[0]:g} N m s/rad) at w_c = {PAPER_TUNING[0]:g} rad/s, "
            f"phi_m = {PAPER_TUNING[1]:g} deg: Kp = {kp26:.4f} N m/rad, Kd = {kd26:.5f} N m s/rad "
            f"(`cspr.tune_cascade_pd`).",
            f"- The paper's (30), Kp = {PAPER_GAINS[0]}, Kd = {PAPER_GAINS[1]}, is what (26) gives "
            f"with the same drum at w_c = {w30:.1f} rad/s, phi_m = {phi30:.2f} deg "
            f"(inverting (26); `tune_cascade_pd` there gives Kp = {kp_back:.4f}, Kd = {kd_back:.5f}).",
        ]
    )

    # Feasibility of the plan: the waypoints that fail, the segments' lowest reference tension.
    rep = plan.feasibility(robot).to_dict()
    bad = [w for w in rep["waypoints"] if not w["feasible"]]
    lines = []
    for w in bad:
        q = w["q"]
        lines.append(
            f"- waypoint {w['name']} at ({q[0]:.2f}, {q[1]:.2f}, {q[2]:.2f}) m, "
            f"{math.degrees(q[3]):.0f} deg, holding {w['payload']:.3f} kg: static pair tensions "
            f"[{', '.join(f'{t:.3f}' for t in w['tension'])}] N"
        )
    for yaw in (0.0, 9.0):
        w = bad[0] if bad else None
        if w is None:
            break
        q = np.array(w["q"], dtype=float)
        q[3] = math.radians(yaw)
        t = robot.holding_torques(q, w["payload"]) / robot.drum_radius
        lines.append(
            f"  - the same position with yaw {yaw:+.0f} deg: "
            f"[{', '.join(f'{v:.3f}' for v in t)}] N"
        )
    blocks["static"] = "\n".join(lines) if lines else "Every waypoint is statically feasible."

    # Per segment: az rule durations and min reference tension, horizontal acceleration,
    # tension rule durations.
    seg_rows = []
    q = np.asarray(paper.waypoints)
    for k, s in enumerate(rep["segments"]):
        seg = cspr.plan_pick_place(robot, q[k], q[k + 1], payload=paper.payloads[k])
        _, _, qdd = seg.sample(np.linspace(0.0, seg.duration, 2001))
        ah = np.hypot(qdd[:, 0], qdd[:, 1]).max()
        try:
            tseg = cspr.plan_pick_place(
                robot, q[k], q[k + 1], payload=paper.payloads[k], rule="tension"
            )
            tdur = f"{tseg.duration:.3f}"
        except cspr.CsprError as e:
            tdur = f"none: {str(e).split(';')[0]}"
        seg_rows.append(
            [
                f"{k}: {s['from']} -> {s['to']}",
                f"{s['payload']:.3f}",
                f"{s['duration']:.3f}",
                f"{s['min_az']:.3f}",
                f"{s['min_tension']:.3f} (pair {s['min_pair'] + 1})",
                f"{ah:.2f} ({ah / G:.2f} g)",
                tdur,
            ]
        )
    negative = sum(1 for s in rep["segments"] if s["min_tension"] <= 0.0)
    blocks["segments"] = (
        table(
            [
                "segment",
                "payload [kg]",
                "T, rule az [s]",
                "min z*'' [m/s^2]",
                "min planned tension, rule az [N]",
                "max horizontal \\|a*\\| [m/s^2]",
                "T, rule tension >= 0 N [s]",
            ],
            seg_rows,
        )
        + f"\n\n{negative} of {len(rep['segments'])} segments planned by the az rule have a "
        "planned pair tension <= 0."
    )

    # The paper scenario where feasible, planned with the tension rule, in closed loop.
    subset = cspr.Scenario.from_toml_str(feasible_subset_toml())
    controllers = [
        ("paper controller", cspr.CascadePD.tuned(robot)),
        (
            "exact inverse dynamics",
            cspr.CascadePD.tuned(robot, feedforward="full", damping="error"),
        ),
    ]
    # A margin can be no larger than the smallest static waypoint tension.
    w_min = min(
        (min(w["tension"]), w["name"])
        for w in subset.plan(robot).feasibility(robot).to_dict()["waypoints"]
    )
    margin = float(f"{0.5 * w_min[0]:.2g}")
    rows = []
    for rule, tmin in (("az", None), ("tension", 0.0), ("tension", margin)):
        opts = {"rule": rule} if tmin is None else {"rule": rule, "tension_min": tmin}
        p = subset.plan(robot, **opts)
        frep = p.feasibility(robot).to_dict()
        what = "rule az" if tmin is None else f"rule tension >= {tmin:g} N"
        for label, ctl in controllers:
            # Simulating the Plan keeps the slack threshold at 0 N.
            s = cspr.simulate(robot, p, controller=ctl).summary()
            r = row_of(f"{what} ({p.duration:.3f} s), {label}", s)
            r.insert(1, f"{min(x['min_tension'] for x in frep['segments']):.3f}")
            rows.append(r)
    try:
        paper.plan(robot, rule="tension")
        full = "The full paper scenario plans with the tension rule."
    except cspr.CsprError as e:
        full = f"The full paper scenario does not plan with the tension rule: `{e}`"
    blocks["tension-rule"] = (
        full
        + "\n\n"
        + f"Without object 1 the smallest static waypoint tension is {w_min[0]:.3f} N (at "
        f"{w_min[1]}), which bounds any planned margin; the last rows plan with "
        f"{margin:g} N.\n\n"
        + table([VARIANT_HEAD[0], "min planned T [N]"] + VARIANT_HEAD[1:], rows)
    )

    if images:
        os.makedirs(IMG, exist_ok=True)
        run = {
            k: np.asarray(getattr(base_result, k))
            for k in ("t", "q", "q_ref", "tau", "tension", "payload")
        }
        run["qdd_ref"] = np.asarray(plan.sample(1e-3)["qdd"])[: len(run["t"])]
        for n in (10, 12):
            path = plots.save_figures(run, IMG, slack=slack, figures=(n,))[0]
            os.replace(path, os.path.join(IMG, "paper_" + os.path.basename(path)))
    w, l, h = robot.ee_width, robot.ee_length, robot.ee_height
    blocks["geometry"] = (
        f"With Table 2 and same-side attachments the home lengths are "
        f"[{', '.join(f'{v:.7f}' for v in robot.home_lengths)}] m; eq (11)'s "
        f"d = {math.sqrt(w * w + l * l + h * h) / 2:.4f} m, the lever arm "
        f"rho = {math.sqrt(w * w + l * l) / 2:.4f} m."
    )
    return blocks


def main(argv: Optional[Sequence[str]] = None) -> int:
    def options(ap):
        ap.add_argument("--no-images", action="store_true", help="do not draw docs/img/*.png")

    return docblocks.main(
        "docs/paper.md",
        lambda args: build(images=not (args.no_images or args.check)),
        __doc__,
        argv,
        add_arguments=options,
    )


if __name__ == "__main__":
    sys.exit(main())
