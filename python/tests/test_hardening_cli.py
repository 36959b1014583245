"""Hostile input to the surfaces written in Python (docs/robustness.md,
"Python package surfaces"): the MuJoCo plant, the replay's frames, the
output folder, the errors of the ``cspr`` command and the progress
callback of batches."""

import importlib.util
import json
import math
import os
import pathlib
import sys

import numpy as np
import pytest

import cspr
from cspr import cli, logfile, outdir
from cspr.replay_frames import MAX_FRAMES, frame_rate, frames

from conftest import SHORT

ROOT = pathlib.Path(__file__).resolve().parents[2]
ROBOT = cspr.Robot.paper()
Q = np.array([0.55, 0.65, 0.45, 0.1])
TAU = ROBOT.holding_torques(Q)
FAST = ["--no-plots", "--no-replay", "--quiet", "--format", "csv"]


def needs(module):
    return pytest.importorskip(module, reason=f"{module} is not installed")


def latency_script():
    spec = importlib.util.spec_from_file_location(
        "interrupt_latency", ROOT / "scripts" / "interrupt_latency.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# ---------------------------------------------------------------- MujocoPlant


@pytest.fixture
def plant():
    needs("mujoco")
    from cspr.mujoco import MujocoPlant

    return MujocoPlant(ROBOT, Q)


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child is POSIX")
@pytest.mark.parametrize("name", ["MujocoPlant.step, 10^8 steps"])
def test_mujoco_step_of_many_steps_stops_on_ctrl_c(name):
    """One step() of 10^8 steps (hours of MuJoCo) stops with
    KeyboardInterrupt. (The latency is measured by
    scripts/interrupt_latency.py --group python, not asserted here.)"""
    needs("mujoco")
    script = latency_script()
    setup, call = script.PYTHON_CALLS[name]
    last, took = script.interrupt_after(call, delay=0.5, setup=setup)
    assert took is not None, last


@pytest.mark.parametrize("tau", [[2e10, 0.3, 0.3, 0.3], [0.3, -7.5e12, 0.3, 0.3], [0.3, 0.3, 0.3, 1e300]])
def test_mujoco_refuses_a_torque_it_would_zero(plant, tau):
    from cspr.mujoco import MAX_TORQUE

    for call in (lambda: plant.step(tau, 2), lambda: plant.tensions(tau),
                 lambda: plant.cable_tensions(tau), lambda: plant.pair_tensions(tau)):
        with pytest.raises(cspr.InvalidInputError, match=r"tau: drum torque .*MAX_TORQUE") as e:
            call()
        assert e.value.field == "tau"
    with pytest.raises(cspr.InvalidInputError, match="controller output"):
        plant.run(lambda t, a, ad: tau, 0.01, dt=1e-3)
    assert plant.time == 0.0
    # Just below the bound is taken (and blows up, which is reported).
    from cspr.mujoco import MujocoUnstableError

    with pytest.raises(MujocoUnstableError):
        plant.step(np.clip(tau, -0.5 * MAX_TORQUE, 0.5 * MAX_TORQUE), 1)


def test_mujoco_bad_control_and_velocity_are_errors(plant):
    """MuJoCo's BADCTRL (controls zeroed) and BADQVEL (velocities reset)
    raise MujocoUnstableError, a cspr.CsprError, never a silent result."""
    from cspr.mujoco import MujocoUnstableError

    assert issubclass(MujocoUnstableError, cspr.CsprError)
    assert issubclass(MujocoUnstableError, RuntimeError)
    plant.data.ctrl[:] = [0.3, 4e10, 0.3, 0.3]  # written into MuJoCo's data directly
    with pytest.raises(MujocoUnstableError, match="bad control"):
        plant.tensions()
    plant.reset(Q)
    plant.data.qvel[2] = -3e10
    with pytest.raises(MujocoUnstableError, match="bad velocity"):
        plant.step(TAU, 5)


@pytest.mark.parametrize("qd0", [[0.0, 0.0, -2e10, 0.0], [0.0, 0.0, 0.0, 5e11]])
def test_mujoco_refuses_a_rate_beyond_its_bound_and_keeps_its_state(plant, qd0):
    plant.step(TAU, 10)
    before = (plant.time, plant.pose()[0].copy(), plant.drums()[0].copy())
    with pytest.raises(cspr.InvalidInputError, match="qd0") as e:
        plant.reset(Q, qd0)
    assert e.value.field == "qd0"
    assert plant.time == before[0]
    np.testing.assert_array_equal(plant.pose()[0], before[1])
    np.testing.assert_array_equal(plant.drums()[0], before[2])


@pytest.mark.parametrize("timestep", [5e-5, 2.5e-4])
def test_mujoco_plant_exposes_its_timestep(timestep):
    needs("mujoco")
    from cspr.mujoco import MujocoPlant

    p = MujocoPlant(ROBOT, Q, timestep=timestep)
    assert p.timestep == timestep == p.model.opt.timestep
    p.step(TAU, 4)
    np.testing.assert_allclose(p.time, 4 * timestep, rtol=1e-12)
    p.model.opt.timestep = 2 * timestep
    assert p.timestep == 2 * timestep


def test_mujoco_step_in_slices_equals_one_call(plant):
    """Stepping in slices gives MuJoCo's own trajectory bit for bit."""
    import mujoco

    from cspr.mujoco import MujocoPlant

    other = MujocoPlant(ROBOT, Q)
    plant._slice = 7  # slices of 7, 28, ... steps
    plant.step(TAU * 1.01, 300)
    other.data.ctrl[:] = TAU * 1.01
    mujoco.mj_step(other.model, other.data, nstep=300)
    np.testing.assert_array_equal(plant.data.qpos, other.data.qpos)
    np.testing.assert_array_equal(plant.data.qvel, other.data.qvel)


# ---------------------------------------------------------------- replay frames


def synthetic_run(duration, dt=0.01):
    """A log of `duration` s at `dt`: the EE circling at the home height,
    pair tensions dipping to slack now and then."""
    t = np.arange(0.0, duration + dt / 2, dt)
    q = np.column_stack([0.6 + 0.1 * np.cos(t), 0.6 + 0.1 * np.sin(t),
                         np.full_like(t, 0.5), 0.05 * np.sin(0.3 * t)])
    tension = 3.0 + 2.9 * np.sin(np.outer(t, [1.0, 1.3, 1.7, 2.3]))
    tension[::5000, 1] = -0.1
    return {"t": t, "q": q, "q_ref": q, "tension": tension}


@pytest.mark.parametrize("duration", [400.0, 7200.0])
def test_frames_are_bounded_whatever_the_duration(duration):
    run = synthetic_run(duration)
    fr = frames(ROBOT, run, 45.0)
    assert len(fr) == MAX_FRAMES
    assert fr.fps < 45.0 and fr.fps == frame_rate(duration, 45.0)[0]
    assert "45" in fr.note and str(MAX_FRAMES) in fr.note
    # The frames still span the run, 1 / fps apart.
    np.testing.assert_allclose(np.diff(fr.t), 1.0 / fr.fps, rtol=1e-9)
    assert fr.t[-1] <= run["t"][-1] + 1e-9 and run["t"][-1] - fr.t[-1] < 1.0 / fr.fps


def test_a_short_replay_keeps_its_frame_rate():
    run = synthetic_run(20.0)
    fr = frames(ROBOT, run, 24.0)
    assert fr.fps == 24.0 and fr.note == "" and len(fr) == 20 * 24 + 1


def test_replay_file_of_a_long_run_is_bounded(tmp_path):
    """The file of a 2-hour run is about as large as that of a 400 s run,
    and the note is returned and shown on the page."""
    needs("plotly")
    sizes = {}
    for duration in (400.0, 7200.0):
        path = tmp_path / f"r{duration:.0f}.html"
        note = cspr.replay(ROBOT, synthetic_run(duration), path, 30.0)
        assert "frames per second instead of 30" in note
        text = path.read_text()
        assert note.split(":")[0] in text
        sizes[duration] = len(text)
    assert sizes[7200.0] < 1.1 * sizes[400.0]
    assert sizes[7200.0] < 30e6


def test_long_run_envelope_keeps_the_slack_dips():
    """The tension panel of a long run keeps each bucket's extremes: the
    lowest value of the run is drawn."""
    from cspr.replay import MAX_POINTS, _envelope

    run = synthetic_run(7200.0)
    xs, ys = _envelope(run["t"], run["tension"][:, 1])
    assert len(xs) <= MAX_POINTS and np.all(np.diff(xs) >= 0)
    assert ys.min() == np.float32(run["tension"][:, 1].min())
    assert ys.max() == np.float32(run["tension"][:, 1].max())


# ---------------------------------------------------------------- lost files


@pytest.mark.parametrize("force", [False, True])
def test_manifest_partial_list_never_removes_a_user_file(tmp_path, capsys, force):
    out = tmp_path / "out"
    assert cli.main(["simulate", "--out", str(out), *FAST]) == 0
    mine = {"notes.txt": "mine", ".draft.part": "draft", "log.csv.part": "x", ".a.1234.part": "y"}
    for name, text in mine.items():
        (out / name).write_text(text)
    manifest = json.loads((out / cli.MANIFEST).read_text())
    manifest["partial"] = sorted(mine)
    (out / cli.MANIFEST).write_text(json.dumps(manifest))
    code = cli.main(["simulate", "--out", str(out), *FAST] + (["--force"] if force else []))
    err = capsys.readouterr().err
    assert code == (0 if force else 1), err
    if not force:
        assert "not a temporary name of cspr" in err and "Traceback" not in err
    for name, text in mine.items():
        assert (out / name).read_text() == text


def test_temporary_names_are_recognised():
    for _ in range(20):
        assert outdir.is_temporary_name(outdir.temporary_name("log.csv"))
    for name in ("notes.txt", ".x.part", ".x.0123abc.part", ".x.0123ABCD.part", "..0123abcd.part",
                 ".a/b.0123abcd.part", f".{cli.MANIFEST}.0123abcd.part", "x.0123abcd.part"):
        assert not outdir.is_temporary_name(name), name


def test_one_run_never_writes_one_name_twice(tmp_path):
    d = outdir.OutputDir(str(tmp_path / "o"))
    with d.open("a.png") as f:
        f.write(b"first")
    with pytest.raises(outdir.OutputDirError, match="already written"):
        with d.open("a.png") as f:
            f.write(b"second")
    assert (tmp_path / "o" / "a.png").read_bytes() == b"first"


def test_workspace_heights_close_together_get_their_own_maps(tmp_path, capsys):
    needs("matplotlib")
    out = tmp_path / "ws"
    assert cli.main(["workspace", "--z", "0.3", "0.3001", "0.45", "--n", "3", "--out", str(out)]) == 0
    pngs = sorted(n for n in os.listdir(out) if n.endswith(".png"))
    heights = ["z0.300", "z0.3001", "z0.450"]
    # Each height has its pair map and its level map.
    assert pngs == sorted(f"{kind}_{h}.png" for kind in ("workspace", "level") for h in heights)
    digests = {outdir.digest(str(out / n)) for n in pngs}
    assert len(digests) == 6
    capsys.readouterr()
    assert cli.main(["workspace", "--z", "0.3", "0.30", "--out", str(tmp_path / "b")]) == 1
    err = capsys.readouterr().err
    assert "--z" in err and "more than once" in err and not (tmp_path / "b").exists()


# ---------------------------------------------------------------- CLI errors


def _npz(path, **arrays):
    np.savez(path, **arrays)
    return str(path)


@pytest.fixture(scope="module")
def logged(tmp_path_factory):
    """An output folder of cspr simulate with log.npz and summary.json."""
    folder = tmp_path_factory.mktemp("logged") / "run"
    scen = folder.parent / "short.toml"
    scen.write_text(SHORT)
    assert cli.main(["simulate", "--out", str(folder), "--scenario", str(scen), "--no-plots",
                     "--no-replay", "--quiet", "--format", "npz"]) == 0
    return folder


def bad_inputs(tmp, logged):
    """(argv, words of the message) of malformed files and options, one per
    kind, for every subcommand."""
    log = dict(np.load(logged / "log.npz"))
    n = len(log["t"])
    junk = tmp / "junk.bin"
    junk.write_bytes(bytes(range(256)) * 10)
    deep = tmp / "deep.json"
    deep.write_text("[" * 100_000)
    folder_bad_summary = tmp / "s"
    folder_bad_summary.mkdir()
    _npz(folder_bad_summary / "log.npz", **log)
    (folder_bad_summary / "summary.json").write_text('{"overall": {"slack_intervals": 3}}')
    folder_deep = tmp / "d"
    folder_deep.mkdir()
    _npz(folder_deep / "log.npz", **log)
    (folder_deep / "summary.json").write_text("[" * 100_000)
    manifest_deep = tmp / "m"
    manifest_deep.mkdir()
    (manifest_deep / cli.MANIFEST).write_text('{"files": ' * 50_000)
    empty = tmp / "empty"
    empty.mkdir()
    out = str(tmp / "out")
    return [
        (["replay", str(junk)], "not an NPZ log"),
        (["replay", _npz(tmp / "shape.npz", **{**log, "tension": log["tension"][:, :3]})],
         "'tension'"),
        (["replay", _npz(tmp / "rows.npz", **{**log, "q": log["q"][: n - 2]})], "'q'"),
        (["replay", _npz(tmp / "nan.npz", **{**log, "q": log["q"] * np.nan})], "non-finite"),
        (["replay", _npz(tmp / "back.npz", **{**log, "t": log["t"][::-1]})], "decrease"),
        (["replay", _npz(tmp / "text.npz", **{**log, "q": log["q"].astype(str)})], "real numbers"),
        (["replay", _npz(tmp / "robot.npz", **{**log, "robot": np.array("{not json")})], "robot"),
        (["replay", _npz(tmp / "wp.npz", **{**log, "waypoints": np.zeros((3, 2))})], "plan"),
        (["replay", _npz(tmp / "none.npz", q=log["q"], tension=log["tension"])], "'t'"),
        (["replay", str(folder_bad_summary)], "slack_intervals"),
        (["replay", str(folder_deep)], "summary"),
        (["replay", str(empty)], "no such file"),
        (["replay", str(logged), "--fps", "1e9", "--out", str(tmp / "r.html")], "fps"),
        (["replay", str(logged), "--fps", "2500", "--out", str(tmp / "r.html")], "fps"),
        (["workspace", "--n", "1", "--out", out], "--n"),
        (["workspace", "--z", "0.4", "0.40", "--out", out], "--z"),
        (["workspace", "--robot", str(junk), "--out", out], "junk.bin"),
        (["workspace", "--out", str(manifest_deep), "--n", "3"], "unreadable"),
        (["simulate", "--out", str(manifest_deep), *FAST], "unreadable"),
        (["simulate", "--scenario", str(deep), "--out", out, *FAST], "deep.json"),
        (["simulate", "--robot", str(tmp), "--out", out, *FAST], str(tmp)),
        (["plan", "--scenario", str(junk)], "junk.bin"),
        (["robot", "--robot", str(deep)], "deep.json"),
    ]


def test_every_subcommand_reports_bad_input_in_one_line(tmp_path, capsys, logged):
    """Malformed logs, summaries, manifests, files and option values: one
    error line naming the problem, exit 1, no traceback, nothing written."""
    needs("plotly")
    needs("matplotlib")
    cases = bad_inputs(tmp_path, logged)
    for argv, words in cases:
        code = cli.main(argv)
        captured = capsys.readouterr()
        lines = captured.err.strip().splitlines()
        assert code == 1, (argv, captured.err)
        assert len(lines) == 1 and lines[0].startswith(f"cspr {argv[0]}: error: "), (argv, lines)
        assert words in lines[0], (argv, lines)
    assert not (tmp_path / "out").exists() and not (tmp_path / "r.html").exists()


def test_a_bug_still_shows_its_traceback(monkeypatch, tmp_path):
    """Only the package's typed errors (and OSError) become one line: an
    error of another kind (a bug) propagates."""
    from cspr.commands import workspace

    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(workspace, "workspace_map", broken)
    with pytest.raises(ZeroDivisionError):
        cli.main(["workspace", "--n", "3", "--out", str(tmp_path / "o")])


def test_a_long_log_is_replayed_with_a_note(tmp_path, capsys):
    needs("plotly")
    path = tmp_path / "long.npz"
    run = synthetic_run(900.0, dt=0.05)
    np.savez(path, **run)
    assert cli.main(["replay", str(path), "--out", str(tmp_path / "r.html")]) == 0
    out = capsys.readouterr().out
    assert "Note: replay at" in out and str(MAX_FRAMES) in out


def test_check_run_names_the_key():
    run = synthetic_run(2.0)
    logfile.check_run(run)
    with pytest.raises(cspr.InvalidInputError, match=r"run\['q_ref'\]"):
        logfile.check_run({**run, "q_ref": run["q_ref"][:, :2]})
    with pytest.raises(cspr.InvalidInputError, match="mapping"):
        logfile.check_run([1, 2])
    assert math.isfinite(logfile.slack_threshold({"slack_threshold": 0.5}))
    with pytest.raises(cspr.InvalidInputError, match="slack_threshold"):
        logfile.slack_threshold({"slack_threshold": "high"})


# ---------------------------------------------------------------- progress


@pytest.fixture(scope="module")
def dask_client():
    distributed = needs("distributed")
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                       dashboard_address=None)
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


def batch_runs(n):
    short = cspr.Scenario.from_toml_str(SHORT)
    return [{"scenario": short, "payloads": [0.05 * k]} for k in range(n)]


@pytest.mark.parametrize("where", ["local", "client"])
def test_progress_has_one_contract_with_and_without_a_client(where, request):
    client = request.getfixturevalue("dask_client") if where == "client" else None
    extra = {"client": client, "chunk_size": 2} if client is not None else {}
    runs = batch_runs(5)
    fractions, counts, defaults = [], [], []
    cspr.simulate_batch(ROBOT, runs, progress=fractions.append, **extra)
    cspr.simulate_batch(ROBOT, runs, progress=lambda done, total: counts.append((done, total)),
                        **extra)
    cspr.simulate_batch(ROBOT, runs, None, lambda f, label="x": defaults.append(f), **extra)
    for seen in (fractions, defaults):
        assert seen and seen[-1] == 1.0 and seen == sorted(seen)
        assert all(isinstance(f, float) and 0.0 <= f <= 1.0 for f in seen)
    assert counts and counts[-1] == (5, 5) and counts == sorted(counts)
    assert all(total == 5 and isinstance(done, int) for done, total in counts)
    # An empty batch ends with "done" in both forms.
    empty_f, empty_c = [], []
    cspr.simulate_batch(ROBOT, [], progress=empty_f.append, **extra)
    cspr.simulate_batch(ROBOT, [], progress=lambda d, t: empty_c.append((d, t)), **extra)
    assert empty_f == [1.0] and empty_c == [(0, 0)]


def test_which_callables_take_counts():
    from cspr.sim import takes_counts

    class Counter:
        def __call__(self, finished, total):
            pass

    def keyword_total(finished, *, total=0):
        pass

    yes = [lambda a, b: None, Counter(), lambda a, b, c=1: None]
    no = [lambda f: None, lambda *a: None, lambda f, g=1: None, keyword_total, print, [].append]
    assert [takes_counts(f) for f in yes] == [True] * len(yes)
    assert [takes_counts(f) for f in no] == [False] * len(no)


def test_a_closed_client_is_refused_naming_it():
    distributed = needs("distributed")
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                       dashboard_address=None)
    client = distributed.Client(cluster)
    client.close()
    cluster.close()
    with pytest.raises(cspr.InvalidInputError, match="client: the Dask client is 'closed'") as e:
        cspr.simulate_batch(ROBOT, batch_runs(2), client=client)
    assert e.value.field == "client"
