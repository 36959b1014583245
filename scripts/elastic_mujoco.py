#!/usr/bin/env python3
"""Independent check of cspr's elastic-cable plant against MuJoCo.

MuJoCo model: a free 6-DOF end-effector with the robot's mass and box
inertia, and eight spatial tendons from the frame exits to the attachments,
each a tension-only spring: ``stiffness = EA / s_j`` and
``springlength = "0 s_j"`` (MuJoCo >= 2.3.1 applies no force while the
length is inside [0, s_j]), no damping (CA = 0). The drums are held, so the
rest lengths s_j are those of the start. Both plants integrate with RK4 at
1e-4 s from the elastic equilibrium at home, thrown up at 0.4 m/s with a
sideways push and a spin: the cables go slack, the EE flies and falls back
onto them.

Usage: ``elastic_mujoco.py`` writes the section of docs/validation.md
between its markers; ``--check`` fails if the page differs from a new run or
the gap exceeds 1e-5 m.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

import cspr

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "validation.md"
BEGIN = "<!-- elastic-mujoco:begin (scripts/elastic_mujoco.py) -->"
END = "<!-- elastic-mujoco:end -->"
TOLERANCE = 1e-5
EA = 1.0e4
STEP = 1e-4
DURATION = 0.4


def robot() -> cspr.Robot:
    p = json.loads(cspr.Robot.paper().to_json())
    p["cables"] = {"ea": EA, "ca": 0.0}
    return cspr.Robot.from_json_str(json.dumps(p))


def kick(x: np.ndarray) -> np.ndarray:
    """The throw: v = (0.05, 0, 0.4) m/s, omega = (0.3, 0, -0.5) rad/s."""
    x = x.copy()
    x[7:10] = (0.05, 0.0, 0.4)
    x[10:13] = (0.3, 0.0, -0.5)
    return x


def rest_lengths(params: dict, alpha: np.ndarray, home_length: float) -> list[float]:
    r = [d["radius"] for d in params["drums"]]
    return [float(home_length + r[j // 2] * alpha[j // 2]) for j in range(8)]


def mujoco_xml(params: dict, rest: list[float]) -> str:
    ee = params["end_effector"]
    w, l, h, m = ee["width"], ee["length"], ee["height"], ee["mass"]
    inertia = (m * (l * l + h * h) / 12.0, m * (w * w + h * h) / 12.0, ee["inertia_z"])
    sites, attach, tendons = [], [], []
    for j in range(8):
        pair, side = params["pairs"][j // 2], ("upper", "lower")[j % 2]
        ex, at = pair["exit_" + side], pair["attach_" + side]
        sites.append(f'<site name="f{j}" pos="{ex[0]!r} {ex[1]!r} {ex[2]!r}"/>')
        attach.append(f'<site name="b{j}" pos="{at[0]!r} {at[1]!r} {at[2]!r}"/>')
        k = EA / rest[j]
        tendons.append(
            f'<spatial name="c{j}" stiffness="{k!r}" damping="0" springlength="0 {rest[j]!r}">'
            f'<site site="f{j}"/><site site="b{j}"/></spatial>'
        )
    g = params["gravity"]
    return f"""<mujoco>
  <option timestep="{STEP!r}" integrator="RK4" gravity="0 0 {-g!r}"><flag contact="disable"/></option>
  <worldbody>
    {"".join(sites)}
    <body name="ee">
      <freejoint/>
      <inertial pos="0 0 0" mass="{m!r}" diaginertia="{inertia[0]!r} {inertia[1]!r} {inertia[2]!r}"/>
      {"".join(attach)}
    </body>
  </worldbody>
  <tendon>{"".join(tendons)}</tendon>
</mujoco>"""


def rotation(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def compare() -> dict:
    """Runs both plants; returns the largest gaps and the slack phase."""
    import mujoco

    rob = robot()
    params = json.loads(rob.to_json())
    home = np.array([0.6, 0.6, 0.6, 0.0])
    plant = cspr.ElasticPlant(rob, home, timestep=STEP)
    plant.hold_drums()
    plant.set_state(kick(plant.state()))
    x0 = plant.state()
    pair = params["pairs"][0]
    home_length = float(np.linalg.norm(np.array(pair["exit_upper"]) - home[:3] - np.array(pair["attach_upper"])))
    model = mujoco.MjModel.from_xml_string(mujoco_xml(params, rest_lengths(params, x0[13:17], home_length)))
    data = mujoco.MjData(model)
    data.qpos[:3] = x0[:3]
    data.qpos[3:7] = x0[3:7]
    data.qvel[:3] = x0[7:10]
    data.qvel[3:6] = rotation(x0[3:7]).T @ x0[10:13]  # MuJoCo: body axes
    mujoco.mj_forward(model, data)
    n = int(round(DURATION / STEP))
    gap_p = gap_rot = 0.0
    slack_steps = 0
    for _ in range(n):
        slack_steps += bool(np.all(plant.cable_tensions() == 0.0))
        plant.step(np.zeros(4))
        mujoco.mj_step(model, data)
        x = plant.state()
        gap_p = max(gap_p, float(np.max(np.abs(x[:3] - data.qpos[:3]))))
        gap_rot = max(gap_rot, float(np.max(np.abs(rotation(x[3:7]) - rotation(data.qpos[3:7])))))
    return {
        "mujoco": mujoco.__version__,
        "gap_position": gap_p,
        "gap_rotation": gap_rot,
        "slack_time": slack_steps * STEP,
        "duration": DURATION,
    }


def section(r: dict) -> str:
    return "\n".join(
        [
            BEGIN,
            "## Elastic cables against MuJoCo",
            "",
            "The 6-DOF elastic-cable plant (docs/elastic.md) against an independent MuJoCo "
            f"model (MuJoCo {r['mujoco']}): a free end-effector on eight spatial tendons with "
            '`stiffness = EA / s_j` and `springlength = "0 s_j"` (a tension-only spring), '
            f"EA = {EA:g} N, CA = 0, drums held, both integrated by RK4 at {STEP:g} s. From the "
            "elastic equilibrium at home the end-effector is thrown up at 0.4 m/s with a "
            "sideways push and a spin; every cable goes slack, it flies and falls back onto them.",
            "",
            "| quantity | value |",
            "|---|---|",
            f"| run | {r['duration']:g} s |",
            f"| time with all eight cables slack | {r['slack_time']:.4f} s |",
            f"| largest position gap | {r['gap_position']:.2e} m (bound {TOLERANCE:g} m) |",
            f"| largest rotation-matrix entry gap | {r['gap_rotation']:.2e} |",
            "",
            "Regenerate with `python scripts/elastic_mujoco.py` (`--check` to verify).",
            END,
        ]
    )


def render(page: str, block: str) -> str:
    if BEGIN in page:
        head, rest = page.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        return head + block + tail
    return page.rstrip("\n") + "\n\n" + block + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="fail if the page is not up to date")
    args = ap.parse_args()
    r = compare()
    if r["gap_position"] > TOLERANCE:
        print(f"elastic vs MuJoCo: position gap {r['gap_position']:.3e} m > {TOLERANCE} m", file=sys.stderr)
        return 1
    page = PAGE.read_text()
    new = render(page, section(r))
    if args.check:
        if new != page:
            print(f"{PAGE} is out of date: run scripts/elastic_mujoco.py", file=sys.stderr)
            return 1
        return 0
    PAGE.write_text(new)
    print(json.dumps(r, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
