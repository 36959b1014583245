#!/usr/bin/env python3
"""Validation of cspr's reduced model against the MuJoCo multibody model.

Writes docs/validation.md and docs/img/validation_*.png:

- Fig. 6 of the paper: from (0.6, 0.6, 0.2, 0) at rest, tau_i = 0.4956 + 0.1 (i - 1)
  N m, until a pair tension reaches zero, the end-effector leaves the frame,
  or 1 s; cspr (RK4 at the same step) against MuJoCo;
- a gentle step around the holding torque for 1 s, with and without payload;
- how the agreement depends on MuJoCo's solref, solimp, time step and integrator;
- the cause of the remaining difference (the constraint violation MuJoCo's
  soft constraints leave, measured against its prediction);
- the time of one 1 kHz tick on each plant, in the same run;
- the paper's closed-loop scenario on both plants, when ``cspr.simulate`` exists.

Usage: python scripts/validate_mujoco.py [--check]

docs/validation.md is made of generated blocks (scripts/docblocks.py): the
script rewrites them and the images, or with ``--check`` recomputes them and
fails if a block differs. The blocks of this machine's timings (wall times,
speed) are rewritten but not compared; where the installed MuJoCo is not the
version the page was made with, the check is skipped with that reason.
"""

from __future__ import annotations

import os
import re
import sys
import platform
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import docblocks  # noqa: E402

import cspr  # noqa: E402
from cspr.mujoco import DEFAULT_SOLIMP, MujocoPlant, MujocoUnstableError, default_solref  # noqa: E402

FIG6_Q0 = cspr.paper.FIG6_Q0
FIG6_TAU = cspr.paper.FIG6_TAU


def pose(q) -> str:
    """A pose as the paper writes it: (0.6, 0.6, 0.2, 0)."""
    return "(" + ", ".join(f"{v:g}" for v in q) + ")"
STEP_Q0 = np.array([0.5, 0.7, 0.4, 0.1])
STEP_DTAU = np.array([0.02, -0.01, 0.01, -0.02])
STEP_PAYLOAD = 0.25  # kg, the heaviest object of Table 3
H = 1e-4  # s, cspr's RK4 step and MuJoCo's default time step
#: The first samples after a torque step, s, where MuJoCo's soft constraints
#: settle (reported apart for the tension).
SETTLE = 0.01


@dataclass
class Run:
    """Both plants sampled at the same instants under the same torque."""

    t: np.ndarray
    q_c: np.ndarray
    q_m: np.ndarray
    tension_c: np.ndarray
    tension_m: np.ndarray
    roll_pitch: np.ndarray
    alpha_c: np.ndarray
    alpha_m: np.ndarray
    stop: str
    wall_m: float = 0.0
    extra: dict = field(default_factory=dict)

    def errors(self) -> dict:
        dq = np.abs(self.q_m - self.q_c)
        dt = np.abs(self.tension_m - self.tension_c)
        late = self.t > SETTLE
        return {
            "pos": dq[:, :3].max(),
            "yaw": dq[:, 3].max(),
            "tension": dt.max(),
            "tension_late": dt[late].max() if late.any() else np.nan,
            "tension_rel": (dt / np.abs(self.tension_c)).max(),
            "alpha": np.abs(self.alpha_m - self.alpha_c).max(),
            "roll_pitch": np.abs(self.roll_pitch).max(),
        }


def inside(robot: cspr.Robot, q: np.ndarray) -> bool:
    return 0.0 < q[0] < robot.frame_width and 0.0 < q[1] < robot.frame_length and 0.0 < q[2] < robot.frame_height


def run_cspr(robot, q0, tau, payload, duration, sample, h=H):
    """cspr's reduced model, RK4 at step h, sampled every `sample` s; stops at
    slack, at the frame, or at `duration`."""
    per = int(round(sample / h))
    q, qd = q0.astype(float), np.zeros(4)
    rows = []
    stop = f"{duration:g} s reached"
    for k in range(int(round(duration / sample))):
        for _ in range(per):
            q, qd = robot.rk4_step(q, qd, tau, h, payload)
        tension = robot.cable_tensions(q, qd, tau, payload)
        rows.append(((k + 1) * sample, q, tension, robot.motor_angles(q)))
        if tension.min() <= 0.0:
            stop = f"pair {int(tension.argmin()) + 1} slack at t = {(k + 1) * sample:.4f} s"
            break
        if not inside(robot, q):
            stop = f"end-effector left the frame at t = {(k + 1) * sample:.4f} s"
            break
    t, qs, ts, al = zip(*rows)
    return np.array(t), np.array(qs), np.array(ts), np.array(al), stop


def run_mujoco(robot, q0, tau, payload, n_samples, sample, **opts):
    plant = MujocoPlant(robot, q0, payload=payload, **opts)
    per = int(round(sample / plant.model.opt.timestep))
    qs, ts, rps, als = [], [], [], []
    t0 = time.perf_counter()
    for _ in range(n_samples):
        try:
            plant.step(tau, per)
        except MujocoUnstableError as e:
            return None, str(e)
        q, rp = plant.pose()
        qs.append(q)
        rps.append(rp)
        ts.append(plant.tensions())
        als.append(plant.drums()[0])
    wall = time.perf_counter() - t0
    return np.array(qs), np.array(ts), np.array(rps), np.array(als), wall, plant


def compare(robot, q0, tau, payload=0.0, duration=1.0, sample=H, reference=None, **opts) -> Run:
    ref = reference or run_cspr(robot, q0, tau, payload, duration, sample)
    t, q_c, t_c, a_c, stop = ref
    out = run_mujoco(robot, q0, tau, payload, len(t), sample, **opts)
    if out[0] is None:
        nan = np.full_like(q_c, np.nan)
        return Run(t, q_c, nan, t_c, nan, nan[:, :2], a_c, nan, out[1].split(" (")[0])
    q_m, t_m, rp, a_m, wall, plant = out
    if t_m.min() <= 0.0:
        stop += f"; MuJoCo: a pair went slack at t = {t[int(np.argmax(t_m.min(axis=1) <= 0))]:.4f} s"
    run = Run(t, q_c, q_m, t_c, t_m, rp, a_c, a_m, stop, wall)
    run.extra["plant"] = plant
    return run


# ----------------------------------------------------------------- figures
def plot_run(run: Run, title: str, path: Path) -> None:
    fig, ax = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    labels = ["x", "y", "z"]
    for i in range(3):
        ax[0, 0].plot(run.t, run.q_c[:, i], label=f"{labels[i]} cspr")
        ax[0, 0].plot(run.t, run.q_m[:, i], "--", label=f"{labels[i]} MuJoCo")
    ax[0, 0].set_ylabel("position, m")
    ax[0, 0].legend(fontsize=7, ncol=3)
    ax[0, 1].plot(run.t, np.degrees(run.q_c[:, 3]), label="cspr")
    ax[0, 1].plot(run.t, np.degrees(run.q_m[:, 3]), "--", label="MuJoCo")
    ax[0, 1].set_ylabel("delta, deg")
    ax[0, 1].legend(fontsize=7)
    for i in range(3):
        ax[1, 0].plot(run.t, run.q_m[:, i] - run.q_c[:, i], label=labels[i])
    ax[1, 0].set_ylabel("MuJoCo - cspr, m")
    ax[1, 0].legend(fontsize=7)
    ax[1, 1].plot(run.t, run.q_m[:, 3] - run.q_c[:, 3], label="delta")
    ax[1, 1].plot(run.t, run.roll_pitch[:, 0], label="MuJoCo roll")
    ax[1, 1].plot(run.t, run.roll_pitch[:, 1], label="MuJoCo pitch")
    ax[1, 1].set_ylabel("rad")
    ax[1, 1].legend(fontsize=7)
    for i in range(4):
        ax[2, 0].plot(run.t, run.tension_c[:, i], label=f"T{i + 1} cspr")
        ax[2, 0].plot(run.t, run.tension_m[:, i], "--", label=f"T{i + 1} MuJoCo")
    ax[2, 0].axhline(0.0, color="k", lw=0.8)
    ax[2, 0].set_ylabel("pair tension, N")
    ax[2, 0].legend(fontsize=7, ncol=2)
    for i in range(4):
        ax[2, 1].plot(run.t, run.tension_m[:, i] - run.tension_c[:, i], label=f"T{i + 1}")
    ax[2, 1].set_ylabel("MuJoCo - cspr, N")
    ax[2, 1].set_yscale("symlog", linthresh=1e-9)
    ax[2, 1].legend(fontsize=7)
    for a in ax[-1]:
        a.set_xlabel("t, s")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ----------------------------------------------------------------- studies
K1E7 = default_solref(1e-4)  # k = 1e7, b = 2 sqrt(k): the default at 1e-4 s
SETTINGS = [
    ("default: RK4, 1e-4 s, solref (-1e7, -6325), solimp 0.9999", {}),
    ("solref k = 1e6 (critical damping)", {"solref": (-1e6, -2e3)}),
    ("solref k = 1e8 (critical damping)", {"solref": (-1e8, -2e4)}),
    ("solref (2e-4 s, 1): time constant 2 h", {"solref": (2e-4, 1.0)}),
    ("solref k = 1e7, damping ratio 2.5", {"solref": (-1e7, -2.5 * 6324.555320336759)}),
    ("solref k = 1e8, damping ratio 2 (b h = 4)", {"solref": (-1e8, -4e4)}),
    ("solimp 0.99", {"solimp": (0.99, 0.99, 0.001, 0.5, 2.0)}),
    (
        "MuJoCo defaults: solref (0.02, 1), solimp (0.9, 0.95, ...)",
        {"solref": (0.02, 1.0), "solimp": (0.9, 0.95, 0.001, 0.5, 2.0)},
    ),
    ("time step 5e-5 s, solref k = 1e7", {"timestep": 5e-5, "solref": K1E7}),
    ("time step 2e-4 s, solref k = 1e7", {"timestep": 2e-4, "solref": K1E7}),
    ("time step 5e-5 s, solref k = 1e8", {"timestep": 5e-5, "solref": (-1e8, -2e4)}),
    ("time step 1e-3 s, solref k = 1e7 (b h = 6.3)", {"timestep": 1e-3, "solref": K1E7}),
    ("time step 1e-3 s, default solref for it (k = 1e5)", {"timestep": 1e-3}),
    ("integrator Euler (semi-implicit)", {"integrator": "Euler"}),
    ("integrator implicitfast", {"integrator": "implicitfast"}),
]


def settings_study(robot):
    sample = 1e-3
    ref = run_cspr(robot, FIG6_Q0, FIG6_TAU, 0.0, 1.0, sample)
    rows = []
    for name, opts in SETTINGS:
        with np.errstate(all="ignore"):
            run = compare(robot, FIG6_Q0, FIG6_TAU, 0.0, sample=sample, reference=ref, **opts)
        rows.append((name, run.errors(), run.wall_m, run.stop))
        print(f"  {name}: pos {rows[-1][1]['pos']:.2e} m, tension {rows[-1][1]['tension']:.2e} N")
        if not opts:
            default = run
    # cspr's own step against MuJoCo's default run, at the same 1 ms samples.
    steps = []
    for h in (1e-3, 5e-4, 2e-4, 1e-4):
        t, q_c, t_c, a_c, _stop = run_cspr(robot, FIG6_Q0, FIG6_TAU, 0.0, 1.0, sample, h=h)
        n = min(len(t), len(default.t))
        run = Run(
            t[:n],
            q_c[:n],
            default.q_m[:n],
            t_c[:n],
            default.tension_m[:n],
            default.roll_pitch[:n],
            a_c[:n],
            default.alpha_m[:n],
            "",
        )
        own = np.abs(q_c[:n] - ref[1][:n])[:, :3].max()  # against cspr at 1e-4 s
        steps.append((h, run.errors(), own))
    return rows, steps


def violation_check(robot, run_opts=None):
    """Measured cable stretch of MuJoCo's soft constraints against its
    prediction -(dJ/dt q')_i / k, at the end of 0.5 s of the Fig. 6 motion."""
    out = []
    for k in (1e6, 1e7, 1e8):
        plant = MujocoPlant(robot, FIG6_Q0, solref=(-k, -2.0 * np.sqrt(k)))
        plant.step(FIG6_TAU, 5000)
        out.append((k, plant.constraint_violation().ravel(), plant.velocity_product().ravel() / k))
    return out


def tick_speed(robot, ticks=500, repeats=5):
    """Wall time of one 1 kHz tick (1 ms of plant time under a held torque):
    the best of `repeats` runs of `ticks` ticks, the four plants interleaved
    so that load from other processes hits them alike."""
    q0, tau = FIG6_Q0, robot.holding_torques(FIG6_Q0) + 0.01
    per = round(1e-3 / H)
    plant = MujocoPlant(robot, q0)
    m, d = plant.model, plant.data
    state = {"q": q0.copy(), "qd": np.zeros(4)}

    def cspr_steps(n, h):
        q, qd = state["q"], state["qd"]
        for _ in range(ticks):
            for _ in range(n):
                q, qd = robot.rk4_step(q, qd, tau, h)

    runs = {
        "mujoco": lambda: [plant.step(tau, per) for _ in range(ticks)],
        "mujoco_raw": lambda: [mujoco.mj_step(m, d, nstep=per) for _ in range(ticks)],
        "cspr": lambda: cspr_steps(per, H),
        "cspr_one_step": lambda: cspr_steps(1, 1e-3),
    }
    best = dict.fromkeys(runs, np.inf)
    for _ in range(repeats):
        plant.reset(q0)
        for name, fn in runs.items():
            t0 = time.perf_counter()
            fn()
            best[name] = min(best[name], (time.perf_counter() - t0) / ticks)
    return best


# Closed loop driven from Python: docs/model.md section 3 with the full
# feedforward (exact inverse dynamics with the known payload) and damping on
# the rate error, gains of eq (26) for w_c = 260 rad/s and phi_m = 72 deg.
KP, KD = 56.877, 0.18705
LOOP_POSES = (
    np.array([0.6, 0.6, 0.6, 0.0]),
    np.array([0.34, 0.32, 0.25, np.radians(6)]),
    np.array([0.8, 0.35, 0.35, 0.0]),
)
LOOP_PICK, LOOP_MOVE, LOOP_END = 1.2, 1.0, 2.5  # s: pick time, duration of each move, end of the run
LOOP_PAYLOAD = 0.25  # kg


def loop_reference(t: float):
    """Quintic moves home -> a (0 to 1 s), hold, pick at 1.2 s, a -> b (1.2 to 2.2 s), hold."""
    a, b, c = LOOP_POSES
    start, (qa, qb) = (0.0, (a, b)) if t < LOOP_PICK else (LOOP_PICK, (b, c))
    s = min(max((t - start) / LOOP_MOVE, 0.0), 1.0)
    inside_move = 0.0 < (t - start) < LOOP_MOVE
    p = 10 * s**3 - 15 * s**4 + 6 * s**5
    pd = (30 * s**2 - 60 * s**3 + 30 * s**4) / LOOP_MOVE if inside_move else 0.0
    pdd = (60 * s - 180 * s**2 + 120 * s**3) / LOOP_MOVE**2 if inside_move else 0.0
    d = qb - qa
    return qa + p * d, pd * d, pdd * d


def loop_payload(t: float) -> float:
    return LOOP_PAYLOAD if t >= LOOP_PICK else 0.0


def loop_controller(robot):
    def control(t, alpha, alpha_dot):
        q, qd, qdd = loop_reference(t)
        tau_ff = robot.inverse_dynamics(q, qd, qdd, loop_payload(t))
        return tau_ff - KP * (robot.motor_angles(q) - alpha) + KD * (alpha_dot - robot.motor_rates(q, qd))

    return control


def cspr_loop(robot, controller, q0, duration, dt=1e-3, substeps=10):
    """The same loop on cspr's reduced model: RK4 with `substeps` steps per tick."""
    q, qd = q0.astype(float), np.zeros(4)
    rows = []
    for k in range(round(duration / dt)):
        t = k * dt
        payload = loop_payload(t)
        tau = controller(t, robot.motor_angles(q), robot.motor_rates(q, qd))
        rows.append((t, q, tau, robot.cable_tensions(q, qd, tau, payload)))
        for _ in range(substeps):
            q, qd = robot.rk4_step(q, qd, tau, dt / substeps, payload)
    t, qs, taus, ts = (np.array(x) for x in zip(*rows))
    return {"t": t, "q": qs, "tau": taus, "tension": ts}


def python_loop(robot):
    controller = loop_controller(robot)
    t0 = time.perf_counter()
    c = cspr_loop(robot, controller, LOOP_POSES[0], LOOP_END)
    wall_c = time.perf_counter() - t0
    plant = MujocoPlant(robot, LOOP_POSES[0])
    t0 = time.perf_counter()
    m = plant.run(controller, LOOP_END, payload=loop_payload)
    wall_m = time.perf_counter() - t0
    q_ref = np.array([loop_reference(t)[0] for t in c["t"]])
    return c, m, q_ref, wall_c, wall_m


def plot_loop(c, m, q_ref, path: Path) -> None:
    fig, ax = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    for i, name in enumerate("xyz"):
        ax[0].plot(c["t"], 1e3 * (c["q"][:, i] - q_ref[:, i]), label=f"e_{name} cspr")
        ax[0].plot(m["t"], 1e3 * (m["q"][:, i] - q_ref[:, i]), "--", label=f"e_{name} MuJoCo")
    ax[0].set_ylabel("tracking error, mm")
    ax[0].legend(fontsize=7, ncol=3)
    for i in range(3):
        ax[1].plot(c["t"], m["q"][:, i] - c["q"][:, i], label="xyz"[i])
    ax[1].plot(c["t"], m["q"][:, 3] - c["q"][:, 3], label="delta (rad)")
    ax[1].set_ylabel("MuJoCo - cspr, m")
    ax[1].legend(fontsize=7)
    for i in range(4):
        ax[2].plot(c["t"], c["tension"][:, i], label=f"T{i + 1} cspr")
        ax[2].plot(m["t"], m["tension"][:, i], "--", label=f"T{i + 1} MuJoCo")
    ax[2].axhline(0.0, color="k", lw=0.8)
    ax[2].set_ylabel("pair tension, N")
    ax[2].set_xlabel("t, s")
    ax[2].legend(fontsize=7, ncol=4)
    fig.suptitle("Closed loop at 1 kHz: feedforward + PD, pick at 1.2 s")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def closed_loop(robot):
    """The paper scenario (Table 3, default planner and controller) on both
    plants through cspr.simulate, 10 substeps of 1e-4 s per 1 ms tick; None
    when this build of cspr has no simulate."""
    if not hasattr(cspr, "simulate"):
        return None
    scenario = cspr.Scenario.paper()
    out = {}
    for name in ("cspr", "mujoco"):
        t0 = time.perf_counter()
        res = cspr.simulate(robot, scenario, substeps=10, plant=name)
        out[name] = (res, time.perf_counter() - t0)
    return out


def plot_scenario(rc, rm, path: Path) -> None:
    fig, ax = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    for i, name in enumerate("xyz"):
        ax[0].plot(rc.t, 1e3 * (rc.q[:, i] - rc.q_ref[:, i]), label=f"e_{name} cspr")
        ax[0].plot(rm.t, 1e3 * (rm.q[:, i] - rm.q_ref[:, i]), "--", label=f"e_{name} MuJoCo")
    ax[0].set_ylabel("tracking error, mm")
    ax[0].legend(fontsize=7, ncol=3)
    for i in range(4):
        ax[1].plot(rc.t, rm.q[:, i] - rc.q[:, i], label="xyz"[i] if i < 3 else "delta (rad)")
    ax[1].set_ylabel("MuJoCo - cspr, m")
    ax[1].legend(fontsize=7)
    for i in range(4):
        ax[2].plot(rc.t, rm.tension[:, i] - rc.tension[:, i], label=f"T{i + 1}")
    ax[2].set_ylabel("MuJoCo - cspr, N")
    ax[2].set_xlabel("t, s")
    ax[2].legend(fontsize=7)
    fig.suptitle("Paper scenario (Table 3) on both plants")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ----------------------------------------------------------------- report
def fmt(x: float) -> str:
    return f"{x:.2e}" if np.isfinite(x) else "-"


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return (
        f"{cpu}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}, "
        f"MuJoCo {mujoco.__version__}, cspr {cspr.__version__}"
    )


PAGE = "docs/validation.md"


class Page:
    """The page's lines, block by block (`w` appends to the current block)."""

    def __init__(self):
        self.blocks = {}
        self.measured = set()
        self.lines = None

    def block(self, name: str, measured: bool = False) -> None:
        """Starts block `name`; a `measured` one holds this machine's timings."""
        self.lines = self.blocks.setdefault(name, [])
        if measured:
            self.measured.add(name)

    def __call__(self, line: str) -> None:
        self.lines.append(line)

    def texts(self) -> dict:
        return {k: "\n".join(v).strip("\n") for k, v in self.blocks.items()}


def page_mujoco_version() -> str:
    with open(os.path.join(docblocks.ROOT, PAGE), encoding="utf-8") as f:
        m = re.search(r"MuJoCo ([0-9][\w.]*)", docblocks.block(f.read(), "validation-machine") or "")
    return m.group(1) if m else ""


def main() -> int:
    measured = set()

    def build(args) -> dict:
        if args.check and page_mujoco_version() != mujoco.__version__:
            raise docblocks.Skip(
                f"{PAGE} was made with MuJoCo {page_mujoco_version() or '?'}, "
                f"this is MuJoCo {mujoco.__version__}"
            )
        # MuJoCo writes its warnings (the unstable settings of the study) to MUJOCO_LOG.TXT in
        # the working directory: run in a temporary one. --check draws its images there too.
        cwd = os.getcwd()
        with tempfile.TemporaryDirectory() as tmp:
            os.chdir(tmp)
            try:
                img = Path(tmp) if args.check else Path(docblocks.ROOT) / "docs" / "img"
                page = report(img)
            finally:
                os.chdir(cwd)
        measured.update(page.measured)
        return page.texts()

    return docblocks.main(PAGE, build, __doc__, unchecked=measured)


def report(img: Path) -> Page:
    """Runs every comparison, draws the images into `img` and returns the page."""
    img.mkdir(parents=True, exist_ok=True)
    robot = cspr.Robot.paper()

    print("Fig. 6 ...")
    fig6 = compare(robot, FIG6_Q0, FIG6_TAU)
    e6 = fig6.errors()
    plot_run(fig6, "Fig. 6 test: MuJoCo against cspr (RK4, 1e-4 s)", img / "validation_fig6.png")

    print("gentle steps ...")
    steps = []
    for payload in (0.0, STEP_PAYLOAD):
        tau = robot.holding_torques(STEP_Q0, payload) + STEP_DTAU
        run = compare(robot, STEP_Q0, tau, payload)
        steps.append((payload, tau, run, run.errors()))
        plot_run(run, f"Gentle step, payload {payload:g} kg", img / f"validation_step_{int(payload * 1000)}g.png")

    print("statics ...")
    hold = robot.holding_torques(FIG6_Q0)
    plant = MujocoPlant(robot, FIG6_Q0)
    plant.step(hold, 10000)
    drift = np.abs(plant.pose()[0] - FIG6_Q0).max()
    static_t = plant.tensions()
    static_c = robot.cable_tensions(FIG6_Q0, np.zeros(4), hold)
    slack_q = np.array([0.6, 0.6, 0.4, 0.0])
    slack_tau = robot.holding_torques(slack_q)
    slack_tau[0] = -0.2  # drum 1 pays out faster than the end-effector can follow
    slack_plant = MujocoPlant(robot, slack_q)
    slack_plant.step(slack_tau, 20)
    slack_m = slack_plant.tensions()
    slack_c = robot.cable_tensions(slack_plant.pose()[0], slack_plant.pose_rate(), slack_tau)
    split_q = np.array([0.4, 0.8, 0.5, -0.15])
    split_hold = robot.holding_torques(split_q)
    split_plant = MujocoPlant(robot, split_q)
    split_plant.step(split_hold, 2000)
    split = split_plant.cable_tensions()
    split_pair = robot.cable_tensions(split_q, np.zeros(4), split_hold)

    print("settings ...")
    study, cspr_steps = settings_study(robot)
    print("constraint violation ...")
    viol = violation_check(robot)
    print("speed ...")
    speed = tick_speed(robot)
    print("closed loop ...")
    loop_c, loop_m, loop_ref, loop_wall_c, loop_wall_m = python_loop(robot)
    plot_loop(loop_c, loop_m, loop_ref, img / "validation_loop.png")
    loop = closed_loop(robot)

    w = Page()
    w.block("validation-intro")
    w("The paper checked its Simulink model against a multibody model in MSC-ADAMS (Fig. 6, agreement")
    w("within 2e-4). cspr is checked the same way against MuJoCo, an independent multibody engine, through")
    w("`cspr.mujoco`. Every number and figure on this page is written by `scripts/validate_mujoco.py`")
    w("(`pip install .[mujoco]` then `python scripts/validate_mujoco.py`); the pytest file")
    w("`python/tests/test_mujoco.py` asserts the same agreement.")
    w("")
    w.block("validation-machine", measured=True)
    w(f"Machine of this run: {machine()}.")
    w.block("validation-model")
    w("## The MuJoCo model")
    w("")
    w("`cspr.mujoco.model_xml(robot)` builds MJCF from the robot description alone (no reduced equations):")
    w("")
    w("- the end-effector is a free 6-DOF body with the robot's mass; `ixx`, `iyy` are the box values,")
    w("  `izz` the robot's `inertia_z`. A payload is a point mass at the box centre; `set_payload` changes")
    w("  `body_mass` (and `body_inertia` if an inertia is given) and calls `mj_setConst`, without which")
    w("  MuJoCo keeps the old subtree mass and computes wrong accelerations (the tests show it);")
    w("- the 8 cables are spatial tendons from a frame site to an end-effector site;")
    w("- each drum is a hinge joint with armature `J` and damping `nu`; a fixed tendon of length `r alpha`")
    w("  is the wound cable, and one tendon equality per cable imposes `L - L0 = r alpha` (`alpha > 0` pays")
    w("  out). `qpos0` is the home pose with the drums at 0, so `L0` are the home lengths and the drum")
    w("  angles equal cspr's motor angles;")
    w("- the motors are torque actuators on the drum joints with gear -1 (`tau > 0` reels in);")
    w("- the constraints are bilateral, as cspr's rigid cables: a MuJoCo cable can push. A pair tension <= 0")
    w("  means that pair would be slack, and neither model holds from then on; `tensions()` reports it. With")
    w(f"  drum 1 driven at {slack_tau[0]:.1f} N m from rest at {slack_q.tolist()} (others holding), after 2 ms MuJoCo")
    w(f"  gives T1 = {slack_m[0]:.5f} N, cspr {slack_c[0]:.5f} N at the same state;")
    w("- pair tensions are minus the sum of the two equality-constraint forces (`efc_force`) of the pair:")
    w("  the constraint `(L - L0) - r alpha` pushes the end-effector along `+dL/dq`, a cable in tension")
    w("  pulls it along `-dL/dq`. At rest under the holding torques they equal cspr's static tensions (below).")
    w("")
    w(f"Default settings: integrator RK4, time step 1e-4 s, cable constraints `solref = {default_solref(1e-4)}`")
    w("(direct stiffness k = 1e7 1/s^2 and critical damping b = 2 sqrt(k); for another time step h,")
    w(f"`default_solref(h)` scales k by (1e-4 / h)^2 to keep b h = 0.63), `solimp = {DEFAULT_SOLIMP}`,")
    w("Newton solver, tolerance 1e-12, up to 100 iterations, dense Jacobians (faster than sparse at this size),")
    w("contacts disabled.")
    w("")
    w.block("validation-statics")
    w("## Statics and tension sign")
    w("")
    w(f"At {pose(FIG6_Q0)} under cspr's holding torques ({hold[0]:.6f} N m each), after 1 s the MuJoCo")
    w(f"end-effector has moved {fmt(drift)} m; its pair tensions are {np.array2string(static_t, precision=6)} N,")
    w(f"cspr's {np.array2string(static_c, precision=6)} N (difference {fmt(np.abs(static_t - static_c).max())} N).")
    w("")
    w("cspr's model has pair tensions only: how a pair's tension splits between its upper and lower cable")
    w("is statically indeterminate for rigid cables (a parallelogram can carry a self-stress, equal and")
    w("opposite in its two cables). MuJoCo fixes the split through its constraint compliance, which is")
    w("not a model of real cable elasticity. At rest at (0.4, 0.8, 0.5, -0.15) under the holding torques:")
    w("")
    w("| pair | cspr pair tension | MuJoCo pair tension | MuJoCo upper cable | MuJoCo lower cable |")
    w("|---|---|---|---|---|")
    for i in range(4):
        w(f"| {i + 1} | {split_pair[i]:.6f} N | {split[i].sum():.6f} N | {split[i, 0]:.4f} N | {split[i, 1]:.4f} N |")
    w("")
    w("The pair sums agree; a negative entry in MuJoCo's split would be a cable pushing, so")
    w("`MujocoPlant.cable_tensions()` is no evidence about single cables going slack. Pair 2 at that pose")
    w("holds almost nothing, which both models report alike.")
    w("")
    w.block("validation-fig6")
    w(f"## Fig. 6: step torques from {pose(FIG6_Q0)}")
    w("")
    w(f"tau_i = {cspr.paper.FIG6_TAU0:g} + {cspr.paper.FIG6_TAU_STEP:g} (i - 1) N m, from rest. cspr: `robot.rk4_step` at 1e-4 s; MuJoCo: default settings;")
    w(f"both sampled at every 1e-4 s step. Run: {fig6.stop}.")
    w("")
    w("| quantity | max difference MuJoCo - cspr |")
    w("|---|---|")
    w(f"| position x, y, z | {fmt(e6['pos'])} m |")
    w(f"| yaw delta | {fmt(e6['yaw'])} rad |")
    w(f"| drum angle | {fmt(e6['alpha'])} rad |")
    w(f"| pair tension, whole run | {fmt(e6['tension'])} N ({fmt(e6['tension_rel'])} relative) |")
    w(f"| pair tension, t > {SETTLE:g} s | {fmt(e6['tension_late'])} N |")
    w(f"| MuJoCo roll and pitch (cspr: 0) | {fmt(e6['roll_pitch'])} rad |")
    w("")
    k_top = int(np.argmax(fig6.q_c[:, 2]))
    w(f"The end-effector rises to z = {fig6.q_c[k_top, 2]:.3f} m at t = {fig6.t[k_top]:.3f} s and")
    w(f"ends at {np.array2string(fig6.q_c[-1], precision=4)} (cspr); the smallest pair tension is")
    w(f"{fig6.tension_c.min():.3f} N (cspr), {fig6.tension_m.min():.3f} N (MuJoCo). The paper's agreement was 2e-4.")
    above = np.nonzero(fig6.q_c[:, 2] + robot.ee_height / 2 > robot.frame_height)[0]
    if above.size:
        w(f"The run stops only at the frame box for the end-effector centre; from t = {fig6.t[above[0]]:.3f} s")
        w("the upper attachments are above the frame exits (z + h/2 > H), a pose a real robot could not")
        w("reach (its end-effector would meet the pulleys). Both models describe the same rigid-cable")
        w("mechanics there, so the comparison holds over the whole run, but it is a model check, not a")
        w("prediction of the real robot after that time.")
    w("The largest tension difference is in the first milliseconds: the torques step at t = 0, the reduced")
    w("model's tensions jump at once, and MuJoCo's soft constraints need about 1/sqrt(k) = 0.3 ms per")
    w("e-fold to settle (the regularisation makes the first force short of the jump by a fraction of order")
    w("(1 - d), larger for smaller d: solimp 0.99 in the settings table).")
    w("")
    w("![Fig. 6 comparison](img/validation_fig6.png)")
    w("")
    w.block("validation-steps")
    w("## Gentle step around the holding torque")
    w("")
    w(f"From rest at {STEP_Q0.tolist()}, tau = holding torque + {STEP_DTAU.tolist()} N m, for 1 s; every 1e-4 s.")
    w("")
    w("| payload | position | yaw | pair tension (t > 0.01 s) | pair tension (all) | roll, pitch |")
    w("|---|---|---|---|---|---|")
    for payload, _tau, _run, e in steps:
        w(
            f"| {payload:g} kg | {fmt(e['pos'])} m | {fmt(e['yaw'])} rad | {fmt(e['tension_late'])} N "
            f"| {fmt(e['tension'])} N | {fmt(e['roll_pitch'])} rad |"
        )
    w("")
    for payload, *_ in steps:
        w(f"![Gentle step, payload {payload:g} kg](img/validation_step_{int(payload * 1000)}g.png)")
        w("")
    w.block("validation-stretch")
    w("## Where the difference comes from: the stretch of soft constraints")
    w("")
    w("MuJoCo imposes an equality constraint through a reference acceleration on `J qacc`,")
    w("`aref = -b v - k r` (r the violation), and leaves out the velocity-product term `dJ/dt q'` of the")
    w("cable's second derivative. In steady motion each cable therefore stretches by about")
    w("`r = (dJ/dt q')_i / k`, its centripetal term over the stiffness, so the end-effector lags the drums")
    w("by an amount proportional to 1/k. Measured after 0.5 s of the Fig. 6 motion (largest cable):")
    w("")
    w("| k, 1/s^2 | measured violation | predicted (dJ/dt q')/k |")
    w("|---|---|---|")
    for k, meas, pred in viol:
        i = int(np.argmax(np.abs(meas)))
        w(f"| {k:.0e} | {fmt(meas[i])} m | {fmt(pred[i])} m |")
    w("")
    w("A stiffer constraint shrinks this stretch but, at a fixed time step, the constraint's own dynamics")
    w("(rates up to b) is integrated less accurately and the tensions get noisier; RK4's stability interval")
    w("on the negative real axis ends near b h = 2.79, and the row with b h = 4 in the table below blows up.")
    w("k = 1e7 (b h = 0.63) at 1e-4 s keeps the position within 1e-6 m and the tension within 1e-4 N after")
    w("the first step, hence the default.")
    w("")
    w.block("validation-settings")
    w("## Settings: solref, solimp, time step, integrator")
    w("")
    w("The Fig. 6 run, sampled every 1 ms, against cspr at 1e-4 s (converged: see the cspr table below).")
    w("The first sample is at 1 ms, after most of the first-step tension transient; the wall time of each")
    w("MuJoCo run follows the table.")
    w("")
    w("| MuJoCo settings | position | yaw | tension (all) | tension (t > 0.01 s) | roll, pitch | run |")
    w("|---|---|---|---|---|---|---|")
    for name, e, _wall, stop in study:
        w(
            f"| {name} | {fmt(e['pos'])} m | {fmt(e['yaw'])} rad | {fmt(e['tension'])} N | "
            f"{fmt(e['tension_late'])} N | {fmt(e['roll_pitch'])} rad | {stop} |"
        )
    w.block("validation-settings-wall", measured=True)
    w("Wall time of each MuJoCo run of the table, in this run: "
      + "; ".join(f"{name}: {wall:.2f} s" for name, _e, wall, _stop in study) + ".")
    w.block("validation-settings-steps")
    w("cspr's own step, against MuJoCo with the default settings, at the same 1 ms samples, and against")
    w("cspr at 1e-4 s (its integration error):")
    w("")
    w("| cspr RK4 step | position vs MuJoCo | yaw vs MuJoCo | tension vs MuJoCo | position vs cspr at 1e-4 s |")
    w("|---|---|---|---|---|")
    for h, e, own in cspr_steps:
        w(f"| {h:g} s | {fmt(e['pos'])} m | {fmt(e['yaw'])} rad | {fmt(e['tension'])} N | {fmt(own)} m |")
    w("")
    w("On this motion cspr's step error is far below the difference between the engines at any step here.")
    w("")
    w("- The position difference follows 1/k (the stretch above) and hardly depends on solimp or the step.")
    w("- The tension difference after the first step grows with k at a fixed step (the constraint's fast")
    w("  dynamics is resolved less well) and falls with the step; solimp's impedance d scales the initial")
    w("  tension transient by (1 - d).")
    w("- MuJoCo's default softness (solref 0.02 s) lets the cables stretch by millimetres.")
    w("- Euler and implicitfast are first order: their error is set by the step, not by the constraints.")
    coarse = next(e for name, e, *_ in study if name.startswith("time step 1e-3 s, default"))
    w("- At 1e-3 s (one MuJoCo step per 1 kHz tick) k = 1e7 is unstable and `default_solref` softens it")
    w(f"  to 1e5: the difference grows to {fmt(coarse['pos'])} m. For validation, use 1e-4 s (10 steps per tick).")
    w("")
    w.block("validation-speed", measured=True)
    w("## Speed of one 1 kHz tick")
    w("")
    w("One tick is 1 ms of plant time under a held torque, called from Python as a user's control loop")
    w("would; best of 5 runs of 500 ticks in this run (the machine is shared, so the best is the least")
    w("disturbed):")
    w("")
    w("| plant | per tick |")
    w("|---|---|")
    w(f"| cspr, 10 RK4 steps of 1e-4 s (`robot.rk4_step`, 10 calls) | {speed['cspr'] * 1e6:.1f} us |")
    w(f"| cspr, 1 RK4 step of 1e-3 s | {speed['cspr_one_step'] * 1e6:.1f} us |")
    w(f"| MuJoCo, 10 RK4 steps of 1e-4 s (`plant.step(tau, 10)`) | {speed['mujoco'] * 1e6:.1f} us |")
    w(f"| MuJoCo, `mj_step(m, d, nstep=10)` directly | {speed['mujoco_raw'] * 1e6:.1f} us |")
    w("")
    w(f"Ratio MuJoCo / cspr at the same step (10 x 1e-4 s): {speed['mujoco'] / speed['cspr']:.1f}.")
    w("Both are driven from Python here. cspr's figure is mostly the cost of one Python call per RK4 step")
    w("(compare the single 1e-3 s step); the Rust tick without Python calls is timed by the criterion")
    w("benches in `benches/`. MuJoCo's is its own RK4 with a constraint solve at each of the 4 stages.")
    w("")
    if loop is not None:
        n = len(loop["cspr"][0].t)
        per_c, per_m = loop["cspr"][1] / n, loop["mujoco"][1] / n
        w(f"In the paper scenario below, run by `cspr.simulate` with 10 substeps ({n} ticks; planning, controller and")
        w(f"log included): {per_c * 1e6:.1f} us per tick on cspr's plant (Rust, no Python in the loop) and")
        w(f'{per_m * 1e6:.0f} us on `plant="mujoco"` (per substep a tension evaluation and a Python `step`')
        w(f"call), a ratio of {per_m / per_c:.0f}.")
        w("")
    w.block("validation-loop")
    w("## Closed loop")
    w("")
    dq = np.abs(loop_m["q"] - loop_c["q"])
    dT = np.abs(loop_m["tension"] - loop_c["tension"])
    smooth = (loop_c["t"] > 0.0) & ~np.isclose(loop_c["t"], LOOP_PICK)
    ec = np.abs(loop_c["q"] - loop_ref)
    em = np.abs(loop_m["q"] - loop_ref)
    ticks = len(loop_c["t"])
    w("A 1 kHz loop written in Python drives both plants through the same code path: `MujocoPlant.run`")
    w("against the same loop on `robot.rk4_step` (10 RK4 steps per tick). Reference: quintic moves")
    w(f"{LOOP_POSES[0].tolist()} -> {np.round(LOOP_POSES[1], 4).tolist()} (0-1 s), hold, pick {LOOP_PAYLOAD} kg")
    w(f"at {LOOP_PICK} s, move to {LOOP_POSES[2].tolist()} ({LOOP_PICK}-{LOOP_PICK + LOOP_MOVE} s),")
    w(f"hold to {LOOP_END} s. Controller: docs/model.md section 3 with feedforward by inverse dynamics (known payload),")
    w(f"PD on the drum angles with Kp = {KP} N m/rad and damping on the rate error, Kd = {KD} N m s/rad (eq 26).")
    w("")
    w("| quantity | value |")
    w("|---|---|")
    w(f"| max difference MuJoCo - cspr, position | {fmt(dq[:, :3].max())} m |")
    w(f"| max difference MuJoCo - cspr, yaw | {fmt(dq[:, 3].max())} rad |")
    w(f"| max difference MuJoCo - cspr, pair tension | {fmt(dT.max())} N |")
    w(f"| the same, except at t = 0 and at the pick (torque jumps) | {fmt(dT[smooth].max())} N |")
    w(f"| max tracking error x, y, z: cspr / MuJoCo | {fmt(ec[:, :3].max())} / {fmt(em[:, :3].max())} m |")
    w(f"| max tracking error delta: cspr / MuJoCo | {fmt(ec[:, 3].max())} / {fmt(em[:, 3].max())} rad |")
    k_min, i_min = np.unravel_index(np.argmin(loop_c["tension"]), loop_c["tension"].shape)
    w(
        f"| min pair tension: cspr / MuJoCo | {loop_c['tension'].min():.3f} / {loop_m['tension'].min():.3f} N "
        f"(pair {i_min + 1}, t = {loop_c['t'][k_min]:.3f} s) |"
    )
    w(f"| MuJoCo roll, pitch | {fmt(np.abs(loop_m['roll_pitch']).max())} rad |")
    w.block("validation-loop-wall", measured=True)
    w(
        f"Wall time per tick of this loop, controller included, in this run: cspr "
        f"{loop_wall_c / ticks * 1e6:.0f} us, MuJoCo {loop_wall_m / ticks * 1e6:.0f} us."
    )
    w.block("validation-loop-notes")
    w("The poses are object 4's pick and place poses of Table 3. Close to the frame corner one pair comes")
    w("near slack (the minimum in the table); both plants agree on it. The tracking error is that of the")
    w("zero-order hold: with this feedforward the controller is exact inverse dynamics.")
    w("")
    w("![Closed loop](img/validation_loop.png)")
    w("")
    w.block("validation-scenario")
    w("### The paper scenario")
    w("")
    if loop is None:
        w('Not run: this build has no `cspr.simulate` (with `plant="mujoco"`) yet. `MujocoPlant` is ready to be')
        w("driven from a Python loop: `step(tau, n)`, `drums()` for the encoders, `pose()`, `pose_rate()`,")
        w("`tensions()`, `set_payload(kg)` at pick and release, or `run(controller, duration)`.")
    else:
        (rc, tc), (rm, tm) = loop["cspr"], loop["mujoco"]
        plot_scenario(rc, rm, img / "validation_scenario.png")
        sc, sm = (r.summary()["overall"] for r in (rc, rm))
        w("`cspr.simulate(robot, cspr.Scenario.paper(), substeps=10, plant=...)` with the default planner and")
        w('controller, on cspr\'s plant and on `plant="mujoco"` (time step 1e-3 s / 10). Both log the pair')
        w("tensions at the start of each substep under the held torque: cspr's rigid plant from the first RK4")
        w("stage, the MuJoCo plant by `MujocoPlant.tensions(tau)` before each `step(tau, 1)` (the plant object")
        w("protocol). A tension difference is therefore a difference of the models, not of the sampling instant.")
        w("")
        w('| quantity | cspr | `plant="mujoco"` |')
        w("|---|---|---|")
        dq_m = np.abs(rm.q - rc.q)
        dt_m = np.abs(rm.tension - rc.tension).max(axis=1)
        w(f"| max position difference from cspr | | {fmt(dq_m[:, :3].max())} m |")
        w(f"| max yaw difference from cspr | | {fmt(dq_m[:, 3].max())} rad |")
        w(f"| max tension difference from cspr | | {fmt(dt_m.max())} N |")
        w(f"| median tension difference | | {fmt(np.median(dt_m))} N |")
        for key, label, unit in (
            ("max_error_3d", "max 3D tracking error", "m"),
            ("max_error_delta", "max yaw error", "rad"),
        ):
            w(f"| {label} | {fmt(sc[key])} {unit} | {fmt(sm[key])} {unit} |")
        w(f"| min pair tension | {sc['min_tension']:.4f} N | {sm['min_tension']:.4f} N |")
        w(f"| slack time | {sc['slack_time']:.4f} s | {sm['slack_time']:.4f} s |")
        n_c, n_m = (len(x["slack_intervals"]) for x in (sc, sm))
        w(f"| slack intervals | {n_c} | {n_m} |")
        same_pairs = n_c == n_m and all(
            a["pair"] == b["pair"] for a, b in zip(sc["slack_intervals"], sm["slack_intervals"])
        )
        if same_pairs:
            d_edge = max(
                max(abs(a["start"] - b["start"]), abs(a["end"] - b["end"]))
                for a, b in zip(sc["slack_intervals"], sm["slack_intervals"])
            )
            w(f"| max shift of a slack interval's start or end | | {fmt(d_edge)} s |")
        w.block("validation-scenario-wall", measured=True)
        w(f"Wall time of the two runs, in this run: cspr {tc:.2f} s, MuJoCo {tm:.2f} s.")
        w.block("validation-scenario-notes")
        w("The tensions agree to the soft constraints' transient after each torque change.")
        w("")
        w("Where the scenario drives a pair slack (a negative tension: neither model holds there), the plants")
        if same_pairs and d_edge == 0.0:
            w("report the same slack intervals: the same pairs, starting and ending at the same substeps.")
        elif same_pairs:
            w("report the same slack intervals, pair by pair, shifted by at most the time in the table.")
        else:
            w("do not report the same slack intervals (the counts or pairs differ): a tension that grazes zero by")
            w("less than the tension difference is slack on one plant only.")
        w("")
        w("![Paper scenario on both plants](img/validation_scenario.png)")
    return w


if __name__ == "__main__":
    sys.exit(main())
