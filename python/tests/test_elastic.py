"""The elastic-cable plant from Python: API contract, bad input, and the
independent MuJoCo check (docs/elastic.md)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import cspr

HOME = np.array([0.6, 0.6, 0.6, 0.0])


def robot_with(**cables):
    p = json.loads(cspr.Robot.paper().to_json())
    p["cables"] = cables
    return cspr.Robot.from_json_str(json.dumps(p))


def test_state_order_and_settle():
    robot = cspr.Robot.paper()
    plant = cspr.ElasticPlant(robot, HOME)
    x = plant.state()
    assert x.shape == (21,)
    eq = robot.elastic_equilibrium(HOME)
    np.testing.assert_allclose(x[:3], eq.position, atol=1e-15)
    np.testing.assert_allclose(x[3:7], [1, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(x[7:], 0.0)
    # Sag at home: 0.35 mm for the default cables.
    assert 3.4e-4 < HOME[2] - x[2] < 3.6e-4
    q, rp = plant.pose()
    assert q.shape == (4,) and rp.shape == (2,)
    t = plant.cable_tensions()
    assert t.shape == (4, 2)
    np.testing.assert_allclose(4 * t.sum(axis=1) * 0.075 / 4, eq.torques, rtol=1e-12)
    np.testing.assert_array_equal(plant.tensions(), t.sum(axis=1))
    # Held by its own holding torques, it stays put.
    plant.step(eq.torques, n=100)
    np.testing.assert_allclose(plant.state(), x, atol=1e-11)
    alpha, alpha_dot = plant.drums()
    assert alpha.shape == (4,) and alpha_dot.shape == (4,)
    unsettled = cspr.ElasticPlant(robot, HOME, settle=False)
    np.testing.assert_allclose(unsettled.cable_tensions(), 0.0)


def test_natural_frequencies_at_home():
    f = cspr.Robot.paper().natural_frequencies(HOME)
    assert f.shape == (6,)
    assert np.all(np.diff(f) >= 0)
    np.testing.assert_allclose(f, [17, 25, 26, 27, 50, 52], rtol=0.06)


def test_payload_lowers_the_frequencies():
    robot = cspr.Robot.paper()
    assert robot.natural_frequencies(HOME, payload=0.25)[0] < robot.natural_frequencies(HOME)[0]
    plant = cspr.ElasticPlant(robot, HOME)
    plant.set_payload(0.25)
    plant.step(np.zeros(4), n=10)
    assert plant.state()[9] < 0.0  # heavier: it starts to sink


@pytest.mark.parametrize(
    "cables, field",
    [({"ea": 0.0}, "cables.ea"), ({"ea": -1.0}, "cables.ea"), ({"ca": -0.5}, "cables.ca")],
)
def test_bad_cable_data_names_field_and_value(cables, field):
    with pytest.raises(cspr.InvalidInputError, match=field.replace(".", r"\.")):
        robot_with(**cables)


def test_nan_ea_is_refused():
    p = json.loads(cspr.Robot.paper().to_json())
    p["cables"] = {"ea": [1e4] * 7 + [float("nan")]}
    with pytest.raises((cspr.InvalidInputError, cspr.ParseError, ValueError)):
        cspr.Robot.from_json_str(json.dumps(p).replace("NaN", "NaN"))


def test_bad_state_and_steps():
    plant = cspr.ElasticPlant(cspr.Robot.paper(), HOME)
    x = plant.state()
    bad = x.copy()
    bad[5] = math.nan
    with pytest.raises(cspr.InvalidInputError, match=r"x\[5\]"):
        plant.set_state(bad)
    bad = x.copy()
    bad[3] = 1.1
    with pytest.raises(cspr.InvalidInputError, match="unit quaternion"):
        plant.set_state(bad)
    with pytest.raises(ValueError, match="x"):
        plant.set_state(x[:20])
    with pytest.raises(cspr.InvalidInputError, match="timestep"):
        cspr.ElasticPlant(cspr.Robot.paper(), HOME, timestep=0.0)
    with pytest.raises(cspr.InvalidInputError, match="stable") as e:
        cspr.ElasticPlant(cspr.Robot.paper(), HOME, timestep=1e-2)
    assert "Hz" in str(e.value)
    with pytest.raises(cspr.InvalidInputError, match="n"):
        plant.step(np.zeros(4), n=0)


def test_leaving_the_frame_names_time_and_cable():
    plant = cspr.ElasticPlant(cspr.Robot.paper(), HOME)
    with pytest.raises(cspr.CsprError, match=r"at t = .* s cable \d \(pair \d (upper|lower)\)"):
        plant.step(np.full(4, 3.0), n=20000)


def rise(height, period, n=300):
    """q_ref, qd_ref, qdd_ref (n, 4) at 1 kHz: a rise of `height` m and back
    down over `period` s, from (0.6, 0.6, 0.5, 0); and q0 there."""
    q0 = np.array([0.6, 0.6, 0.5, 0.0])
    t = np.arange(n) * 1e-3
    q_ref = np.tile(q0, (n, 1))
    q_ref[:, 2] += height * (1 - np.cos(2 * np.pi * t / period)) / 2
    qd = np.gradient(q_ref, 1e-3, axis=0)
    return q_ref, qd, np.gradient(qd, 1e-3, axis=0), q0


def test_simulate_on_the_elastic_plant():
    robot = cspr.Robot.paper()
    n = 300
    q_ref, qd, qdd, q0 = rise(0.02, 0.3, n)
    pd = cspr.CascadePD(*cspr.tune_cascade_pd(robot))
    res = cspr.track(robot, q_ref, qd, qdd, 0.1, pd, substeps=10, plant="elastic")
    rigid = cspr.track(robot, q_ref, qd, qdd, 0.1, pd, substeps=10)
    assert res.q.shape == (n, 4)
    assert res.roll_pitch.shape == (n, 2)
    assert res.cable_tension.shape == (n, 4, 2)
    assert rigid.roll_pitch is None
    # The EE starts sagged by the stretch and follows the rigid plant within a millimetre.
    np.testing.assert_allclose(res.q, rigid.q, atol=1e-3)
    s = res.summary()["elastic"]
    assert set(s) >= {"cable_slack", "max_roll", "max_pitch", "lowest_frequency"}
    assert s["lowest_frequency"]["frequency"] > 5.0
    with pytest.raises(cspr.InvalidInputError, match="q0"):
        cspr.track(robot, q_ref, qd, qdd, 0.1, pd, q0=q0, plant="elastic")


def test_mujoco_agrees_through_slack():
    pytest.importorskip("mujoco")
    import importlib.util

    path = Path(__file__).resolve().parents[2] / "scripts" / "elastic_mujoco.py"
    spec = importlib.util.spec_from_file_location("elastic_mujoco", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    r = mod.compare()
    assert r["slack_time"] > 0.05, r
    assert r["gap_position"] < 1e-5, r


def test_pickled_elastic_result_keeps_its_elastic_parts():
    import pickle

    robot = cspr.Robot.paper()
    # A fall faster than g: cables go slack.
    q_ref, qd, qdd, _ = rise(0.02, 0.1)
    pd = cspr.CascadePD(*cspr.tune_cascade_pd(robot))
    a = cspr.track(robot, q_ref, qd, qdd, 0.1, pd, substeps=10, plant="elastic")
    assert a.summary()["elastic"]["cable_slack"], "the run must have slack cables"
    b = pickle.loads(pickle.dumps(a, protocol=pickle.HIGHEST_PROTOCOL))
    for name in ("t", "q", "tension", "roll_pitch", "cable_tension"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes(), name
    assert b.summary() == a.summary()
    # A rigid result stays rigid.
    rigid = pickle.loads(pickle.dumps(cspr.track(robot, q_ref, qd, qdd, 0.1, pd)))
    assert rigid.roll_pitch is None and "elastic" not in rigid.summary()
    with pytest.raises(cspr.ParseError, match="elastic summary"):
        cspr.SimResult._from_pickle(*a.__reduce__()[1][:5], (a.roll_pitch, a.cable_tension, "{}"))
