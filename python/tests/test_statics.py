"""Tension distribution and the max-min margin from Python (docs/statics.md)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cspr

IPANEMA = cspr.CableRobot.builtin("ipanema1")


def pose(r):
    """IPAnema's pose at position r, R = I."""
    return np.concatenate([np.asarray(r, dtype=float), [1.0, 0.0, 0.0, 0.0]])


def wrench_matrix(r):
    """IPAnema's 6 x 8 wrench matrix at position r, R = I."""
    return IPANEMA.wrench_matrix(pose(r))


def weight(mass):
    return np.array([0.0, 0.0, -9.81 * mass, 0.0, 0.0, 0.0])


def test_methods_are_one_list():
    assert cspr.TENSION_METHODS == ("closed_form", "improved_closed_form", "min_norm", "max_min")
    with pytest.raises(cspr.InvalidInputError) as e:
        cspr.distribute(wrench_matrix([0, 0, 1]), np.zeros(6), 1.0, 10.0, method="simplex")
    assert e.value.field == "method"
    assert "min_norm" in str(e.value)


def test_wirex_closed_form_at_the_centre():
    # WireX: 5.5 N in each cable at (0, 0, 1), zero wrench, f in [1, 10] N.
    for method in ("closed_form", "improved_closed_form"):
        f = cspr.distribute(wrench_matrix([0, 0, 1]), np.zeros(6), 1.0, 10.0, method=method)
        np.testing.assert_allclose(f, np.full(8, 5.5), rtol=0, atol=1e-12)


def test_infeasible_error_carries_the_margin():
    w = wrench_matrix([0, 0, 1])
    for method in cspr.TENSION_METHODS:
        with pytest.raises(cspr.InfeasibleError) as e:
            cspr.distribute(w, weight(100.0), 1.0, 10.0, method=method)
        assert isinstance(e.value, cspr.CsprError)
        assert e.value.method == method
        assert e.value.margin < 0
    margin = cspr.max_min_margin(w, weight(100.0), 1.0, 10.0)
    with pytest.raises(cspr.InfeasibleError) as e:
        cspr.distribute(w, weight(100.0), 1.0, 10.0, method="min_norm")
    assert e.value.margin == margin


def test_batch_rows_equal_single_calls():
    rs = np.array([[0.0, 0.0, 1.0], [0.3, -0.2, 0.9], [-0.4, 0.3, 1.1]])
    ws = np.stack([wrench_matrix(r) for r in rs])
    for method in cspr.TENSION_METHODS:
        batch = cspr.distribute(ws, weight(2.0), 1.0, 100.0, method=method)
        assert batch.shape == (3, 8)
        for k in range(3):
            single = cspr.distribute(ws[k], weight(2.0), 1.0, 100.0, method=method)
            np.testing.assert_array_equal(batch[k], single)
    margins = cspr.max_min_margin(ws, weight(2.0), 1.0, 100.0)
    assert margins.shape == (3,)
    assert margins[0] == cspr.max_min_margin(ws[0], weight(2.0), 1.0, 100.0)


def test_an_error_in_a_batch_names_its_row():
    ws = np.stack([wrench_matrix([0, 0, 1]), wrench_matrix([0, 0, 1])])
    wrench = np.stack([weight(0.0), weight(100.0)])
    with pytest.raises(cspr.InfeasibleError) as e:
        cspr.distribute(ws, wrench, 1.0, 10.0)
    assert e.value.row == 1


def test_bad_input_names_the_argument():
    w = wrench_matrix([0, 0, 1])
    cases = [
        ((w[:5].T, np.zeros(8), 1.0, 10.0), "wrench_matrix"),
        ((w, np.zeros(5), 1.0, 10.0), "wrench"),
        ((w, np.zeros(6), np.ones(7), 10.0), "f_min"),
        ((w, np.zeros(6), 11.0, 10.0), "f_min[0]"),
        ((w, np.array([0, 0, np.nan, 0, 0, 0]), 1.0, 10.0), "wrench[2]"),
        ((np.zeros((2, 2, 2, 2)), np.zeros(2), 1.0, 10.0), "wrench_matrix"),
    ]
    for args, field in cases:
        with pytest.raises(ValueError) as e:
            cspr.distribute(*args)
        assert isinstance(e.value, cspr.InvalidInputError)
        assert e.value.field == field, (field, str(e.value))


def test_max_min_margin_agrees_with_scipy():
    linprog = pytest.importorskip("scipy.optimize").linprog
    rng = np.random.default_rng(7)
    for _ in range(20):
        r = rng.uniform([-1.5, -1.0, 0.3], [1.5, 1.0, 1.7])
        w = wrench_matrix(r)
        wrench = weight(rng.uniform(0, 8))
        # max t: W f = -w, f - t >= f_min, f <= f_max; variables (f, t).
        c = np.zeros(9)
        c[8] = -1.0
        a_ub = np.hstack([-np.eye(8), np.ones((8, 1))])
        res = linprog(c, A_ub=a_ub, b_ub=-np.full(8, 1.0), A_eq=np.hstack([w, np.zeros((6, 1))]),
                      b_eq=-wrench, bounds=[(None, 100.0)] * 8 + [(None, None)], method="highs")
        assert res.status == 0
        np.testing.assert_allclose(cspr.max_min_margin(w, wrench, 1.0, 100.0), -res.fun,
                                   rtol=1e-7, atol=1e-7)


positions = st.tuples(
    st.floats(-1.8, 1.8), st.floats(-1.3, 1.3), st.floats(0.1, 1.9)
)


@settings(max_examples=60, deadline=None)
@given(r=positions, mass=st.floats(0.0, 10.0), floor=st.floats(0.0, 5.0))
def test_invariants(r, mass, floor):
    """Every answer balances the wrench within its bounds; max_min has the
    largest smallest tension above the floor and min_norm the least norm;
    the exact methods fail only where the max-min margin is negative."""
    w, wrench, f_max = wrench_matrix(r), weight(mass), floor + 80.0
    margin = cspr.max_min_margin(w, wrench, floor, f_max)
    answers = {}
    for method in cspr.TENSION_METHODS:
        try:
            f = cspr.distribute(w, wrench, floor, f_max, method=method)
        except cspr.InfeasibleError as e:
            assert e.margin < 0
            if method in ("min_norm", "max_min"):
                assert margin < 1e-7
            continue
        np.testing.assert_allclose(w @ f + wrench, 0.0, atol=1e-7 * (1 + np.abs(f).max()))
        assert f.min() >= floor - 1e-7 * (1 + f_max)
        assert f.max() <= f_max + 1e-7 * (1 + f_max)
        answers[method] = f
    if margin > 1e-7:
        assert {"min_norm", "max_min"} <= answers.keys()
    for f in answers.values():
        assert (f - floor).min() <= margin + 1e-7 * (1 + f_max)
        if "min_norm" in answers:
            assert np.linalg.norm(answers["min_norm"]) <= np.linalg.norm(f) + 1e-7 * (1 + f_max)


def test_wirex_hull():
    # WireX's published hull of IPAnema 1 (closed form, f in [1, 10] N, zero
    # wrench, R = I, centre (0, 0, 1), 3 subdivisions, bisection to 1e-4 m).
    h = cspr.workspace_hull(IPANEMA, [0.0, 0.0, 1.0], f_min=1.0, f_max=10.0, wrench=np.zeros(6))
    assert h["vertices"].shape == (258, 3) and h["triangles"].shape == (512, 3)
    assert h["center_feasible"]
    np.testing.assert_allclose(h["volume"], 5.731436529861277, rtol=1e-6)
    np.testing.assert_allclose(h["surface"], 17.789244457956457, rtol=1e-6)
    exact = cspr.workspace_hull(IPANEMA, [0.0, 0.0, 1.0], method="max_min", f_min=1.0,
                                f_max=10.0, wrench=np.zeros(6), subdivisions=1)
    assert exact["volume"] > 0


def test_robot_tension_distribution_holds_gravity():
    q = pose([0.2, -0.1, 0.9])
    f = IPANEMA.tension_distribution(q, payload=2.0, f_min=1.0, f_max=1000.0)
    np.testing.assert_allclose(
        IPANEMA.wrench_matrix(q) @ f + IPANEMA.gravity_wrench(q, payload=2.0), 0.0, atol=1e-8)
    batch = IPANEMA.tension_distribution(np.stack([q, q]), payload=2.0, f_min=1.0, f_max=1000.0)
    assert batch.shape == (2, 8)
    np.testing.assert_array_equal(batch[1], f)
    with pytest.raises(cspr.InvalidInputError) as e:
        IPANEMA.tension_distribution(q, wrench=np.zeros(5))
    assert e.value.field == "wrench"


def test_wrench_feasible_matches_max_min_tension():
    qs = np.stack([pose([x, 0.3, 1.0]) for x in np.linspace(-1.9, 1.9, 9)])
    feasible, margin = cspr.wrench_feasible(IPANEMA, qs, wrench=np.zeros(6), f_min=1.0, f_max=10.0)
    assert feasible.shape == margin.shape == (9,)
    np.testing.assert_array_equal(feasible, margin >= 0)
    assert feasible.any()
    one = cspr.wrench_feasible(IPANEMA, qs[4], wrench=np.zeros(6), f_min=1.0, f_max=10.0)
    assert one[1] == margin[4]
    # With the robot's own limits, the margin is max_min_tension's.
    _, own = cspr.wrench_feasible(IPANEMA, qs, payload=1.0)
    np.testing.assert_array_equal(own, IPANEMA.max_min_tension(qs, payload=1.0))
