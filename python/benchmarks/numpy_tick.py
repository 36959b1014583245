"""The 1 kHz closed-loop tick in plain numpy, timed against cspr in the same run.

A Python user's transcription of docs/model.md: cable vectors, the structure
matrix A(Q) and its time derivative, the reduced dynamics solved with
np.linalg.solve, RK4 with the torque held, and the controller (reference IK,
A(Q*), paper feedforward r A^-1 (M Q*'' - w_g), cascade PD on the measured
drum rate, known mass, gains of eq (26)). Not part of the library.

It first checks that it computes the same thing as cspr (the final state of
a 1 s run agrees to rounding), then times, per tick, the numpy loop and
cspr.track on the same reference, with 1 and with 10 RK4 substeps, and
prints the ratio.

    python python/benchmarks/numpy_tick.py [--ticks 1000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import cspr

# Table 2 with the same-side geometry of docs/model.md.
W = L = H = 1.2
w, l, h = 0.1, 0.2, 0.2
M_E, I_Z = 1.0, 1.0 * (0.1**2 + 0.2**2) / 12
J, NU, R, G = 2.6e-4, 2.1e-2, 0.075, 9.81
EXITS = np.array([[0, 0, H], [W, 0, H], [W, L, H], [0, L, H]], dtype=float)
ATTACH = np.array([[-w / 2, -l / 2, h / 2], [w / 2, -l / 2, h / 2],
                   [w / 2, l / 2, h / 2], [-w / 2, l / 2, h / 2]])


def levers(delta):
    c, s = np.cos(delta), np.sin(delta)
    rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return ATTACH @ rz.T  # rows: R_z(delta) b_i


def cables(q):
    lev = levers(q[3])
    vec = EXITS - q[:3] - lev  # rows l_i, EE to frame
    length = np.linalg.norm(vec, axis=1)
    unit = vec / length[:, None]
    return lev, length, unit


def structure(q):
    lev, length, unit = cables(q)
    a = np.empty((4, 4))
    a[:3] = unit.T
    a[3] = lev[:, 0] * unit[:, 1] - lev[:, 1] * unit[:, 0]
    return a, length, lev, unit


def structure_dot(q, qd, length, lev, unit):
    lev_d = qd[3] * np.column_stack([-lev[:, 1], lev[:, 0], np.zeros(4)])
    vec_d = -(qd[:3] + lev_d)
    unit_d = (vec_d - unit * np.sum(unit * vec_d, axis=1)[:, None]) / length[:, None]
    ad = np.empty((4, 4))
    ad[:3] = unit_d.T
    ad[3] = (lev_d[:, 0] * unit[:, 1] + lev[:, 0] * unit_d[:, 1]
             - lev_d[:, 1] * unit[:, 0] - lev[:, 1] * unit_d[:, 0])
    return ad


L0 = cables(np.array([W / 2, L / 2, H / 2, 0.0]))[1]


def mass_matrix(payload):
    m = M_E + payload
    return np.diag([m, m, m, I_Z]), np.array([0.0, 0.0, -m * G, 0.0])


def derivative(x, tau, payload):
    """(x', tensions) of the rigid-cable model, x = (Q, Q')."""
    q, qd = x[:4], x[4:]
    a, length, lev, unit = structure(q)
    ad = structure_dot(q, qd, length, lev, unit)
    m, wg = mass_matrix(payload)
    lhs = m + J * a @ a.T / R**2
    rhs = a @ tau / R - a @ (J * ad.T + NU * a.T) @ qd / R**2 + wg
    qdd = np.linalg.solve(lhs, rhs)
    alpha_d = -a.T @ qd / R
    alpha_dd = -(a.T @ qdd + ad.T @ qd) / R
    tension = (tau + J * alpha_dd + NU * alpha_d) / R
    return np.concatenate([qd, qdd]), tension


def rk4(x, tau, payload, dt):
    k1, tension = derivative(x, tau, payload)
    k2, _ = derivative(x + 0.5 * dt * k1, tau, payload)
    k3, _ = derivative(x + 0.5 * dt * k2, tau, payload)
    k4, _ = derivative(x + dt * k3, tau, payload)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4), tension


def control(q_ref, qdd_ref, payload, alpha, alpha_d, kp, kd):
    a, length, _, _ = structure(q_ref)
    alpha_ref = (length - L0) / R
    m, wg = mass_matrix(payload)
    tau_ff = R * np.linalg.solve(a, m @ qdd_ref - wg)
    return tau_ff - kp * (alpha_ref - alpha) + kd * alpha_d


def tick(x, q_ref, qdd_ref, payload, kp, kd, dt, substeps):
    """One control period: measure, control, integrate with the torque held."""
    q, qd = x[:4], x[4:]
    a, length, _, _ = structure(q)
    alpha = (length - L0) / R
    alpha_d = -a.T @ qd / R
    tau = control(q_ref, qdd_ref, payload, alpha, alpha_d, kp, kd)
    tension_min = np.full(4, np.inf)
    for _ in range(substeps):
        x, tension = rk4(x, tau, payload, dt / substeps)
        tension_min = np.minimum(tension_min, tension)
    return x, tau, tension_min


def run_numpy(ref, n, kp, kd, dt, substeps):
    x = np.concatenate([ref["q"][0], np.zeros(4)])
    for k in range(n):
        x, _, _ = tick(x, ref["q"][k], ref["qdd"][k], ref["payload"][k], kp, kd, dt, substeps)
    return x


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=5, help="best of this many timings")
    args = ap.parse_args()
    n, dt = args.ticks, 1e-3

    robot = cspr.Robot.paper()
    kp, kd = cspr.tune_cascade_pd(robot, 260.0, 72.0)
    pd = cspr.CascadePD(kp, kd)
    full = cspr.Scenario.paper().plan(robot).sample(dt)
    ref = {k: full[k][:n] for k in ("q", "qd", "qdd", "payload")}

    def run_cspr(substeps):
        return cspr.track(robot, ref["q"], ref["qd"], ref["qdd"], ref["payload"], pd,
                          dt=dt, substeps=substeps)

    def best(f):
        times = []
        for _ in range(args.repeat):
            t = time.perf_counter()
            f()
            times.append(time.perf_counter() - t)
        return min(times)

    print(f"{n} ticks of the paper plan, dt = {dt} s, best of {args.repeat}")
    print(f"{'substeps':>8} {'numpy us/tick':>14} {'cspr us/tick':>13} {'ratio':>8} {'max |dx|':>10}")
    for substeps in (1, 10):
        # The same computation: the final states agree to rounding.
        r = run_cspr(substeps)
        q_end, qd_end = r.final_state
        x_np = run_numpy(ref, n, kp, kd, dt, substeps)
        diff = float(np.max(np.abs(x_np - np.concatenate([q_end, qd_end]))))
        assert diff < 1e-9, f"numpy and cspr disagree by {diff}"
        t_np = best(lambda: run_numpy(ref, n, kp, kd, dt, substeps)) / n
        t_cs = best(lambda: run_cspr(substeps)) / n
        print(f"{substeps:>8} {t_np * 1e6:>14.1f} {t_cs * 1e6:>13.3f} {t_np / t_cs:>7.0f}x {diff:>10.1e}")


if __name__ == "__main__":
    main()
