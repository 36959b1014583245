"""cspr's reduced model against the independent MuJoCo multibody model (cspr.mujoco).

Tolerances are the agreement measured by scripts/validate_mujoco.py
(docs/validation.md) with a margin of about 2x, and each has its cause:
with the default settings (RK4, 1e-4 s, solref k = 1e7) the position
difference is the stretch of MuJoCo's soft cable constraints, about
(dJ/dt q')/k, 4.4e-7 m in the fast Fig. 6 motion and 8e-10 m in a gentle step;
the tension difference after the first 10 ms is the integration error of the
constraints' fast dynamics (7.5e-5 N in Fig. 6).
"""

import json

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import cspr  # noqa: E402
from cspr.mujoco import MujocoPlant, MujocoUnstableError, model_xml  # noqa: E402

H = 1e-4
FIG6_Q0 = cspr.paper.FIG6_Q0
FIG6_TAU = cspr.paper.FIG6_TAU


def run_both(robot, q0, tau, duration, payload=0.0, plant=None, h=H):
    """cspr RK4 and MuJoCo at the same step h under a held torque; per-step arrays."""
    plant = plant or MujocoPlant(robot, q0, timestep=h, payload=payload)
    q, qd = np.asarray(q0, float), np.zeros(4)
    rows = []
    for k in range(round(duration / h)):
        q, qd = robot.rk4_step(q, qd, tau, h, payload)
        plant.step(tau, 1)
        qm, rp = plant.pose()
        rows.append(((k + 1) * h, q, qm, rp, robot.cable_tensions(q, qd, tau, payload), plant.tensions()))
    t, qc, qm, rp, tc, tm = (np.array(x) for x in zip(*rows))
    return t, qc, qm, rp, tc, tm


def test_model_structure(robot):
    m = mujoco.MjModel.from_xml_string(model_xml(robot))
    assert (m.ntendon, m.neq, m.nu, m.nv) == (12, 8, 4, 10)
    assert all(m.tendon_num[:8] == 2)  # spatial: two sites each
    assert np.all(m.actuator_gear[:, 0] == -1.0)
    ee = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "end_effector")
    w, l, h, mass = robot.ee_width, robot.ee_length, robot.ee_height, robot.mass
    assert m.body_mass[ee] == mass
    np.testing.assert_allclose(
        m.body_inertia[ee], [mass * (l * l + h * h) / 12, mass * (w * w + h * h) / 12, robot.inertia_z], rtol=1e-15
    )
    # Reference lengths are cspr's home lengths; the drum inertia about its axis is J.
    np.testing.assert_allclose(m.tendon_length0[:8], np.repeat(robot.home_lengths, 2), rtol=0, atol=1e-15)
    drum = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"drum{i}") for i in range(4)]
    dof = m.jnt_dofadr[drum]
    body = m.jnt_bodyid[drum]
    np.testing.assert_allclose(m.dof_armature[dof] + m.body_inertia[body, 0], robot.drum_inertia, rtol=1e-14)
    np.testing.assert_array_equal(m.dof_damping[dof], robot.drum_friction)
    np.testing.assert_array_equal(m.opt.gravity, [0.0, 0.0, -robot.gravity])
    # A cspr.Robot and its JSON dict give the same model.
    assert model_xml(json.loads(robot.to_json())) == model_xml(robot)


def test_initial_state_matches_cspr_kinematics(robot):
    q0 = np.array([0.45, 0.72, 0.35, 0.12])
    qd0 = np.array([0.1, -0.05, 0.2, 0.3])
    plant = MujocoPlant(robot, q0, qd0=qd0)
    q, rp = plant.pose()
    np.testing.assert_allclose(q, q0, atol=1e-15)
    np.testing.assert_allclose(rp, 0.0, atol=1e-15)
    alpha, alpha_d = plant.drums()
    np.testing.assert_allclose(alpha, robot.motor_angles(q0), atol=1e-13)
    np.testing.assert_allclose(alpha_d, robot.motor_rates(q0, qd0), atol=1e-13)
    np.testing.assert_allclose(plant.pose_rate(), qd0, atol=1e-15)
    assert np.abs(plant.constraint_violation()).max() < 1e-15


@pytest.mark.parametrize("payload", [0.0, 0.25])
@pytest.mark.parametrize("q0", [[0.6, 0.6, 0.2, 0.0], [0.4, 0.8, 0.5, -0.15]])
def test_holding_torque_holds_and_tensions_match_statics(robot, q0, payload):
    q0 = np.array(q0)
    hold = robot.holding_torques(q0, payload)
    plant = MujocoPlant(robot, q0, payload=payload)
    plant.step(hold, 2000)
    q, rp = plant.pose()
    # Measured: drift 4e-10 to 7e-10 m (the constraints' static stretch, about R f / k);
    # roll and pitch up to 5.6e-9 rad (upper and lower cables stretch unequally).
    assert np.abs(q - q0).max() < 2e-9
    assert np.abs(rp).max() < 1e-8
    tension = plant.tensions()
    static = robot.cable_tensions(q0, np.zeros(4), hold, payload)
    assert np.all(tension > 0.0)  # sign: a holding cable pulls
    # Measured: 6e-9 N (pair 2 of the second pose holds only 3e-3 N: an absolute bound).
    np.testing.assert_allclose(tension, static, rtol=0, atol=3e-8)


def test_tension_sign_and_drum_direction(robot):
    # More torque than holding reels in (alpha falls) and raises the tension;
    # no torque lets the end-effector fall, paying the cables out.
    q0 = np.array([0.6, 0.6, 0.4, 0.0])
    hold = robot.holding_torques(q0)
    up, down = MujocoPlant(robot, q0), MujocoPlant(robot, q0)
    up.step(hold + 0.05, 100)
    down.step(np.zeros(4), 100)
    assert np.all(up.drums()[1] < 0.0) and up.pose()[0][2] > q0[2]
    assert np.all(down.drums()[1] > 0.0) and down.pose()[0][2] < q0[2]
    assert np.all(up.tensions() > robot.cable_tensions(q0, np.zeros(4), hold))
    np.testing.assert_allclose(up.tensions(), robot.cable_tensions(*_reduced_state(robot, up), hold + 0.05), rtol=1e-4)


def test_slack_is_reported_not_hidden(robot):
    # The cable constraints are bilateral, as cspr's rigid cables: a drum that
    # pays out faster than the end-effector can follow gives a negative pair
    # tension in both models, and tensions() reports it.
    q0 = np.array([0.6, 0.6, 0.4, 0.0])
    tau = robot.holding_torques(q0)
    tau[0] = -0.2
    plant = MujocoPlant(robot, q0)
    plant.step(tau, 20)
    tension = plant.tensions()
    assert tension[0] < -2.0 and np.all(tension[1:] > 0.0)
    # Measured 4e-6 N after 2 ms (the first-step transient has settled).
    np.testing.assert_allclose(tension, robot.cable_tensions(*_reduced_state(robot, plant), tau), atol=2e-5)
    # Under other torques at the same state (what the next step would start with); the
    # state's constraint stretch belongs to the old torques (the first-step transient): measured 5.0e-4 N.
    other = robot.holding_torques(q0)
    np.testing.assert_allclose(
        plant.tensions(other), robot.cable_tensions(*_reduced_state(robot, plant), other), atol=1e-3
    )
    np.testing.assert_array_equal(plant.tensions(), tension)  # evaluating under other torques changed nothing


def _reduced_state(robot, plant):
    return plant.pose()[0], plant.pose_rate()


def test_fig6_agreement(robot):
    t, qc, qm, rp, tc, tm = run_both(robot, FIG6_Q0, FIG6_TAU, 1.0)
    assert tc.min() > 0.0 and tm.min() > 0.0  # no slack within 1 s (docs/validation.md)
    assert np.abs(qm[:, :3] - qc[:, :3]).max() < 1e-6  # measured 4.4e-7 m
    assert np.abs(qm[:, 3] - qc[:, 3]).max() < 1e-7  # measured 4.7e-8 rad
    assert np.abs(rp).max() < 2e-8  # measured 6.4e-9 rad
    late = t > 0.01
    assert np.abs(tm[late] - tc[late]).max() < 2e-4  # measured 7.5e-5 N
    assert np.abs(tm - tc).max() < 1e-3  # measured 3.7e-4 N, the first steps after the torque step


def test_default_solref_follows_the_time_step(robot):
    # At 1e-3 s (one step per 1 kHz tick) k = 1e5 keeps RK4 stable; the
    # stretch grows as 1/k: measured 4.4e-5 m in Fig. 6 (4.4e-7 m at 1e-4 s).
    t, qc, qm, _, tc, tm = run_both(robot, FIG6_Q0, FIG6_TAU, 1.0, h=1e-3)
    assert np.abs(qm[:, :3] - qc[:, :3]).max() < 1e-4
    assert np.abs(tm[t > 0.01] - tc[t > 0.01]).max() < 3e-3  # measured 1.4e-3 N


def test_position_difference_is_the_constraint_stretch(robot):
    # The cause of the Fig. 6 difference: each cable stretches by (dJ/dt q')/k.
    for k in (1e6, 1e7):
        plant = MujocoPlant(robot, FIG6_Q0, solref=(-k, -2.0 * np.sqrt(k)))
        plant.step(FIG6_TAU, 3000)
        np.testing.assert_allclose(plant.constraint_violation(), plant.velocity_product() / k, rtol=0.02)


@pytest.mark.parametrize("payload", [0.0, 0.25])
def test_gentle_step_agreement(robot, payload):
    q0 = np.array([0.5, 0.7, 0.4, 0.1])
    tau = robot.holding_torques(q0, payload) + np.array([0.02, -0.01, 0.01, -0.02])
    t, qc, qm, _, tc, tm = run_both(robot, q0, tau, 0.5, payload)
    assert np.abs(qm - qc).max() < 2e-9  # measured 8.4e-10 m, 7.8e-10 rad over 1 s
    assert np.abs(tm[t > 0.01] - tc[t > 0.01]).max() < 2e-7  # measured 9.3e-8 N


def test_any_robot_geometry(robot):
    # Another frame and box, an I_z unrelated to the box, four different drums.
    p = json.loads(robot.to_json())
    big_w, big_l, big_h, w, l, h = 1.5, 1.0, 1.3, 0.12, 0.18, 0.16
    p["frame"] = {"width": big_w, "length": big_l, "height": big_h}
    p["end_effector"].update(width=w, length=l, height=h, mass=1.4, inertia_z=0.01)
    corners = [(0.0, 0.0), (big_w, 0.0), (big_w, big_l), (0.0, big_l)]
    for i, pair in enumerate(p["pairs"]):
        x, y = corners[i]
        dx, dy = (-w / 2, w / 2, w / 2, -w / 2)[i], (-l / 2, -l / 2, l / 2, l / 2)[i]
        pair.update(exit_upper=[x, y, big_h], exit_lower=[x, y, big_h - h])
        pair.update(attach_upper=[dx, dy, h / 2], attach_lower=[dx, dy, -h / 2])
    for i, drum in enumerate(p["drums"]):
        drum.update(inertia=2e-4 * (1 + 0.3 * i), friction=0.015 + 0.005 * i, radius=0.05 + 0.01 * i)
    p["gravity"] = 9.80665
    other = cspr.Robot.from_dict(p)
    m = MujocoPlant(other, other.home).model
    ee = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "end_effector")
    assert m.body_inertia[ee, 2] == 0.01 and m.body_mass[ee] == 1.4
    q0 = np.array([0.7, 0.45, 0.6, 0.05])
    tau = other.holding_torques(q0) + np.array([0.01, -0.01, 0.02, -0.005])
    t, qc, qm, _, tc, tm = run_both(other, q0, tau, 0.3)
    assert np.abs(qm - qc).max() < 2e-9  # measured 6.8e-10
    assert np.abs(tm[t > 0.01] - tc[t > 0.01]).max() < 2e-7  # measured 5e-8 N


def test_set_payload_takes_effect(robot):
    q0 = np.array([0.6, 0.6, 0.4, 0.0])
    hold = robot.holding_torques(q0)  # holds the bare end-effector only
    plant = MujocoPlant(robot, q0)
    ee = mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_BODY, "end_effector")
    plant.set_payload(0.25)
    assert plant.model.body_subtreemass[ee] == robot.mass + 0.25  # mj_setConst ran
    _, qc, qm, *_ = run_both(robot, q0, hold, 0.05, payload=0.25, plant=plant)
    assert qc[-1, 2] < q0[2] - 1e-3  # it sinks
    assert np.abs(qm - qc).max() < 1e-9
    # Without mj_setConst MuJoCo keeps the old subtree mass and the acceleration is wrong.
    stale = MujocoPlant(robot, q0)
    stale.model.body_mass[ee] += 0.25
    stale.data.ctrl[:] = hold
    mujoco.mj_forward(stale.model, stale.data)
    zdd = robot.forward_dynamics(q0, np.zeros(4), hold, 0.25)[2]
    assert abs(stale.data.qacc[2] - zdd) > 0.1 * abs(zdd)
    plant.set_payload(0.0)
    assert plant.model.body_subtreemass[ee] == robot.mass


def test_reading_does_not_change_the_run(robot):
    # Read-outs evaluate on a scratch copy: a plant that is read every step
    # follows the same trajectory, bit for bit, as one that is not.
    read, quiet = MujocoPlant(robot, FIG6_Q0), MujocoPlant(robot, FIG6_Q0)
    for _ in range(50):
        read.step(FIG6_TAU, 2)
        read.tensions(), read.constraint_violation(), read.velocity_product(), read.pose(), read.drums()
    quiet.step(FIG6_TAU, 100)
    np.testing.assert_array_equal(read.data.qpos, quiet.data.qpos)
    np.testing.assert_array_equal(read.data.qvel, quiet.data.qvel)
    assert read.time == quiet.time == pytest.approx(0.01)


def test_closed_loop_run_matches_cspr(robot):
    # A PD on the drum angles around the holding torque, at 1 kHz with zero-order
    # hold, on both plants; a 0.1 kg payload is picked at 0.1 s. The offset is
    # small: with these gains a 1 mm step already drives a pair tension below zero.
    q0 = np.array([0.6, 0.6, 0.4, 0.0])
    target = q0 + np.array([2e-4, -2e-4, 2e-4, 4e-4])
    alpha_ref = robot.motor_angles(target)

    def payload(t):
        return 0.1 if t >= 0.1 else 0.0

    def control(t, alpha, alpha_dot):
        return robot.holding_torques(target, payload(t)) - 56.877 * (alpha_ref - alpha) + 0.18705 * alpha_dot

    log = MujocoPlant(robot, q0).run(control, 0.3, dt=1e-3, payload=payload)
    assert log["q"].shape == (300, 4) and log["tau"].shape == (300, 4) and log["t"][-1] == pytest.approx(0.299)
    assert log["payload"][99] == 0.0 and log["payload"][100] == 0.1
    q, qd = q0.copy(), np.zeros(4)
    for k in range(300):
        t = k * 1e-3
        tau = control(t, robot.motor_angles(q), robot.motor_rates(q, qd))
        np.testing.assert_allclose(log["tau"][k], tau, atol=5e-6)  # measured 1.7e-6 N m
        np.testing.assert_allclose(log["q"][k], q, atol=5e-9)  # measured 1.1e-9 m
        for _ in range(10):
            q, qd = robot.rk4_step(q, qd, tau, 1e-4, payload(t))
    assert log["tension"].min() > 0.0  # taut throughout (a larger step would slacken the cables)
    assert np.abs(log["q"][-1] - target).max() < 1e-5  # it settles (measured 3.3e-6)
    with pytest.raises(ValueError, match="dt"):
        MujocoPlant(robot, q0).run(control, 0.1, dt=1.5e-4)


@pytest.mark.skipif(not hasattr(cspr, "track"), reason="this build of cspr has no closed-loop API")
def test_track_on_both_plants(robot):
    # cspr.track with plant="mujoco": the same log as on cspr's plant, to the
    # agreement of the open-loop tests. Both plants log the tensions at each
    # substep's start under the held torque.
    t = np.arange(300) * 1e-3
    s = np.clip(t / 0.25, 0.0, 1.0)
    move = np.array([0.02, -0.015, 0.02, 0.05])
    q_ref = np.array([0.6, 0.6, 0.5, 0.0]) + np.outer(10 * s**3 - 15 * s**4 + 6 * s**5, move)
    qd_ref = np.outer((30 * s**2 - 60 * s**3 + 30 * s**4) / 0.25 * (t < 0.25), move)
    qdd_ref = np.outer((60 * s - 180 * s**2 + 120 * s**3) / 0.25**2 * (t < 0.25), move)
    controller = cspr.CascadePD.tuned(robot, feedforward="full", damping="error")
    runs = [
        cspr.track(robot, q_ref, qd_ref, qdd_ref, 0.1, controller, substeps=10, plant=plant)
        for plant in ("cspr", "mujoco")
    ]
    dq = np.abs(runs[1].q - runs[0].q)
    assert dq[:, :3].max() < 2e-8 and dq[:, 3].max() < 1e-7  # measured 9.5e-9 m, 4.1e-8 rad
    assert np.abs(runs[1].alpha - runs[0].alpha).max() < 2e-8  # measured 6.6e-9 rad
    assert np.abs(runs[1].tau - runs[0].tau).max() < 2e-6  # measured 8.3e-7 N m
    dT = np.abs(runs[1].tension - runs[0].tension)
    # The first step holds the soft constraints' transient after the torque jump from rest.
    assert dT.max() < 5e-4 and dT[1:].max() < 3e-5  # measured 2.3e-4 N (t = 0), 1.4e-5 N after
    assert runs[0].tension.min() > 1.0
    assert runs[1].summary()["overall"]["slack_time"] == runs[0].summary()["overall"]["slack_time"] == 0.0


def test_bad_input(robot):
    with pytest.raises(ValueError, match="q0"):
        MujocoPlant(robot, [0.6, 0.6, 0.6])
    with pytest.raises(ValueError, match="q0"):
        MujocoPlant(robot, [0.6, np.nan, 0.6, 0.0])
    plant = MujocoPlant(robot, FIG6_Q0)
    with pytest.raises(ValueError, match="tau"):
        plant.step([0.1, 0.1, np.inf, 0.1])
    with pytest.raises(ValueError, match="n"):
        plant.step(FIG6_TAU, 0)
    with pytest.raises(ValueError, match="payload"):
        plant.set_payload(-0.1)
    with pytest.raises(ValueError, match="timestep"):
        MujocoPlant(robot, FIG6_Q0, timestep=0.0)
    with pytest.raises(ValueError, match="integrator"):
        MujocoPlant(robot, FIG6_Q0, integrator="rk45")
    with pytest.raises(TypeError, match="robot"):
        model_xml(42)
    params = json.loads(robot.to_json())
    params["end_effector"]["mass"] = -1.0
    with pytest.raises(ValueError, match="mass"):
        model_xml(params)


def test_too_stiff_settings_are_reported(robot, tmp_path, monkeypatch):
    # b h = 4 is outside RK4's stability region: an error, not a silently reset state.
    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warning to MUJOCO_LOG.TXT in the working directory
    plant = MujocoPlant(robot, FIG6_Q0, solref=(-1e8, -4e4))
    with pytest.raises(MujocoUnstableError, match="unstable"):
        plant.step(FIG6_TAU, 200)
