"""Interrupts: SIGTERM and SIGINT stop a sweep within seconds with one line and exit 143 / 130, and no
worker process survives it; nothing half-written is left in the output folder."""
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


@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_stops_the_figures_sweep_and_leaves_no_worker(tmp_path, sig, code):
    proc = subprocess.Popen([BIN, "figures", "--out", str(tmp_path / "figs")], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            env=os.environ | {"BOUNDING_COMPILE": "0"})  # interrupted: nothing worth compiling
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
