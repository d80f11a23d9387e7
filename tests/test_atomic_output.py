"""Atomic output (#13): under a file-size limit that stops a figure mid-write, the command fails with one
line and exit 3, and every file left in the folder is whole (no partial PNG or CSV, no temporary file)."""
import csv
import resource
import signal
import subprocess
import sys

import pytest


def _limit(nbytes):
    def apply():
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG instead
    return apply


@pytest.mark.parametrize("nbytes", [3_000, 40_000])
def test_a_write_cut_short_by_a_file_size_limit_leaves_only_whole_files(tmp_path, nbytes):
    out = tmp_path / "figs"
    run = subprocess.run([sys.executable, "-m", "bounding.cli", "figures", "--quick", "--only", "2", "--out", str(out)],
                         capture_output=True, text=True, timeout=120, preexec_fn=_limit(nbytes))
    assert run.returncode == 3, run.stderr
    errors = [ln for ln in run.stderr.splitlines() if "File too large" in ln]
    assert len(errors) == 1 and "Traceback" not in run.stderr, run.stderr
    left = sorted(p.name for p in out.iterdir()) if out.exists() else []
    assert out.exists() == bool(left)  # no empty folder left behind
    assert not [n for n in left if n.startswith(".") or n.endswith(".part")], left
    for name in left:  # whatever was renamed into place is complete
        data = (out / name).read_bytes()
        if name.endswith(".png"):
            assert data.endswith(b"IEND\xaeB`\x82"), name
        else:
            rows = list(csv.reader(data.decode().splitlines()))
            assert data.endswith(b"\n") and len({len(r) for r in rows}) == 1, name
    assert "fig2.png" not in left  # the PNG is larger than either limit: it never appears half-written
