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
    # A string for a number is a type error, named (one schema for every option).
    with pytest.raises(TypeError, match="planner.b1"):
        cspr.plan_pick_place(robot, QA, QB, b1="wide")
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
    assert scenario.controller["crossover"] == cspr.paper.CROSSOVER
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
    # With the geometry of docs/model.md, pair index 1 would have to push at 1a (the 0.15 kg object held).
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


# --- Rules optimal and taut, the path, the renamed samplers -----------------

QA_2A = np.array([0.6, 0.6, 0.6, 0.0])
QB_2A = np.array([0.38, 0.63, 0.25, np.radians(8.0)])


def ee_tensions(robot, q, qd, qdd, payload=0.0):
    """Pair tensions of EE inverse dynamics, T = A^-1 (M Q'' - w_g), in numpy."""
    m = robot.mass + payload
    mass = np.array([m, m, m, robot.inertia_z])
    weight = np.array([0.0, 0.0, m * robot.gravity, 0.0])
    return np.array([np.linalg.solve(robot.structure_matrix(a), mass * b + weight)
                     for a, b in zip(q, qdd)])


def test_segment_path_is_the_timed_path(robot):
    seg = cspr.plan_pick_place(robot, QA, QB)
    s = np.linspace(0.0, seg.length, 301)
    q, dq, ddq = seg.path(s)
    assert q.shape == dq.shape == ddq.shape == (301, 4)
    assert_allclose(q[0], QA, atol=1e-12)
    assert_allclose(q[-1], QB, atol=1e-12)
    h = 1e-6
    inner = s[1:-1]
    assert_allclose((seg.path(inner + h)[0] - seg.path(inner - h)[0]) / (2 * h), dq[1:-1],
                    atol=1e-7)
    assert_allclose((seg.path(inner + h)[1] - seg.path(inner - h)[1]) / (2 * h), ddq[1:-1],
                    atol=1e-4)
    # The reference is Q(s(t)): its pose at any time lies on the path.
    qt, qdt, _ = seg.at(0.4 * seg.duration)
    one = seg.path(0.0)
    assert one[0].shape == (4,)
    d = np.linalg.norm(q[:, :3] - qt[:3], axis=1)
    assert d.min() < seg.length / 300


def test_renamed_samplers_keep_the_old_names(robot):
    seg = cspr.plan_pick_place(robot, QA, QB)
    t = np.array([-0.5, 0.3, seg.duration + 1.0])
    for a, b in zip(seg.at(t), seg.sample(t)):
        assert_allclose(a, b, rtol=0, atol=0)
    # Before 0 the start pose at rest, after the end the end pose (as documented).
    q, qd, qdd = seg.at(t)
    assert_allclose(q[0], QA, atol=0)
    assert_allclose(q[2], QB, atol=0)
    assert_allclose(qd[[0, 2]], 0.0, atol=0)
    plan = cspr.Scenario.paper().plan(robot)
    a, b = plan.sample_every(1e-2), plan.sample(1e-2)
    for k in a:
        assert_allclose(a[k], b[k], rtol=0, atol=0)
    # The size is bounded before allocating.
    with pytest.raises(cspr.CsprError):
        plan.sample_every(1e-12)


def test_optimal_keeps_the_tension_bounds_at_the_grid_and_beats_tension(robot):
    o = dict(tension_min=0.5, tension_max=20.0, samples=400)
    opt = cspr.plan_pick_place(robot, QA_2A, QB_2A, rule="optimal", **o)
    ten = cspr.plan_pick_place(robot, QA_2A, QB_2A, rule="tension", tension_min=0.5)
    assert opt.rule == "optimal" and ten.rule == "tension"
    assert opt.duration < ten.duration
    # Sampled densely in time, the tensions stay within the bounds up to the
    # discretisation of the path (collocation at 401 points).
    t = np.linspace(0.0, opt.duration, 4001)
    q, qd, qdd = opt.at(t)
    tension = ee_tensions(robot, q, qd, qdd)
    assert tension.min() > 0.5 - 0.05, tension.min()
    assert tension.max() < 20.0 + 0.5, tension.max()
    # Time-optimal: some pair sits at a bound most of the time.
    at_bound = (np.abs(tension.min(axis=1) - 0.5) < 0.05) | (np.abs(tension.max(axis=1) - 20) < 0.5)
    assert at_bound.mean() > 0.5


def test_optimal_agrees_with_toppra(robot):
    toppra = pytest.importorskip("toppra", reason="toppra (PyPI, test extra) is not installed")
    del toppra
    import importlib.util
    import pathlib

    spec = importlib.util.spec_from_file_location(
        "toppra_check", pathlib.Path(__file__).parents[2] / "scripts" / "toppra_check.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    r = mod.compare(200)
    assert r["gap"] < 0.01, r


def test_taut_is_verified_in_closed_loop(robot):
    ctl = cspr.CascadePD.tuned(robot, damping="error")
    scen, _ = cspr.Scenario.paper().repaired(robot, tension_min=0.5)
    plan = scen.plan(robot, controller=ctl, rule="taut", tension_min=0.0)
    assert all(s.rule == "taut" for s in plan.segments)
    res = cspr.simulate(robot, plan, controller=ctl)
    s = res.summary()["overall"]
    # The report is that of an independent run, and no pair goes slack.
    assert_allclose(plan.verified_min_tension, s["min_tension"], rtol=0, atol=0)
    assert s["min_tension"] > 0.0 and not s["slack_intervals"]
    assert plan.duration <= 16.0
    opt = scen.plan(robot, rule="optimal", tension_min=0.0)
    assert plan.duration >= opt.duration
    for seg in plan.segments:
        assert seg.taut["closed_loop_min"] > 0.0
        assert seg.taut["window"] >= 0.0 and seg.taut["floor_cap"] >= 0.0


def test_headline_simulate_with_taut(robot):
    rep, changes = cspr.Scenario.paper().repaired(robot, tension_min=0.5)
    assert [c["name"] for c in changes] == ["1a", "4a"]
    res = cspr.simulate(robot, rep, cspr.CascadePD.tuned(robot, damping="error"), rule="taut",
                        tension_min=0.0)
    s = res.summary()["overall"]
    assert not s["slack_intervals"] and s["min_tension"] > 0.0
    assert s["duration"] <= 16.0


def test_bad_optimal_and_taut_input(robot):
    for kw, field in [
        (dict(tension_min=2.0, tension_max=1.0), "planner.tension_min"),
        (dict(tension_max=float("nan")), "planner.tension_max"),
        (dict(tension_max=None), "planner.tension_max"),
        (dict(grid=1e-200), "planner.grid"),
        (dict(grid=1e-20), "planner.grid"),
        (dict(samples=10**9), "planner.samples"),
    ]:
        with pytest.raises(cspr.CsprError) as e:
            cspr.plan_pick_place(robot, QA_2A, QB_2A, rule="optimal", **kw)
        assert field in str(e.value), (kw, str(e.value))
    # No feasible time law: where (s, pose, pair).
    with pytest.raises(cspr.CsprError) as e:
        cspr.plan_pick_place(robot, QA, np.array([0.16, 0.86, 0.25, np.radians(-9)]),
                             rule="optimal", tension_min=0.5)
    assert "s = " in str(e.value) and "pose" in str(e.value) and "pair" in str(e.value)
    # A taut bound that cannot be met names the best minimum reached.
    with pytest.raises(cspr.InvalidInputError, match="best minimum reached is") as e:
        cspr.plan_pick_place(robot, QA_2A, QB_2A, rule="taut", tension_min=1.0, samples=300)
    assert e.value.field == "planner.tension_min"


def test_feasibility_report_gains_rule_durations(robot):
    scen, _ = cspr.Scenario.paper().repaired(robot, tension_min=0.5)
    plan = scen.plan(robot)
    rep = plan.feasibility(robot, rules=True)
    d = rep.to_dict()["rule_durations"]
    assert len(d) == 11
    for r, seg in zip(d, plan.segments):
        assert_allclose(r["az"], seg.duration, rtol=0, atol=1e-12)
        # Both keep the reference tensions >= 0; the optimum is the shorter.
        assert r["optimal"] < r["tension"]
        assert r["taut"] is None  # no controller given
    assert "Segment durations by rule" in str(rep)
    # Unrepaired, 1a cannot be held: the time-optimal rule refuses its segments.
    d = cspr.Scenario.paper().plan(robot).feasibility(robot, rules=True).to_dict()
    assert d["rule_durations"][0]["optimal"] is None
    assert d["rule_durations"][2]["optimal"] is not None


def test_planner_schema_is_the_one_source(robot):
    sch = cspr.option_schema()["planner"]
    assert sch["rule"]["choices"] == ["az", "tension", "optimal", "taut", "level"]
    assert set(cspr.Scenario.paper().planner) == set(sch)
    with pytest.raises(TypeError):
        cspr.plan_pick_place(robot, QA, QB, rule=3)
    with pytest.raises(TypeError):
        cspr.plan_pick_place(robot, QA, QB, h3=0.1)


def test_results_are_named_tuples(robot):
    seg = cspr.plan_pick_place(robot, QA, QB)
    t = np.array([0.0, 0.3 * seg.duration, seg.duration])
    s = seg.at(t)
    assert type(s) is cspr.Sample and s._fields == ("q", "qd", "qdd")
    q, qd, qdd = s  # unpacks as the tuple it replaces
    np.testing.assert_array_equal(s.q, q)
    np.testing.assert_array_equal(s.qdd, qdd)
    assert s.q.shape == (3, 4)
    np.testing.assert_array_equal(seg.sample(t).qd, qd)
    p = seg.path(0.5 * seg.length)
    assert type(p) is cspr.PathPoint and p._fields == ("q", "dq_ds", "d2q_ds2")
    # dQ/ds against a central difference of the path.
    h = 1e-6
    fd = (seg.path(0.5 * seg.length + h).q - seg.path(0.5 * seg.length - h).q) / (2 * h)
    np.testing.assert_allclose(p.dq_ds, fd, atol=1e-8)
    fixed = cspr.Scenario.paper().repaired(robot)
    assert type(fixed) is cspr.Repaired and fixed._fields == ("scenario", "changes")
    assert isinstance(fixed.scenario, cspr.Scenario) and fixed.changes
    step = robot.rk4_step(QA, np.zeros(4), robot.holding_torques(QA), 1e-3)
    assert type(step) is cspr.State
    np.testing.assert_allclose(step.q, QA, atol=1e-9)
