"""The rigid-platform dynamics of ``cspr.CableRobot`` (docs/robots.md,
"Dynamics"): mass matrix, forward and inverse dynamics, the RK4 step and
the energy."""

import numpy as np
import pytest

import cspr

IPANEMA = cspr.CableRobot.builtin("ipanema1")
POSE = np.array([0.1, 0.2, 1.0, 1.0, 0.0, 0.0, 0.0])
TWIST = np.array([0.1, -0.2, 0.05, 0.3, -0.1, 0.2])


def rotated_pose():
    """A pose of IPAnema 1 turned about a tilted axis."""
    axis = np.array([1.0, 2.0, 0.5]) / np.linalg.norm([1.0, 2.0, 0.5])
    half = 0.15
    q = np.concatenate([[np.cos(half)], np.sin(half) * axis])
    return np.concatenate([[0.05, -0.1, 0.9], q])


def test_mass_matrix_symmetric_positive_definite():
    for payload in (0.0, 2.5):
        m = IPANEMA.mass_matrix(rotated_pose(), payload=payload)
        assert m.shape == (6, 6)
        np.testing.assert_allclose(m, m.T, rtol=0, atol=1e-12)
        assert np.linalg.eigvalsh(m).min() > 0.0
        np.testing.assert_allclose(np.diag(m)[:3], IPANEMA.mass + payload, rtol=1e-14)


def test_forward_then_inverse_gives_back_the_cable_wrench():
    pose = rotated_pose()
    forces = np.linspace(20.0, 90.0, IPANEMA.cable_count)
    wrench = np.array([1.0, -2.0, 0.5, 0.1, 0.0, -0.2])
    accel = IPANEMA.forward_dynamics(pose, TWIST, forces, wrench=wrench, payload=1.5)
    assert accel.shape == (6,)
    out = IPANEMA.inverse_dynamics(pose, TWIST, accel, wrench=wrench, payload=1.5)
    w = IPANEMA.wrench_matrix(pose)
    np.testing.assert_allclose(out["wrench"], w @ forces, rtol=1e-10, atol=1e-9)
    # The distributed forces supply that wrench.
    np.testing.assert_allclose(w @ out["forces"], out["wrench"], rtol=1e-8, atol=1e-8)
    k = IPANEMA.winch_count
    for key in ("winch_rates", "winch_accelerations", "winch_torques"):
        assert out[key].shape == (k,)
        assert np.all(np.isfinite(out[key]))
    assert out["forces"].shape == (IPANEMA.cable_count,)
    assert np.isfinite(out["margin"])


def test_point_mass_accelerates_at_wf_over_m_minus_g():
    r = cspr.CableRobot.builtin("point4")
    pose = r.home
    forces = np.array([10.0, 20.0, 30.0, 40.0])[: r.cable_count]
    a = r.forward_dynamics(pose, np.zeros(3), forces)
    expected = r.wrench_matrix(pose) @ forces / r.mass - np.array([0.0, 0.0, r.gravity])
    np.testing.assert_allclose(a, expected, rtol=1e-12, atol=1e-12)


def tumbling_ipanema():
    """IPAnema 1 with its centre of mass off the reference point and a full
    inertia tensor (its built-in one is a sphere's: a free flight of it
    is integrated exactly)."""
    text = IPANEMA.to_toml()
    text = text.replace("com = [0.0, 0.0, 0.0]", "com = [0.02, -0.01, 0.03]", 1)
    text = text.replace(
        "inertia = [[14.0, 0.0, 0.0], [0.0, 14.0, 0.0], [0.0, 0.0, 14.0]]",
        "inertia = [[10.0, 0.5, -0.3], [0.5, 14.0, 0.8], [-0.3, 0.8, 18.0]]",
        1,
    )
    r = cspr.CableRobot.from_toml_str(text)
    np.testing.assert_allclose(r.com, [0.02, -0.01, 0.03])
    return r


TUMBLING = tumbling_ipanema()


def energy_drift(h, duration=0.4):
    """Largest |E - E0| (J) of a tumbling free flight of IPAnema 1."""
    r = TUMBLING
    pose, twist = rotated_pose(), np.array([0.2, -0.1, 0.3, 3.0, -2.0, 4.0])
    forces = np.zeros(r.cable_count)
    e0 = sum(r.energy(pose, twist))
    drift = 0.0
    for _ in range(int(round(duration / h))):
        pose, twist = r.step(pose, twist, forces, h)
        drift = max(drift, abs(sum(r.energy(pose, twist)) - e0))
    assert pose.shape == (7,) and twist.shape == (6,)
    np.testing.assert_allclose(np.linalg.norm(pose[3:]), 1.0, rtol=1e-14)
    return drift


def test_energy_conserved_to_fourth_order():
    coarse, fine = energy_drift(0.02), energy_drift(0.01)
    assert 1e-9 < coarse < 1e-3, coarse
    # RK4: the drift falls like h^4 (16-fold when h halves).
    assert coarse / fine > 10.0, (coarse, fine)


def test_energy_of_a_point_mass():
    r = cspr.CableRobot.builtin("point4")
    v = np.array([0.3, -0.4, 1.2])
    kinetic, potential = r.energy(r.home, v, payload=0.5)
    m = r.mass + 0.5
    np.testing.assert_allclose(kinetic, 0.5 * m * v @ v, rtol=1e-14)
    np.testing.assert_allclose(potential, m * r.gravity * r.home[2], rtol=1e-14)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: IPANEMA.mass_matrix(np.zeros(6)), "pose"),
        (lambda: IPANEMA.mass_matrix(np.stack([POSE, POSE])), "pose"),
        (lambda: IPANEMA.forward_dynamics(POSE, np.zeros(5), np.zeros(8)), "twist"),
        (lambda: IPANEMA.forward_dynamics(POSE, np.zeros(6), np.zeros(7)), "forces"),
        (lambda: IPANEMA.forward_dynamics(POSE, np.zeros(6), np.zeros(8), wrench=np.zeros(3)),
         "wrench"),
        (lambda: IPANEMA.inverse_dynamics(POSE, np.zeros(6), np.zeros(4)), "accel"),
        (lambda: IPANEMA.inverse_dynamics(POSE, np.zeros(6), np.zeros(6), f_min=np.zeros(3)),
         "f_min"),
        (lambda: IPANEMA.step(POSE, np.zeros((2, 6)), np.zeros(8), 1e-3), "twist"),
        (lambda: IPANEMA.step(POSE, np.zeros(6), np.zeros(8), 0.0), "h"),
        (lambda: IPANEMA.energy(POSE, np.zeros(2)), "twist"),
    ],
)
def test_bad_shapes_raise_value_error_naming_the_argument(call, name):
    with pytest.raises(ValueError, match=name):
        call()
