"""Closed-loop control of any cable robot from Python: cspr.move,
cspr.ComputedTorque, cspr.WinchPD and cspr.track with a CableRobot."""

import pathlib
import pickle

import numpy as np
import pytest

import cspr

CASPR = pathlib.Path(__file__).resolve().parents[2] / "crates" / "cspr-core" / "data" / "caspr"


def cogiro():
    """CoGiRo from CASPR's XML with a 4 mm steel cable and the drums of
    CASPR's CoGiRo_description.pdf."""
    return (
        cspr.CableRobot.from_caspr(CASPR / "CoGiRo_bodies.xml", CASPR / "CoGiRo_cables.xml")
        .with_cables(ea=8.2e5, ca=0.0)
        .with_winches(radius=0.0675, inertia=0.27, friction=0.0)
    )


def point4():
    return (
        cspr.CableRobot.builtin("point4")
        .with_cables(ea=1e4, ca=1.0)
        .with_winches(radius=0.02, inertia=1e-3, friction=0.0)
    )


def test_move_is_quintic_and_differentiates():
    r = cogiro()
    a = np.array([0.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0])
    c, s = np.cos(0.1), np.sin(0.1)
    b = np.array([0.5, 0.5, 2.5, c, 0.0, 0.0, s])
    ref = cspr.move(r, a, b, 1.0, law="quintic", dt=1e-3)
    t, q, qd, qdd = ref["t"], ref["q"], ref["qd"], ref["qdd"]
    assert q.shape == (len(t), 7) and qd.shape == qdd.shape == (len(t), 6)
    np.testing.assert_allclose(q[0], a, atol=1e-15)
    np.testing.assert_allclose(q[-1], b, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(q[:, 3:], axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(qd[[0, -1]], 0.0, atol=1e-12)
    np.testing.assert_allclose(qdd[[0, -1]], 0.0, atol=1e-9)
    # Finite differences of the positions and of the twist.
    np.testing.assert_allclose(np.gradient(q[:, :3], t, axis=0)[1:-1], qd[1:-1, :3], atol=1e-5)
    np.testing.assert_allclose(np.gradient(qd, t, axis=0)[1:-1], qdd[1:-1], atol=1e-4)
    # The yaw rate of the slerp: 0.2 rad about z over the quintic.
    assert np.trapezoid(qd[:, 5], t) == pytest.approx(0.2, rel=1e-5)
    with pytest.raises(cspr.InvalidInputError, match="law"):
        cspr.move(r, a, b, 1.0, law="septic")
    with pytest.raises(cspr.InvalidInputError, match="pose_b"):
        cspr.move(r, a, b[:3], 1.0)
    with pytest.raises(cspr.InvalidInputError, match="duration"):
        cspr.move(r, a, b, -1.0)


def test_cogiro_holds_its_pose_at_the_min_norm_tensions():
    r = cogiro()
    home = np.array([0.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0])
    ref = cspr.move(r, home, home, 3.0)
    res = cspr.track(r, ref["q"], ref["qd"], ref["qdd"], 0.0, cspr.ComputedTorque(r), plant="elastic")
    assert isinstance(res, cspr.general.TrackResult)
    n = len(res)
    assert res.q.shape == (n, 7)
    assert res.cable_tension.shape == (n, r.cable_count)
    assert res.winch_angle.shape == (n, r.winch_count)
    np.testing.assert_allclose(res.q[-1], home, atol=1e-5)
    want = cspr.distribute(
        r.wrench_matrix(home), r.gravity_wrench(home), r.f_min, r.f_max, method="min_norm"
    )
    np.testing.assert_allclose(res.cable_tension[-1], want, rtol=1e-3)
    assert res.summary()["slack_intervals"] == []
    assert "no cable below" in res.report()
    # Pickles like every result.
    back = pickle.loads(pickle.dumps(res))
    np.testing.assert_array_equal(back.cable_tension, res.cable_tension)


def test_cogiro_tracks_a_diagonal_move_within_a_millimetre():
    r = cogiro()
    a = np.array([-0.35, -0.35, 2.0, 1.0, 0.0, 0.0, 0.0])
    b = a + [0.7, 0.7, np.sqrt(0.02), 0, 0, 0, 0]
    assert np.linalg.norm(b[:3] - a[:3]) == pytest.approx(1.0, rel=1e-3)
    ref = cspr.move(r, a, b, 3.0)
    # With the winches pretensioned the elastic equilibrium is at the
    # first pose; the default start sags 13.7 mm below it under the weight.
    sagged = cspr.track(r, ref["q"][:2], ref["qd"][:2], ref["qdd"][:2], 0.0)
    assert sagged.position_error[0] == pytest.approx(0.0137, abs=5e-4)
    res = cspr.track(r, ref["q"], ref["qd"], ref["qdd"], 0.0, cspr.ComputedTorque(r), pretension=True)
    assert res.position_error[0] < 1e-6
    s = res.summary()
    assert s["max_position_error"] <= 1e-3, s
    assert s["slack_intervals"] == []
    assert s["min_tension"] >= r.f_min.min()


def test_point_mass_tracks_with_both_controllers_and_gains_matter():
    r = point4()
    a = r.home
    b = a + [0.05, -0.03, 0.04]
    ref = cspr.move(r, a, b, 1.0)
    # The feedforward is exact, so the error comes from the cables and the
    # winch loop: both loops' bandwidths are scaled, the winch loop at 5 w
    # (its default gains are tuned at 50 rad/s).
    wkp, wkd = cspr.ComputedTorque(r).winch_gains

    def scaled(w):
        f = 5 * w / 50
        return cspr.ComputedTorque(
            r, kp=w**2, kd=2 * w, winch_kp=wkp * f**2, winch_kd=wkd * f
        )

    errors = {}
    for name, ctl in [("ct5", scaled(5.0)), ("ct20", scaled(20.0)), ("pd", cspr.WinchPD(r))]:
        res = cspr.track(r, ref["q"], ref["qd"], ref["qdd"], 0.0, ctl, pretension=True)
        assert res.summary()["slack_intervals"] == []
        errors[name] = res.summary()["max_position_error"]
    assert errors["ct20"] < 0.6 * errors["ct5"], errors
    assert errors["pd"] < 1e-3, errors


def test_measured_winches_estimate_the_pose():
    r = cogiro()
    home = np.array([0.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0])
    ref = cspr.move(r, home, home, 1.0)
    ctl = cspr.ComputedTorque(r, measure="winches")
    assert ctl.measure == "winches"
    res = cspr.track(r, ref["q"], ref["qd"], ref["qdd"], 0.0, ctl)
    assert np.all(np.isfinite(res.q))
    assert res.summary()["slack_intervals"] == []


def test_a_reference_outside_the_workspace_is_refused_before_the_run():
    r = point4()
    a = r.home
    top = a.copy()
    top[2] = r.exits[:, 2].max() + 0.2
    ref = cspr.move(r, a, top, 1.0)
    with pytest.raises(cspr.InfeasibleError, match="reference sample") as e:
        cspr.track(r, ref["q"], ref["qd"], ref["qdd"], 0.0)
    assert e.value.margin < 0
    assert len(e.value.pose) == 3


def test_controller_and_track_errors_name_the_argument():
    r = point4()
    with pytest.raises(cspr.InvalidInputError, match="kd needs kp"):
        cspr.ComputedTorque(r, kd=3.0)
    with pytest.raises(ValueError, match="kp"):
        cspr.ComputedTorque(r, kp=[1.0, 2.0])
    with pytest.raises(cspr.InvalidInputError, match="method"):
        cspr.WinchPD(r, method="simplex")
    with pytest.raises(cspr.InvalidInputError, match="measure"):
        cspr.ComputedTorque(r, measure="camera")
    ref = cspr.move(r, r.home, r.home, 0.1)
    q, qd, qdd = ref["q"], ref["qd"], ref["qdd"]
    with pytest.raises(ValueError, match="q_ref"):
        cspr.track(r, q[:, :2], qd, qdd, 0.0)
    bad = qd.copy()
    bad[3, 1] = np.nan
    with pytest.raises(cspr.CsprError, match=r"qd_ref\[3, 1\]"):
        cspr.track(r, q, bad, qdd, 0.0)
    with pytest.raises(cspr.InvalidInputError, match="plant"):
        cspr.track(r, q, qd, qdd, 0.0, plant="rigid")
    with pytest.raises(cspr.InvalidInputError, match="q0"):
        cspr.track(r, q, qd, qdd, 0.0, q0=r.home)
    with pytest.raises(TypeError, match="controller"):
        cspr.track(r, q, qd, qdd, 0.0, cspr.CascadePD.tuned(cspr.Robot.paper()))
    with pytest.raises(cspr.InvalidInputError, match="settle"):
        robot = cspr.Robot.paper()
        cspr.track(robot, np.tile(robot.home, (3, 1)), np.zeros((3, 4)), np.zeros((3, 4)), 0.0, settle=True)
    # One step from Python.
    plant = cspr.ElasticPlant(r, r.home)
    tau = cspr.ComputedTorque(r).torques(plant.state(), r.home, np.zeros(3), np.zeros(3))
    assert tau.shape == (r.winch_count,) and np.all(tau > 0)


def test_a_run_replays(tmp_path):
    pytest.importorskip("plotly", reason="the replay needs plotly")
    r = point4()
    ref = cspr.move(r, r.home, r.home + [0.05, -0.03, 0.04], 1.0)
    res = cspr.track(r, ref["q"], ref["qd"], ref["qdd"], 0.0, pretension=True)
    path = tmp_path / "replay.html"
    cspr.replay(r, res, path)
    text = path.read_text()
    assert "plotly" in text.lower()
