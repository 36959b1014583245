"""cspr.simulate_batch(..., client=client) on a Dask LocalCluster of two
worker processes: the same results as the local batch bit for bit, in
input order, whatever the chunking; a killed worker loses no run; failed
runs and failed chunks are reported by index; bad input raises."""


import operator
import os
import signal

import numpy as np
import pytest

import cspr

distributed = pytest.importorskip(
    "distributed", reason="dask.distributed is not installed (pip install cspr[dask])"
)



@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()



def sweep(short, n, seed=7):
    """n runs with random payloads, model errors and gains; run 5 starts
    outside the frame (a failed run), run 8 stops on slack."""
    rng = np.random.default_rng(seed)
    runs = []
    for i in range(n):
        run = {
            "scenario": short,
            "payloads": [float(rng.uniform(0.0, 0.5))],
            "model_error": {"mass": float(rng.uniform(-0.1, 0.1))},
            "substeps": int(rng.integers(1, 3)),
        }
        if i % 3 == 0:
            run["crossover"] = float(rng.uniform(200.0, 300.0))
        runs.append(run)
    if n > 5:
        runs[5]["q0_offset"] = [0.0, 0.0, 1.0, 0.0]
    if n > 8:
        runs[8].update(on_slack="stop", tension_min=15.0)
    return runs


def assert_same(a, b):
    assert a.keys() == b.keys()
    for key in a:
        if key == "logs":
            assert len(a[key]) == len(b[key])
            for x, y in zip(a[key], b[key]):
                assert (x is None) == (y is None)
                if x is not None:
                    for name in ("t", "q", "tau", "tension", "segment"):
                        assert getattr(x, name).tobytes() == getattr(y, name).tobytes(), name
                    assert x.summary() == y.summary()
            continue
        assert a[key].dtype == b[key].dtype, key
        assert a[key].shape == b[key].shape, key
        assert a[key].tobytes() == b[key].tobytes(), key


@pytest.mark.parametrize("chunk_size", [None, 1, 4, 100])
def test_same_results_as_the_local_batch_bit_for_bit(client, robot, short, chunk_size):
    runs = sweep(short, 13)
    local = cspr.simulate_batch(robot, runs, progress=False, logs=True)
    remote = cspr.simulate_batch(
        robot, runs, client=client, chunk_size=chunk_size, progress=False, logs=True
    )
    assert_same(remote, local)
    # The failed run is reported in its row, the others ran.
    assert "outside the frame" in remote["error"][5]
    assert (np.delete(remote["error"], 5) == "").all()
    assert remote["stopped"][8] and not np.delete(remote["stopped"], 8).any()


def test_without_logs_and_with_worker_threads(client, robot, short):
    runs = sweep(short, 9, seed=3)
    local = cspr.simulate_batch(robot, runs, progress=False)
    assert_same(cspr.simulate_batch(robot, runs, client=client, threads=2, progress=False),
                local)


def test_empty_runs(client, robot):
    out = cspr.simulate_batch(robot, [], client=client, progress=False)
    assert_same(out, cspr.simulate_batch(robot, [], progress=False))


def test_progress_callable_and_bar(client, robot, short, capsys):
    seen = []
    runs = sweep(short, 7)
    cspr.simulate_batch(robot, runs, client=client, chunk_size=2,
                        progress=lambda done, total: seen.append((done, total)))
    assert [t for _, t in seen] == [7] * 4
    assert [d for d, _ in seen] == sorted(d for d, _ in seen) and seen[-1] == (7, 7)
    cspr.simulate_batch(robot, runs[:2], client=client, chunk_size=1, progress=True)
    assert "100%" in capsys.readouterr().out  # dask's text progress bar


def kill_one_worker(client):
    """Kills the process of one worker with SIGKILL (its nanny starts a new one)."""
    pids = client.run(os.getpid)
    pid = pids[sorted(pids)[0]]
    os.kill(pid, signal.SIGKILL)
    return pid


def test_a_worker_killed_mid_sweep_loses_no_run(client, robot, short):
    runs = sweep(short, 24, seed=11)
    local = cspr.simulate_batch(robot, runs, progress=False)
    killed = []

    def progress(done, total):
        if not killed:
            killed.append((done, kill_one_worker(client)))

    remote = cspr.simulate_batch(robot, runs, client=client, chunk_size=2, progress=progress)
    (done, pid), = killed
    assert done < len(runs)
    assert_same(remote, local)
    client.wait_for_workers(2, timeout=60)
    assert pid not in client.run(os.getpid).values()


class FailsOnTheWorker:
    """Pickles, but cannot be unpickled (on the worker)."""

    def __reduce__(self):
        return (operator.truediv, (1, 0))


def test_a_failed_chunk_marks_its_runs_and_keeps_the_others(client, robot, short):
    runs = sweep(short, 6, seed=5)
    local = cspr.simulate_batch(robot, runs, progress=False)
    runs[2] = dict(runs[2], payloads=FailsOnTheWorker())
    out = cspr.simulate_batch(robot, runs, client=client, chunk_size=2, progress=False)
    for k in (2, 3):
        # (the scheduler already fails to unpickle the task: dask's error names that)
        assert out["error"][k].startswith("chunk of runs 2..3 failed: ")
        assert "deserializ" in out["error"][k]
        assert np.isnan(out["max_error_3d"][k]) and out["steps"][k] == 0
    keep = [0, 1, 4, 5]
    for key in local:
        if key == "error":  # a wider string dtype: the chunk's message is long
            assert out[key][keep].tolist() == local[key][keep].tolist()
        else:
            assert local[key][keep].tobytes() == out[key][keep].tobytes(), key


def test_bad_run_raises_with_its_index_in_the_whole_list(client, robot, short):
    runs = sweep(short, 9)
    runs[7] = dict(runs[7], colour="red")
    with pytest.raises(TypeError, match=r"^runs\[7\]: unknown key 'colour'") as e:
        cspr.simulate_batch(robot, runs, client=client, chunk_size=3, progress=False)
    assert e.value.row == 7
    runs[7] = dict(sweep(short, 9)[7], payloads=[-1.0])
    with pytest.raises(cspr.InvalidInputError, match=r"^runs\[7\]: .*payloads\[0\]") as e:
        cspr.simulate_batch(robot, runs, client=client, chunk_size=3, progress=False)
    assert e.value.row == 7 and e.value.field == "payloads[0]"


@pytest.mark.parametrize(
    "kwargs, cls, match",
    [
        ({"chunk_size": 0}, cspr.InvalidInputError, "chunk_size"),
        ({"chunk_size": 2.5}, cspr.InvalidInputError, "chunk_size"),
        ({"progress": "yes"}, TypeError, "progress"),
    ],
)
def test_bad_arguments(client, robot, kwargs, cls, match):
    with pytest.raises(cls, match=match):
        cspr.simulate_batch(robot, [{}], client=client, **kwargs)


def test_bad_runs_and_clients(client, robot, short):
    with pytest.raises(TypeError, match=r"runs\[1\]: a run must be a dict"):
        cspr.simulate_batch(robot, [{}, 3], client=client)
    plan = short.plan(robot)
    with pytest.raises(TypeError, match=r"runs\[0\]: .*cspr.Scenario"):
        cspr.simulate_batch(robot, [{"scenario": plan}], client=client)
    with pytest.raises(TypeError, match="dask.distributed Client"):
        cspr.simulate_batch(robot, [{}], client="tcp://localhost:8786")
    with pytest.raises(TypeError, match="chunk_size"):
        cspr.simulate_batch(robot, [{}], chunk_size=3)
