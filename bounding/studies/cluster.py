"""The embedded Dask cluster of an atlas (bounding.studies.atlas): its workers started quietly, the cluster started
again where a worker died while starting, and the run ended where a worker's start-up hangs."""
from __future__ import annotations

import os
import sys
import time

from bounding.numerics.budget import check, remaining

# The embedded cluster's housekeeping, which shares the cores with the lines: the workers' statistical profiler
# (it samples the running task's stack every 10 ms), the event loops' 20 ms tick monitor, the 0.5 s system
# monitor. With the defaults, two idle workers and the scheduler took 0.25-0.3 s of CPU a second; with these,
# 0.15 s (measured over 100 sleeping tasks).
QUIET_CLUSTER = {"distributed.worker.profile.enabled": False, "distributed.admin.tick.interval": "1s",
                 "distributed.admin.system-monitor.interval": "2s"}


CLUSTER_STARTS = 3  # a worker that dies while the embedded cluster starts ends that start: up to this many
WORKER_START = 60.0  # s: a worker not started within this (a start-up that hangs) ends the run (a start takes 2-5 s)


class ClusterError(RuntimeError):
    """The embedded Dask cluster did not start: its workers died, or hung, while starting."""


def local_cluster(workers, show):
    """The embedded LocalCluster, started again (after one line on stderr) where a worker died while it
    started ("Nanny failed to start"); a worker that dies later is the scheduler's to replace. A worker whose
    start-up hangs ends the run after WORKER_START s (within the time budget), and is not started again."""
    import logging

    from dask.distributed import LocalCluster  # with the cluster only: 0.6 s to import (2.2 s cold)

    for attempt in range(1, CLUSTER_STARTS + 1):
        limit, t0 = min(WORKER_START, max(remaining(), 0.1)), time.monotonic()
        try:
            # ":0": the scheduler's HTTP server on a free port (the default 8787 would warn on stderr whenever
            # another cluster holds it); the dashboard (bokeh) on it only where someone can look at it;
            # death_timeout: the nanny's wait for its worker to start
            return LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                                dashboard_address=":0", scheduler_kwargs={"dashboard": show},
                                silence_logs=logging.CRITICAL, death_timeout=limit)
        except (RuntimeError, AssertionError) as exc:  # the cluster closed what it had started before raising
            logging.getLogger("distributed").setLevel(logging.CRITICAL)  # its stray workers reaped at exit silently
            check()  # the time budget spent while it started
            if time.monotonic() - t0 >= limit:  # (distributed asserts on the worker that timed out)
                raise ClusterError(f"a Dask worker did not start within {limit:g} s: its start-up hangs (a "
                                   "preload, an unreachable file system?)") from None
            if attempt == CLUSTER_STARTS:
                raise ClusterError(f"the Dask cluster failed to start {CLUSTER_STARTS} times: a worker died while "
                                   f"it started ({exc})") from None
            print(f"bounding: a worker died while the Dask cluster started ({exc}); starting it again "
                  f"({attempt + 1} of {CLUSTER_STARTS})", file=sys.stderr)
