"""``cspr.simulate_batch``: the Rust batch on this machine, or on a Dask
cluster when a ``client`` is given (see :mod:`cspr.dask`)."""

import functools

from . import _cspr

__all__ = ["simulate_batch"]


@functools.wraps(_cspr.simulate_batch)
def simulate_batch(robot, runs, *args, client=None, chunk_size=None, **kwargs):
    if client is None:
        if chunk_size is not None:
            raise TypeError("chunk_size applies to a Dask client only (client=None)")
        return _cspr.simulate_batch(robot, runs, *args, **kwargs)
    from .dask import simulate_batch_on

    return simulate_batch_on(client, robot, runs, *args, chunk_size=chunk_size, **kwargs)


simulate_batch.__doc__ = (_cspr.simulate_batch.__doc__ or "") + """

client: a dask.distributed Client; the runs then go out in chunks of
chunk_size runs (None: about four chunks per worker thread, at most 1000
runs each), each run by the Rust batch on a worker; see cspr.dask."""
