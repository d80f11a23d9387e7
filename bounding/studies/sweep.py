"""Sweeps of independent tasks (families, gaits, gait families) in a process pool over all cores,
with a progress bar on a terminal; results come back in the order of the tasks."""
from __future__ import annotations

import math
import os
import signal
from concurrent.futures import ProcessPoolExecutor, as_completed

from bounding.numerics.budget import check, remaining
from bounding.numerics.progress import progress


def run_task(task):
    """One task of a sweep: ("family", kwargs), ("gait", kwargs), ("gait_family", kwargs) or ("asymmetry",
    kwargs): a split of fore/hind parameters (bounding.studies.asymmetry_figure)."""
    kind, kwargs = task
    if kind == "family":
        from bounding.flexible.family import family

        return family(**kwargs)
    if kind == "gait":
        from bounding.gait import solve_gait

        return solve_gait(raise_on_failure=False, **kwargs)
    if kind == "gait_family":
        from bounding.gait import gait_family

        return gait_family(**kwargs)
    if kind == "asymmetry":
        from bounding.studies.asymmetry_figure import members_along_split

        return members_along_split(**kwargs)
    raise ValueError(f"unknown sweep task {kind!r}")


def sweep(tasks, workers=None, desc="families"):
    """Run independent tasks [(kind, kwargs), ...] (see run_task) over `workers` processes (default: all
    cores; 1: in this process)."""
    if not tasks:
        return []
    workers = workers or os.cpu_count() or 1
    bar = progress(len(tasks), desc)
    results = [None] * len(tasks)
    if workers == 1 or len(tasks) == 1:
        for i, t in enumerate(tasks):
            check()
            results[i] = run_task(t)
            bar.update(1)
    else:
        pool = ProcessPoolExecutor(max_workers=min(workers, len(tasks)), initializer=_worker_signals)
        try:
            futures = {pool.submit(run_task, t): i for i, t in enumerate(tasks)}
            for fut in as_completed(futures, timeout=remaining() if remaining() < math.inf else None):
                results[futures[fut]] = fut.result()
                bar.update(1)
        except TimeoutError:  # as_completed waited out the time budget
            _terminate(pool)
            check()
            raise
        except BaseException:  # an interrupt, a spent budget or a failed task: leave no worker behind
            _terminate(pool)
            raise
        pool.shutdown()
    bar.close()
    return results


def _worker_signals():
    """Workers leave interrupts to the parent (which terminates them) and die quietly on SIGTERM."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _terminate(pool: ProcessPoolExecutor):
    """Cancel what has not started, terminate the workers and reap them."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        proc.terminate()
    for proc in processes:
        proc.join(timeout=5)
        if proc.is_alive():
            proc.kill()
            proc.join(timeout=5)
