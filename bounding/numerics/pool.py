"""Independent calls over a process pool: results in the order of the items, the time budget kept, and on an
interrupt, a spent budget or a failed call no worker left behind. Workers are forked, so they start with the
compiled functions the parent has loaded, and die with it."""
from __future__ import annotations

import math
import multiprocessing
import os
import signal
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from bounding.numerics.budget import check, remaining


def cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


_in_worker = False  # set in the pool's workers: a parallel_map inside one runs in that worker


def parallel_map(fn, items, workers=None, bar=None) -> list:
    """[fn(item) for item in items] over `workers` processes (default: every core; 1, one item, or a call from
    inside a pool's worker, whose siblings already hold the cores: in this process); bar.update(1) after each
    result."""
    items = list(items)
    workers = 1 if _in_worker else min(workers or cores(), len(items))
    results = [None] * len(items)
    if workers <= 1:
        for i, item in enumerate(items):
            check()
            results[i] = fn(item)
            if bar is not None:
                bar.update(1)
        return results
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_worker_signals,
                               mp_context=multiprocessing.get_context("fork"))
    try:
        futures = {pool.submit(fn, item): i for i, item in enumerate(items)}
        pending = set(futures)
        while pending:
            # in slices of POLL: a signal that the kernel gave one of the pool's threads leaves the main
            # thread's wait uninterrupted, its handler pending until the main thread next runs (a Ctrl-C
            # once waited for the next result, minutes under load); the budget between results too
            done, pending = wait(pending, timeout=min(POLL, max(remaining(), 0.0)), return_when=FIRST_COMPLETED)
            for fut in done:
                results[futures[fut]] = fut.result()
                if bar is not None:
                    bar.update(1)
            if pending and remaining() <= 0:
                raise TimeoutError
    except TimeoutError:  # the time budget is spent
        _terminate(pool)
        check()
        raise
    except BaseException:  # an interrupt, a spent budget or a failed call: leave no worker behind
        _terminate(pool)
        raise
    pool.shutdown()
    return results


POLL = 0.25  # s: the longest a signal's handler waits in the main thread while the workers compute


def _worker_signals():
    """Workers leave interrupts to the parent (which terminates them), die quietly on SIGTERM, and are sent
    SIGTERM when the parent dies, however it dies (Linux's PR_SET_PDEATHSIG): none is left computing for
    no one."""
    global _in_worker
    _in_worker = True
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    parent = os.getppid()
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):  # not Linux: the parent's clean-up alone
        return
    if os.getppid() != parent:  # the parent died before the request was in place
        os._exit(0)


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
