"""Pickling of Robot, Scenario, CascadePD, SimResult and batch results:
the copies are equal bit for bit and give the same runs."""

import pickle

import numpy as np
import pytest

import cspr

# A scenario with a payload of its own yaw inertia, planner and controller
# options off their defaults: all of it must survive pickling.
TOML = """
start = { name = "home", x = 0.6, y = 0.6, z = 0.5, delta_deg = 0.0 }
[[objects]]
name = "box"
mass = 0.2
inertia_z = 0.0013
pick = { x = 0.55, y = 0.6, z = 0.45, delta_deg = 3.0 }
place = { x = 0.65, y = 0.62, z = 0.47, delta_deg = -3.0 }
[planner]
h0 = 0.02
h1 = 0.02
b0 = 0.02
b1 = 0.02
b2 = 0.02
[controller]
crossover = 240.0
damping = "error"
"""

LOG = ("t", "q", "qd", "q_ref", "alpha", "alpha_ref", "tau", "tau_ff", "tau_fb", "tension",
       "payload", "segment")


def copy(ob):
    return pickle.loads(pickle.dumps(ob, protocol=pickle.HIGHEST_PROTOCOL))


@pytest.fixture(scope="module")
def scenario():
    return cspr.Scenario.from_toml_str(TOML)


def same_arrays(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def test_robot_round_trip(robot):
    r = copy(robot)
    assert r.to_json() == robot.to_json()
    assert same_arrays(r.home_lengths, robot.home_lengths)


def test_scenario_round_trip(scenario):
    s = copy(scenario)
    assert s.names == scenario.names
    assert same_arrays(s.waypoints, scenario.waypoints)
    assert s.payloads == scenario.payloads
    assert s.planner == scenario.planner
    assert s.controller == scenario.controller
    assert s.moves == scenario.moves
    # Same plan, sample for sample (the payload's yaw inertia included).
    robot = cspr.Robot.paper()
    p, q = scenario.plan(robot), s.plan(robot)
    assert same_arrays(p.start_times, q.start_times)
    for a, b in zip(p.segments, q.segments):
        t = np.linspace(0.0, a.duration, 101)
        for x, y in zip(a.sample(t), b.sample(t)):
            assert same_arrays(x, y)


def test_controller_round_trip(robot):
    model = cspr.Robot.paper()
    for c in (
        cspr.CascadePD(kp=[50.0, 51.0, 52.0, 53.0], kd=0.3, feedforward="full", mass="nominal"),
        cspr.CascadePD.tuned(robot, crossover=233.3, damping="error", model=model),
    ):
        d = copy(c)
        assert repr(d) == repr(c)
        assert same_arrays(d.kp, c.kp) and same_arrays(d.kd, c.kd)
        assert (d.feedforward, d.damping, d.mass) == (c.feedforward, c.damping, c.mass)
        assert (d.model is None) == (c.model is None)


def test_unpickled_objects_give_the_same_run(robot, scenario):
    c = cspr.CascadePD.tuned(robot, damping="error")
    a = cspr.simulate(robot, scenario, controller=c, substeps=2)
    b = cspr.simulate(copy(robot), copy(scenario), controller=copy(c), substeps=2)
    for name in LOG:
        assert same_arrays(getattr(a, name), getattr(b, name)), name
    assert a.summary() == b.summary()


def test_sim_result_round_trip(robot, scenario):
    a = cspr.simulate(robot, scenario, on_slack="stop", tension_min=5.0)
    b = copy(a)
    assert a.stopped is not None  # the summary's optional parts are carried too
    for name in LOG:
        assert same_arrays(getattr(a, name), getattr(b, name)), name
    assert len(b) == len(a) and b.final_time == a.final_time
    assert b.summary() == a.summary() and b.stopped == a.stopped
    for x, y in zip(a.final_state, b.final_state):
        assert same_arrays(x, y)
    assert repr(b) == repr(a)


def test_batch_results_round_trip(robot, scenario):
    out = cspr.simulate_batch(
        robot,
        [{"scenario": scenario}, {"scenario": scenario, "q0_offset": [0, 0, 1.0, 0]}],
        progress=False,
        logs=True,
    )
    back = copy(out)
    assert back.keys() == out.keys()
    for key, value in out.items():
        if key != "logs":
            assert same_arrays(back[key], value), key
    assert back["logs"][1] is None
    assert same_arrays(back["logs"][0].tau, out["logs"][0].tau)


def test_bad_pickle_data_raises_typed_errors():
    with pytest.raises(cspr.ParseError, match="Scenario"):
        cspr.Scenario._from_pickle('{"start": 1}')
    with pytest.raises(ValueError, match="12 log arrays"):
        cspr.SimResult._from_pickle([np.zeros(3)], 0.0, [0.0] * 4, [0.0] * 4, "{}")
    arrays = [np.zeros(3)] * 12
    with pytest.raises(cspr.ParseError, match="SimResult.summary"):
        cspr.SimResult._from_pickle(arrays, 0.0, [0.0] * 4, [0.0] * 4, "{}")
