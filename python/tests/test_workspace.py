"""Static workspace: yaw ranges with exact edges, grid maps, waypoint repair."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

import cspr

P1A = [0.16, 0.86, 0.25]
P4A = [0.34, 0.32, 0.25]


def static_tensions(robot, q, payload=0.0):
    """T = A(q)^-1 (0, 0, m g, 0), in numpy."""
    m = robot.mass + payload
    return np.linalg.solve(robot.structure_matrix(q), [0.0, 0.0, m * robot.gravity, 0.0])


def margin(robot, xyz, delta, payload, tmin, tmax=math.inf):
    t = static_tensions(robot, np.array([*xyz, delta]), payload)
    return min((t - tmin).min(), (tmax - t).min())


@pytest.mark.parametrize("xyz,payload,tmin,tmax", [
    (P1A, 0.0, 0.5, math.inf),
    (P4A, 0.25, 0.5, math.inf),
    ([0.2, 0.3, 0.4], 0.0, 0.3, 8.0),
    ([0.9, 0.8, 0.3], 0.1, 0.5, 12.0),
])
def test_edges_are_exact_roots(robot, xyz, payload, tmin, tmax):
    r = robot.yaw_range(xyz, payload=payload, tension_min=tmin, tension_max=tmax)
    lo_s, hi_s = -math.pi / 4, math.pi / 4
    assert r, "no feasible yaw"
    for lo, hi in r:
        assert lo <= hi
        for edge, out, is_end in ((lo, lo - 1e-9, lo == lo_s), (hi, hi + 1e-9, hi == hi_s)):
            # Inside at the edge (up to the round-off of an independent solve),
            # outside 1e-9 rad beyond it.
            assert margin(robot, xyz, edge, payload, tmin, tmax) >= -1e-12
            if not is_end:
                assert margin(robot, xyz, out, payload, tmin, tmax) < 0.0
    # A dense scan agrees away from the edges.
    for d in np.linspace(lo_s, hi_s, 1501):
        m = margin(robot, xyz, d, payload, tmin, tmax)
        if abs(m) > 1e-9:
            assert any(lo <= d <= hi for lo, hi in r) == (m >= 0.0)


def test_batched_yaw_range_matches_single(robot):
    pts = np.array([P1A, P4A, [0.6, 0.6, 0.3]])
    many = robot.yaw_range(pts, tension_min=0.5)
    assert len(many) == 3
    for p, r in zip(pts, many):
        assert r == robot.yaw_range(p, tension_min=0.5)


def test_bad_yaw_range_input(robot):
    with pytest.raises(cspr.CsprError, match="tension_min"):
        robot.yaw_range(P1A, tension_min=2.0, tension_max=1.0)
    with pytest.raises(cspr.CsprError, match="tension_max"):
        robot.yaw_range(P1A, tension_max=float("nan"))
    with pytest.raises(cspr.CsprError, match="tension_min"):
        robot.yaw_range(P1A, tension_min=float("nan"))
    with pytest.raises(cspr.CsprError, match="search"):
        robot.yaw_range(P1A, search=(0.3, 0.3))
    with pytest.raises(cspr.CsprError):
        robot.yaw_range([1.6, 0.5, 0.5])
    with pytest.raises(cspr.InvalidInputError, match="xyz"):
        robot.yaw_range([0.5, 0.5])


def test_workspace_grid(robot):
    x = np.linspace(0.1, 1.1, 6)
    y = np.linspace(0.1, 1.1, 5)
    w = cspr.workspace(robot, x, y, [0.25, 0.35], payload=0.25, tension_min=0.5)
    assert w["yaw_width"].shape == (6, 5, 2) and w["feasible_at_zero"].dtype == bool
    for i, j, k in [(0, 0, 0), (2, 3, 1), (5, 4, 0), (3, 2, 0)]:
        xyz = [x[i], y[j], [0.25, 0.35][k]]
        r = robot.yaw_range(xyz, payload=0.25, tension_min=0.5)
        assert_allclose(w["yaw_width"][i, j, k], sum(b - a for a, b in r), rtol=0, atol=0)
        ok0 = static_tensions(robot, np.array([*xyz, 0.0]), 0.25).min() >= 0.5
        assert w["feasible_at_zero"][i, j, k] == ok0
    assert_allclose(w["feasible_fraction"], np.mean(w["yaw_width"] > 0))
    with pytest.raises(cspr.CsprError):
        cspr.workspace(robot, np.full(1000, 0.5), np.full(1000, 0.5), np.full(2, 0.5))


def test_paper_repair(robot):
    rep, changes = cspr.Scenario.paper().repaired(robot, tension_min=0.5)
    assert [c["name"] for c in changes] == ["1a", "4a"]
    assert [c["field"] for c in changes] == ["delta", "delta"]
    # The figures (1a -9 -> about 0.7 deg, 4a 6 -> about 2.9 deg) are a
    # 0.1 deg search from the old yaw; the exact edges are 0.601 and 2.939 deg.
    d1, d4 = (math.degrees(c["new"]) for c in changes)
    assert abs(d1 - 0.6014) < 1e-3 and abs(d4 - 2.9389) < 1e-3
    assert math.ceil((d1 + 9.0) / 0.1 - 1e-9) * 0.1 - 9.0 == pytest.approx(0.7)
    assert 6.0 - math.ceil((6.0 - d4) / 0.1 - 1e-9) * 0.1 == pytest.approx(2.9)
    # Each waypoint of the result holds with every payload held there.
    wp = np.asarray(rep.waypoints)
    pay = rep.payloads
    for i, q in enumerate(wp):
        held = [pay[k] for k in (i - 1, i) if 0 <= k < len(pay)]
        for m in held:
            assert static_tensions(robot, q, m).min() >= 0.5 - 1e-12, (i, m)
    assert "0.601" in changes[0]["text"]
    # Nothing else moved, and the original is untouched.
    old = np.asarray(cspr.Scenario.paper().waypoints)
    moved = np.flatnonzero(np.any(old != wp, axis=1))
    assert list(moved) == [1, 7]
    again, none = rep.repaired(robot, tension_min=0.5)
    assert none == []
    assert_allclose(np.asarray(again.waypoints), wp, rtol=0, atol=0)
    with pytest.raises(cspr.CsprError):
        cspr.Scenario.paper().repaired(robot, tension_min=float("nan"))


def test_cli_workspace_and_repair(tmp_path):
    from cspr.cli import main
    import io

    out = io.StringIO()
    code = main(["workspace", "--z", "0.25", "--payload", "0.25", "--tension-min", "0.5",
                 "--n", "9", "--out", str(tmp_path / "ws")], stdout=out, stderr=io.StringIO())
    assert code == 0, out.getvalue()
    assert (tmp_path / "ws" / "workspace_z0.250.png").exists()
    assert (tmp_path / "ws" / "level_z0.250.png").exists()
    assert "NOT FEASIBLE" in out.getvalue()  # 1a at -9 deg with 0.5 N
    # The level truth beside the pair model: 1a has a slack cable.
    line = next(ln for ln in out.getvalue().splitlines() if ln.strip().startswith("1a"))
    assert "SLACK CABLE" in line, line
    assert "level" in out.getvalue() and "best split" in out.getvalue()
    out = io.StringIO()
    code = main(["plan", "--repair"], stdout=out, stderr=io.StringIO())
    assert code == 0
    text = out.getvalue()
    assert "Repaired waypoints" in text and "1a" in text and "Segment durations by rule" in text
    out = io.StringIO()
    assert main(["plan"], stdout=out, stderr=io.StringIO()) == 0
    assert "Suggested repair" in out.getvalue()
