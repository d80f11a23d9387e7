"""Design atlases (bounding.studies.atlas): the store's shape and contract, resumption, determinism across
schedulers, a worker killed mid-run, an interrupted run completed by the next, and grids that must not
share a store."""
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import psutil
import pytest
import xarray as xr

from bounding.studies import atlas as AT
from bounding.cli.main import main, parser

GRID = ["--model", "flexible", "--n", "1", "--energy", "260:340:3", "--kt", "60:900:5"]


def _atlas(capsys, *argv):
    code = main(["atlas", *argv, "--json"])
    out, err = capsys.readouterr()
    return code, (json.loads(out) if out else None), err


def _values(path):
    ds = xr.open_zarr(path).load()
    return {k: ds[k].values for k in ds.data_vars}


def _same(a, b):
    assert sorted(a) == sorted(b)
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=True), k


def _synchronous(grid, path) -> dict:
    """The atlas of `grid` computed in this process into `path` with Dask's synchronous scheduler; its summary."""
    return AT.build(AT.spec_from_args(parser().parse_args(["atlas", *grid, "--store", path])), path,
                    scheduler="synchronous")


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The grid computed in this process with Dask's synchronous scheduler."""
    path = str(tmp_path_factory.mktemp("atlas") / "reference.zarr")
    summary = _synchronous(GRID, path)
    assert summary["computed"] == summary["points"] == 15 and summary["failed"] == 0
    return path


def test_axes_are_log_spaced_for_kt_and_linear_otherwise_and_refused_with_the_syntax():
    assert np.allclose(AT.parse_axis("--kt", "10:1000:3", log=True), [10, 100, 1000])
    assert np.allclose(AT.parse_axis("--energy", "200:400:3"), [200, 300, 400])
    assert AT.parse_axis("--energy", "300").tolist() == [300.0]
    for bad in ("1:2", "a:b:3", "1:2:0", "2:1:3", "nan", "1:2:1e9"):
        with pytest.raises(ValueError, match=r"--energy must be"):
            AT.parse_axis("--energy", bad, bounds=(0, 1e7))


def test_the_store_opens_as_one_dataset_with_the_axes_as_dimensions_and_the_orbit_numbers(reference):
    ds = xr.open_zarr(reference)
    assert ds["period"].dims == ("energy", "kt") and ds.sizes == {"energy": 3, "kt": 5, "special": AT.SPECIAL}
    for name in ("period", "impulse", "apex_height", "largest_floquet_modulus", "success", "admissible",
                 "impulse_ratio", "rigid_impulse", "status"):
        assert name in ds
    assert {"parameters", "toolkit_version", "command", "atlas"} <= set(ds.attrs)
    assert np.all(ds["done"].values == 1)
    # every stored orbit is the orbit the API gives at that grid point
    from bounding.flexible.orbit import solve_orbit

    E, kt = float(ds["energy"][1]), float(ds["kt"][2])
    o = solve_orbit(kt, 1, energy=E, phi_guess=float(ds["phi"].sel(energy=E, kt=kt)))
    assert float(ds["period"].sel(energy=E, kt=kt)) == pytest.approx(o.period, rel=1e-9)
    assert float(ds["impulse_ratio"].sel(energy=E, kt=kt)) < 1  # the flexible body's impulse is the smaller


def test_a_rerun_skips_everything_and_another_grid_is_refused(reference, capsys):
    code, summary, _ = _atlas(capsys, *GRID, "--store", reference, "--scheduler", "synchronous")
    assert code == 0 and summary["computed"] == 0 and summary["skipped"] == summary["points"] == 15
    assert set(summary) >= {"store", "points", "computed", "skipped", "failed", "seconds"}
    code, summary, err = _atlas(capsys, *GRID[:-1], "60:900:6", "--store", reference)
    assert code == 2 and summary is None and "holds another atlas grid" in err


@pytest.mark.parametrize("schema", [0, None])
def test_a_store_of_another_schema_is_refused_not_mixed(reference, tmp_path, capsys, schema):
    """The store records its layout's schema (and the toolkit's version); one of another schema, or of none (a
    store older than the schema), is refused in one line, exit 2, and left as it was."""
    import shutil

    import zarr

    assert xr.open_zarr(reference).attrs["schema"] == 1
    store = str(tmp_path / "old.zarr")
    shutil.copytree(reference, store)
    group = zarr.open_group(store, mode="r+")
    attrs = dict(group.attrs) | {"toolkit_version": "0.0.1"}
    if schema is None:
        attrs.pop("schema")
    else:
        attrs["schema"] = schema
    group.attrs.clear()
    group.attrs.update(attrs)
    zarr.consolidate_metadata(store)
    before = sorted((p.relative_to(store).as_posix(), p.stat().st_size) for p in pathlib.Path(store).rglob("*"))
    code, summary, err = _atlas(capsys, *GRID, "--store", store, "--scheduler", "synchronous")
    assert code == 2 and summary is None and len(err.strip().splitlines()) == 1, err
    assert f"schema {schema if schema is not None else 'none'} (written by bounding 0.0.1)" in err
    assert "writes schema 1" in err
    assert sorted((p.relative_to(store).as_posix(), p.stat().st_size) for p in pathlib.Path(store).rglob("*")) == before


def test_a_lines_chunks_are_fsynced_before_its_done_flag(tmp_path, monkeypatch):
    """LineWriter: every chunk file fsynced before it is renamed, the folders after, the done flag last."""
    from bounding.studies import atlas_store

    path = str(tmp_path / "s.zarr")
    spec = AT.spec_from_args(parser().parse_args(["atlas", *GRID, "--store", path]))
    atlas_store.open_or_create(spec, path, "test")
    calls = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(os, "fsync", lambda fd: (calls.append(("fsync", os.readlink(f"/proc/self/fd/{fd}"))),
                                                 real_fsync(fd))[1])
    monkeypatch.setattr(os, "replace", lambda a, b: (calls.append(("replace", b)), real_replace(a, b))[1])
    result = AT.run_line(spec, (0,))
    atlas_store.write_line(spec, path, result)
    done = [i for i, (what, where) in enumerate(calls) if what == "replace" and "/done/" in where][0]
    data = [i for i, (what, where) in enumerate(calls) if what == "replace" and "/done/" not in where]
    assert data and max(data) < done
    for i in data + [done]:  # the file fsynced just before its rename
        assert calls[i - 1][0] == "fsync" and calls[i - 1][1].endswith(".writing")
    synced_folders = [where for what, where in calls[max(data) + 1:done] if what == "fsync"]
    assert {os.path.dirname(calls[i][1]) for i in data} <= set(synced_folders)
    assert calls[-1] == ("fsync", os.path.dirname(calls[done][1]))


def _descendants(pid):
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def _workers(pid):
    """The Dask worker processes under the atlas command (spawned interpreters)."""
    return [p for p in _descendants(pid) if "multiprocessing" in " ".join(p.cmdline()) and
            "resource_tracker" not in " ".join(p.cmdline())]


def _start(store, workers=2, env=None, grid=GRID):
    return subprocess.Popen([sys.executable, "-m", "bounding.cli", "atlas", *grid, "--store", store, "--workers",
                             str(workers), "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env)


def _wait_for_workers(proc, count, timeout=60):
    t0 = time.time()
    while time.time() - t0 < timeout:
        found = _workers(proc.pid)
        if len(found) >= count:
            return found
        time.sleep(0.1)
    raise AssertionError("the LocalCluster started no workers")


def _wait_for_a_line(store, timeout=120):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if os.path.exists(store) and xr.open_zarr(store)["done"].values.sum() >= 1:
            return
        time.sleep(0.1)
    raise AssertionError("no line was written")


def test_a_worker_that_dies_at_start_up_and_one_killed_mid_run_are_survived(tmp_path):
    """Two faults in one run. The first worker to start dies during its start-up (a Dask preload that exits
    the process once, before the worker has joined): the cluster's start fails ('Nanny failed to start'),
    is begun again with one line on stderr. Then, once a line is in the store and the others are in
    flight, a worker is SIGKILLed: its task is retried. The atlas equals the one computed without faults,
    and stderr holds nothing but the start-up's line. Nine lines (energies): with GRID's three, the run could
    end between the first line's write and the kill, leaving no worker to kill (1 run in 3 of the suite)."""
    preload, marker = tmp_path / "die_once.py", tmp_path / "died"
    preload.write_text(f"import os, pathlib\nmarker = pathlib.Path({str(marker)!r})\nif not marker.exists():\n"
                       "    marker.touch()\n    os._exit(1)\n")
    store, grid = str(tmp_path / "faults.zarr"), GRID[:5] + ["260:340:9"] + GRID[6:]
    proc = _start(store, workers=2, env=os.environ | {"DASK_DISTRIBUTED__WORKER__PRELOAD": json.dumps([str(preload)])},
                  grid=grid)
    try:
        _wait_for_workers(proc, 2)
        _wait_for_a_line(store)  # the cluster is up; the other lines are in flight on the workers
        victims = _workers(proc.pid)
        assert victims, "the run ended before a worker could be killed"
        victims[0].kill()
        out, err = proc.communicate(timeout=240)
    finally:  # a failed wait leaves no atlas command or worker running
        if proc.poll() is None:
            for child in _descendants(proc.pid):
                child.kill()
            proc.kill()
            proc.wait()
    assert marker.exists() and proc.returncode == 0, err
    summary = json.loads(out)
    assert summary["computed"] == 45 and summary["failed"] == 0
    lines = err.splitlines()
    assert len(lines) == 1 and "a worker died while the Dask cluster started" in lines[0] and "(2 of 3)" in lines[0], err
    path = str(tmp_path / "reference.zarr")  # the same nine lines with Dask's synchronous scheduler
    _synchronous(grid, path)
    _same(_values(store), _values(path))


def test_a_worker_whose_start_up_hangs_ends_the_run_with_one_line_and_leaves_no_process(tmp_path):
    """A Dask preload that never returns: the worker it starts never joins. The atlas waits for it WORKER_START
    seconds (5 here, 60 by default), then ends with exit 3 and one line naming the hang, without starting the
    cluster again; no worker is left running. It had waited forever."""
    hang, pids = tmp_path / "hang.py", tmp_path / "pids"
    hang.write_text(f"import os, time\nwith open({str(pids)!r}, 'a') as f:\n    f.write(f'{{os.getpid()}}\\n')\n"
                    "time.sleep(10**6)\n")
    code = ("import sys\nimport bounding.studies.cluster as C\nC.WORKER_START = 5.0\n"
            "from bounding.cli.main import main\n"
            f"sys.exit(main(['atlas', *{GRID!r}, '--store', {str(tmp_path / 'hang.zarr')!r}, '--workers', '2']))\n")
    t0 = time.monotonic()
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env=os.environ | {"DASK_DISTRIBUTED__WORKER__PRELOAD": json.dumps([str(hang)])})
    assert out.returncode == 3 and time.monotonic() - t0 < 60, out.stderr
    assert out.stderr.splitlines() == ["bounding: a Dask worker did not start within 5 s: its start-up hangs (a preload, "
                                       "an unreachable file system?); no result, nothing half-written"], out.stderr
    started = [int(v) for v in pids.read_text().split()]
    alive = []
    for pid in started:
        try:
            alive.append(psutil.Process(pid))
        except psutil.NoSuchProcess:
            pass
    assert started and not psutil.wait_procs(alive, timeout=10)[1]  # each gone (at most a moment after the run)


def test_a_worker_killed_while_the_writer_writes_a_line_is_survived(reference, tmp_path, monkeypatch):
    """The third moment: a worker SIGKILLed by the writer itself between two chunk files of the first line it
    writes (that line half on disk, the other lines in flight on the workers). The write goes on, the lost
    tasks are recomputed on the replacement worker, and the store equals the one written without faults."""
    from bounding.studies import atlas_store

    store = str(tmp_path / "writer.zarr")
    spec = AT.spec_from_args(parser().parse_args(["atlas", *GRID, "--store", store]))
    killed = []
    real_put = atlas_store.LineWriter._put

    def put_and_kill(self, name, index, values):
        folder = real_put(self, name, index, values)
        if not killed and name != "done":  # after the line's first chunk, before its others and its flag
            workers = _workers(os.getpid())
            assert workers, "no Dask worker under this process"
            workers[0].kill()
            workers[0].wait(30)
            killed.append(workers[0].pid)
        return folder

    monkeypatch.setattr(atlas_store.LineWriter, "_put", put_and_kill)
    summary = AT.build(spec, store, workers=2)
    assert killed and summary["computed"] == 15 and summary["failed"] == 0, summary
    _same(_values(store), _values(reference))


def test_an_interrupted_atlas_on_a_terminal_names_its_dashboard_and_leaves_a_store_the_next_run_completes(
        reference, tmp_path, capsys):
    """Run with its stderr on a pseudo-terminal, `bounding atlas` prints one line with the scheduler and the
    address of Dask's dashboard (bokeh is installed; piped, as in the other tests, it prints none). SIGINT
    once a line is in the store: nothing is left running, and the next run (synchronous here, one worker
    there, two in the test above) completes the store to the reference, value for value."""
    import pty
    import threading

    leader, follower = pty.openpty()
    chunks = []

    def drain():  # the terminal read as it is written (a full one would block the writer)
        while True:
            try:
                data = os.read(leader, 4096)
            except OSError:  # the terminal closed with the process
                return
            if not data:
                return
            chunks.append(data)

    store = str(tmp_path / "interrupted.zarr")
    proc = subprocess.Popen([sys.executable, "-m", "bounding.cli", "atlas", *GRID, "--store", store, "--workers", "1",
                             "--json"], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=follower, text=True)
    os.close(follower)
    reader = threading.Thread(target=drain, daemon=True)
    reader.start()
    _wait_for_workers(proc, 1)
    _wait_for_a_line(store)  # interrupt once at least one line is in the store
    children = _descendants(proc.pid)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=60)
    reader.join(timeout=10)
    os.close(leader)
    text = b"".join(chunks).decode(errors="replace")
    assert proc.returncode in (0, 130), text  # 0: it finished before the signal arrived
    lines = [ln for ln in text.splitlines() if "dashboard:" in ln]
    assert len(lines) == 1 and "http://127.0.0.1:" in lines[0] and "tcp://" in lines[0], text
    time.sleep(0.5)
    assert not [c for c in children if c.is_running() and c.status() != psutil.STATUS_ZOMBIE]
    done = int(xr.open_zarr(store)["done"].values.sum())
    code, summary, _ = _atlas(capsys, *GRID, "--store", store, "--scheduler", "synchronous")
    assert code == 0 and summary["skipped"] == 5 * done and summary["computed"] == 15 - 5 * done
    _same(_values(store), _values(reference))


def test_atlas_plot_draws_the_maps(reference, tmp_path, capsys):
    assert main(["atlas-plot", reference, "--out", str(tmp_path)]) == 0
    png = tmp_path / "reference.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_each_line_is_stored_as_its_task_computed_it(reference):
    """The writer (atlas_store.LineWriter) puts every variable of a line where the axes say, in its dtype."""
    ds = xr.open_zarr(reference).load()
    spec = AT.spec_from_args(parser().parse_args(["atlas", *GRID, "--store", reference]))
    line = AT.run_line(spec, (2,))
    for name, values in line["values"].items():
        assert np.array_equal(ds[name].values[2], values, equal_nan=True), name
    assert np.array_equal(ds["special_kt"].values[2], line["special_kt"], equal_nan=True)
    assert ds["done"].dtype == np.int8 and ds["period"].dtype == np.float64


def test_the_writers_chunk_files_give_the_values_zarrs_setitem_gives_and_it_is_the_one_writer(tmp_path):
    """The writer's own chunk files (the store's uncompressed layout, one line a chunk) and Zarr's setitem (the
    writer's path for any other layout) store every line of a two-line-axis grid where the axes say, value
    for value (an all-NaN line too); a second writer of the same store is refused while the first is open."""
    from bounding.studies.atlas_store import SPECIAL, LineWriter, StoreBusy, open_or_create

    grid = ["--model", "flexible", "--n", "1", "--energy", "260:340:3", "--m", "9:10:2", "--kt", "60:900:5"]
    spec = AT.spec_from_args(parser().parse_args(["atlas", *grid, "--store", "x"]))
    rng = np.random.default_rng(0)
    results = [{"index": ix, "values": {k: rng.random(5) if ix != (1, 1) else np.full(5, np.nan)  # no orbit
                                        for k in spec.variables()},
                "special_kt": rng.random(SPECIAL), "special_kind": rng.integers(0, 4, SPECIAL).astype(float)}
               for ix in spec.lines]
    stores = {}
    for raw in (True, False):
        path = str(tmp_path / f"raw_{raw}")
        open_or_create(spec, path, "test")
        writer = LineWriter(spec, path)
        assert all(writer.raw.values())  # every array of a new store has the layout the writer's files need
        with pytest.raises(StoreBusy, match="being written by another"):
            LineWriter(spec, path)
        writer.raw = dict.fromkeys(writer.raw, raw)
        for r in results:
            writer.write(r)
        writer.close()
        LineWriter(spec, path).close()  # free again
        stores[raw] = xr.open_zarr(path).load()
        assert not [f for f in os.listdir(path) if f.endswith(".writing")]
    ours, zarrs = stores[True], stores[False]
    for name in ours.data_vars:
        assert np.array_equal(ours[name].values, zarrs[name].values, equal_nan=True), name
    for r in results:
        for name, values in r["values"].items():
            assert np.array_equal(ours[name].values[r["index"]], values, equal_nan=True), (name, r["index"])
        assert np.array_equal(ours["special_kind"].values[r["index"]], r["special_kind"])
    assert ours["done"].values.all() and np.isnan(ours["impulse"].values[1, 1]).all()
