"""Interrupts: SIGTERM and SIGINT stop a sweep within seconds with one line and exit 143 / 130, and no
worker process survives it; nothing half-written is left in the output folder."""
import contextlib
import os
import signal
import subprocess
import sys
import time

import pytest

BIN = os.path.join(os.path.dirname(sys.executable), "bounding")


def _children(pid):
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout.split()
    return [int(c) for c in out]


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as fh:  # a zombie is dead
        return fh.read().split()[2] != "Z"


@contextlib.contextmanager
def _reaped(proc):
    """Whatever the test finds, the command's whole session is killed afterwards: a failure leaves no
    process to load the runs after it."""
    try:
        yield
    finally:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(10)


POOL_SCRIPT = """
import os, signal, sys, threading, time
from bounding.numerics.pool import parallel_map
from bounding.cli.main import entry  # noqa: F401 - the command line's handlers are not needed here
def slow(x):
    time.sleep(60)
    return x
def deliver():  # once the pool's threads are up: the signal to one of them, not to the main thread
    time.sleep(2.0)
    others = [t for t in threading.enumerate() if t is not threading.main_thread() and t.name != 'deliver']
    print(os.getpid(), flush=True)
    signal.pthread_kill(others[0].ident, signal.SIGINT)
threading.Thread(target=deliver, name='deliver', daemon=True).start()
try:
    parallel_map(slow, range(4), workers=2)
except KeyboardInterrupt:
    print('interrupted', flush=True)
    sys.exit(130)
"""


def test_a_ctrl_c_given_to_one_of_the_pools_threads_still_stops_the_map_within_a_second():
    """The kernel gives a process's signal to any of its threads; one given to the pool's queue-management
    thread used to leave the main thread waiting for the next result (the figures sweep under load: minutes)."""
    t0 = time.time()
    proc = subprocess.run([sys.executable, "-c", POOL_SCRIPT], capture_output=True, text=True, timeout=50)
    assert proc.returncode == 130 and proc.stdout.strip().endswith("interrupted"), proc.stderr
    assert time.time() - t0 < 20  # 2 s to the signal, then at most pool.POLL to the handler and the clean-up


def test_the_pools_workers_die_with_a_parent_that_is_killed_outright():
    proc = subprocess.Popen([sys.executable, "-c", POOL_SCRIPT.replace("time.sleep(2.0)", "time.sleep(600)")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    with _reaped(proc):
        deadline = time.time() + 30
        while len(_children(proc.pid)) < 2 and time.time() < deadline:
            time.sleep(0.2)
        workers = _children(proc.pid)
        assert len(workers) == 2, "the pool started no workers"
        proc.kill()  # SIGKILL: no clean-up of its own runs
        proc.wait(10)
        deadline = time.time() + 10
        while [w for w in workers if _alive(w)] and time.time() < deadline:
            time.sleep(0.1)
        assert not [w for w in workers if _alive(w)]


@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_stops_the_figures_sweep_and_leaves_no_worker(tmp_path, sig, code):
    proc = subprocess.Popen([BIN, "figures", "--out", str(tmp_path / "figs")], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env=os.environ | {"BOUNDING_COMPILE": "0"})  # interrupted: nothing worth compiling
    with _reaped(proc):
        deadline = time.time() + 60
        while len(_children(proc.pid)) < 2 and time.time() < deadline:  # the pool's workers are up
            time.sleep(0.2)
        workers = _children(proc.pid)
        assert workers, "the sweep started no worker"
        time.sleep(1.0)
        t0 = time.time()
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == code and time.time() - t0 < 10
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith("bounding: computing")]  # progress
    assert len(lines) == 1 and "nothing half-written" in lines[0], err
    time.sleep(0.5)
    assert not [w for w in workers if _alive(w)]
    assert not (tmp_path / "figs").exists() or not list((tmp_path / "figs").glob(".*.part"))


def test_a_ctrl_c_after_the_answer_is_out_neither_kills_the_command_nor_changes_its_exit_status():
    """Python restores SIGINT's default action late in its shutdown: a Ctrl-C then killed the process with no
    message and exit status -2 (seen as an atlas ended). The command ignores it once its answer is out."""
    script = ("import os, signal, sys, time\n"
              "sys.argv = ['bounding', 'thresholds', '--json']\n"
              "from bounding.cli.main import entry\n"
              "code = entry()\n"
              "os.kill(os.getpid(), signal.SIGINT)\n"
              "time.sleep(0.2)\n"
              "sys.exit(code)\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stdout.strip().startswith("{") and done.stderr == ""
