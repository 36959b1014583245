"""The 3D replay: frame data against the log and the model, the HTML file,
the CLI, and the page rendered by headless Chromium with the network off."""

import json
import math
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

import cspr
from cspr import cli, logfile
from cspr.replay import (
    PLOTLY_HINT,
    SLACK_COLOR,
    cable_colors,
    exits_and_attachments,
    figure_dict,
    frames,
    have_plotly,
    log_slack,
)

needs_plotly = pytest.mark.skipif(not have_plotly(), reason="plotly not installed (.[viz])")


@pytest.fixture(scope="module")
def paper():
    robot, scenario = cspr.Robot.paper(), cspr.Scenario.paper()
    result = cspr.simulate(robot, scenario)
    return robot, scenario, result, logfile.run_arrays(result), result.summary()


@pytest.mark.parametrize("fps", [30, 12.5, 1])
def test_one_frame_per_period(paper, fps):
    robot, _, _, run, _ = paper
    fr = frames(robot, run, fps)
    t = run["t"]
    assert len(fr) == math.floor((t[-1] - t[0]) * fps + 1e-9) + 1
    np.testing.assert_allclose(np.diff(fr.t), 1.0 / fps, rtol=0, atol=1e-9)
    assert fr.t[0] == t[0] and fr.t[-1] <= t[-1]
    # Each frame shows the log row nearest its time.
    dt = t[1] - t[0]
    assert np.all(np.abs(t[fr.index] - fr.t) <= dt / 2 + 1e-12)
    np.testing.assert_array_equal(fr.q, run["q"][fr.index])


def test_cable_ends_are_the_models_exits_and_attachments(paper):
    robot, _, _, run, _ = paper
    fr = frames(robot, run, 30)
    for j in range(0, len(fr), 17):
        q = fr.q[j]
        v = robot.cable_vectors(q)  # (4, 3), attachment -> exit, the bindings' kinematics
        lengths = robot.cable_lengths(q)
        for i, pair in enumerate(robot.pairs):
            for c, side in ((2 * i, "upper"), (2 * i + 1, "lower")):
                np.testing.assert_array_equal(fr.exits[c], pair[f"exit_{side}"])
                np.testing.assert_allclose(
                    fr.attachments[j, c], np.asarray(pair[f"exit_{side}"]) - v[i], atol=1e-12
                )
                np.testing.assert_allclose(
                    np.linalg.norm(fr.exits[c] - fr.attachments[j, c]), lengths[i], atol=1e-12
                )


def test_slack_flags_are_the_logs(paper):
    robot, _, _, run, summary = paper
    fps = 30
    fr = frames(robot, run, fps)
    t, tension = run["t"], run["tension"]
    slack_rows = tension <= 0.0
    for j in range(len(fr)):
        window = (t >= fr.t[j] - 0.5 / fps) & (t < fr.t[j] + 0.5 / fps)
        expect = slack_rows[window].any(axis=0)
        np.testing.assert_array_equal(fr.slack[j], np.repeat(expect, 2))
    # The log's flag at the row shown is among them.
    shown = slack_rows[fr.index]
    assert np.all(fr.slack[:, ::2][shown])


def test_paper_slack_intervals_show_at_their_times(paper):
    """Each of the paper scenario's slack intervals is a run of frames with
    that pair's cables slack, within half a frame of the interval."""
    robot, _, _, run, summary = paper
    fps = 30
    fr = frames(robot, run, fps)
    intervals = summary["overall"]["slack_intervals"]
    assert len(intervals) == 20
    seen = []
    for i in range(4):
        flags = fr.slack[:, 2 * i]
        assert np.array_equal(flags, fr.slack[:, 2 * i + 1])
        edges = np.diff(np.r_[0, flags.astype(int), 0])
        starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1
        seen += [(i, fr.t[a], fr.t[b]) for a, b in zip(starts, ends)]
    assert len(seen) == len(intervals)
    for iv in intervals:
        match = [
            s
            for s in seen
            if s[0] == iv["pair"]
            and abs(s[1] - iv["start"]) <= 0.5 / fps + 1e-9
            and abs(s[2] - (iv["end"] - summary["dt"])) <= 0.5 / fps + 1e-9
        ]
        assert len(match) == 1, iv


def test_roll_pitch_and_cable_tensions(paper):
    """A run with roll and pitch and per-cable tensions: the box and the
    attachments turn with R = R_z(yaw) R_y(pitch) R_x(roll), each cable
    shows its own tension and is slack where it is <= 0."""
    robot = paper[0]
    n = 400
    t = np.arange(n) * 1e-3
    q = np.column_stack([0.6 + 0.1 * np.sin(t), 0.6 + 0.05 * t, 0.6 + 0.0 * t, 0.3 * np.sin(3 * t)])
    rp = np.column_stack([0.05 * np.sin(5 * t), -0.04 * np.cos(4 * t)])
    rng = np.random.default_rng(1)
    cable_t = rng.uniform(-0.5, 3.0, size=(n, 4, 2))
    run = {"t": t, "q": q, "roll_pitch": rp, "cable_tension": cable_t, "tension": cable_t.sum(-1)}
    fr = frames(robot, run, 50)
    _, attach = exits_and_attachments(robot)

    def rot(axis, a):
        c, s = math.cos(a), math.sin(a)
        m = {"x": [[1, 0, 0], [0, c, -s], [0, s, c]], "y": [[c, 0, s], [0, 1, 0], [-s, 0, c]]}
        m["z"] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
        return np.array(m[axis])

    for j in range(len(fr)):
        k = fr.index[j]
        r = rot("z", q[k, 3]) @ rot("y", rp[k, 1]) @ rot("x", rp[k, 0])
        np.testing.assert_allclose(fr.attachments[j], q[k, :3] + attach @ r.T, atol=1e-14)
        np.testing.assert_array_equal(fr.tension[j], cable_t[k].ravel())
        lo, hi = np.searchsorted(t, [fr.t[j] - 0.01, fr.t[j] + 0.01])
        np.testing.assert_array_equal(
            fr.slack[j], (cable_t[lo:hi].reshape(-1, 8) <= 0.0).any(axis=0)
        )
    np.testing.assert_array_equal(log_slack(run), cable_t.reshape(n, 8) <= 0.0)
    # The box's centre is the pose's position, its edges the box's size.
    np.testing.assert_allclose(fr.box.mean(axis=1), q[fr.index, :3], atol=1e-14)
    edge = np.linalg.norm(fr.box[:, 1] - fr.box[:, 0], axis=1)
    np.testing.assert_allclose(edge, robot.ee_width, atol=1e-14)


def test_bad_fps_is_refused(paper):
    robot, _, _, run, _ = paper
    for fps in (0, -1, float("nan"), float("inf"), 1e9):
        with pytest.raises(ValueError, match="fps"):
            frames(robot, run, fps)


@needs_plotly
def test_figure_frames_carry_the_frame_data(paper):
    robot, scenario, _, run, summary = paper
    fig = figure_dict(
        robot,
        run,
        30,
        waypoints=(scenario.names, scenario.waypoints),
        slack_intervals=summary["overall"]["slack_intervals"],
    )
    fr = frames(robot, run, 30)
    assert len(fig["frames"]) == len(fr)
    colors = cable_colors(fr, float(run["tension"].max()))
    for j in range(0, len(fr), 11):
        cables = fig["frames"][j]["data"][:8]
        for c, tr in enumerate(cables):
            ends = np.array([tr["x"], tr["y"], tr["z"]]).T
            np.testing.assert_allclose(ends[0], fr.exits[c], atol=5e-6)
            np.testing.assert_allclose(ends[1], fr.attachments[j, c], atol=5e-6)
            assert (tr["line"]["dash"] != "solid") == fr.slack[j, c]
            assert (tr["line"]["color"] == SLACK_COLOR) == fr.slack[j, c]
            assert tr["line"]["color"] == colors[j][c]
    # Waypoints with their names.
    wp = next(tr for tr in fig["data"] if tr.get("name") == "waypoints")
    assert list(wp["text"]) == list(scenario.names)
    # Slider and play/pause.
    assert len(fig["layout"]["sliders"][0]["steps"]) == len(fr)
    labels = [b["label"] for b in fig["layout"]["updatemenus"][0]["buttons"]]
    assert labels == ["Play", "Pause"]


@needs_plotly
def test_html_is_self_contained_and_small(paper, tmp_path):
    robot, scenario, result, _, _ = paper
    path = tmp_path / "replay.html"
    cspr.replay(robot, result, str(path), plan=scenario)
    text = path.read_text(encoding="utf-8")
    assert not re.search(r"""src\s*=\s*["']?\s*(https?:)?//""", text, re.I)
    assert "<script" in text and "Plotly.newPlot" in text
    size = path.stat().st_size
    assert size <= 10e6, size
    # Not replaced without asking.
    with pytest.raises(FileExistsError):
        cspr.replay(robot, result, str(path))
    cspr.replay(robot, result, str(path), fps=5, overwrite=True)
    assert path.stat().st_size < size
    assert [p.name for p in tmp_path.iterdir()] == ["replay.html"]


def test_without_plotly_simulate_finishes_with_a_hint(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sys.modules["cspr.replay"], "have_plotly", lambda: False)
    out = tmp_path / "o"
    assert cli.main(["simulate", "--out", str(out), "--no-plots", "--format", "npz"]) == 0
    text = capsys.readouterr().out
    hint = [line for line in text.splitlines() if "replay" in line and "pip install" in line]
    assert len(hint) == 1 and PLOTLY_HINT in hint[0]
    assert sorted(os.listdir(out)) == sorted([cli.MANIFEST, "log.npz", "summary.json"])
    with pytest.raises(ImportError, match="cspr\\[viz\\]"):
        cspr.replay(cspr.Robot.paper(), {"t": [0.0]}, str(tmp_path / "x.html"))
    assert cli.main(["replay", str(out)]) == 1
    assert PLOTLY_HINT in capsys.readouterr().err


@needs_plotly
def test_simulate_writes_the_replay_and_cspr_replay_remakes_it(tmp_path, capsys):
    out = tmp_path / "o"
    assert cli.main(["simulate", "--out", str(out), "--no-plots", "--quiet"]) == 0
    first = (out / "replay.html").read_text(encoding="utf-8")
    files = json.loads((out / cli.MANIFEST).read_text())["files"]
    assert "replay.html" in files
    (out / "replay.html").unlink()
    # From the folder: the robot and the waypoints come from log.npz.
    assert cli.main(["replay", str(out)]) == 0
    assert "replay.html" in capsys.readouterr().out
    again = (out / "replay.html").read_text(encoding="utf-8")
    uuid = r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}"
    assert re.sub(uuid, "", again) == re.sub(uuid, "", first)
    # The folder stays cspr's: the next simulate accepts it.
    assert cli.main(["simulate", "--out", str(out), "--no-plots", "--quiet", "--no-replay"]) == 0
    assert not (out / "replay.html").exists()  # a stale output, removed
    # From the log file, to a file of one's own; not replaced without --force.
    dest = tmp_path / "mine.html"
    assert cli.main(["replay", str(out / "log.npz"), "--out", str(dest), "--fps", "10"]) == 0
    assert dest.stat().st_size > 1e6
    assert cli.main(["replay", str(out / "log.npz"), "--out", str(dest)]) == 1
    assert "--force" in capsys.readouterr().err
    assert cli.main(["replay", str(out / "log.npz"), "--out", str(dest), "--force"]) == 0


@needs_plotly
def test_cspr_replay_bad_sources(tmp_path, capsys):
    assert cli.main(["replay", str(tmp_path)]) == 1
    assert "log.npz" in capsys.readouterr().err
    bad = tmp_path / "log.npz"
    bad.write_bytes(b"not a zip")
    assert cli.main(["replay", str(bad)]) == 1
    err = capsys.readouterr().err
    assert "not an NPZ log" in err and "Traceback" not in err
    assert cli.main(["replay", str(tmp_path), "--fps", "0"]) == 2


# ---------------------------------------------------------------- in a browser


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


needs_chromium = pytest.mark.skipif(
    chromium() is None,
    reason="no Chromium on PATH (scripts/test.sh installs Debian's chromium when run as root)",
)


def offline(argv):
    """`argv` with the network off: in a network namespace of its own where
    `unshare -n` works, and always with every host unresolvable and a dead
    proxy."""
    flags = [
        "--proxy-server=127.0.0.1:9",
        "--host-resolver-rules=MAP * ~NOTFOUND",
        "--no-first-run",
        "--no-default-browser-check",
        "--disable-background-networking",
    ]
    cmd = argv[:1] + flags + argv[1:]
    unshare = shutil.which("unshare")
    if unshare and subprocess.run([unshare, "-n", "true"], capture_output=True).returncode == 0:
        cmd = [unshare, "-n"] + cmd
    return cmd


@pytest.fixture(scope="module")
def paper_html(paper, tmp_path_factory):
    robot, scenario, result, _, _ = paper
    path = tmp_path_factory.mktemp("replay") / "replay.html"
    cspr.replay(robot, result, str(path), plan=scenario)
    return path


@pytest.fixture(scope="module")
def page(paper_html):
    """The paper replay open in one headless Chromium with the network off
    (loaded once: the tests read its DOM and move it to other times with
    ``#t=`` links, as a user's link does)."""
    import browser

    argv = [chromium(), "--headless", "--no-sandbox", "--enable-unsafe-swiftshader",
            "--hide-scrollbars", "--window-size=1400,800"]
    p = browser.Page(offline(argv))
    try:
        p.open(paper_html.as_uri())
        yield p
    finally:
        p.close()


@needs_plotly
@needs_chromium
def test_chromium_renders_plotly_offline(page):
    dom = page.dom()
    assert 'class="main-svg"' in dom  # plotly's SVG layers
    assert "gl-container" in dom and "<canvas" in dom  # the WebGL canvas of the 3D scene
    assert "slider-container" in dom and "updatemenu-container" in dom


def _shot(page, tmp_path, name, t):
    import matplotlib.image

    png = tmp_path / f"{name}.png"
    page.run(f"window.location.hash = '#t={t}'")
    page.settle(5000)
    page.screenshot(str(png))
    img = np.asarray(matplotlib.image.imread(str(png)))[..., :3]
    return np.round(img * 255).astype(int)


def _near(img, hex_or_rgb, tol=40):
    if hex_or_rgb.startswith("#"):
        rgb = [int(hex_or_rgb[k : k + 2], 16) for k in (1, 3, 5)]
    else:
        rgb = [int(v) for v in re.findall(r"[0-9]+", hex_or_rgb)[:3]]
    return (np.abs(img - np.array(rgb)).max(axis=-1) <= tol).sum()


@needs_plotly
@needs_chromium
def test_chromium_screenshot_shows_cables_and_slack(paper, page, tmp_path):
    robot, _, _, run, summary = paper
    fr = frames(robot, run, 30)
    colors = cable_colors(fr, float(run["tension"].max()))
    iv = max(summary["overall"]["slack_intervals"], key=lambda v: v["end"] - v["start"])
    t_slack = 0.5 * (iv["start"] + iv["end"])
    j_slack = int(np.argmin(np.abs(fr.t - t_slack)))
    j_taut = int(np.nonzero(~fr.slack.any(axis=1))[0][0])
    for name, j in (("taut", j_taut), ("slack", j_slack)):
        img = _shot(page, tmp_path, name, f"{fr.t[j]:.3f}")
        view = img[:, : int(0.6 * img.shape[1])]  # the 3D view
        # Not blank: a good share of the pixels are drawn.
        assert (img.min(axis=-1) < 230).mean() > 0.05
        slack_px = _near(view, SLACK_COLOR, tol=60)
        if name == "slack":
            assert fr.slack[j, 2 * iv["pair"]]
            assert slack_px > 100, slack_px
        else:
            assert slack_px == 0, slack_px
        for c in np.nonzero(~fr.slack[j])[0]:
            assert _near(view, colors[j][c]) > 50, (name, c, colors[j][c])



@needs_plotly
@needs_chromium
def test_chromium_shows_slack_shorter_than_a_frame(paper, page, tmp_path):
    """The two shortest slack intervals of the paper scenario (20 and 24 ms,
    less than a frame period) show as slack cables in the browser at the
    frame nearest their middle. test_paper_slack_intervals_show_at_their_times
    checks all 20 in the frame data."""
    robot, _, _, run, summary = paper
    fr = frames(robot, run, 30)
    shortest = sorted(summary["overall"]["slack_intervals"], key=lambda v: v["end"] - v["start"])
    for k, iv in enumerate(shortest[:2]):
        assert iv["end"] - iv["start"] < 1 / 30
        j = int(np.argmin(np.abs(fr.t - 0.5 * (iv["start"] + iv["end"]))))
        assert fr.slack[j, 2 * iv["pair"]] and fr.slack[j, 2 * iv["pair"] + 1]
        img = _shot(page, tmp_path, f"short{k}", f"{fr.t[j]:.3f}")
        view = img[:, : int(0.6 * img.shape[1])]
        assert _near(view, SLACK_COLOR, tol=60) > 30, iv  # (0 at a taut time, above)
