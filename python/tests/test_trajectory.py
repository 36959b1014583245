"""Planner bindings: pick-and-place segments, durations, scenarios, plans, feasibility."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

import cspr

G = 9.81
QA = np.array([0.2, 0.23, 0.3, np.radians(-7.0)])
QB = np.array([0.7, 0.72, 0.42, np.radians(10.0)])


def check_times(seg, samples=1000):
    """The planner's check times i T / samples."""
    return seg.duration * (np.arange(samples + 1) / samples)


def test_segment_passes_through_a_and_b(robot):
    seg = cspr.plan_pick_place(robot, QA, QB)
    assert seg.time_law == "cubic" and seg.payload == 0.0
    assert_allclose(seg.start, QA, rtol=0, atol=0)
    assert_allclose(seg.end, QB, rtol=0, atol=0)
    q, qd, qdd = seg.sample(0.0)
    assert q.shape == qd.shape == qdd.shape == (4,)
    assert_allclose(q, QA, atol=1e-12)
    assert_allclose(qd, 0.0, atol=1e-12)
    q, qd, _ = seg.sample(seg.duration)
    assert_allclose(q, QB, atol=1e-12)
    assert_allclose(qd, 0.0, atol=1e-12)
    # The path rises vertically from a first, ends with a vertical descent to b.
    q, _, _ = seg.sample(np.array([0.02, 0.98]) * seg.duration)
    assert_allclose(q[0, :2], QA[:2], atol=1e-12)
    assert q[0, 2] > QA[2]
    assert_allclose(q[1, :2], QB[:2], atol=1e-12)
    assert seg.corners.shape == (4, 4)


def test_sample_of_an_array_matches_floats(robot):
    seg = cspr.plan_pick_place(robot, QA, QB, payload=0.1, time_law="quintic")
    t = np.linspace(-0.1, seg.duration + 0.1, 37)
    q, qd, qdd = seg.sample(t)
    assert q.shape == qd.shape == qdd.shape == (37, 4)
    for k, tk in enumerate(t):
        one = seg.sample(float(tk))
        for a, b in zip(one, (q[k], qd[k], qdd[k])):
            assert_allclose(a, b, rtol=0, atol=0)
    # The quintic law starts and ends with zero acceleration.
    assert_allclose(seg.sample(0.0)[2], 0.0, atol=1e-9)
    assert_allclose(seg.sample(seg.duration)[2], 0.0, atol=1e-9)


def test_derivatives_are_analytic(robot):
    seg = cspr.plan_pick_place(robot, QA, QB)
    h = 1e-6
    t = np.linspace(0.05, 0.95, 41) * seg.duration
    q_p, qd_p, _ = seg.sample(t + h)
    q_m, qd_m, _ = seg.sample(t - h)
    _, qd, qdd = seg.sample(t)
    assert_allclose((q_p - q_m) / (2 * h), qd, atol=1e-6)
    assert_allclose((qd_p - qd_m) / (2 * h), qdd, atol=1e-4)


@pytest.mark.parametrize("law", ["cubic", "quintic"])
def test_az_duration_is_the_shortest_on_the_grid(robot, law):
    seg = cspr.plan_pick_place(robot, QA, QB, time_law=law)
    az_min = -0.8 * G
    az = seg.sample(check_times(seg))[2][:, 2]
    assert az.min() >= az_min
    assert_allclose(seg.duration / 1e-3, round(seg.duration / 1e-3), atol=1e-9)
    # Same path and law one grid step shorter: the acceleration scales as 1/T^2.
    shorter = seg.duration - 1e-3
    assert az.min() * (seg.duration / shorter) ** 2 < az_min
    # A gentler bound gives a longer segment that keeps it.
    slow = cspr.plan_pick_place(robot, QA, QB, time_law=law, az_min=-0.4 * G)
    assert slow.duration > seg.duration
    assert slow.sample(check_times(slow))[2][:, 2].min() >= -0.4 * G


def tensions_of(robot, seg, q, qd, qdd):
    tau = robot.inverse_dynamics(q, qd, qdd, seg.payload)
    return robot.cable_tensions(q, qd, tau, seg.payload)


def test_tension_duration_is_the_shortest_on_the_grid(robot):
    qa = np.array([0.3, 0.6, 0.4, 0.0])
    qb = np.array([0.9, 0.6, 0.4, 0.0])
    seg = cspr.plan_pick_place(robot, qa, qb, payload=0.2, rule="tension", tension_min=1.0)
    q, qd, qdd = seg.sample(check_times(seg))
    assert tensions_of(robot, seg, q, qd, qdd).min() >= 1.0
    # One grid step shorter, at the same fractions of the segment: some tension is below 1 N.
    k = seg.duration / (seg.duration - 1e-3)
    assert tensions_of(robot, seg, q, qd * k, qdd * k * k).min() < 1.0


def test_bad_planner_input(robot):
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.plan_pick_place(robot, QA, QB, h0=-0.1)
    assert e.value.field == "planner.h0"
    with pytest.raises(cspr.InvalidInputError, match="'cubic', 'quintic'") as e:
        cspr.plan_pick_place(robot, QA, QB, time_law="linear")
    assert e.value.field == "planner.time_law"
    with pytest.raises(cspr.InvalidInputError, match="'az', 'tension'"):
        cspr.plan_pick_place(robot, QA, QB, rule="fast")
    with pytest.raises(cspr.InvalidInputError, match="must be a number") as e:
        cspr.plan_pick_place(robot, QA, QB, b1="wide")
    assert e.value.field == "planner.b1"
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.plan_pick_place(robot, QA, QB, az_min=1.0)
    assert e.value.field == "planner.az_min"
    with pytest.raises(TypeError, match="'speed'"):
        cspr.plan_pick_place(robot, QA, QB, speed=1.0)
    with pytest.raises(cspr.InvalidInputError):
        cspr.plan_pick_place(robot, QA, QA)
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.plan_pick_place(robot, QA, [0.7, 0.72, 1.5, 0.0])
    assert e.value.field == "b"
    with pytest.raises(cspr.InvalidInputError, match=r"shape \(4,\)"):
        cspr.plan_pick_place(robot, QA[:3], QB)
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.plan_pick_place(robot, [0.2, np.nan, 0.3, 0.0], QB)
    assert e.value.field == "qa[1]"
    with pytest.raises(cspr.InvalidInputError):
        cspr.plan_pick_place(robot, QA, QB, payload=-0.1)
    seg = cspr.plan_pick_place(robot, QA, QB)
    with pytest.raises(cspr.InvalidInputError) as e:
        seg.sample(np.array([0.0, np.inf]))
    assert e.value.field == "t[1]"


def test_paper_scenario_plan(robot):
    scenario = cspr.Scenario.paper()
    assert len(scenario) == 11
    assert scenario.names[:3] == ["Q0", "1a", "1b"] and scenario.names[-1] == "Q0"
    assert scenario.planner["time_law"] == "cubic"
    assert scenario.controller["crossover"] == 260.0
    plan = scenario.plan(robot)
    assert len(plan) == 11 and len(plan.segments) == 11
    durations = np.array([s.duration for s in plan.segments])
    assert_allclose(plan.duration, durations.sum(), rtol=1e-12)
    assert_allclose(plan.start_times, np.concatenate([[0.0], np.cumsum(durations)[:-1]]), rtol=1e-12)
    assert_allclose(plan.waypoints, scenario.waypoints, atol=1e-12)
    s = plan.sample(1e-3)
    n = int(np.floor(plan.duration / 1e-3 + 1e-6)) + 1
    assert s["t"].shape == (n,) and s["q"].shape == (n, 4)
    assert s["qd"].shape == s["qdd"].shape == (n, 4)
    assert s["payload"].shape == s["segment"].shape == (n,)
    assert_allclose(s["q"][0], scenario.waypoints[0], atol=1e-12)
    assert_allclose(s["q"][-1], scenario.waypoints[-1], atol=1e-12)
    # Objects ride on the odd segments, with their Table 3 masses.
    for k in range(11):
        assert np.all(s["payload"][s["segment"] == k] == scenario.payloads[k])
    assert scenario.payloads[1::2] == [0.15, 0.2, 0.1, 0.25, 0.05]
    # Options override the scenario's.
    quintic = scenario.plan(robot, time_law="quintic")
    assert quintic.duration > plan.duration
    with pytest.raises(TypeError, match="'law'"):
        scenario.plan(robot, law="quintic")


def test_feasibility_report_names_waypoint_1a(robot):
    plan = cspr.Scenario.paper().plan(robot)
    report = plan.feasibility(robot)
    text = str(report)
    assert text.startswith("Feasibility")
    assert "INFEASIBLE" in text and "waypoint 1 (1a)" in text
    assert not report.feasible
    assert "1a" in report.infeasible_waypoints
    d = report.to_dict()
    assert len(d["waypoints"]) == 12 and len(d["segments"]) == 11
    w = d["waypoints"][1]
    assert w["name"] == "1a" and not w["feasible"]
    # With MODEL.md's geometry pair index 1 would have to push at 1a (the 0.15 kg object held).
    assert_allclose(w["payload"], 0.15)
    assert_allclose(w["tension"][1], -0.94, atol=0.01)
    # The same statics from the Robot binding.
    q = np.array(w["q"])
    tau = robot.holding_torques(q, 0.15)
    assert_allclose(robot.cable_tensions(q, np.zeros(4), tau, 0.15), w["tension"], atol=1e-9)
    seg = d["segments"][0]
    assert (seg["from"], seg["to"]) == ("Q0", "1a") and 0 <= seg["min_pair"] < 4


SCENARIO = """
start = { name = "S", x = 0.6, y = 0.6, z = 0.6, delta_deg = 0.0 }

[[objects]]
name = "A"
mass = 0.1
pick = { x = 0.4, y = 0.6, z = 0.3, delta_deg = 5.0 }
place = { x = 0.8, y = 0.6, z = 0.35, delta_deg = 0.0 }

[planner]
time_law = "quintic"
"""


def test_scenario_from_toml(tmp_path, robot):
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO)
    s = cspr.Scenario.from_toml(path)
    assert s.names == ["S", "Aa", "Ab", "S"]
    assert s.planner["time_law"] == "quintic"
    assert len(s.plan(robot)) == 3
    bad = tmp_path / "bad.toml"
    bad.write_text(SCENARIO.replace("mass = 0.1", "mass = -0.1"))
    with pytest.raises(cspr.ParseError, match="line"):
        cspr.Scenario.from_toml(bad)
    with pytest.raises(cspr.ParseError, match="frobnicate"):
        cspr.Scenario.from_toml_str(SCENARIO + "\n[controller]\nfrobnicate = 1\n")
    with pytest.raises(cspr.MissingFileError):
        cspr.Scenario.from_toml(tmp_path / "none.toml")
