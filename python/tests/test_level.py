"""The level statics of the paper's robot from Python: the drum-given split
of the eight cable tensions, its margin, the best split, and where they show
(the feasibility report, the workspace maps, the level repair, the tilt of
the elastic equilibrium). docs/workspace.md."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cspr

ROBOT = cspr.Robot.paper()
HOME = np.array([0.6, 0.6, 0.6, 0.0])


def robot_with(**cables):
    p = json.loads(ROBOT.to_json())
    p["cables"] = cables
    return cspr.Robot.from_json_str(json.dumps(p))


poses = st.tuples(
    st.floats(0.15, 1.05), st.floats(0.15, 1.05), st.floats(0.15, 1.0), st.floats(-0.7, 0.7)
).map(np.array)


@settings(max_examples=40, deadline=None)
@given(q=poses, payload=st.floats(0.0, 0.5))
def test_split_sums_to_the_pair_tensions_and_margin_is_its_minimum(q, payload):
    split = ROBOT.level_split(q, payload=payload)
    assert split.shape == (4, 2)
    # Each pair's two cables carry its 4-DOF pair tension (statics: tau = r T).
    pairs = ROBOT.holding_torques(q, payload=payload) / ROBOT.drum_radius
    np.testing.assert_allclose(split.sum(axis=1), pairs, rtol=1e-10, atol=1e-10)
    assert ROBOT.level_margin(q, payload=payload) == split.min()
    assert ROBOT.level_capacity(q, payload=payload) >= split.min() - 1e-8


def test_batches_and_broadcasting():
    q = np.array([HOME, [0.45, 0.7, 0.3, 0.0], [0.16, 0.86, 0.25, np.radians(-9)]])
    payload = np.array([0.0, 0.15, 0.15])
    split = ROBOT.level_split(q, payload=payload)
    assert split.shape == (3, 4, 2)
    margin = ROBOT.level_margin(q, payload=payload)
    capacity = ROBOT.level_capacity(q, payload=payload)
    assert margin.shape == capacity.shape == (3,)
    for k in range(3):
        np.testing.assert_array_equal(split[k], ROBOT.level_split(q[k], payload=payload[k]))
        assert margin[k] == ROBOT.level_margin(q[k], payload=payload[k])
        np.testing.assert_allclose(capacity[k], ROBOT.level_capacity(q[k], payload=payload[k]),
                                   rtol=1e-12)
    # A single payload broadcasts against the batch.
    np.testing.assert_array_equal(ROBOT.level_margin(q, payload=0.15)[1:], margin[1:])
    assert isinstance(ROBOT.level_margin(HOME), float)


def test_the_issue_figures_against_the_elastic_equilibrium():
    # At (0.45, 0.7, 0.3, 0) with 0.15 kg: 0.279 N in the split, 0.287 N in
    # the elastic equilibrium at EA = 1e4 N; the gap shrinks like 1 / EA.
    q = np.array([0.45, 0.7, 0.3, 0.0])
    gaps = []
    for ea in (1e4, 1e5, 1e6):
        r = robot_with(ea=ea, ca=0.0)
        split = r.level_split(q, payload=0.15)
        eq = r.elastic_equilibrium(q, payload=0.15)
        if ea == 1e4:
            assert abs(split.min() - 0.279) < 5e-4
            assert abs(eq.tensions.min() - 0.287) < 5e-4
        gaps.append(np.abs(split - eq.tensions).max())
    ratios = np.array(gaps[:-1]) / np.array(gaps[1:])
    assert np.all((ratios > 8) & (ratios < 12.5)), gaps


def test_tilt_of_the_elastic_equilibrium_where_a_cable_goes_slack():
    level = ROBOT.elastic_equilibrium(HOME)
    assert level.roll_pitch.shape == (2,)
    assert np.abs(level.roll_pitch).max() < 1e-6
    # 1a of Table 3 with its object: the split asks a cable to push.
    q = np.array([0.16, 0.86, 0.25, np.radians(-9)])
    assert ROBOT.level_margin(q, payload=0.15) < -2.7
    eq = ROBOT.elastic_equilibrium(q, payload=0.15)
    assert np.degrees(np.abs(eq.roll_pitch).max()) > 1.0
    assert (eq.tensions == 0.0).any()  # a slack cable


def test_bad_input_is_typed():
    with pytest.raises(cspr.InvalidInputError, match="q"):
        ROBOT.level_split([0.6, 0.6, np.nan, 0.0])
    with pytest.raises(cspr.InvalidInputError):
        ROBOT.level_margin([0.6, 1.5, 0.6, 0.0])
    with pytest.raises(ValueError, match="q"):
        ROBOT.level_capacity([0.6, 0.6, 0.6])
    with pytest.raises(cspr.InvalidInputError, match="payload"):
        ROBOT.level_split(HOME, payload=-1.0)
    # Every cable horizontal at z = H - h/2: nothing holds the weight.
    with pytest.raises(cspr.SingularError):
        ROBOT.level_split([0.5, 0.6, 1.1, 0.0])


def test_feasibility_report_names_the_slack_waypoints():
    scenario = cspr.Scenario.paper()
    plan = scenario.plan(ROBOT)
    rep = plan.feasibility(ROBOT)
    d = rep.to_dict()
    level = {w["name"]: w["level"] for w in d["waypoints"]}
    for w in d["waypoints"]:
        assert w["level"] == (w["level_margin"] > 0)
    slack = sorted({w["name"] for w in d["waypoints"] if not w["level"]})
    assert slack == ["1a", "1b", "2a", "3a", "4a", "4b", "5a", "5b"], level
    text = str(rep)
    assert "Slack cable at rest: 8 of 12 waypoints" in text
    for name in slack:
        assert f"({name}): weakest cable" in text


def test_workspace_level_keys():
    x = np.linspace(0.1, 1.1, 11)
    plain = cspr.workspace(ROBOT, x, x, 0.25, payload=0.25, tension_min=0.5)
    w = cspr.workspace(ROBOT, x, x, 0.25, payload=0.25, tension_min=0.5, level=True)
    # The contract is kept: the same keys and values, and more.
    for k, v in plain.items():
        np.testing.assert_array_equal(w[k], v)
    assert w["level_margin"].shape == w["level_capacity"].shape == (11, 11, 1)
    assert w["level_fraction"] == (w["level_margin"] >= 0.5).mean()
    assert w["capacity_fraction"] == (w["level_capacity"] >= 0.5).mean()
    assert np.all(w["level_capacity"] >= w["level_margin"] - 1e-8)
    # Level holdable is stricter than the pair model's yaw-0 feasibility.
    assert np.all(w["feasible_at_zero"][w["level_margin"] >= 0.5])
    q = np.array([x[3], x[5], 0.25, 0.0])
    assert w["level_margin"][3, 5, 0] == ROBOT.level_margin(q, payload=0.25)


def test_level_repair_of_the_paper_task():
    fixed, changes = cspr.Scenario.paper().repaired(ROBOT, tension_min=0.5, level=True)
    names = {c["name"] for c in changes}
    assert {"1a", "1b", "2a", "3a", "4a", "4b", "5a", "5b"} <= names
    # Object 5's pick cannot be made level below 1 m.
    raised = {c["name"]: c["new"] for c in changes if c["field"] == "z"}
    assert raised["5a"] > 1.0
    for q, name in zip(fixed.waypoints, fixed.names):
        assert ROBOT.level_margin(q) >= 0.5 - 1e-12, name
    # An impossible floor names the waypoint.
    with pytest.raises(cspr.InvalidInputError, match=r"waypoint 0 \(Q0\)"):
        cspr.Scenario.paper().repaired(ROBOT, tension_min=100.0, level=True)
