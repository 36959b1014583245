"""Rule "level" with an input shaper of the time law and closed-loop
verification on the elastic plant (trajectory/shaper.rs, trajectory/verify.rs)."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

import cspr

QA = np.array([0.5, 0.55, 0.5, 0.0])
QB = np.array([0.7, 0.65, 0.55, 0.0])

# Two 0.1 kg objects near the frame centre, every waypoint level with every
# cable >= 0.2 N at rest (the core's test task, trajectory/verify.rs).
CENTRAL2 = """
start = { name = "Q0", x = 0.6, y = 0.6, z = 0.6, delta_deg = 0.0 }
[[objects]]
mass = 0.1
pick = { x = 0.5, y = 0.55, z = 0.5, delta_deg = 0.0 }
place = { x = 0.7, y = 0.65, z = 0.55, delta_deg = 0.0 }
[[objects]]
mass = 0.1
pick = { x = 0.65, y = 0.5, z = 0.5, delta_deg = 0.0 }
place = { x = 0.55, y = 0.7, z = 0.5, delta_deg = 0.0 }
"""


@pytest.fixture(scope="module")
def controller():
    return cspr.CascadePD.tuned(cspr.Robot.paper(), damping="error")


def test_the_contract_plan_is_taut_on_the_elastic_plant(robot, controller):
    scenario = cspr.Scenario.from_toml_str(CENTRAL2)
    plan = scenario.plan(
        robot, controller, rule="level", tension_min=0.2, verify="elastic",
        verify_min=0.05, shaper="zvd",
    )
    assert plan.verified_plant == "elastic"
    assert plan.verified_min_cable_tension >= 0.05
    assert plan.verified_min_tension is None
    for s in plan.segments:
        assert s.level["plant"] == "elastic"
        assert s.level["stretch"] >= 1.0
        assert s.shaper["kind"] == "zvd"
    # Brute force: the plan run again on the elastic plant keeps every cable taut.
    res = cspr.simulate(robot, plan, controller, plant="elastic", substeps=10)
    assert res.cable_tension.min() >= 0.05
    rep = plan.feasibility(robot).to_dict()
    assert rep["verified_plant"] == "elastic"
    assert rep["verified_min_cable_tension"] == plan.verified_min_cable_tension
    assert "elastic plant" in str(plan.feasibility(robot))
    # Unverified: no figure.
    plain = scenario.plan(robot, rule="level", tension_min=0.2, shaper="zvd")
    assert plain.verified_min_cable_tension is None and plain.verified_plant is None
    assert plan.duration >= plain.duration


def test_the_shaper_convolves_the_time_law(robot):
    plain = cspr.plan_pick_place(robot, QA, QB, payload=0.1, rule="level", tension_min=0.2)
    assert plain.shaper is None
    lengths = {}
    for kind in ["zv", "zvd", "ei"]:
        seg = cspr.plan_pick_place(
            robot, QA, QB, payload=0.1, rule="level", tension_min=0.2, shaper=kind
        )
        sh = seg.shaper
        assert sh["kind"] == kind
        assert_allclose(sum(sh["amplitudes"]), 1.0, rtol=1e-15)
        assert 10.0 < sh["frequency"] < 30.0
        # The duration grows by the shaper's length: half a period (zv) or one.
        period = 1.0 / sh["frequency"]
        assert_allclose(sh["length"], period / 2 if kind == "zv" else period, rtol=1e-12)
        assert_allclose(seg.duration, plain.duration + sh["length"], rtol=1e-12)
        lengths[kind] = sh["length"]
        # The ends stay, and the reference is smoother: its peak acceleration drops.
        q, qd, _ = seg.sample(seg.duration)
        assert_allclose(q, QB, atol=1e-12)
        assert_allclose(qd, 0.0, atol=1e-9)
        t = np.linspace(0.0, seg.duration, 4001)
        tp = np.linspace(0.0, plain.duration, 4001)
        assert np.abs(seg.sample(t)[2]).max() < np.abs(plain.sample(tp)[2]).max()
        # s(t) is the weighted sum of the unshaped law: the height z follows
        # the same path, so every shaped pose is a pose of the unshaped motion.
        qs = seg.sample(t)[0]
        qp = plain.sample(np.linspace(0.0, plain.duration, 40001))[0]
        gap = np.min(np.linalg.norm(qs[:, None, :3] - qp[None, ::10, :3], axis=2), axis=1)
        assert gap.max() < 2e-3
    assert lengths["zvd"] == pytest.approx(2 * lengths["zv"])


@pytest.mark.parametrize(
    ("options", "field"),
    [
        ({"shaper": "zvdd"}, "shaper"),
        ({"verify": "yes"}, "verify"),
        ({"verify_min": -1.0}, "planner.verify_min"),
        ({"verify_min": float("nan")}, "planner.verify_min"),
    ],
)
def test_bad_values_name_the_field_and_value(robot, options, field):
    with pytest.raises((cspr.InvalidInputError, ValueError)) as e:
        cspr.plan_pick_place(robot, QA, QB, rule="level", tension_min=0.2, **options)
    msg = str(e.value)
    assert field in msg, msg
    assert str(list(options.values())[0]).lower() in msg.lower(), msg


def test_options_for_the_wrong_rule_are_refused(robot):
    with pytest.raises(cspr.InvalidInputError, match="planner.shaper") as e:
        cspr.plan_pick_place(robot, QA, QB, rule="az", shaper="zvd")
    assert "zvd" in str(e.value) and "az" in str(e.value)
    with pytest.raises(cspr.InvalidInputError, match="planner.verify"):
        cspr.plan_pick_place(robot, QA, QB, rule="taut", verify="elastic")


def test_verify_rigid_reports_the_pair_minimum_of_the_rigid_run(robot, controller):
    scenario = cspr.Scenario.from_toml_str(CENTRAL2)
    plan = scenario.plan(
        robot, controller, rule="level", tension_min=0.2, verify="rigid", shaper="zvd"
    )
    assert plan.verified_plant == "rigid"
    assert plan.verified_min_cable_tension is None
    assert all(s.level["plant"] == "rigid" for s in plan.segments)
    # The verified figure is the lowest pair tension of the same run (plus
    # 0.3 s of holding, which the plain run leaves out).
    res = cspr.simulate(robot, plan, controller)
    assert plan.verified_min_tension >= 0.05
    assert res.tension.min() >= plan.verified_min_tension - 1e-12
