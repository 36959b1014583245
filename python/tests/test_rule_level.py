"""Rule "level" through the bindings: the time-optimal law under the eight
cable tensions of the rigid level motion (docs/planning.md)."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

import cspr

# A move near the centre whose path holds level with 0.1 kg and every
# cable >= 0.2 N at rest (the core's test move, trajectory/level_tests.rs).
QA = np.array([0.5, 0.55, 0.5, 0.0])
QB = np.array([0.7, 0.65, 0.55, 0.0])

CENTRAL = """
start = { name = "Q0", x = 0.6, y = 0.6, z = 0.6, delta_deg = 0.0 }
[[objects]]
mass = 0.1
pick = { x = 0.5, y = 0.55, z = 0.5, delta_deg = 0.0 }
place = { x = 0.7, y = 0.65, z = 0.55, delta_deg = 0.0 }
"""


@pytest.fixture
def central():
    return cspr.Scenario.from_toml_str(CENTRAL)


def test_plan_pick_place_level_is_time_optimal_on_the_cables(robot):
    seg = cspr.plan_pick_place(robot, QA, QB, payload=0.1, rule="level", tension_min=0.2)
    assert seg.rule == "level"
    # The core's figure for this move (level_tests.rs): 0.6790 s.
    assert_allclose(seg.duration, 0.6790, atol=5e-5)
    q, qd, _ = seg.sample(0.0)
    assert_allclose(q, QA, atol=1e-12)
    assert_allclose(qd, 0.0, atol=1e-12)
    q, qd, _ = seg.sample(seg.duration)
    assert_allclose(q, QB, atol=1e-12)
    assert_allclose(qd, 0.0, atol=1e-9)
    # A looser floor is faster; a tighter ceiling slower.
    loose = cspr.plan_pick_place(robot, QA, QB, payload=0.1, rule="level", tension_min=0.1)
    tight = cspr.plan_pick_place(
        robot, QA, QB, payload=0.1, rule="level", tension_min=0.2, tension_max=5.0
    )
    assert loose.duration < seg.duration < tight.duration


def test_scenario_plan_level_times_every_move_as_plan_pick_place(robot, central):
    plan = central.plan(robot, rule="level", tension_min=0.2)
    assert all(s.rule == "level" for s in plan.segments)
    moves = central.moves
    wp = central.waypoints
    for k, s in enumerate(plan.segments):
        one = cspr.plan_pick_place(
            robot, wp[k], wp[k + 1], payload=moves[k]["payload"], rule="level", tension_min=0.2
        )
        assert_allclose(s.duration, one.duration, rtol=1e-15)
    assert_allclose(plan.duration, sum(s.duration for s in plan.segments), rtol=1e-12)
    assert plan.verified_min_tension is None


def test_simulate_with_rule_level_runs_the_level_plan(robot, central):
    plan = central.plan(robot, rule="level", tension_min=0.2)
    res = cspr.simulate(robot, central, rule="level", tension_min=0.2)
    assert res.final_time >= plan.duration
    # The run tracks the plan it made: the reference is the plan's.
    ref = plan.sample_every(1e-3)
    n = min(len(res.t), len(ref["q"]))
    assert_allclose(res.q_ref[:n], ref["q"][:n], atol=1e-12)
    assert res.stopped is None


def test_an_unreachable_floor_names_the_move_and_the_cable(robot, central):
    with pytest.raises(cspr.InvalidInputError, match="planner.tension_min") as e:
        central.plan(robot, rule="level", tension_min=3.0)
    msg = str(e.value)
    assert "rule `level` on the segment" in msg
    assert "moves[0]: Q0 -> 1a" in msg
    assert "static level tension" in msg
    with pytest.raises(cspr.InvalidInputError, match="`level`"):
        cspr.plan_pick_place(robot, QA, QB, rule="level", tension_max=None)


def test_level_is_a_rule_of_the_schema():
    assert "level" in cspr.option_schema()["planner"]["rule"]["choices"]
