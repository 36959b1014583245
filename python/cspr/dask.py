"""Batches of closed-loop runs on a Dask cluster (``pip install cspr[dask]``).

``cspr.simulate_batch(robot, runs, client=client)`` calls
:func:`simulate_batch_on`: the runs go out in chunks, each chunk runs on a
worker with the Rust batch (``cspr.simulate_batch`` there, without a
client), and the chunks' arrays come back concatenated in input order, so
the result has the same keys, dtypes and values as the local call, bit
for bit. A worker that dies mid-sweep costs nothing: the scheduler runs
its chunks again elsewhere.

A run that fails in the simulation has its message in ``error`` and NaN
figures, as locally. A chunk that fails as a whole (say its workers kept
dying) marks each of its runs failed with the chunk's error, and the other
chunks' runs are still returned. A bad run dict raises, as locally, with
its index in the whole list: ``runs[i]: ...``.

>>> from dask.distributed import Client  # doctest: +SKIP
>>> client = Client("tcp://scheduler:8786")  # doctest: +SKIP
>>> out = cspr.simulate_batch(robot, runs, client=client)  # doctest: +SKIP
"""

import re

import numpy as np

from . import _cspr
from ._check import integer, invalid, show
from .sim import progress_reporter

__all__ = ["simulate_batch_on", "default_chunk_size"]

#: Upper bound of the default chunk size, runs.
MAX_CHUNK = 1000


def default_chunk_size(runs: int, worker_threads: int) -> int:
    """About four chunks per worker thread (so that a slow or lost worker
    delays little), at most :data:`MAX_CHUNK` runs per chunk."""
    for name, v in (("runs", runs), ("worker_threads", worker_threads)):
        if integer(name, v) < 0:
            raise invalid(name, f"expected an integer >= 0, got {show(v)}")
    per = 4 * max(1, int(worker_threads))
    return max(1, min(MAX_CHUNK, -(-int(runs) // per)))  # ceil in integers: no overflow


def run_chunk(robot, runs, threads, logs, kwargs):
    """One chunk on a worker: the Rust batch, without progress output."""
    return _cspr.simulate_batch(robot, runs, threads=threads, progress=False, logs=logs,
                                **kwargs)


def _check_runs(runs):
    runs = list(runs)
    for i, run in enumerate(runs):
        if not isinstance(run, dict):
            raise TypeError(
                f"runs[{i}]: a run must be a dict of simulate() keyword arguments "
                f"and variations, got {run!r}"
            )
        if isinstance(run.get("scenario"), _cspr.Plan):
            raise TypeError(
                f"runs[{i}]: with a Dask client the scenario must be a cspr.Scenario "
                "(a cspr.Plan is not sent to workers; pass the Scenario it was planned from)"
            )
    return runs


def _chunk_size(client, n, chunk_size):
    if chunk_size is None:
        return default_chunk_size(n, sum(client.nthreads().values()))
    try:
        size = integer("chunk_size", chunk_size)
    except TypeError:
        size = 0
    if size < 1:
        raise invalid("chunk_size", f"expected an integer >= 1 or None, got {chunk_size!r:.60}")
    return size


def _in_whole(err, start):
    """A run-dict error of a chunk starting at run `start`, renamed to the
    run's index in the whole list."""
    row = getattr(err, "row", None)
    if not isinstance(row, int):
        return err
    message = re.sub(r"^runs\[\d+\]: ", "", str(err))
    new = type(err)(f"runs[{start + row}]: {message}")
    new.field = getattr(err, "field", None)
    new.row = start + row
    return new


def _is_input_error(err):
    return isinstance(err, (TypeError, _cspr.InvalidInputError)) and isinstance(
        getattr(err, "row", None), int
    )


def _failed(template, n, message):
    """`n` rows of failed runs shaped like the chunk result `template`."""
    out = {}
    for key, value in template.items():
        if key == "logs":
            out[key] = [None] * n
            continue
        shape = (n,) + value.shape[1:]
        if value.dtype.kind == "U":
            out[key] = np.full(shape, message if key == "error" else "")
        elif value.dtype.kind == "f":
            out[key] = np.full(shape, np.nan, dtype=value.dtype)
        else:
            out[key] = np.zeros(shape, dtype=value.dtype)
    return out


def _concatenate(parts):
    out = {}
    for key in parts[0]:
        if key == "logs":
            out[key] = [log for p in parts for log in p[key]]
        else:
            out[key] = np.concatenate([p[key] for p in parts])
    return out


def _progress_arg(progress):
    if progress is None or isinstance(progress, bool) or callable(progress):
        return progress
    raise TypeError(
        "progress must be True, False, None or a callable taking the fraction done "
        f"(or (finished, total)), got {progress!r:.60}"
    )


def _check_client(client):
    """`client` as a running dask.distributed Client: TypeError for another
    object, ``cspr.InvalidInputError`` naming ``client`` for a client that
    is closed or not connected."""
    if not hasattr(client, "submit") or not hasattr(client, "nthreads"):
        raise TypeError(f"client must be a dask.distributed Client, got {client!r:.80}")
    status = getattr(client, "status", "running")
    if status != "running":
        raise invalid(
            "client",
            f"the Dask client is {status!r}, not running (it was closed, or never connected); "
            "pass a connected Client",
        )
    return client


def simulate_batch_on(client, robot, runs, threads=1, progress=True, logs=False, *,
                      chunk_size=None, **kwargs):
    """``cspr.simulate_batch`` on the workers of the Dask ``client``.

    threads: Rust threads per chunk (default 1: the chunks themselves run
    in parallel on the workers' threads). progress: True shows dask's
    progress bar, a callable gets the fraction of the runs finished as
    chunks finish (last 1.0), or (runs finished, total) if it requires two
    positional arguments (:func:`cspr.sim.takes_counts`), False or None
    shows nothing. chunk_size: runs per chunk (None: see
    :func:`default_chunk_size`). Other arguments as ``cspr.simulate_batch``.
    """
    from distributed import as_completed
    from distributed import progress as dask_progress

    _check_client(client)
    progress = _progress_arg(progress)
    runs = _check_runs(runs)
    n = len(runs)
    report = progress_reporter(progress, n) if callable(progress) else None
    size = _chunk_size(client, n, chunk_size)
    starts = list(range(0, n, size))
    if not starts:
        out = run_chunk(robot, [], threads, logs, kwargs)
        if report is not None:
            report(0)  # as the local batch: the last call says done
        return out
    futures = [
        client.submit(run_chunk, robot, runs[s:s + size], threads, logs, kwargs, pure=False)
        for s in starts
    ]
    first = {f.key: s for f, s in zip(futures, starts)}
    results = {}
    try:
        if progress is True:
            dask_progress(futures)
        finished = 0
        for future in as_completed(futures):
            s = first[future.key]
            if future.status == "error":
                err = future.exception()
                if _is_input_error(err):
                    client.cancel(futures)
                    raise _in_whole(err, s) from None
                results[s] = err
            else:
                results[s] = future.result()
            finished += min(size, n - s)
            if report is not None:
                report(finished)
    except BaseException:
        client.cancel(futures)
        raise
    template = next((r for r in results.values() if isinstance(r, dict)), None)
    if template is None:
        raise next(iter(results.values()))
    parts = []
    for s in starts:
        r = results[s]
        if not isinstance(r, dict):
            r = _failed(template, min(size, n - s),
                        f"chunk of runs {s}..{min(s + size, n) - 1} failed: "
                        f"{type(r).__name__}: {r}")
        parts.append(r)
    return _concatenate(parts)
