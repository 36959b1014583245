"""Closed-loop bindings: simulate, track, plant objects, results and errors."""

import importlib.util

import numpy as np
import pytest
from numpy.testing import assert_allclose

import cspr

ROWS4 = ("q", "qd", "q_ref", "alpha", "alpha_ref", "tau", "tau_ff", "tau_fb", "tension")
QA = np.array([0.3, 0.5, 0.35, np.radians(-5.0)])
QB = np.array([0.8, 0.7, 0.45, np.radians(8.0)])


@pytest.fixture(scope="module")
def paper_run():
    robot = cspr.Robot.paper()
    seen = []
    result = cspr.simulate(robot, cspr.Scenario.paper(), progress=seen.append)
    return robot, result, seen


def test_paper_scenario_log_and_summary(paper_run):
    robot, r, seen = paper_run
    plan = cspr.Scenario.paper().plan(robot)
    n = int(np.floor(plan.duration / 1e-3 + 1e-6)) + 1
    assert len(r) == n
    assert r.t.shape == r.payload.shape == r.segment.shape == (n,)
    for name in ROWS4:
        assert getattr(r, name).shape == (n, 4), name
    assert r.segment.dtype == np.int64
    assert_allclose(r.t, np.arange(n) * 1e-3, rtol=1e-12)
    # The log is the plan sampled at the control rate, the torque split in two parts.
    ref = plan.sample(1e-3)
    assert_allclose(r.q_ref, ref["q"], rtol=0, atol=0)
    assert_allclose(r.payload, ref["payload"], rtol=0, atol=0)
    assert np.array_equal(r.segment, ref["segment"])
    assert_allclose(r.tau, r.tau_ff + r.tau_fb, rtol=1e-15, atol=1e-15)
    assert_allclose(r.alpha, robot.motor_angles(r.q), atol=1e-12)
    assert_allclose(r.alpha_ref, robot.motor_angles(r.q_ref), atol=1e-12)
    s = r.summary()
    assert set(s) == {
        "overall", "segments", "stopped", "dt", "substeps", "slack_threshold", "tension_min"
    }
    assert len(s["segments"]) == 11 and s["stopped"] is None and r.stopped is None
    keys = {
        "steps", "duration", "max_error_x", "max_error_y", "max_error_z", "max_error_delta",
        "max_error_3d", "min_tension", "max_tension", "slack_time", "min_ref_accel_z",
        "slack_intervals",
    }
    assert set(s["overall"]) == keys
    assert sum(g["steps"] for g in s["segments"]) == s["overall"]["steps"] == n
    e = r.q - r.q_ref
    assert_allclose(s["overall"]["max_error_3d"], np.linalg.norm(e[:, :3], axis=1).max(), rtol=1e-12)
    assert_allclose(s["overall"]["max_error_delta"], abs(e[:, 3]).max(), rtol=1e-12)
    assert_allclose(s["overall"]["min_tension"], r.tension.min(), rtol=1e-12)
    # Waypoint 1a is statically infeasible: pair index 1 goes slack around it.
    iv = s["overall"]["slack_intervals"]
    assert iv and all(set(v) == {"pair", "start", "end", "min_tension", "segment"} for v in iv)
    assert any(v["pair"] == 1 and v["segment"] in (0, 1) for v in iv)
    assert all(v["min_tension"] <= 0.0 and v["end"] >= v["start"] for v in iv)
    assert s["overall"]["slack_time"] > 0.0
    q_end, qd_end = r.final_state
    assert q_end.shape == qd_end.shape == (4,)
    assert_allclose(r.final_time, n * 1e-3, rtol=1e-12)
    # Progress: increasing fractions ending at 1.
    assert 50 <= len(seen) <= 101 and seen[-1] == 1.0 and np.all(np.diff(seen) > 0)


def test_slack_stop_and_threshold(paper_run):
    robot, full, _ = paper_run
    s = cspr.Scenario.paper()
    stop = cspr.simulate(robot, s, on_slack="stop")
    assert stop.stopped is not None and len(stop) < len(full)
    assert set(stop.stopped) == {"time", "pair", "tension", "segment"}
    first = full.summary()["overall"]["slack_intervals"][0]
    assert_allclose(stop.stopped["time"], first["start"], rtol=1e-12)
    # The run is the same up to the stop.
    assert_allclose(stop.q, full.q[: len(stop)], rtol=0, atol=0)
    # A higher slack threshold flags more time.
    strict = cspr.simulate(robot, s, slack_threshold=1.0)
    assert strict.summary()["overall"]["slack_time"] > full.summary()["overall"]["slack_time"]
    assert strict.summary()["slack_threshold"] == strict.summary()["tension_min"] == 1.0
    # tension_min is the planner's bound (rule "tension"), not the threshold.
    # The paper's path has a pose where a static pair tension is below 1 N.
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.simulate(robot, s, rule="tension", tension_min=1.0)
    assert e.value.field == "planner.tension_min"


def test_plan_and_controller_arguments(paper_run):
    robot, full, _ = paper_run
    plan = cspr.Scenario.paper().plan(robot)
    same = cspr.simulate(robot, plan, controller=cspr.CascadePD.tuned(robot))
    assert_allclose(same.q, full.q, rtol=0, atol=0)
    with pytest.raises(TypeError, match="Scenario only"):
        cspr.simulate(robot, plan, h0=0.2)
    # The controller's model may differ from the plant: a 10 % heavier model
    # with known-mass feedforward leaves a different error.
    heavy = cspr.Robot.from_dict(
        {**robot.to_dict(), "end_effector": {**robot.to_dict()["end_effector"], "mass": 1.1}}
    )
    other = cspr.simulate(robot, plan, controller=cspr.CascadePD.tuned(robot, model=heavy))
    assert not np.allclose(other.q, full.q, rtol=0, atol=1e-6)
    assert_allclose(other.q_ref, full.q_ref, rtol=0, atol=0)


def segment_reference(robot, dt, payload=0.1):
    seg = cspr.plan_pick_place(robot, QA, QB, payload=payload, time_law="quintic")
    t = np.arange(int(np.floor(seg.duration / dt + 1e-6)) + 1) * dt
    q, qd, qdd = seg.sample(t)
    return q, qd, qdd


def test_exact_inverse_dynamics_error_halves_with_dt(robot):
    # Feedforward full, damping error, mass known: the controller is the plant's
    # inverse dynamics at the reference, and the plant starts on it, so the
    # error comes from the zero-order hold (first order in dt) and RK4.
    exact = cspr.CascadePD.tuned(robot, feedforward="full", damping="error", mass="known")
    err = []
    for dt in (2e-3, 1e-3, 5e-4):
        q, qd, qdd = segment_reference(robot, dt)
        r = cspr.track(robot, q, qd, qdd, 0.1, exact, dt=dt)
        assert len(r) == len(q)
        err.append(r.summary()["overall"]["max_error_3d"])
    ratios = np.array(err[:-1]) / np.array(err[1:])
    assert np.all((ratios > 1.8) & (ratios < 2.2)), (err, ratios)
    q, qd, qdd = segment_reference(robot, 1e-3)
    paper = cspr.track(robot, q, qd, qdd, 0.1, cspr.CascadePD.tuned(robot), dt=1e-3)
    assert err[1] < 0.1 * paper.summary()["overall"]["max_error_3d"]


def test_track_initial_state_and_payload_array(robot):
    q, qd, qdd = segment_reference(robot, 1e-3)
    n = len(q)
    payload = np.where(np.arange(n) < n // 2, 0.2, 0.0)
    segment = (np.arange(n) >= n // 2).astype(int)
    r = cspr.track(robot, q, qd, qdd, payload, None, segment=segment, substeps=2)
    assert_allclose(r.payload, payload, rtol=0, atol=0)
    assert np.array_equal(r.segment, segment)
    assert len(r.summary()["segments"]) == 2
    assert r.summary()["substeps"] == 2
    # Started on the reference at rest: the first row is the reference.
    assert_allclose(r.q[0], q[0], rtol=0, atol=0)
    assert_allclose(r.qd[0], 0.0, atol=0)
    off = cspr.track(robot, q, qd, qdd, payload, None, q0=q[0] + [0.0, 0.0, 0.01, 0.0],
                     qd0=[0.0, 0.0, 0.05, 0.0])
    assert_allclose(off.q[0], q[0] + [0.0, 0.0, 0.01, 0.0], rtol=0, atol=0)
    assert_allclose(off.qd[0], [0.0, 0.0, 0.05, 0.0], rtol=0, atol=0)
    assert abs(off.q[0, 2] - off.q_ref[0, 2]) > 0.009


class RigidObjectPlant:
    """A plant object with the plant methods, integrating a cspr.Robot by RK4."""

    def __init__(self, robot, q0, timestep, with_rate=True):
        self.robot, self.h = robot, timestep
        self.q, self.qd = np.array(q0, float), np.zeros(4)
        self.mass, self.payloads = 0.0, []
        if with_rate:
            self.pose_rate = lambda: self.qd

    def set_payload(self, kg):
        self.mass = kg
        self.payloads.append(kg)

    def step(self, tau, n):
        for _ in range(n):
            self.q, self.qd = self.robot.rk4_step(self.q, self.qd, tau, self.h, self.mass)

    def pose(self):
        return self.q, np.zeros(2)

    def drums(self):
        return self.robot.motor_angles(self.q), self.robot.motor_rates(self.q, self.qd)

    def tensions(self, tau):
        return self.robot.cable_tensions(self.q, self.qd, tau, self.mass)


@pytest.mark.parametrize("with_rate", [True, False])
def test_object_plant_gives_the_same_log(robot, with_rate):
    q, qd, qdd = segment_reference(robot, 1e-3, payload=0.15)
    q, qd, qdd = q[:400], qd[:400], qdd[:400]
    c = cspr.CascadePD.tuned(robot, feedforward="full")
    rigid = cspr.track(robot, q, qd, qdd, 0.15, c, substeps=2)
    twin = RigidObjectPlant(cspr.Robot.paper(), q[0], 5e-4, with_rate)
    other = cspr.track(robot, q, qd, qdd, 0.15, c, substeps=2, plant=twin)
    # Bit for bit, tensions included: the object reports them at each substep's
    # start under the held torque, as the rigid plant does. With pose_rate the
    # logged Q' is the object's own; without, it is solved from the drum rates
    # (the only row that is not exact, measured 1.8e-15).
    for name in ("t", "payload") + ROWS4:
        tol = 1e-14 if name == "qd" and not with_rate else 0.0
        assert_allclose(getattr(other, name), getattr(rigid, name), rtol=tol, atol=tol, err_msg=name)
    assert twin.payloads == [0.15]
    a, b = other.summary(), rigid.summary()
    assert a["overall"]["steps"] == b["overall"]["steps"]
    assert a["overall"]["max_error_3d"] == b["overall"]["max_error_3d"]
    assert a["overall"]["min_tension"] == b["overall"]["min_tension"]


def test_object_plant_errors(robot):
    q, qd, qdd = segment_reference(robot, 1e-3)
    q, qd, qdd = q[:20], qd[:20], qdd[:20]

    class Failing(RigidObjectPlant):
        def step(self, tau, n):
            raise RuntimeError("motor driver fault")

    with pytest.raises(RuntimeError, match="motor driver fault"):
        cspr.track(robot, q, qd, qdd, 0.0, None, plant=Failing(robot, q[0], 1e-3))

    class BadShape(RigidObjectPlant):
        def tensions(self, tau):
            return np.zeros(3)

    with pytest.raises(cspr.InvalidInputError, match="tensions"):
        cspr.track(robot, q, qd, qdd, 0.0, None, plant=BadShape(robot, q[0], 1e-3))
    with pytest.raises(TypeError, match="set_payload, step"):
        cspr.track(robot, q, qd, qdd, 0.0, None, plant=object())
    with pytest.raises(cspr.InvalidInputError, match="own state") as e:
        cspr.track(robot, q, qd, qdd, 0.0, None, plant=RigidObjectPlant(robot, q[0], 1e-3), q0=q[0])
    assert e.value.field == "q0"
    with pytest.raises(cspr.InvalidInputError, match="'cspr', 'mujoco'") as e:
        cspr.track(robot, q, qd, qdd, 0.0, None, plant="bullet")
    assert e.value.field == "plant"


@pytest.mark.skipif(
    importlib.util.find_spec("mujoco") is not None,
    reason="the mujoco package is installed",
)
def test_mujoco_plant_without_the_package(robot):
    q, qd, qdd = segment_reference(robot, 1e-3)
    with pytest.raises(ImportError, match=r"pip install \.\[mujoco\]"):
        cspr.track(robot, q[:10], qd[:10], qdd[:10], 0.0, None, plant="mujoco")


def test_bad_run_options(robot):
    s = cspr.Scenario.paper()
    with pytest.raises(cspr.InvalidInputError, match="'flag', 'stop'") as e:
        cspr.simulate(robot, s, on_slack="ignore")
    assert e.value.field == "simulation.on_slack"
    for kw, field in [
        ({"dt": 0.0}, "simulation.dt"),
        ({"dt": float("nan")}, "simulation.dt"),
        ({"substeps": 0}, "simulation.substeps"),
        ({"substeps": -3}, "simulation.substeps"),
        ({"slack_threshold": -1.0}, "simulation.slack_threshold"),
        ({"tension_min": float("nan")}, "planner.tension_min"),
        ({"h0": -1.0}, "planner.h0"),
        ({"rule": "slow"}, "planner.rule"),
    ]:
        with pytest.raises(cspr.InvalidInputError) as e:
            cspr.simulate(robot, s, **kw)
        assert e.value.field == field, kw
    with pytest.raises(TypeError, match="'substep'"):
        cspr.simulate(robot, s, substep=2)
    with pytest.raises(TypeError, match="Scenario or a cspr.Plan"):
        cspr.simulate(robot, "paper")
    with pytest.raises(TypeError, match="progress"):
        cspr.simulate(robot, s, progress=3)
    q, qd, qdd = segment_reference(robot, 1e-3)
    with pytest.raises(cspr.InvalidInputError, match=r"\(N, 4\)") as e:
        cspr.track(robot, q[:, :3], qd, qdd, 0.0, None)
    assert e.value.field == "q_ref"
    with pytest.raises(cspr.InvalidInputError, match="same N"):
        cspr.track(robot, q, qd[:-1], qdd, 0.0, None)
    bad = qdd.copy()
    bad[5, 2] = np.inf
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.track(robot, q, qd, bad, 0.0, None)
    assert e.value.field == "qdd_ref[5, 2]"
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.track(robot, q, qd, qdd, -0.1, None)
    assert e.value.field == "payload"
    with pytest.raises(cspr.InvalidInputError, match="segment"):
        cspr.track(robot, q, qd, qdd, 0.0, None, segment=[0, 1])
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.track(robot, q, qd, qdd, 0.0, None, q0=[0.6, 0.6, 1.5, 0.0])
    assert e.value.field == "initial.q"


def test_runs_without_the_gil(robot):
    # While a rigid-plant run is in Rust, another Python thread keeps running.
    import threading

    plan = cspr.Scenario.paper().plan(robot)
    done = threading.Event()
    out = {}

    def run():
        out["r"] = cspr.simulate(robot, plan, substeps=3)
        done.set()

    worker = threading.Thread(target=run)
    count = 0
    worker.start()
    while not done.is_set():
        count += 1
    worker.join()
    assert len(out["r"]) > 0
    assert count > 1000, count


def test_progress_errors_propagate(robot):
    q, qd, qdd = segment_reference(robot, 1e-3)

    def fail(fraction):
        raise KeyError("stop here")

    with pytest.raises(KeyError, match="stop here"):
        cspr.track(robot, q, qd, qdd, 0.0, None, progress=fail)


def test_text_progress(robot, capsys):
    q, qd, qdd = segment_reference(robot, 1e-3)
    cspr.track(robot, q, qd, qdd, 0.0, None, progress=True)
    err = capsys.readouterr().err
    assert err.endswith("100.0 %\n") and "track:" in err
    cspr.track(robot, q, qd, qdd, 0.0, None, progress=False)
    assert capsys.readouterr().err == ""


def test_mujoco_plant_is_built_with_the_run_timestep(robot, monkeypatch):
    # A stand-in cspr.mujoco module: plant="mujoco" builds its MujocoPlant
    # with the robot, q0, timestep = dt / substeps and qd0.
    import sys
    import types

    built = {}

    class MujocoPlant(RigidObjectPlant):
        def __init__(self, robot, q0, timestep=1e-4, qd0=None):
            built.update(robot=robot, q0=np.array(q0), timestep=timestep, qd0=qd0)
            super().__init__(robot, q0, timestep)
            if qd0 is not None:
                self.qd = np.array(qd0, float)

    fake = types.ModuleType("cspr.mujoco")
    fake.MujocoPlant = MujocoPlant
    monkeypatch.setitem(sys.modules, "cspr.mujoco", fake)
    q, qd, qdd = segment_reference(robot, 1e-3)
    q, qd, qdd = q[:200], qd[:200], qdd[:200]
    rigid = cspr.track(robot, q, qd, qdd, 0.0, None, substeps=4)
    other = cspr.track(robot, q, qd, qdd, 0.0, None, substeps=4, plant="mujoco")
    assert built["robot"] == robot and built["timestep"] == 2.5e-4 and built["qd0"] is None
    assert_allclose(built["q0"], q[0], rtol=0, atol=0)
    assert_allclose(other.q, rigid.q, rtol=0, atol=0)
    assert_allclose(other.tension, rigid.tension, rtol=0, atol=0)
    moving = cspr.track(robot, q, qd, qdd, 0.0, None, plant="mujoco", qd0=[0.0, 0.0, 0.01, 0.0])
    assert_allclose(built["qd0"], [0.0, 0.0, 0.01, 0.0])
    assert_allclose(moving.qd[0], [0.0, 0.0, 0.01, 0.0], rtol=0, atol=0)


def test_summary_report_and_named_final_state(paper_run):
    robot, r, _ = paper_run
    s = r.summary()
    names = cspr.Scenario.paper().names
    text = r.report(names)
    lines = text.splitlines()
    assert lines[0].startswith("Tracking summary")
    assert len([ln for ln in lines if "->" in ln]) == len(s["segments"])
    overall = next(ln for ln in lines if ln.strip().startswith("overall")).split()
    o = s["overall"]
    assert_allclose(float(overall[1]), o["duration"], atol=5e-4)
    assert_allclose(float(overall[6]), o["max_error_3d"] * 1e3, atol=5e-4)
    assert_allclose(float(overall[7]), o["min_tension"], atol=5e-4)
    n = len(o["slack_intervals"])
    assert f"Slack intervals (tension <= 0 N): {n}," in text
    # str() is the same table with the segments numbered.
    assert str(r).splitlines()[2].split()[0] == "0"
    assert [ln.split()[-10:] for ln in str(r).splitlines()] == [
        ln.split()[-10:] for ln in lines
    ]
    q, qd = r.final_state
    assert_allclose(r.final_state.q, q, rtol=0) and assert_allclose(r.final_state.qd, qd, rtol=0)
    assert type(r.final_state).__name__ == "State" and r.final_state._fields == ("q", "qd")
