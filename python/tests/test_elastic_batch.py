"""simulate_batch on the elastic-cable plant: the same results as
simulate(plant="elastic") of each run, bit for bit whatever the thread
count, and the figures only an elastic run has (docs/elastic.md)."""

from __future__ import annotations


import numpy as np
import pytest

import cspr

from conftest import SHORT  # noqa: E402
ARRAYS = ("t", "q", "tau", "tension", "roll_pitch", "cable_tension")



def runs_of(short):
    return [
        {"scenario": short, "substeps": 10},
        {"scenario": short, "substeps": 10, "payloads": [0.4]},
        {"scenario": short, "substeps": 10, "kp": 30.0, "kd": 0.1},
    ]


def assert_same_result(a, b):
    for name in ARRAYS:
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name
    assert a.summary() == b.summary()


def test_batch_equals_simulate_whatever_the_thread_count(short):
    robot = cspr.Robot.paper()
    runs = runs_of(short)
    outs = [
        cspr.simulate_batch(robot, runs, threads=n, progress=False, logs=True, plant="elastic")
        for n in (1, 2)
    ]
    for key, value in outs[0].items():
        if key != "logs":
            assert value.tobytes() == outs[1][key].tobytes(), key
    for x, y in zip(outs[0]["logs"], outs[1]["logs"]):
        assert_same_result(x, y)
    # Without logs the table is the same (the waypoints come from the plan).
    bare = cspr.simulate_batch(robot, runs, threads=2, progress=False, plant="elastic")
    for key, value in bare.items():
        assert value.tobytes() == outs[0][key].tobytes(), key
    out = outs[0]
    assert list(out["plant"]) == ["elastic"] * 3
    assert np.all(out["error"] == "")
    # Run 1 alone, with its payload given to the scenario.
    carried = cspr.Scenario.from_toml_str(SHORT.replace("mass = 0.2", "mass = 0.4"))
    alone = [
        cspr.simulate(robot, short, substeps=10, plant="elastic"),
        cspr.simulate(robot, carried, substeps=10, plant="elastic"),
        cspr.simulate(robot, short, {"kp": 30.0, "kd": 0.1}, substeps=10, plant="elastic"),
    ]
    for k, (log, res) in enumerate(zip(out["logs"], alone)):
        assert_same_result(log, res)
        e = res.summary()["elastic"]
        assert out["max_roll"][k] == e["max_roll"]
        assert out["max_pitch"][k] == e["max_pitch"]
        assert out["lowest_frequency"][k] == e["lowest_frequency"]["frequency"]
        assert out["cable_slack_intervals"][k] == len(e["cable_slack"])
        assert out["max_error_3d"][k] == res.summary()["overall"]["max_error_3d"]
        n = len(res.t)
        assert res.roll_pitch.shape == (n, 2) and res.cable_tension.shape == (n, 4, 2)
    # The variations changed the runs.
    assert len(set(out["max_roll"].tolist())) == 3


def test_plant_per_run_and_rigid_runs(short):
    robot = cspr.Robot.paper()
    runs = [{"scenario": short}, {"scenario": short, "plant": "elastic", "substeps": 10}]
    out = cspr.simulate_batch(robot, runs, progress=False, logs=True)
    assert list(out["plant"]) == ["cspr", "elastic"]
    assert np.isnan(out["max_roll"][0]) and np.isnan(out["lowest_frequency"][0])
    assert out["cable_slack_intervals"][0] == 0
    assert out["max_roll"][1] > 0.0
    rigid, elastic = out["logs"]
    assert rigid.roll_pitch is None
    assert_same_result(elastic, cspr.simulate(robot, short, substeps=10, plant="elastic"))
    # A run's own key wins over the batch's plant.
    both = cspr.simulate_batch(robot, [{"scenario": short, "plant": "cspr"}], progress=False,
                               plant="elastic")
    assert list(both["plant"]) == ["cspr"]
    assert both["max_error_3d"][0] == out["max_error_3d"][0]


def test_bad_plant_and_offset_are_refused(short):
    robot = cspr.Robot.paper()
    with pytest.raises(cspr.InvalidInputError, match="plant"):
        cspr.simulate_batch(robot, [{}], progress=False, plant="mujoco")
    with pytest.raises(cspr.InvalidInputError, match=r"runs\[1\].*plant") as e:
        cspr.simulate_batch(robot, [{}, {"plant": "rigid"}], progress=False)
    assert e.value.row == 1
    with pytest.raises(cspr.InvalidInputError, match=r"runs\[0\].*q0_offset") as e:
        cspr.simulate_batch(robot, [{"scenario": short, "q0_offset": [0, 0, 1e-3, 0]}],
                            progress=False, plant="elastic")
    assert e.value.field == "q0_offset"


def test_dask_client_runs_elastic_batches(short):
    distributed = pytest.importorskip(
        "distributed", reason="dask.distributed is not installed (pip install cspr[dask])"
    )
    robot = cspr.Robot.paper()
    runs = runs_of(short)
    local = cspr.simulate_batch(robot, runs, progress=False, plant="elastic")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = cspr.simulate_batch(robot, runs, progress=False, plant="elastic",
                                     client=client, chunk_size=2)
    assert local.keys() == remote.keys()
    for key in local:
        assert local[key].tobytes() == remote[key].tobytes(), key
