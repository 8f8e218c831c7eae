"""Where a sweep's points run: a Dask LocalCluster sized to this machine, or an existing
scheduler (started by hand, or a dask-jobqueue cluster) given by its address."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

#: Seconds to wait for an existing scheduler to answer before giving up.
CONNECT_TIMEOUT = 10

#: The local cluster's settings: no statistical profiler and slow monitor ticks. They feed
#: the dashboard, which is off, and by taking the GIL from a run's Python step loop every few
#: milliseconds they cost 10-30 % of each point's time.
QUIET_WORKERS = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
}


class ClusterError(Exception):
    """The cluster could not be set up or reached; the message is one line for the user."""


def check_target(scheduler, workers: int | None) -> None:
    if scheduler is not None and workers is not None:
        raise ClusterError("--workers sizes the local cluster; with --scheduler the "
                           "scheduler's own workers run the points")


@contextmanager
def connect(scheduler=None, workers: int | None = None) -> Iterator:
    """A ``distributed.Client``: on ``scheduler`` (an address such as ``tcp://host:8786``, or
    a cluster object such as dask-jobqueue's) if given, else on a LocalCluster of ``workers``
    single-threaded worker processes (default: one per core), each under a nanny that
    restarts it if it dies. Closes what it started."""
    import dask
    from distributed import Client, LocalCluster

    check_target(scheduler, workers)
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, ValueError, TypeError) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ClusterError(f"cannot reach the Dask scheduler at {scheduler}: "
                               f"{reason}") from None
        with client:
            yield client
        return
    n = workers or os.cpu_count() or 1
    # One thread per worker: a point's own parallelism is its config's run.threads.
    with dask.config.set(QUIET_WORKERS), LocalCluster(
            n_workers=n, threads_per_worker=1, processes=True,
            dashboard_address=None) as cluster, Client(cluster) as client:
        yield client
