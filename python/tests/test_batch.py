"""cspr.simulate_batch: defaults, determinism across threads, variations,
per-run errors, progress and Ctrl-C."""


import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import cspr

from conftest import SHORT, BATCH_ARRAYS  # noqa: E402



@pytest.fixture(scope="module")
def robot():
    return cspr.Robot.paper()



def overall(out, k):
    """Row k of the batch as the keys of simulate()'s overall summary."""
    e = out["max_error"][k]
    return {
        "max_error_x": e[0], "max_error_y": e[1], "max_error_z": e[2], "max_error_delta": e[3],
        "max_error_3d": out["max_error_3d"][k], "min_tension": out["min_tension"][k],
        "max_tension": out["max_tension"][k], "slack_time": out["slack_time"][k],
        "slack_intervals": out["slack_intervals"][k], "steps": out["steps"][k],
    }


def expected(summary):
    o = summary["overall"]
    return {k: (len(o[k]) if k == "slack_intervals" else o[k]) for k in overall_keys()}


def overall_keys():
    return (
        "max_error_x", "max_error_y", "max_error_z", "max_error_delta", "max_error_3d",
        "min_tension", "max_tension", "slack_time", "slack_intervals", "steps",
    )


def test_empty_dict_is_the_paper_scenario_with_defaults(robot):
    out = cspr.simulate_batch(robot, [{}], progress=False, logs=True)
    ref = cspr.simulate(robot, cspr.Scenario.paper())
    # Exactly equal, not close: the same computation.
    assert overall(out, 0) == expected(ref.summary())
    assert out["final_time"][0] == ref.final_time
    assert not out["stopped"][0] and np.isnan(out["stop_time"][0])
    assert out["error"][0] == ""
    log = out["logs"][0]
    for name in ("q", "tau", "tension", "payload"):
        assert np.array_equal(getattr(log, name), getattr(ref, name)), name
    assert log.summary() == ref.summary()


def varied(short):
    runs = [{}, {"scenario": short}]
    for k in range(4):
        runs.append({
            "scenario": short,
            "payloads": [0.05 + 0.1 * k],
            "model_error": {"mass": 0.03 * k - 0.05, "inertia": 0.1 - 0.05 * k, "friction": 0.1 * k},
            "q0_offset": [1e-3 * k, -5e-4, 2e-4 * k, 0.01],
            "substeps": 1 + k % 2,
            "dt": 2e-3 if k == 3 else 1e-3,
            **({"crossover": 200.0 + 10 * k, "damping": "error"} if k % 2 else {}),
        })
    runs.append({"scenario": short, "controller": cspr.CascadePD(40.0, 0.15, feedforward="full")})
    runs.append({"scenario": short, "q0_offset": [0.0, 0.0, 1.0, 0.0]})  # starts outside the frame
    return runs


def test_bit_identical_whatever_the_thread_count(robot, short):
    runs = varied(short)
    outs = [
        cspr.simulate_batch(robot, runs, threads=n, progress=False, logs=True) for n in (1, 2, 3)
    ]
    for out in outs[1:]:
        for key in BATCH_ARRAYS:
            assert out[key].dtype == outs[0][key].dtype, key
            assert out[key].tobytes() == outs[0][key].tobytes(), key
        for a, b in zip(out["logs"], outs[0]["logs"]):
            if a is None:
                assert b is None
                continue
            for name in ("q", "tau", "tension"):
                assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name
    # Every variation changed the run.
    e3 = outs[0]["max_error_3d"][1:-1]
    assert len(set(e3.tolist())) == len(e3)


def test_a_failed_run_is_reported_in_its_row(robot, short):
    out = cspr.simulate_batch(robot, varied(short)[1:], progress=False)
    assert (out["error"][:-1] == "").all()
    assert "initial.q" in out["error"][-1] and "outside the frame" in out["error"][-1]
    assert np.isnan(out["max_error_3d"][-1]) and out["steps"][-1] == 0
    assert np.isfinite(out["max_error_3d"][:-1]).all()


def test_variations_take_effect(robot, short):
    runs = [
        {"scenario": short},
        {"scenario": short, "payloads": [0.2]},  # the scenario's own
        {"scenario": short, "payloads": [0.6]},
        {"scenario": short, "model_error": {"mass": 0.2}},
        {"scenario": short, "kp": 30.0, "kd": 0.1},
        {"scenario": short, "mass": "nominal"},
        {"scenario": short, "q0_offset": [0.0, 0.0, 0.01, 0.0]},
    ]
    out = cspr.simulate_batch(robot, runs, progress=False, logs=True)
    e3, tmax = out["max_error_3d"], out["max_tension"]
    assert e3[1] == e3[0] and tmax[1] == tmax[0]
    # A heavier object pulls harder on the cables and changes the errors.
    assert tmax[2] > tmax[0] + 1.0
    assert e3[2] != e3[0]
    assert out["logs"][2].payload.max() == 0.6
    # Softer gains track worse; a nominal mass model ignores the payload.
    assert e3[4] > 1.1 * e3[0]
    assert e3[5] > e3[0]
    assert e3[3] != e3[0]
    # The offset is the error at the start.
    assert e3[6] >= 0.01 and out["logs"][6].q[0, 2] - out["logs"][6].q_ref[0, 2] == pytest.approx(0.01, abs=1e-15)


@pytest.mark.parametrize(
    "run, key, cls",
    [
        ({"payload": [0.1]}, "payload", TypeError),
        ({"payloads": [0.1, 0.2]}, "payloads", cspr.InvalidInputError),
        ({"payloads": "heavy"}, "payloads", cspr.InvalidInputError),
        ({"payloads": [0.1, 0.1, 0.1, 0.1, -0.1]}, r"payloads\[4\]", cspr.InvalidInputError),
        ({"model_error": {"mass": -1.5}}, "model_error.mass", cspr.InvalidInputError),
        ({"model_error": {"J": 0.1}}, "'J'.*model_error", TypeError),
        ({"model_error": {"mass": "0.1"}}, r"model_error\.mass", TypeError),
        ({"model_error": {"mass": float("inf")}}, r"model_error\.mass", cspr.InvalidInputError),
        ({"dt": "0.001"}, r"simulation\.dt", TypeError),
        ({"substeps": 2.0}, r"simulation\.substeps", TypeError),
        ({"slack_threshold": True}, r"simulation\.slack_threshold", TypeError),
        ({"kp": "50"}, r"controller\.kp", TypeError),
        ({"controller": {"damping": "viscous"}}, r"controller\.damping", cspr.InvalidInputError),
        ({"controller": {"gain": 1.0}}, "'gain'", TypeError),
        ({"kp": 50.0}, "kd", cspr.InvalidInputError),
        ({"phase_margin_deg": 95.0}, "phase_margin_deg", cspr.InvalidInputError),
        ({"damping": "viscous"}, "damping", cspr.InvalidInputError),
        ({"controller": cspr.CascadePD(50.0, 0.2), "kp": 50.0}, "controller", cspr.InvalidInputError),
        ({"controller": "pd"}, "controller", TypeError),
        ({"h0": -0.1}, r"planner\.h0", cspr.InvalidInputError),
        ({"substeps": 0}, "substeps", cspr.InvalidInputError),
        ({"on_slack": "ignore"}, "on_slack", cspr.InvalidInputError),
        ({"dt": float("nan")}, "dt", cspr.InvalidInputError),
        ({"q0_offset": [0.0, 0.0]}, "q0_offset", cspr.InvalidInputError),
        ({"scenario": "paper"}, "scenario", TypeError),
    ],
)
def test_bad_run_raises_naming_index_and_key(robot, run, key, cls):
    with pytest.raises(cls, match=rf"^runs\[2\]: .*{key}") as info:
        cspr.simulate_batch(robot, [{}, {}, run], progress=False)
    if issubclass(cls, cspr.CsprError):
        assert info.value.row == 2


def test_bad_arguments(robot):
    with pytest.raises(TypeError, match=r"runs\[0\]: a run must be a dict"):
        cspr.simulate_batch(robot, [3], progress=False)
    with pytest.raises(cspr.InvalidInputError, match="threads"):
        cspr.simulate_batch(robot, [{}], threads=0, progress=False)
    with pytest.raises(TypeError, match="progress"):
        cspr.simulate_batch(robot, [{}], progress=3)
    plan = cspr.Scenario.paper().plan(robot)
    with pytest.raises(TypeError, match=r"runs\[0\]: planner options apply to a Scenario"):
        cspr.simulate_batch(robot, [{"scenario": plan, "h0": 0.05}], progress=False)


def test_plan_and_planner_options(robot, short):
    plan = short.plan(robot)
    out = cspr.simulate_batch(
        robot, [{"scenario": plan}, {"scenario": short}, {"scenario": short, "h1": 0.03}],
        progress=False,
    )
    assert out["max_error_3d"][0] == out["max_error_3d"][1]
    assert out["steps"][2] != out["steps"][1]
    assert overall(out, 2) == expected(cspr.simulate(robot, short, h1=0.03).summary())


def test_progress(robot, short, capsys):
    seen = []
    # One callback signature with simulate and track: the fraction done.
    cspr.simulate_batch(robot, [{"scenario": short}] * 3, progress=seen.append)
    assert seen[-1] == 1.0
    assert all(0.0 <= f <= 1.0 for f in seen) and seen == sorted(seen)
    cspr.simulate_batch(robot, [{"scenario": short}] * 2)
    err = capsys.readouterr().err
    assert "simulate_batch: 100.0 %" in err and err.endswith("\n")
    cspr.simulate_batch(robot, [{"scenario": short}], progress=False)
    assert capsys.readouterr().err == ""


def test_ctrl_c_stops_cleanly_and_says_how_many_finished(robot):
    script = textwrap.dedent(
        """
        import sys, cspr
        robot = cspr.Robot.paper()
        print("ready", flush=True)
        try:
            cspr.simulate_batch(robot, [{}] * 5000, threads=2, progress=False)
        except KeyboardInterrupt as e:
            print("interrupted:", e, flush=True)
            sys.exit(3)
        print("finished", flush=True)
        """
    )
    p = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert p.stdout.readline().strip() == "ready"
    import time

    time.sleep(1.5)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 3, (out, err)
    line = out.strip().splitlines()[-1]
    assert line.startswith("interrupted: simulate_batch interrupted: "), line
    done = int(line.split(": ")[-1].split()[0])
    assert 0 < done < 5000, line


def test_runs_from_a_generator_keep_their_own_scenarios(robot):
    # Each scenario object dies after its dict is parsed; a reused id must not
    # give a later run an earlier scenario.
    heights = [0.45, 0.40, 0.35]
    runs = ({"scenario": cspr.Scenario.from_toml_str(SHORT.replace("z = 0.45", f"z = {z}"))}
            for z in heights)
    out = cspr.simulate_batch(robot, runs, progress=False)
    alone = [cspr.simulate(robot, cspr.Scenario.from_toml_str(SHORT.replace("z = 0.45", f"z = {z}")))
             for z in heights]
    assert out["steps"].tolist() == [len(r) for r in alone]
    assert len(set(out["steps"].tolist())) == 3


def test_the_gil_is_released_while_the_batch_runs(robot, short):
    import threading

    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(1)
            stop.wait(0.001)

    t = threading.Thread(target=count)
    t.start()
    try:
        cspr.simulate_batch(robot, [{"scenario": short}] * 300, threads=1, progress=False)
    finally:
        stop.set()
        t.join()
    # About 0.5 s of runs: a thread starved of the GIL would count a handful.
    assert len(ticks) > 50, len(ticks)
