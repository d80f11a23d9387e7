"""Compiled numerics (bounding.numerics.compiled): the C libraries give the answers of CasADi's virtual machine,
the toolkit runs (and says so once) without a C compiler, and a second process reuses the cache."""
import json
import math
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from bounding.numerics import compiled as CC

pytestmark = pytest.mark.xdist_group("gait")  # shares the compiled hop with test_gait.py

BIN = pathlib.Path(sys.executable).parent


def _without_a_compiler(cache, code: str) -> subprocess.CompletedProcess:
    """Python code run in a process with no C compiler on its PATH and an empty cache; it succeeded and said
    once that it runs the virtual machine."""
    env = {k: v for k, v in os.environ.items() if k not in ("CC", "BOUNDING_COMPILE")} | {  # compiling wanted
        "PATH": str(BIN), "BOUNDING_CACHE": str(cache)}
    out = subprocess.run([str(BIN / "python"), "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr
    assert len([ln for ln in out.stderr.strip().splitlines() if "no C compiler found" in ln]) == 1
    return out


def test_without_a_compiler_the_virtual_machine_gives_the_same_gait_and_says_so_once(tmp_path):
    """The hop's half-cycle residual, evaluated where the compiled solve converged and 1e-3 off it, gives the
    same numbers on CasADi's virtual machine in a process without a compiler, which says so once."""
    from bounding.gait import solve_gait
    from bounding.gait.segments import half_cycle, half_shooting

    hop = solve_gait(250.0, 300.0, 0.0, 0.0)
    key, wh = half_cycle(tuple(hop.segments), hop.w)
    points = [list(wh), list(np.asarray(wh) + 1e-3)]
    cond = [hop.E0, hop.xdot, hop.thetadot]
    args = dict(points=points, cond=cond, p=list(hop.p), key=key, steps=hop.steps)
    code = ("import json, numpy as np\n"
            "from bounding.gait.segments import half_shooting\n"
            f"a = json.loads({json.dumps(json.dumps(args))})\n"
            "G = half_shooting('flexible', a['key'], a['steps'])[0]\n"
            "print(json.dumps([np.array(G(w, a['cond'], a['p'])).ravel().tolist() for w in a['points']]))\n")
    out = _without_a_compiler(tmp_path, code)
    G = half_shooting("flexible", key, hop.steps)[0]
    for got, w in zip(json.loads(out.stdout), points):
        want = np.array(G(w, cond, hop.p)).ravel()
        assert np.allclose(got, want, rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(json.loads(out.stdout)[1])) > 1e-4  # off the solution: a comparison of real numbers
    assert not list(tmp_path.glob("*.so"))  # nothing was compiled


def test_a_second_process_reuses_the_cache_without_calling_the_compiler(tmp_path):
    if not CC.active():
        pytest.skip("no C compiler on this machine, or BOUNDING_COMPILE=0: the test above covers the fallback")
    log = tmp_path / "cc.log"
    wrapper = tmp_path / "cc"
    wrapper.write_text(f'#!/bin/sh\necho "$@" >> {log}\nexec {CC.compiler()} "$@"\n')
    wrapper.chmod(0o755)
    # a derived function compiled through the same cache as the gait's shooting systems (small: quick to build)
    code = ("from bounding.numerics import compiled as CC; import generated.flexible_body as F; "
            "f = CC.cached('flexible_flight_rhs', lambda: F.flight_rhs); "
            "print(repr(float(f([0.6, 0.1, 0.2, 0.3], [250, 18.4, 0.18, 0.19, 0.57, 8000, 9.81])[3])))")
    env = os.environ | {"CC": str(wrapper), "BOUNDING_CACHE": str(tmp_path / "cache")}
    first = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    calls = log.read_text().count("\n")
    second = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    import generated.flexible_body as F

    vm = float(F.flight_rhs([0.6, 0.1, 0.2, 0.3], [250, 18.4, 0.18, 0.19, 0.57, 8000, 9.81])[3])
    assert float(first.stdout) == float(second.stdout) == pytest.approx(vm, rel=1e-14), first.stderr
    assert calls >= 1 and log.read_text().count("\n") == calls  # built once, then only loaded
    assert len(list((tmp_path / "cache").glob("*.so"))) == calls
    assert not list((tmp_path / "cache").glob(".build-*"))  # no half-written build left behind


def test_a_cached_recipe_loads_its_library_without_building_the_function_again(tmp_path, monkeypatch):
    if not CC.active():
        pytest.skip("no C compiler on this machine, or BOUNDING_COMPILE=0")
    import casadi as ca

    monkeypatch.setenv("BOUNDING_CACHE", str(tmp_path))
    built = []

    def build():
        built.append(1)
        x = ca.SX.sym("x")
        return ca.Function("recipe_probe", [x], [ca.sin(x) * x])

    first = CC.cached("recipe_probe", build)
    CC._loaded.clear()  # as in a new process
    second = CC.cached("recipe_probe", build)
    assert len(built) == 1 and float(second(0.5)) == pytest.approx(float(first(0.5)), abs=0) == 0.5 * math.sin(0.5)
    assert len(list(tmp_path.glob("recipe_probe-*.recipe"))) == 1 and not list(tmp_path.glob(".recipe-*"))
    monkeypatch.setattr(CC, "_code_key", lambda: "changed-code")  # other sources: the recipe is not trusted
    CC._loaded.clear()
    CC.cached("recipe_probe", build)
    assert len(built) == 2


_PROBE = """
import casadi as ca
from bounding.numerics import compiled as CC


def step():
    x, h = ca.SX.sym("x", 2), ca.SX.sym("h")
    return ca.Function("probe_step", [x, h], [x + h * ca.vertcat(x[1], -ca.sin(x[0]) * x[1] ** 2)])


def loop(f):
    X0, H = ca.MX.sym("X0", 2), ca.MX.sym("H")
    X = f.fold(10)(X0, ca.repmat(H, 1, 10))
    return ca.Function("probe_loop", [X0, H], [X, ca.jacobian(X, X0)])
"""
_ARGS = (([0.3, 0.1], 0.05), ([-1.2, 2.0], 0.1))


def test_a_graph_over_a_kernel_is_stored_loaded_in_another_process_and_gives_the_same_numbers(tmp_path, monkeypatch):
    """A loop over a kernel (CC.kernel: a function and its forward derivative in a library of their own) with the
    loop's Jacobian, kept as a graph (CC.graphs), not compiled: the numbers of the same loop over the plain
    function on CasADi's virtual machine, to the bit. It is stored in the cache: another process loads it
    without building it, with the same numbers; a damaged file is built again; on a full disk it serves unstored."""
    if not CC.active():
        pytest.skip("no C compiler on this machine, or BOUNDING_COMPILE=0")
    monkeypatch.setenv("BOUNDING_CACHE", str(tmp_path))
    probe = {}
    exec(_PROBE, probe)
    built = []

    def build():
        built.append(1)
        return (probe["loop"](CC.kernel("probe_step", probe["step"]())),)

    (graph,) = CC.graphs("probe_loop", build)
    assert graph.class_name() == "MXFunction"  # a graph, not a compiled library's External
    want = [[np.array(v) for v in probe["loop"](probe["step"]())(*a)] for a in _ARGS]
    got = [[np.array(v) for v in graph(*a)] for a in _ARGS]
    assert all(np.array_equal(g, w) and np.any(w != 0) for gs, ws in zip(got, want) for g, w in zip(gs, ws))
    (stored,) = tmp_path.glob("probe_loop-*.casadi")
    assert [p.name.split("-")[0] for p in tmp_path.glob("*.so")] == ["probe_step"]  # the kernel alone compiled
    code = (_PROBE + "import json, numpy as np\n"
            "(g,) = CC.graphs('probe_loop', lambda: 1 / 0)\n"  # built, it would raise
            f"print(json.dumps([[np.array(v).tolist() for v in g(*a)] for a in {_ARGS!r}]))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env=os.environ | {"BOUNDING_CACHE": str(tmp_path)})
    assert out.returncode == 0, out.stderr
    assert all(np.array_equal(np.array(g), w) for gs, ws in zip(json.loads(out.stdout), want) for g, w in zip(gs, ws))
    stored.write_bytes(b"damaged")
    CC.graphs("probe_loop", build)
    assert len(built) == 2 and not list(tmp_path.glob(".graphs-*"))
    stored.unlink()

    def full(*args):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(CC.os, "replace", full)  # a full disk: the graphs serve unstored, no part of a file left
    (unstored,) = CC.graphs("probe_loop", build)
    assert len(built) == 3 and np.array_equal(np.array(unstored(*_ARGS[0])[0]), want[0][0])
    assert not list(tmp_path.glob(".graphs-*")) and not list(tmp_path.glob("probe_loop-*.casadi"))


def test_without_a_compiler_the_flexible_body_shooting_gives_the_same_numbers(tmp_path):
    """The flexible body's shooting residual and Jacobians (one library for every impact and anchor, the
    selector picking them; the continuation's dG/dk_t too) on CasADi's virtual machine, in a process
    without a compiler, at an orbit and 1e-3 off it: the numbers of this process (compiled where a compiler
    exists); and the orbit solved there by bounding.numerics.newton is this process's (found by the compiled Newton
    iteration)."""
    from bounding.flexible.orbit import solve_orbit
    from bounding.flexible.shooting import functions

    if not CC.active():
        pytest.skip("no C compiler here: both sides would be the virtual machine (the gait test covers the fallback)")
    orbit = solve_orbit(300.0, 1, energy=320.0, impact="lagrangian")
    points = [list(orbit.z), list(orbit.z + 1e-3)]
    args = dict(points=points, p=list(orbit.p), c=orbit.anchor_value, level=orbit.level)
    code = ("import json\n"
            "from bounding.flexible.shooting import functions\n"
            f"a = json.loads({json.dumps(json.dumps(args))})\n"
            "fs = functions('lagrangian', 'energy', 1, a['level'])\n"
            "print(json.dumps([[v.ravel().tolist() for v in f(z, a['p'], a['c'])]\n"
            "                  for f in (fs.newton, fs.continuation) for z in a['points']]))\n"
            "from bounding.flexible.orbit import solve_orbit\n"  # the whole solve: bounding.numerics.newton, not newton_solve
            "o = solve_orbit(300.0, 1, energy=320.0, impact='lagrangian')\n"
            "print(json.dumps([list(o.z), o.period, o.admissible]))\n")
    out = _without_a_compiler(tmp_path, code)
    shooting, solved = out.stdout.strip().splitlines()
    fs = functions("lagrangian", "energy", 1, orbit.level)
    for got, (f, z) in zip(json.loads(shooting), [(f, z) for f in (fs.newton, fs.continuation) for z in points]):
        for g, want in zip(got, f(z, orbit.p, orbit.anchor_value)):  # G, G_z and q(tau-), or dG/dk_t
            assert np.allclose(g, want.ravel(), rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(json.loads(shooting)[1][0])) > 1e-4  # off the orbit: real numbers compared
    z, period, admissible = json.loads(solved)
    assert np.allclose(z, orbit.z, rtol=1e-10, atol=1e-12) and admissible == orbit.admissible
    assert not list(tmp_path.glob("*.so"))


def test_a_buffered_call_gives_the_plain_calls_numbers_in_every_shape_and_thread():
    """bounding.numerics.buffered: dense and sparse matrices, a sparse vector, vectors and 1 x 1 outputs as the plain
    CasADi call gives them (column-major inputs read as such), from four threads at once with the
    interpreter switching threads every microsecond (one shared buffer would mix their arguments)."""
    import threading

    import casadi as ca

    from bounding.numerics.buffered import Buffered

    x, A = ca.SX.sym("x", 3), ca.SX.sym("A", 2, 3)
    sparse, column = ca.SX(3, 3), ca.SX(4, 1)
    sparse[0, 2], sparse[2, 1] = x[0] * x[1], ca.sin(x[2])
    column[1], column[3] = ca.cos(x[0]), x[1] * x[2]
    fn = ca.Function("probe", [x, A], [ca.mtimes(A, x), ca.jacobian(ca.sin(x) * x[0], x), sparse,
                                       ca.sumsqr(x), A.T, column])
    assert not fn.sparsity_out(2).is_dense() and not fn.sparsity_out(5).is_dense()
    fast = Buffered(fn)
    rng = np.random.default_rng(5)
    cases = [(rng.normal(size=3), rng.normal(size=(2, 3))) for _ in range(2000)]
    want = [[np.array(v) for v in fn(xv, Av)] for xv, Av in cases]
    got = [None] * len(cases)

    def work(k):
        for i in range(k, len(cases), 4):
            got[i] = fast(*cases[i])

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(interval)
    for g, w in zip(got, want):
        assert g[0].shape == (2,) and isinstance(g[3], float) and g[4].shape == (3, 2) and g[5].shape == (4,)
        for a, b in zip(g, w):
            assert np.array_equal(np.reshape(a, b.shape), b)
    with pytest.raises(ValueError, match="probe"):
        fast(np.zeros(2), np.zeros((2, 3)))  # a wrong size is refused, not spread
