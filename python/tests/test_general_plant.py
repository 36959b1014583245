"""cspr.ElasticPlant of any cable robot (from a cspr.CableRobot)."""

import numpy as np
import pytest

import cspr

PAPER = cspr.Robot.paper()


def point4(ea=1e4):
    return cspr.CableRobot.builtin("point4").with_cables(ea=ea, ca=0.0)


def test_settled_point_mass_sags_and_rests():
    r = point4()
    plant = cspr.ElasticPlant(r, r.home, payload=0.2, hold_winches=True)
    pose = plant.pose()
    assert pose.shape == (3,)
    # Unstretched at home, the cables stretch under the weight: it sags.
    assert pose[2] < r.home[2]
    np.testing.assert_allclose(pose[:2], r.home[:2], atol=1e-9)
    t = plant.tensions()
    assert t.shape == (r.cable_count,)
    assert np.all(t > 0.0)
    np.testing.assert_array_equal(plant.cable_tensions(), t)
    tau = plant.holding_torques()
    assert tau.shape == (r.winch_count,)
    np.testing.assert_allclose(
        tau, r.winch_radius * np.bincount(r.winch, weights=t, minlength=r.winch_count), rtol=1e-12
    )
    x0 = plant.state()
    plant.step(tau, 200)
    assert plant.time == pytest.approx(200 * plant.timestep)
    np.testing.assert_allclose(plant.state(), x0, atol=1e-9)
    angles, rates = plant.winches()
    assert angles.shape == rates.shape == (r.winch_count,)
    assert plant.pose_rate().shape == (r.dof,)
    assert r.name in repr(plant)


def test_general_path_steps_like_the_paper_plant():
    """The paper's robot through the general plant: the same 21-entry
    state, the same RK4 steps, the same numbers."""
    q = PAPER.home
    paper = cspr.ElasticPlant(PAPER, q)
    general = cspr.ElasticPlant(cspr.CableRobot.from_robot(PAPER), np.r_[q[:3], 1.0, 0.0, 0.0, 0.0])
    general.set_state(paper.state())
    tau = paper.holding_torques() * 1.01
    paper.step(tau, 300)
    general.step(tau, 300)
    np.testing.assert_allclose(general.state(), paper.state(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        general.cable_tensions(), paper.cable_tensions().ravel(), rtol=1e-10, atol=1e-10
    )


def test_free_oscillation_has_the_predicted_frequency():
    r = point4(2e3)
    plant = cspr.ElasticPlant(r, r.home, hold_winches=True, timestep=1e-5)
    f = plant.natural_frequencies()
    assert f.shape == (r.dof,)
    assert np.all(f > 0.0)
    assert plant.highest_frequency() == pytest.approx(f.max())
    x = plant.state()
    z0 = x[2]
    x[3 + 2] = 1e-4  # a vertical push
    plant.set_state(x)
    tau = plant.holding_torques()
    z = []
    for _ in range(2000):
        plant.step(tau, 50)
        z.append(plant.state()[2] - z0)
    z = np.array(z)
    up = np.flatnonzero((z[:-1] < 0.0) & (z[1:] >= 0.0))
    measured = (len(up) - 1) / ((up[-1] - up[0]) * 50 * 1e-5)
    nearest = f[np.argmin(abs(f - measured))]
    assert nearest == pytest.approx(measured, rel=5e-3)


def test_errors_name_the_argument():
    r = point4()
    with pytest.raises(TypeError, match="cspr.Robot or a cspr.CableRobot"):
        cspr.ElasticPlant("ipanema1", r.home)
    with pytest.raises(cspr.InvalidInputError, match="q0"):
        cspr.ElasticPlant(r, [0.0, 1.0])
    # No EA in CASPR's model.
    with pytest.raises(cspr.CsprError, match="ea|EA"):
        cspr.ElasticPlant(cspr.CableRobot.builtin("point4"), r.home, hold_winches=True)
    # Winches without inertia cannot turn freely.
    with pytest.raises(cspr.InvalidInputError, match="inertia"):
        cspr.ElasticPlant(r, r.home)
    with pytest.raises(cspr.InvalidInputError, match="timestep"):
        cspr.ElasticPlant(r, r.home, hold_winches=True, timestep=0.5)
    plant = cspr.ElasticPlant(r, r.home, hold_winches=True)
    with pytest.raises(ValueError, match="tau"):
        plant.step(np.zeros(3))
    with pytest.raises(ValueError, match="x"):
        plant.set_state(np.zeros(5))
    with pytest.raises(TypeError, match="pairs"):
        plant.pair_tensions()
    with pytest.raises(TypeError, match="Robot.natural_frequencies"):
        cspr.ElasticPlant(PAPER, PAPER.home).natural_frequencies()
    with pytest.raises(cspr.InvalidInputError, match="ea"):
        cspr.CableRobot.builtin("point4").with_cables(ea=-1.0)
    with pytest.raises(cspr.InvalidInputError, match="ca"):
        cspr.CableRobot.builtin("point4").with_cables(ea=1e4, ca=float("nan"))
