"""The ``cspr`` command, run in-process through ``cspr.cli.main``."""

import csv
import io
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import cspr
from cspr import cli, logfile, outdir, plots
from cspr.replay import have_plotly
from cspr.commands import progress


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    """`cspr simulate --no-plots` on the paper scenario, and the same run
    through the Python API."""
    out = tmp_path_factory.mktemp("cli") / "out"
    code = cli.main(["simulate", "--out", str(out), "--no-plots", "--no-replay", "--quiet"])
    robot = cspr.Robot.paper()
    result = cspr.simulate(robot, cspr.Scenario.paper())
    return code, out, result


#: Options of a quick run: no plots, no replay, the CSV log only.
FAST = ["--no-plots", "--no-replay", "--quiet", "--format", "csv"]
#: The same with the NPZ log and the printed report.
NPZ = ["--no-plots", "--no-replay", "--format", "npz"]


def read_csv(path):
    with open(path, newline="", encoding="utf-8") as f:
        header = next(csv.reader(f))
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    return header, data


def test_simulate_writes_log_and_summary(paper_run):
    code, out, result = paper_run
    assert code == 0
    names = sorted(os.listdir(out))
    assert names == sorted(["log.csv", "log.npz", "summary.json", cli.MANIFEST])
    with open(out / cli.MANIFEST, encoding="utf-8") as f:
        assert sorted(json.load(f)["files"]) == ["log.csv", "log.npz", "summary.json"]
    with open(out / "summary.json", encoding="utf-8") as f:
        assert json.load(f) == json.loads(json.dumps(result.summary()))


def test_csv_columns_and_rows_match_result(paper_run):
    _, out, result = paper_run
    header, data = read_csv(out / "log.csv")
    assert header[:9] == [
        "t [s]",
        "x [m]",
        "y [m]",
        "z [m]",
        "delta [rad]",
        "x_ref [m]",
        "y_ref [m]",
        "z_ref [m]",
        "delta_ref [rad]",
    ]
    for name in (
        "alpha1 [rad]",
        "tau4 [N m]",
        "T1 [N]",
        "T4 [N]",
        "payload [kg]",
        "zdd_ref [m/s^2]",
    ):
        assert name in header
    assert data.shape == (len(result.t), len(header))
    col = {name: k for k, name in enumerate(header)}

    def block(prefix, unit, names=("1", "2", "3", "4")):
        return data[:, [col[f"{prefix}{n} [{unit}]"] for n in names]]

    # The CSV values read back to the same float64s.
    np.testing.assert_array_equal(data[:, col["t [s]"]], result.t)
    pose = data[:, [col[h] for h in ("x [m]", "y [m]", "z [m]", "delta [rad]")]]
    np.testing.assert_array_equal(pose, result.q)
    ref = data[:, [col[h] for h in ("x_ref [m]", "y_ref [m]", "z_ref [m]", "delta_ref [rad]")]]
    np.testing.assert_array_equal(ref, result.q_ref)
    rate = data[:, [col[h] for h in ("xd [m/s]", "yd [m/s]", "zd [m/s]", "deltad [rad/s]")]]
    np.testing.assert_array_equal(rate, result.qd)
    np.testing.assert_array_equal(block("alpha", "rad"), result.alpha)
    np.testing.assert_array_equal(
        block("alpha", "rad", [f"{i}_ref" for i in "1234"]), result.alpha_ref
    )
    np.testing.assert_array_equal(block("tau", "N m", [f"{i}_ff" for i in "1234"]), result.tau_ff)
    np.testing.assert_array_equal(block("tau", "N m", [f"{i}_fb" for i in "1234"]), result.tau_fb)
    np.testing.assert_array_equal(data[:, col["segment [-]"]], result.segment)
    np.testing.assert_array_equal(block("tau", "N m"), result.tau)
    np.testing.assert_array_equal(block("T", "N"), result.tension)
    np.testing.assert_array_equal(data[:, col["payload [kg]"]], result.payload)
    # The reference Z acceleration of the log is the plan's, at the same instants.
    plan = cspr.Scenario.paper().plan(cspr.Robot.paper())
    qdd = np.asarray(plan.sample(1e-3)["qdd"])[: len(result.t), 2]
    np.testing.assert_array_equal(data[: len(qdd), col["zdd_ref [m/s^2]"]], qdd)


@given(st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=1, max_size=12))
def test_csv_numbers_are_written_as_repr_writes_them(values):
    """The Rust formatter of log.csv writes every float as Python's repr()
    (the shortest text that reads back to the same bits)."""
    a = np.array(values, dtype=float)
    rows = cspr._cspr._csv_rows(np.ascontiguousarray(np.vstack([a, a[::-1]])))
    expect = ",".join(map(repr, a.tolist())) + "\n" + ",".join(map(repr, a[::-1].tolist())) + "\n"
    assert rows == expect


def test_csv_numbers_at_the_edges_of_the_notations():
    edges = [0.0, -0.0, 1e-4, 9.999e-5, 1e-5, 1e15, 9.999999999999998e15, 1e16, 5e-324,
             2.2250738585072014e-308, 1.7976931348623157e308, 0.1 + 0.2, 123456789.125]
    a = np.array(edges + [-x for x in edges])
    assert cspr._cspr._csv_rows(a.reshape(1, -1)) == ",".join(map(repr, a.tolist())) + "\n"
    with pytest.raises(cspr.InvalidInputError, match="rows"):
        cspr._cspr._csv_rows(np.zeros((4, 3))[:, ::2])


def test_npz_matches_csv(paper_run):
    _, out, result = paper_run
    with np.load(out / "log.npz") as z:
        np.testing.assert_array_equal(z["q"], result.q)
        np.testing.assert_array_equal(z["tension"], result.tension)
        units = json.loads(str(z["units"]))
    assert units["t"] == "s" and units["tension"] == ["N"] * 4


def test_rerun_into_own_folder_is_allowed(paper_run):
    _, out, _ = paper_run
    assert cli.main(["simulate", "--out", str(out), *FAST]) == 0


def test_prints_feasibility_and_summary(tmp_path, capsys):
    assert cli.main(["simulate", "--out", str(tmp_path / "o"), *NPZ]) == 0
    text = capsys.readouterr().out
    assert "Feasibility" in text
    assert "1a" in text and "overall" in text
    summary = cspr.simulate(cspr.Robot.paper(), cspr.Scenario.paper()).summary()
    # One table row per segment, named by its waypoints.
    assert "0: Q0 -> 1a" in text and "10: 5b -> Q0" in text
    if summary["overall"]["slack_intervals"]:
        assert (
            f"Slack intervals (tension <= 0 N): {len(summary['overall']['slack_intervals'])}"
            in text
        )
    assert f"{1e3 * summary['overall']['max_error_3d']:.3f}" in text


def test_plots_are_written(tmp_path):
    out = tmp_path / "plots"
    assert cli.main(["simulate", "--out", str(out), "--format", "npz", "--quiet"]) == 0
    import matplotlib.image

    for name in plots.FIGURES.values():
        path = out / name
        assert path.stat().st_size > 20_000, name
        with open(path, "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n"
        img = matplotlib.image.imread(str(path))
        # Not a blank canvas: a good share of the pixels are drawn.
        assert (img[..., :3] < 0.9).any(axis=-1).mean() > 0.01, name
    # The replay beside them, where plotly is installed (test_replay.py tests it).
    assert (out / "replay.html").exists() == have_plotly()


def test_rerun_removes_stale_own_files(tmp_path, capsys):
    out = tmp_path / "o"
    args = ["simulate", "--out", str(out), "--quiet"]
    assert cli.main([*args, "--no-plots", "--no-replay", "--format", "both"]) == 0
    assert (out / "log.npz").exists()
    assert cli.main([*args, "--no-plots", "--no-replay", "--format", "csv"]) == 0
    assert sorted(os.listdir(out)) == sorted([cli.MANIFEST, "log.csv", "summary.json"])
    with open(out / cli.MANIFEST, encoding="utf-8") as f:
        assert sorted(json.load(f)["files"]) == ["log.csv", "summary.json"]


def test_refuses_folder_with_foreign_files(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    args = ["simulate", "--out", str(out), *FAST]
    assert cli.main(args) == 1
    err = capsys.readouterr().err
    assert "notes.txt" in err and "--force" in err and "Traceback" not in err
    assert sorted(os.listdir(out)) == ["notes.txt"]
    assert cli.main(args + ["--force"]) == 0
    assert (out / "notes.txt").read_text() == "my notes"
    assert (out / "log.csv").exists()


def test_refuses_cspr_file_changed_by_user(tmp_path, capsys):
    out = tmp_path / "o"
    args = ["simulate", "--out", str(out), *FAST]
    assert cli.main(args) == 0
    (out / "summary.json").write_text("{}")
    assert cli.main(args) == 1
    assert "summary.json" in capsys.readouterr().err
    assert (out / "summary.json").read_text() == "{}"


def test_out_is_a_file(tmp_path, capsys):
    path = tmp_path / "file"
    path.write_text("x")
    assert cli.main(["simulate", "--out", str(path), "--quiet"]) == 1
    assert "not a folder" in capsys.readouterr().err


@pytest.mark.parametrize(
    "args, words",
    [
        (["--dt", "-1e-3"], "--dt"),
        (["--dt", "nan"], "--dt"),
        (["--substeps", "0"], "--substeps"),
        (["--feedforward", "exact"], "--feedforward"),
        (["--damping", "none"], "--damping"),
        (["--kp", "50"], "--kp and --kd"),
        (["--kp", "50", "--kd", "0.2", "--crossover", "200"], "not both"),
        (["--phase-margin", "95"], "--phase-margin"),
        (["--az-min", "1.0"], "--az-min"),
        (["--format", "xls"], "--format"),
        (["--bogus"], "--bogus"),
    ],
)
def test_bad_options_exit_2(tmp_path, capsys, args, words):
    out = tmp_path / "o"
    assert cli.main(["simulate", "--out", str(out), "--quiet", *args]) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err
    assert not out.exists() or os.listdir(out) == []


def test_bad_scenario_file_names_key_and_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    text = open(
        os.path.join(os.path.dirname(__file__), "..", "..", "scenarios", "paper.toml")
    ).read()
    lines = text.splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("b0 ="))
    lines[k] = "b0 = -0.1"
    bad.write_text("\n".join(lines) + "\n")
    assert cli.main(["simulate", "--scenario", str(bad), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "b0" in err and f"line {k + 1}" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()

    typo = tmp_path / "typo.toml"
    typo.write_text('start = { x = 0.6, y = "near", z = 0.6, delta_deg = 0.0 }\n')
    assert cli.main(["plan", "--scenario", str(typo)]) == 1
    err = capsys.readouterr().err
    assert "start.y" in err and "line 1" in err


def test_missing_scenario_file(tmp_path, capsys):
    missing = tmp_path / "none.toml"
    assert cli.main(["simulate", "--scenario", str(missing), "--out", str(tmp_path / "o")]) == 1
    assert "none.toml" in capsys.readouterr().err


def test_scenario_file_equals_builtin(tmp_path):
    path = os.path.join(os.path.dirname(__file__), "..", "..", "scenarios", "paper.toml")
    args = FAST
    assert cli.main(["simulate", "--out", str(tmp_path / "a"), *args]) == 0
    assert cli.main(["simulate", "--scenario", path, "--out", str(tmp_path / "b"), *args]) == 0
    assert (tmp_path / "a" / "log.csv").read_bytes() == (tmp_path / "b" / "log.csv").read_bytes()


def test_controller_options_change_the_run(tmp_path):
    base = ["simulate", *FAST]
    assert cli.main([*base, "--out", str(tmp_path / "a"), "--kp", str(cspr.paper.EQ30_KP), "--kd", str(cspr.paper.EQ30_KD)]) == 0
    robot = cspr.Robot.paper()
    expect = cspr.simulate(robot, cspr.Scenario.paper(), controller=cspr.CascadePD(cspr.paper.EQ30_KP, cspr.paper.EQ30_KD))
    _, data = read_csv(tmp_path / "a" / "log.csv")
    np.testing.assert_array_equal(data[:, 1:5], expect.q)
    with open(tmp_path / "a" / "summary.json", encoding="utf-8") as f:
        assert json.load(f)["overall"] == json.loads(json.dumps(expect.summary()["overall"]))


def test_plan_and_robot_commands(capsys):
    assert cli.main(["simulate", "--help"]) == 0
    assert "--phase-margin" in capsys.readouterr().out
    assert cli.main(["plan"]) == 0
    assert "Feasibility" in capsys.readouterr().out
    # The paper scenario cannot be planned with the tension rule: the error names the move.
    assert cli.main(["plan", "--rule", "tension"]) == 1
    assert "moves[0]: Q0 -> 1a" in capsys.readouterr().err
    assert cli.main(["robot"]) == 0
    assert cspr.Robot.from_toml_str(capsys.readouterr().out) == cspr.Robot.paper()


def test_module_entry_point():
    done = subprocess.run(
        [sys.executable, "-m", "cspr.cli", "simulate", "--dt", "0"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2
    assert "--dt" in done.stderr and "Traceback" not in done.stderr


class FakeTerminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_on_a_terminal(tmp_path, monkeypatch):
    monkeypatch.setattr(progress, "PROGRESS_AFTER", 0.0)
    err, out = FakeTerminal(), io.StringIO()
    args = ["simulate", "--out", str(tmp_path / "o"), *NPZ]
    assert cli.main(args, stdout=out, stderr=err) == 0
    shown = err.getvalue()
    assert "\rsimulating" in shown and "100.0 %" in shown
    # Not on a file or pipe.
    err = io.StringIO()
    assert cli.main(args, stdout=out, stderr=err) == 0
    assert err.getvalue() == ""


def test_stop_on_slack(tmp_path, capsys):
    args = ["simulate", "--out", str(tmp_path / "o"), *NPZ]
    assert cli.main([*args, "--on-slack", "stop"]) == 0
    text = capsys.readouterr().out
    stopped = json.loads((tmp_path / "o" / "summary.json").read_text())["stopped"]
    assert stopped is not None
    assert f"Stopped on slack at t = {stopped['time']:.4f} s: pair {stopped['pair'] + 1}" in text
    with np.load(tmp_path / "o" / "log.npz") as z:
        assert z["t"][-1] <= stopped["time"] + 1e-3


def test_planner_options_reach_the_plan(tmp_path):
    args = ["simulate", "--out", str(tmp_path / "o"), *NPZ, "--quiet"]
    assert cli.main([*args, "--time-law", "quintic"]) == 0
    robot = cspr.Robot.paper()
    plan = cspr.Scenario.paper().plan(robot, time_law="quintic")
    with np.load(tmp_path / "o" / "log.npz") as z:
        np.testing.assert_array_equal(z["q_ref"], np.asarray(plan.sample(1e-3)["q"]))


def test_robot_file(tmp_path, capsys):
    path = tmp_path / "robot.json"
    cspr.Robot.paper().to_file(str(path))
    args = FAST
    assert cli.main(["simulate", "--out", str(tmp_path / "a"), *args]) == 0
    assert cli.main(["simulate", "--robot", str(path), "--out", str(tmp_path / "b"), *args]) == 0
    assert (tmp_path / "a" / "log.csv").read_bytes() == (tmp_path / "b" / "log.csv").read_bytes()
    bad = tmp_path / "bad.toml"
    bad.write_text(cspr.Robot.paper().to_toml().replace("radius = 0.075", "radius = -0.075"))
    assert cli.main(["robot", "--robot", str(bad)]) == 1
    err = capsys.readouterr().err
    assert "radius" in err and "Traceback" not in err


# ---------------------------------------------------------------- output folder safety


def write_manifest(folder, files, partial=()):
    folder.mkdir(exist_ok=True)
    (folder / cli.MANIFEST).write_text(
        json.dumps({"written_by": "cspr", "files": files, "partial": list(partial)})
    )


@pytest.fixture
def victim(tmp_path):
    """A user's file beside the output folder, and its digest."""
    path = tmp_path / "victim.txt"
    path.write_text("the user's work")
    return path, outdir.digest(str(path))


def assert_untouched(victim):
    path, d = victim
    assert path.read_text() == "the user's work" and outdir.digest(str(path)) == d


@pytest.mark.parametrize(
    "entry",
    [
        "../victim.txt",
        "sub/../../victim.txt",
        "..",
        "a/b",
        "a\\b",
        "c:victim.txt",
        ".cspr-manifest.json",
        "ABS",
    ],
)
@pytest.mark.parametrize("force", [False, True])
def test_manifest_entry_outside_the_folder_is_refused(tmp_path, capsys, victim, entry, force):
    out = tmp_path / "out"
    name = str(victim[0]) if entry == "ABS" else entry
    for key in ("files", "partial"):
        files = {name: victim[1]} if key == "files" else {}
        write_manifest(out, files, partial=[name] if key == "partial" else [])
        code = cli.main(["simulate", "--out", str(out), *FAST] + (["--force"] if force else []))
        assert code == 1
        err = capsys.readouterr().err
        assert repr(name) in err and "not a file name inside the folder" in err
        assert "Traceback" not in err
        assert_untouched(victim)
        assert sorted(os.listdir(out)) == [cli.MANIFEST]


def test_symlink_in_the_folder_is_replaced_never_written_through(tmp_path, capsys, victim):
    out = tmp_path / "out"
    out.mkdir()
    os.symlink(victim[0], out / "log.csv")
    # Listed in the manifest with the target's digest, it is still not cspr's.
    write_manifest(out, {"log.csv": victim[1]})
    assert cli.main(["simulate", "--out", str(out), *FAST]) == 1
    assert "log.csv" in capsys.readouterr().err
    assert_untouched(victim)
    assert cli.main(["simulate", "--out", str(out), *FAST, "--force"]) == 0
    assert_untouched(victim)
    assert not os.path.islink(out / "log.csv") and (out / "log.csv").stat().st_size > 1000


def test_symlinked_manifest_is_replaced_not_written_through(tmp_path, capsys, victim):
    out = tmp_path / "out"
    out.mkdir()
    os.symlink(victim[0], out / cli.MANIFEST)
    assert cli.main(["simulate", "--out", str(out), *FAST]) == 1
    assert cli.MANIFEST in capsys.readouterr().err
    assert cli.main(["simulate", "--out", str(out), *FAST, "--force"]) == 0
    assert_untouched(victim)
    assert not os.path.islink(out / cli.MANIFEST)
    assert sorted(json.loads((out / cli.MANIFEST).read_text())["files"]) == [
        "log.csv",
        "summary.json",
    ]


def test_stale_entry_that_became_a_symlink_is_not_removed(tmp_path, victim):
    out = tmp_path / "out"
    assert cli.main(["simulate", "--out", str(out), *FAST, "--format", "both"]) == 0
    manifest = json.loads((out / cli.MANIFEST).read_text())
    (out / "log.npz").unlink()
    os.symlink(victim[0], out / "log.npz")
    manifest["files"]["log.npz"] = victim[1]
    (out / cli.MANIFEST).write_text(json.dumps(manifest))
    # The next run does not write log.npz: the stale entry is a symlink, so it
    # is foreign (refused), and with --force left alone, not removed.
    assert cli.main(["simulate", "--out", str(out), *FAST]) == 1
    assert cli.main(["simulate", "--out", str(out), *FAST, "--force"]) == 0
    assert os.path.islink(out / "log.npz")
    assert_untouched(victim)
    assert "log.npz" not in json.loads((out / cli.MANIFEST).read_text())["files"]


def no_partial_files(out):
    return [n for n in os.listdir(out) if n.endswith(".part") or n.endswith(".tmp")] == []


def test_write_interrupted_keeps_the_old_file_and_a_valid_folder(tmp_path, monkeypatch):
    out = tmp_path / "out"
    args = ["simulate", "--out", str(out), *NPZ, "--quiet"]
    assert cli.main(args) == 0
    before = (out / "log.npz").read_bytes()

    def interrupted(f, run, extra=None):
        f.write(b"PK\x03\x04 half an npz")
        raise KeyboardInterrupt

    monkeypatch.setattr(logfile, "write_npz", interrupted)
    assert cli.main(args) == 130
    assert (out / "log.npz").read_bytes() == before
    assert no_partial_files(out)
    monkeypatch.undo()
    assert cli.main(args) == 0


def test_interrupted_between_rename_and_manifest_update(tmp_path, monkeypatch):
    out = tmp_path / "out"
    args = ["simulate", "--out", str(out), *FAST]
    assert cli.main(args) == 0
    real = os.replace

    def replace_then_interrupt(src, dst):
        real(src, dst)
        if os.path.basename(dst) == "summary.json":
            raise KeyboardInterrupt

    monkeypatch.setattr(outdir.os, "replace", replace_then_interrupt)
    assert cli.main([*args, "--dt", "2e-3"]) == 130
    monkeypatch.undo()
    # summary.json is the new one, listed with both digests: the next run accepts it.
    entry = json.loads((out / cli.MANIFEST).read_text())["files"]["summary.json"]
    assert isinstance(entry, list) and len(entry) == 2
    assert cli.main(args) == 0
    assert no_partial_files(out)


def test_killed_run_leaves_a_folder_the_next_run_accepts(tmp_path):
    """A run killed in the middle of a write (no clean-up at all) leaves its
    temporary file listed in the manifest; the next run removes it."""
    out = tmp_path / "out"
    d = outdir.OutputDir(str(out))
    with d.open("summary.json", "w") as f:
        f.write("{}")
    writing = d.open("log.csv", "w")
    writing.__enter__().write("t [s]\n0.0\n")  # and the process dies here
    left = [n for n in os.listdir(out) if n.endswith(".part")]
    assert len(left) == 1
    assert left == json.loads((out / cli.MANIFEST).read_text())["partial"]
    assert cli.main(["simulate", "--out", str(out), *FAST]) == 0
    assert no_partial_files(out)
    assert sorted(os.listdir(out)) == sorted([cli.MANIFEST, "log.csv", "summary.json"])


def test_user_file_named_like_a_temporary_file_is_foreign(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["simulate", "--out", str(out), *FAST]) == 0
    (out / ".log.csv.0123abcd.part").write_text("mine")
    assert cli.main(["simulate", "--out", str(out), *FAST]) == 1
    assert ".log.csv.0123abcd.part" in capsys.readouterr().err
    assert cli.main(["simulate", "--out", str(out), *FAST, "--force"]) == 0
    assert (out / ".log.csv.0123abcd.part").read_text() == "mine"


def test_unreadable_manifest_is_not_trusted(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["simulate", "--out", str(out), *FAST]) == 0
    (out / cli.MANIFEST).write_text('{"files": ')
    assert cli.main(["simulate", "--out", str(out), *FAST]) == 1
    err = capsys.readouterr().err
    assert "unreadable" in err and "log.csv" in err
    assert cli.main(["simulate", "--out", str(out), *FAST, "--force"]) == 0


# ---------------------------------------------------------------- Ctrl-C


def _sigint_run(tmp_path, wait_for):
    """Runs `cspr simulate` in a child process, sends it SIGINT once
    `wait_for(out, stdout_so_far)` holds, and returns (exit code, out)."""
    import signal
    import time

    out = tmp_path / "out"
    child = subprocess.Popen(
        [sys.executable, "-m", "cspr.cli", "simulate", "--out", str(out), "--format", "both", "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        while not wait_for(out) and child.poll() is None and time.monotonic() < deadline:
            time.sleep(0.005)
        child.send_signal(signal.SIGINT)
        _, err = child.communicate(timeout=120)
    finally:
        if child.poll() is None:
            child.kill()
    return child.returncode, out, err


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child is POSIX")
@pytest.mark.parametrize(
    "when",
    ["writing the log", "writing the plots", "writing the replay"],
)
def test_ctrl_c_exits_130_and_leaves_a_consistent_folder(tmp_path, when):
    def ready(out):
        if not (out / cli.MANIFEST).exists():
            return False
        if when == "writing the log":
            return True
        if when == "writing the plots":
            return any(n.endswith(".png") for n in os.listdir(out))
        return "fig12_tensions.png" in os.listdir(out)

    code, out, err = _sigint_run(tmp_path, ready)
    assert code == 130, err
    assert "interrupted" in err and "Traceback" not in err
    outdir.OutputDir(str(out))  # accepted as it is, without --force
    # The next run accepts the folder (what it writes there does not matter).
    assert cli.main(["simulate", "--out", str(out), *FAST]) == 0
    assert no_partial_files(out)


def test_outdir_examples():
    import doctest

    assert doctest.testmod(outdir).failed == 0


def test_slack_threshold_reaches_the_run(tmp_path, capsys):
    base = ["simulate", *NPZ]
    assert cli.main([*base, "--out", str(tmp_path / "a")]) == 0
    assert cli.main([*base, "--out", str(tmp_path / "b"), "--slack-threshold", "0.5"]) == 0
    assert "Slack intervals (tension <= 0.5 N)" in capsys.readouterr().out
    a, b = (json.loads((tmp_path / d / "summary.json").read_text()) for d in "ab")
    assert b["slack_threshold"] == 0.5
    assert b["overall"]["slack_time"] > a["overall"]["slack_time"]
    robot = cspr.Robot.paper()
    expect = cspr.simulate(robot, cspr.Scenario.paper(), slack_threshold=0.5).summary()
    assert b["overall"] == json.loads(json.dumps(expect["overall"]))
    assert cli.main([*base, "--out", str(tmp_path / "c"), "--slack-threshold", "-1"]) == 2


def test_summary_table_is_the_cores(capsys, tmp_path):
    robot, scenario = cspr.Robot.paper(), cspr.Scenario.paper()
    plan = scenario.plan(robot)
    result = cspr.simulate(robot, plan)
    assert cli.main(["simulate", "--out", str(tmp_path / "o"), *NPZ]) == 0
    assert result.report(list(plan.names)).rstrip("\n") in capsys.readouterr().out


def test_simulate_on_the_elastic_plant_writes_its_figures(tmp_path):
    from cspr import plots_elastic

    out = tmp_path / "out"
    code = cli.main(["simulate", "--plant", "elastic", "--out", str(out), "--no-replay", "--quiet"])
    assert code == 0
    with open(out / cli.MANIFEST, encoding="utf-8") as f:
        files = json.load(f)["files"]
    for name in list(plots.FIGURES.values()) + list(plots_elastic.FIGURES.values()):
        assert name in files
        with open(out / name, "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    log = logfile.read_npz(str(out / "log.npz"))
    assert log["roll_pitch"].shape == (len(log["t"]), 2)
    assert log["cable_tension"].shape == (len(log["t"]), 4, 2)
    # A cable that goes slack shows as a zero tension in the log.
    assert (log["cable_tension"] >= 0.0).all()
    assert (log["cable_tension"] == 0.0).any()
