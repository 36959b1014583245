"""The 3D replay of any robot (cspr.replay_general, and cspr.replay with a
cspr.CableRobot): the cables drawn from each exit to p + R a_i, of the
robot's cable lengths, coloured by tension and dashed where slack, the
platform, the paths, the HTML file, and typed errors for bad runs."""

import base64
import math
import os
import re
import types

import numpy as np
import pytest

import cspr
from cspr import replay_general as rg
from cspr.replay import SLACK_COLOR, SLACK_DASH, have_plotly

needs_plotly = pytest.mark.skipif(not have_plotly(), reason="plotly is not installed (pip install plotly)")

#: Built-in robots of each kind.
ROBOTS = {"point": "point4", "spatial": "ipanema1", "planar": "example_point_xz"}
#: The cable made slack, and the times it is slack, s.
SLACK_CABLE, SLACK_FROM, SLACK_TO = 1, 0.4, 0.5


def values(v):
    """A figure's array as a numpy array (plotly stores numpy arrays as
    base64 binary: a dict of dtype and bdata)."""
    if isinstance(v, dict) and "bdata" in v:
        a = np.frombuffer(base64.b64decode(v["bdata"]), dtype=v["dtype"])
        return a.reshape(v["shape"]) if "shape" in v else a
    return np.asarray(v)


def xyz(tr):
    """(k, 3) points of a 3D trace, the None separators left out."""
    cols = [values(tr[c]) for c in "xyz"]
    keep = [i for i, x in enumerate(cols[0]) if x is not None]
    return np.array([[float(c[i]) for c in cols] for i in keep])


def axis_angle_rotation(axis, angle):
    """Rodrigues' rotation matrix (3, 3) of `angle` rad about `axis`."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def circle_run(robot, n=201, duration=1.0, radius=0.03):
    """A run along a small horizontal circle about home (spatial: turning
    about a tilted axis too), with the min-norm tensions that hold the
    platform there, one cable slack (0 N) from SLACK_FROM to SLACK_TO s.
    Also returns the rotation matrices (N, 3, 3) and positions (N, 3) used."""
    t = np.linspace(0.0, duration, n)
    home = robot.home
    u, v = radius * (np.cos(2 * np.pi * t) - 1), radius * np.sin(2 * np.pi * t)
    q = np.tile(home, (n, 1))
    q[:, 0] += u
    q[:, 1] += v  # y of a point or spatial pose, z of a planar one
    axis = np.array([0.3, -0.5, 1.0])
    angles = 0.1 * np.sin(2 * np.pi * t)
    rot = np.array([axis_angle_rotation(axis, a) for a in angles]) if robot.kind == "spatial" else (
        np.broadcast_to(np.eye(3), (n, 3, 3)))
    if robot.kind == "spatial":
        k = axis / np.linalg.norm(axis)
        q[:, 3] = np.cos(angles / 2)
        q[:, 4:7] = np.sin(angles / 2)[:, None] * k
        pos = q[:, :3]
    elif robot.kind == "point":
        pos = q[:, :3]
    else:
        pos = np.column_stack([q[:, 0], np.zeros(n), q[:, 1]])
    f_min = np.maximum(robot.f_min, 1.0)
    tension = cspr.distribute(robot.wrench_matrix(q), robot.gravity_wrench(q), f_min, robot.f_max)
    tension[(t >= SLACK_FROM) & (t <= SLACK_TO), SLACK_CABLE] = 0.0
    q_ref = q.copy()
    q_ref[:, 0] += 0.001
    run = {"t": t, "q": q, "cable_tension": tension, "q_ref": q_ref}
    return run, rot, pos.copy()


@pytest.fixture(scope="module", params=list(ROBOTS.values()))
def case(request):
    robot = cspr.CableRobot.builtin(request.param)
    run, rot, pos = circle_run(robot)
    return robot, run, rot, pos


def test_builtin_names_and_kinds():
    names = cspr.CableRobot.builtins()
    for kind, name in ROBOTS.items():
        assert name in names
        assert cspr.CableRobot.builtin(name).kind == kind


def test_frames_cable_ends_are_exits_and_p_plus_r_a(case):
    """Frame j shows the log row nearest its time; each cable runs from its
    exit to p + R a_i (R from the pose's quaternion, identity for point and
    planar), and its length is the robot's cable length at that pose."""
    robot, run, rot, pos = case
    fr = rg.frames(robot, run, 30)
    t = run["t"]
    assert len(fr) == math.floor((t[-1] - t[0]) * 30 + 1e-9) + 1
    assert np.all(np.abs(t[fr.index] - fr.t) <= (t[1] - t[0]) / 2 + 1e-12)
    np.testing.assert_array_equal(fr.exits, robot.exits)
    a = robot.attachments
    for j in range(len(fr)):
        k = fr.index[j]
        np.testing.assert_allclose(fr.attachments[j], pos[k] + a @ rot[k].T, atol=1e-12)
        lengths = np.linalg.norm(fr.exits - fr.attachments[j], axis=1)
        np.testing.assert_allclose(lengths, robot.cable_lengths(run["q"][k]), atol=1e-12)
        np.testing.assert_array_equal(fr.tension[j], run["cable_tension"][k])
    if robot.kind == "planar":
        np.testing.assert_array_equal(fr.position[:, 1], 0.0)


def test_frames_slack_is_the_logs_within_half_a_period(case):
    robot, run, _, _ = case
    fps = 30
    fr = rg.frames(robot, run, fps)
    t, slack_rows = run["t"], run["cable_tension"] <= 0.0
    assert slack_rows[:, SLACK_CABLE].any()
    for j in range(len(fr)):
        window = (t >= fr.t[j] - 0.5 / fps) & (t < fr.t[j] + 0.5 / fps)
        np.testing.assert_array_equal(fr.slack[j], slack_rows[window].any(axis=0))
    inside = (fr.t > SLACK_FROM + 0.5 / fps) & (fr.t < SLACK_TO - 0.5 / fps)
    outside = (fr.t < SLACK_FROM - 0.5 / fps) | (fr.t > SLACK_TO + 0.5 / fps)
    assert fr.slack[inside, SLACK_CABLE].all() and inside.any()
    assert not fr.slack[outside, SLACK_CABLE].any()


@needs_plotly
def test_figure_one_trace_per_cable_with_the_frame_data(case):
    robot, run, rot, pos = case
    m = robot.cable_count
    fig = rg.figure_dict(robot, run, 30)
    fr = rg.frames(robot, run, 30)
    names = [tr.get("name") for tr in fig["data"]]
    for c in range(m):
        assert names.count(f"cable {c + 1}") == 1
        assert names.count(f"T{c + 1}") == 1
    assert not any(n and re.fullmatch(r"cable \d+", n) and int(n[6:]) > m for n in names)
    assert len(fig["frames"]) == len(fr)
    first = names.index("cable 1")
    tmax = float(np.max(robot.f_max[np.isfinite(robot.f_max)]))
    bar = next(tr for tr in fig["data"] if tr.get("marker", {}).get("colorbar"))
    assert bar["marker"]["cmin"] == 0.0 and bar["marker"]["cmax"] == tmax
    from plotly.colors import sample_colorscale

    for j, frame in enumerate(fig["frames"]):
        k = fr.index[j]
        assert len(frame["data"]) == m + 2  # the cables, the platform, the cursor
        assert frame["traces"][:m] == list(range(first, first + m))
        for c, tr in enumerate(frame["data"][:m]):
            ends = xyz(tr)
            np.testing.assert_allclose(ends[0], robot.exits[c], atol=5e-6)
            np.testing.assert_allclose(ends[1], pos[k] + rot[k] @ robot.attachments[c], atol=5e-6)
            np.testing.assert_allclose(
                np.linalg.norm(ends[1] - ends[0]), robot.cable_lengths(run["q"][k])[c], atol=2e-5
            )
            slack = bool(fr.slack[j, c])
            assert (tr["line"]["dash"] == SLACK_DASH) == slack
            assert (tr["line"]["dash"] == "solid") == (not slack)
            if slack:
                assert tr["line"]["color"] == SLACK_COLOR
            else:
                tension = run["cable_tension"][k, c]
                expect = sample_colorscale("Viridis", [min(tension / tmax, 1.0)])[0]
                assert tr["line"]["color"] == expect
    # The slack cable is dashed in some frames, every other cable in none.
    dashed = np.array([[tr["line"]["dash"] != "solid" for tr in f["data"][:m]] for f in fig["frames"]])
    assert dashed[:, SLACK_CABLE].any()
    np.testing.assert_array_equal(dashed, fr.slack)
    # Slider and play/pause.
    assert len(fig["layout"]["sliders"][0]["steps"]) == len(fr)
    assert [b["label"] for b in fig["layout"]["updatemenus"][0]["buttons"]] == ["Play", "Pause"]


@needs_plotly
def test_figure_frame_exits_paths_and_platform(case):
    robot, run, rot, pos = case
    fig = rg.figure_dict(robot, run, 30)
    fr = rg.frames(robot, run, 30)
    by_name = {tr.get("name"): tr for tr in fig["data"]}
    ex = by_name["cable exits"]
    np.testing.assert_allclose(xyz(ex), robot.exits)
    # The frame: the edges of the bounding box of the exits.
    box = by_name["frame"]
    corners = xyz(box)
    np.testing.assert_allclose(corners.min(axis=0), robot.exits.min(axis=0))
    np.testing.assert_allclose(corners.max(axis=0), robot.exits.max(axis=0))
    # The travelled and the reference paths (planar: in the x-z plane).
    for name, key in (("travelled path", "q"), ("reference path", "q_ref")):
        tr = by_name[name]
        drawn = xyz(tr)
        expect = rg.positions(robot, run[key])
        assert len(drawn) <= len(expect)
        np.testing.assert_allclose(drawn[0], expect[0], atol=1e-5)
        np.testing.assert_allclose(drawn[-1], expect[-1], atol=1e-5)
    if robot.kind == "planar":
        np.testing.assert_array_equal(values(by_name["travelled path"]["y"]), 0.0)
    # The platform in each frame.
    for j, frame in enumerate(fig["frames"]):
        k = fr.index[j]
        tr = frame["data"][robot.cable_count]
        pts = xyz(tr)
        if robot.kind == "spatial":
            world = pos[k] + robot.attachments @ rot[k].T
            # Every drawn point is an attachment point, every attachment point drawn.
            d = np.linalg.norm(pts[:, None] - world[None], axis=2)
            assert d.min(axis=1).max() < 1e-5 and d.min(axis=0).max() < 1e-5  # rounded to 1e-5 m
        else:
            assert len(pts) == 1
            np.testing.assert_allclose(pts[0], pos[k], atol=5e-6)


def test_platform_hull_edges_with_and_without_scipy():
    robot = cspr.CableRobot.builtin("ipanema1")
    # ipanema1: 8 attachments on 4 corners of a square in z = 0.
    vertices, edges = rg.platform_edges(robot, use_scipy=False)
    assert len(vertices) == 4 and len(edges) == 6  # every two points
    if not rg.have_scipy():
        pytest.skip("scipy is not installed: the convex hull is not checked")
    vertices, edges = rg.platform_edges(robot, use_scipy=True)
    assert len(vertices) == 4 and len(edges) == 4  # the square's sides
    lengths = sorted(np.linalg.norm(vertices[a] - vertices[b]) for a, b in edges)
    np.testing.assert_allclose(lengths, 0.12)
    # A solid platform: the 12 edges of a box, no face diagonals.
    box = cspr.CableRobot.paper()
    vertices, edges = rg.platform_edges(box, use_scipy=True)
    assert len(vertices) == 8 and len(edges) == 12
    direction = np.abs(np.array([vertices[a] - vertices[b] for a, b in edges]))
    assert np.all(np.sum(direction > 1e-12, axis=1) == 1)  # each along one axis


@needs_plotly
def test_figure_platform_without_scipy_joins_every_two_attachments(monkeypatch):
    robot = cspr.CableRobot.builtin("ipanema1")
    run, rot, pos = circle_run(robot, n=21)
    monkeypatch.setattr(rg, "have_scipy", lambda: False)
    fig = rg.figure_dict(robot, run, 10)
    fr = rg.frames(robot, run, 10)
    vertices, edges = rg.platform_edges(robot, use_scipy=False)
    for j, frame in enumerate(fig["frames"]):
        tr = frame["data"][robot.cable_count]
        assert list(tr["x"]).count(None) == len(edges) == 6
        world = pos[fr.index[j]] + vertices @ rot[fr.index[j]].T
        expect = np.array([world[i] for a, b in edges for i in (a, b)])
        np.testing.assert_allclose(xyz(tr), expect, atol=5e-6)


def test_tension_scale_falls_back_to_the_runs_largest():
    robot = cspr.CableRobot.builtin("point4")
    assert rg.tension_scale_max(robot, np.ones((3, 4))) == 100.0  # its f_max
    text = robot.to_toml()
    assert "f_max = 100.0" in text
    unlimited = cspr.CableRobot.from_toml_str(text.replace("f_max = 100.0", "f_max = inf"))
    assert not np.isfinite(unlimited.f_max).any()
    assert rg.tension_scale_max(unlimited, np.array([[1.0, 7.5, 0, 0], [2.0, 3.0, 0, 0]])) == 7.5
    assert rg.tension_scale_max(unlimited, np.zeros((2, 4))) == 1.0


@needs_plotly
@pytest.mark.parametrize("as_object", [False, True])
def test_replay_writes_html_atomically_and_keeps_existing_files(case, tmp_path, monkeypatch, as_object):
    """cspr.replay takes a CableRobot and a mapping or an object with the
    arrays (as a tracking result has them, winch_angle included)."""
    robot, run, _, _ = case
    result = run
    if as_object:
        result = types.SimpleNamespace(
            **run, winch_angle=np.zeros((len(run["t"]), robot.winch_count))
        )
    path = tmp_path / "replay.html"
    note = cspr.replay(robot, result, str(path), fps=10)
    assert note == ""
    text = path.read_text(encoding="utf-8")
    assert "<script" in text and "Plotly.newPlot" in text
    assert not re.search(r"""src\s*=\s*["']?\s*(https?:)?//""", text, re.I)
    assert os.listdir(tmp_path) == ["replay.html"]
    with pytest.raises(FileExistsError, match="overwrite=True"):
        cspr.replay(robot, result, str(path), fps=10)
    assert path.read_text(encoding="utf-8") == text
    # A failed write leaves the old file whole and no temporary file.
    def fail(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        cspr.replay(robot, result, str(path), fps=5, overwrite=True)
    assert path.read_text(encoding="utf-8") == text
    assert os.listdir(tmp_path) == ["replay.html"]
    monkeypatch.undo()
    cspr.replay(robot, result, str(path), fps=5, overwrite=True)
    assert path.read_text(encoding="utf-8") != text
    assert os.listdir(tmp_path) == ["replay.html"]


@needs_plotly
def test_replay_of_a_cable_robot_refuses_paper_options(case, tmp_path):
    robot, run, _, _ = case
    with pytest.raises(TypeError, match="plan"):
        cspr.replay(robot, run, str(tmp_path / "a.html"), plan=(["A"], np.zeros((1, 4))))
    with pytest.raises(TypeError, match="robot"):
        cspr.replay(object(), run, str(tmp_path / "a.html"))
    assert not os.listdir(tmp_path)


def _bad_runs(robot, run):
    """(what, the run, the message expected) of bad runs."""
    n, m, p = len(run["t"]), robot.cable_count, run["q"].shape[1]
    other_size = {7: 3, 3: 2, 2: 7}[p]
    nan_q = run["q"].copy()
    nan_q[5, 0] = np.nan
    inf_t = run["t"].copy()
    inf_t[-1] = np.inf
    nan_f = run["cable_tension"].copy()
    nan_f[3, m - 1] = np.nan
    cases = [
        ("q rows", dict(run, q=run["q"][:-1]), rf"run\['q'\].*\({n}, {p}\).*\({n - 1}, {p}\)"),
        ("pose size", dict(run, q=np.zeros((n, other_size))),
         rf"run\['q'\].*{robot.kind}.*\({n}, {other_size}\)"),
        ("tension columns", dict(run, cable_tension=run["cable_tension"][:, :-1]),
         rf"run\['cable_tension'\].*\({n}, {m}\).*\({n}, {m - 1}\)"),
        ("q_ref shape", dict(run, q_ref=run["q_ref"][:, :-1]), r"run\['q_ref'\].*shape"),
        ("t shape", dict(run, t=run["t"][:, None]), r"run\['t'\].*shape"),
        ("nan q", dict(run, q=nan_q), r"run\['q'\].*non-finite"),
        ("inf t", dict(run, t=inf_t), r"run\['t'\].*non-finite"),
        ("nan tension", dict(run, cable_tension=nan_f), r"run\['cable_tension'\].*non-finite"),
        ("missing", {k: v for k, v in run.items() if k != "cable_tension"},
         r"run\['cable_tension'\].*missing"),
        ("decreasing t", dict(run, t=run["t"][::-1].copy()), r"run\['t'\].*decrease"),
    ]
    if robot.kind == "spatial":
        q = run["q"].copy()
        q[7, 3:7] *= 1.1
        cases.append(("quaternion", dict(run, q=q), r"run\['q'\].*row 7.*quaternion"))
    return cases


def test_bad_runs_raise_value_errors_naming_the_argument(case):
    robot, run, _, _ = case
    for what, bad, message in _bad_runs(robot, run):
        with pytest.raises(ValueError, match=message):
            rg.frames(robot, bad, 30)
    for fps in (0, -1, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="fps"):
            rg.frames(robot, run, fps)
    with pytest.raises(ValueError, match="slack_threshold"):
        rg.frames(robot, run, 30, slack_threshold=-1.0)
    with pytest.raises(TypeError, match="robot"):
        rg.frames(cspr.Robot.paper(), run, 30)


@needs_plotly
def test_bad_results_through_cspr_replay_name_result(case, tmp_path):
    robot, run, _, _ = case
    obj = types.SimpleNamespace(**dict(run, q=run["q"][:, :1]))
    with pytest.raises(ValueError, match=r"result\.q: expected shape"):
        cspr.replay(robot, obj, str(tmp_path / "a.html"))
    with pytest.raises(ValueError, match=r"result\['cable_tension'\]"):
        cspr.replay(robot, dict(run, cable_tension=run["cable_tension"].T), str(tmp_path / "a.html"))
    assert not os.listdir(tmp_path)


def test_long_run_is_shown_at_a_lower_frame_rate():
    from cspr.replay_frames import MAX_FRAMES

    robot = cspr.CableRobot.builtin("point4")
    t = np.array([0.0, 100.0, 200.0])
    run = {"t": t, "q": np.tile(robot.home, (3, 1)), "cable_tension": np.full((3, 4), 5.0)}
    fr = rg.frames(robot, run, 30)
    assert len(fr) == MAX_FRAMES and "frames per second instead of 30" in fr.note


@needs_plotly
def test_a_result_without_reference_has_no_reference_path(case):
    robot, run, _, _ = case
    obj = types.SimpleNamespace(**dict(run, q_ref=None))
    names = [tr.get("name") for tr in rg.figure_dict(robot, obj, 5)["data"]]
    assert "reference path" not in names and "travelled path" in names
