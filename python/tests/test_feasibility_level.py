"""The feasibility report warns about segments that pass through poses that
cannot be held level: to_dict() gives each segment's lowest level margin,
where and when, and str() names the segment, the pose and the margin."""

import os

import numpy as np
import pytest

import cspr

CENTRAL = os.path.join(os.path.dirname(__file__), "..", "..", "scenarios", "central5_level.toml")


@pytest.fixture(scope="module")
def paper():
    robot = cspr.Robot.paper()
    plan = cspr.Scenario.paper().plan(robot)
    return robot, plan, plan.feasibility(robot)


def test_segment_margins_are_the_lowest_along_the_plan(paper):
    robot, plan, rep = paper
    d = rep.to_dict()
    ref = plan.sample_every(0.002)
    for s in d["segments"]:
        k = s["index"]
        # The pose named is the plan's, with the margin given.
        assert robot.level_margin(s["level_margin_q"], s["payload"]) == pytest.approx(
            s["level_margin"], abs=1e-9
        )
        assert plan.start_times[k] - 1e-9 <= s["level_margin_time"]
        assert s["level_margin_time"] <= plan.start_times[k] + s["duration"] + 1e-9
        assert s["level"] == (s["level_margin"] > 0.0)
        # Every pose of a 2 ms sweep of the segment holds at least that
        # margin, and the lowest of them is close to it.
        rows = ref["segment"] == k
        swept = np.asarray(robot.level_margin(ref["q"][rows], ref["payload"][rows]))
        assert s["level_margin"] <= swept.min() + 1e-9
        assert swept.min() - s["level_margin"] < 0.05


def test_poses_that_cannot_be_held_level_are_warned_about(paper):
    _, _, rep = paper
    d = rep.to_dict()
    text = str(rep)
    unlevel = [s for s in d["segments"] if not s["level"]]
    # The paper's task passes through poses with a slack cable at rest.
    assert unlevel
    assert f"WARNING: {len(unlevel)} of {len(d['segments'])} segments pass through poses" in text
    for s in unlevel:
        x, y, z, delta = s["level_margin_q"]
        line = (
            f"segment {s['index']} ({s['from']} -> {s['to']}): at t = {s['level_margin_time']:.3f} s, "
            f"pose ({x:.3f}, {y:.3f}, {z:.3f}) m, {np.degrees(delta):.2f} deg, "
            f"weakest cable {s['level_margin']:.3f} N"
        )
        assert line in text


def test_a_level_plan_is_not_warned_about():
    robot = cspr.Robot.paper()
    plan = cspr.Scenario.from_toml(CENTRAL).plan(robot, rule="level", tension_min=0.2)
    rep = plan.feasibility(robot)
    assert all(s["level"] and s["level_margin"] >= 0.2 - 1e-6 for s in rep.to_dict()["segments"])
    assert "cannot be held level" not in str(rep)
