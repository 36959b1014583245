"""cspr.simulate_batch(lanes=True), four runs per thread in SIMD lanes,
against lanes=False, one run at a time: the same results bit for bit on a
Monte Carlo batch (random payloads, model errors, gains, initial offsets,
runs that stop on slack early, failing runs), whatever the thread count."""


import numpy as np
import pytest

import cspr

from conftest import BATCH_ARRAYS  # noqa: E402




def monte_carlo(short, n, seed=11):
    rng = np.random.default_rng(seed)
    runs = []
    for k in range(n):
        run = {
            "scenario": short,
            "payloads": [float(rng.uniform(0.0, 0.4))],
            "model_error": {
                "mass": float(rng.uniform(-0.1, 0.1)),
                "inertia": float(rng.uniform(-0.1, 0.1)),
                "friction": float(rng.uniform(-0.2, 0.2)),
            },
            "crossover": float(rng.uniform(200.0, 300.0)),
            "phase_margin_deg": float(rng.uniform(60.0, 80.0)),
            "q0_offset": [float(rng.uniform(-2e-3, 2e-3)), 0.0, float(rng.uniform(0, 4e-3)), 0.0],
        }
        if k % 5 == 3:
            run["on_slack"] = "stop"
            run["slack_threshold"] = float(rng.uniform(2.5, 4.5))
        if k % 7 == 2:
            run["substeps"] = 2
        runs.append(run)
    return runs


def assert_identical(a, b):
    for key in BATCH_ARRAYS:
        x, y = np.asarray(a[key]), np.asarray(b[key])
        if x.dtype.kind == "f":
            # Bit for bit, NaN where a run failed included.
            assert np.array_equal(x.view(np.uint64), y.view(np.uint64)), key
        else:
            assert np.array_equal(x, y), key


def batch(robot, runs, **kw):
    return cspr.simulate_batch(robot, runs, progress=False, **kw)


@pytest.mark.parametrize("n", [0, 1, 6, 11])
def test_lanes_equal_one_run_at_a_time(robot, short, n):
    runs = monte_carlo(short, n)
    scalar = batch(robot, runs, threads=1, lanes=False)
    for threads in (1, 2):
        assert_identical(batch(robot, runs, threads=threads), scalar)
    if n >= 6:
        assert scalar["stopped"].any(), "some runs must stop on slack early"
        assert (scalar["steps"][scalar["stopped"]] < scalar["steps"].max()).all()


def test_logs_are_the_same(robot, short):
    runs = monte_carlo(short, 5, seed=3)
    a = batch(robot, runs, logs=True, lanes=True, threads=2)
    b = batch(robot, runs, logs=True, lanes=False, threads=1)
    assert_identical(a, b)
    for la, lb in zip(a["logs"], b["logs"]):
        for name in ("q", "qd", "tau", "tension", "alpha"):
            assert np.array_equal(getattr(la, name), getattr(lb, name)), name


def test_a_failing_run_leaves_the_other_lanes(robot, short):
    runs = monte_carlo(short, 7, seed=5)
    runs[1]["q0_offset"] = [5.0, 0.0, 0.0, 0.0]
    # Gains far too high for the control period: the run goes unstable
    # and fails partway.
    for key in ("crossover", "phase_margin_deg"):
        del runs[4][key]
    runs[4].update(kp=2e4, kd=0.0)
    scalar = batch(robot, runs, lanes=False)
    lanes = batch(robot, runs, lanes=True)
    assert_identical(lanes, scalar)
    assert "outside the frame" in lanes["error"][1]
    assert lanes["error"][4] != ""
    assert all(e == "" for k, e in enumerate(lanes["error"]) if k not in (1, 4))


def test_the_default_is_lanes(robot, short):
    runs = monte_carlo(short, 3, seed=7)
    assert_identical(batch(robot, runs), batch(robot, runs, lanes=True))


def test_lanes_must_be_a_bool(robot):
    with pytest.raises(TypeError):
        cspr.simulate_batch(robot, [{}], progress=False, lanes="yes")


def test_elastic_runs_go_beside_the_lanes(robot, short):
    # Rigid runs in lanes, elastic runs alone beside them: each result at
    # its run's index, the same as one run at a time.
    runs = monte_carlo(short, 6, seed=13)
    for k in (1, 4):
        runs[k].update(plant="elastic", q0_offset=[0.0, 0.0, 0.0, 0.0])
    scalar = batch(robot, runs, lanes=False)
    for threads in (1, 2):
        out = batch(robot, runs, threads=threads)
        assert_identical(out, scalar)
        for key in ("max_roll", "max_pitch", "lowest_frequency"):
            np.testing.assert_array_equal(out[key], scalar[key])
    rigid = [k for k in range(6) if k not in (1, 4)]
    assert np.isnan(scalar["max_roll"][rigid]).all()
    assert np.isfinite(scalar["max_roll"][[1, 4]]).all()
    assert all(e == "" for e in scalar["error"])
