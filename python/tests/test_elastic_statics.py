"""Statics of the eight cables: at the frame centre the end-effector hangs
level on eight taut cables; away from it (0.3, 0.3, 0.3, 0) no split of the
pair tensions over taut upper and lower cables holds it level, and the
elastic equilibrium tilts with a slack cable (docs/elastic.md, "Off-centre
poses")."""

import importlib.util
import math
import pathlib

import numpy as np
import pytest

import cspr

_PATH = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "elastic_statics.py"
_SPEC = importlib.util.spec_from_file_location("elastic_statics", _PATH)
statics = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(statics)

CENTRE = np.array([0.6, 0.6, 0.6, 0.0])
OFF_CENTRE = np.array([0.3, 0.3, 0.3, 0.0])


@pytest.fixture(scope="module")
def robot():
    return cspr.Robot.paper()


def test_centre_hangs_level_on_eight_taut_cables(robot):
    s = statics.statics(robot, CENTRE)
    assert s["tilt"] < 1e-9
    assert np.all(s["equilibrium"].tensions > 0.0)
    assert s["slack"] == []
    # the level split there is the symmetric one: m g / (8 u_z) per cable
    u = robot.cable_vectors(CENTRE)
    uz = u[:, 2] / np.linalg.norm(u, axis=1)
    split = s["split"]
    expected = np.repeat(robot.mass * robot.gravity / (8 * uz), 2).reshape(4, 2)
    np.testing.assert_allclose(split.tensions, expected, rtol=1e-12)
    assert split.lowest > 0.0


def test_off_centre_pose_tilts_with_a_slack_cable(robot):
    s = statics.statics(robot, OFF_CENTRE)
    assert s["tilt"] > math.radians(1.0)
    tensions = s["equilibrium"].tensions
    assert np.any(tensions == 0.0)
    assert s["slack"], "a slack cable is named"
    # no level split keeps every cable taut there
    assert s["split"].lowest < 0.0


@pytest.mark.parametrize("q", [CENTRE, OFF_CENTRE, [0.3, 0.6, 0.3, 0.0], [0.8, 0.35, 0.35, 0.2]])
def test_best_split_balances_gravity_with_the_rigid_pair_tensions(robot, q):
    q = np.asarray(q, dtype=float)
    split = statics.best_taut_split(robot, q, payload=0.1)
    assert split.residual < 1e-12
    # the pair sums are the rigid model's static pair tensions
    pair = robot.pair_tensions(q, np.zeros(4), robot.holding_torques(q, payload=0.1), payload=0.1)
    np.testing.assert_allclose(split.tensions.sum(axis=1), pair, rtol=1e-10, atol=1e-12)
    # and no feasible split has a larger lowest tension: moving along the
    # null space of W from the optimum lowers the minimum
    w_mat = statics.wrench_matrix(robot, q)
    _, sv, vt = np.linalg.svd(w_mat)
    null = vt[int(np.sum(sv > sv[0] * 1e-12)):]
    rng = np.random.default_rng(1)
    t = split.tensions.ravel()
    for _ in range(200):
        d = rng.normal(size=null.shape[0]) @ null
        assert np.min(t + 1e-3 * d) <= split.lowest + 1e-12
