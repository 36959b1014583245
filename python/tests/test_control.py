"""Controller bindings: eq (26) gains, the loop they give, CascadePD options."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

import cspr


def open_loop(j, nu, kp, kd, w):
    """Open loop (24) of one motor, H(s) = A Kp / (s (s + B + A Kd)), A = 1/J, B = nu/J."""
    s = 1j * np.asarray(w, dtype=float)
    return (kp / j) / (s * (s + nu / j + kd / j))


def test_table2_gains(robot):
    kp, kd = cspr.tune_cascade_pd(robot)
    assert kp.shape == (4,) and kd.shape == (4,)
    # Eq (26) for Table 2 (J = 2.6e-4 kg m^2, nu = 2.1e-2 N m s/rad), 260 rad/s, 72 deg.
    assert_allclose(kp, 56.877, atol=5e-4)
    assert_allclose(kd, 0.18705, atol=5e-6)
    c = cspr.CascadePD.tuned(robot)
    assert_allclose(c.kp, kp, rtol=0, atol=0)
    assert_allclose(c.kd, kd, rtol=0, atol=0)
    assert (c.feedforward, c.damping, c.mass, c.model) == ("paper", "measured", "known", None)


@pytest.mark.parametrize("wc, pm", [(260.0, 72.0), (100.0, 45.0), (500.0, 30.0), (300.0, 85.0)])
def test_tuned_loop_has_crossover_and_phase_margin(robot, wc, pm):
    kp, kd = cspr.tune_cascade_pd(robot, crossover=wc, phase_margin_deg=pm)
    j, nu = robot.drum_inertia, robot.drum_friction
    for i in range(4):
        h = open_loop(j[i], nu[i], kp[i], kd[i], wc)
        assert_allclose(abs(h), 1.0, rtol=1e-12)
        assert_allclose(np.pi + np.angle(h), np.radians(pm), rtol=1e-12)
        # |H| is monotone: one crossover, found on a sweep, at w_c.
        w = np.logspace(0, 5, 20001)
        mag = abs(open_loop(j[i], nu[i], kp[i], kd[i], w))
        assert np.all(np.diff(mag) < 0)
        k = np.argmax(mag < 1.0)
        w_cross = np.interp(0.0, [np.log(mag[k]), np.log(mag[k - 1])], [w[k], w[k - 1]])
        assert_allclose(w_cross, wc, rtol=1e-3)


def test_given_gains_and_options(robot):
    c = cspr.CascadePD(50.0, 0.2, feedforward="full", damping="error", mass="nominal")
    assert_allclose(c.kp, np.full(4, 50.0))
    assert_allclose(c.kd, np.full(4, 0.2))
    assert (c.feedforward, c.damping, c.mass) == ("full", "error", "nominal")
    per_motor = cspr.CascadePD([50.0, 51.0, 52.0, 53.0], np.array([0.1, 0.2, 0.3, 0.4]))
    assert_allclose(per_motor.kp, [50.0, 51.0, 52.0, 53.0])
    other = cspr.Robot.from_dict({**robot.to_dict(), "gravity": 9.7})
    m = cspr.CascadePD.tuned(robot, crossover=200.0, feedforward="full", model=other)
    assert m.model == other and m.feedforward == "full"
    assert "CascadePD(" in repr(m)


def test_bad_controller_options(robot):
    with pytest.raises(cspr.InvalidInputError, match="'paper', 'full'") as e:
        cspr.CascadePD(50.0, 0.2, feedforward="exact")
    assert e.value.field == "controller.feedforward"
    with pytest.raises(cspr.InvalidInputError, match="'measured', 'error'"):
        cspr.CascadePD(50.0, 0.2, damping="rate")
    with pytest.raises(cspr.InvalidInputError, match="'known', 'nominal'"):
        cspr.CascadePD.tuned(robot, mass="guess")
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.CascadePD(-1.0, 0.2)
    assert e.value.field == "kp"
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.CascadePD([50.0, 50.0, 50.0, 50.0], [0.1, -0.1, 0.1, 0.1])
    assert e.value.field == "kd[1]"
    with pytest.raises(cspr.InvalidInputError, match=r"shape \(4,\)"):
        cspr.CascadePD([50.0, 50.0, 50.0], 0.2)
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.CascadePD(float("nan"), 0.2)
    assert e.value.field == "kp"
    with pytest.raises(TypeError, match="'gain'"):
        cspr.CascadePD.tuned(robot, gain=3.0)
    with pytest.raises(TypeError, match="Robot.*\n.*model"):
        cspr.CascadePD.tuned(robot, model="paper")
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.tune_cascade_pd(robot, phase_margin_deg=95.0)
    assert e.value.field == "phase_margin_deg"
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.tune_cascade_pd(robot, crossover=-1.0)
    assert e.value.field == "crossover"
    # Too low a crossover for the drum friction: eq (26) gives Kd < 0.
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.tune_cascade_pd(robot, crossover=10.0, phase_margin_deg=10.0)
    assert e.value.field == "kd"


def test_tuned_gains_are_a_named_tuple(robot):
    g = cspr.tune_cascade_pd(robot)
    kp, kd = g
    assert type(g) is cspr.Gains and g._fields == ("kp", "kd")
    assert_allclose(g.kp, kp, rtol=0) and assert_allclose(g.kd, kd, rtol=0)
    assert_allclose(cspr.CascadePD.tuned(robot).kp, g.kp, rtol=0)


def test_pair_tensions_is_cable_tensions(robot):
    q = np.array([0.6, 0.6, 0.6, 0.0])
    tau = robot.holding_torques(q)
    assert_allclose(robot.pair_tensions(q, np.zeros(4), tau), robot.cable_tensions(q, np.zeros(4), tau), rtol=0)
    # At rest, holding torques: the pair tensions carry the weight.
    assert robot.pair_tensions(q, np.zeros(4), tau).shape == (4,)
