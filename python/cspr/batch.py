"""``cspr.simulate_batch``: the Rust batch on this machine, or on a Dask
cluster when a ``client`` is given (see :mod:`cspr.dask`).

The progress callback has one contract, the same with and without a
client: ``progress(fraction)``, the fraction of the runs finished (0 to
1, last 1.0), as for ``cspr.simulate`` and ``cspr.track``. A callable that
requires two positional arguments is called ``progress(finished, total)``
instead (runs finished, runs in all), the form the Dask path published
first; :func:`cspr.sim.takes_counts` tells the two apart."""

import functools

from . import _cspr
from .sim import progress_reporter, takes_counts

__all__ = ["simulate_batch"]


@functools.wraps(_cspr.simulate_batch)
def simulate_batch(robot, runs, *args, client=None, chunk_size=None, **kwargs):
    if client is None:
        if chunk_size is not None:
            raise TypeError("chunk_size applies to a Dask client only (client=None)")
        progress = kwargs.get("progress", args[1] if len(args) > 1 else None)
        if callable(progress) and takes_counts(progress) and hasattr(runs, "__len__"):
            # The Rust batch reports finished / total exactly: give the counts back.
            total = len(runs)
            counts = progress_reporter(progress, total)

            def fraction(f):
                return counts(round(f * total))

            if "progress" in kwargs:
                kwargs["progress"] = fraction
            else:
                args = (args[0], fraction, *args[2:])
        return _cspr.simulate_batch(robot, runs, *args, **kwargs)
    from .dask import simulate_batch_on

    return simulate_batch_on(client, robot, runs, *args, chunk_size=chunk_size, **kwargs)


simulate_batch.__doc__ = (_cspr.simulate_batch.__doc__ or "") + """

progress (with or without client): a callable taking the fraction of the
runs finished, or one requiring two positional arguments, called with
(runs finished, total). client: a dask.distributed Client (running); the
runs then go out in chunks of chunk_size runs (None: about four chunks per
worker thread, at most 1000 runs each), each run by the Rust batch on a
worker; see cspr.dask."""
