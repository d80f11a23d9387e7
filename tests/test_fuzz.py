"""Hostile input through the command line, in-process: arbitrary floats (nan, +-inf, 0, subnormals,
1e308), integers and strings for the parameters of the fast commands. Never a traceback: exit 0, 2 or 3;
a refusal is one line on stderr; JSON holds only finite numbers; each answer comes within its budget."""
import contextlib
import io
import json
import math
import os
import time

from hypothesis import Phase, given, settings
from hypothesis import strategies as st

from bounding.cli.main import main

WILD = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -0.0, 5e-324, 1e308, -1e308]),
                 st.integers(-10**6, 10**6), st.sampled_from(["abc", "", "1e", "--", "nan", "-inf"]))
PLAUSIBLE = st.floats(min_value=20.0, max_value=2000.0)


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:  # argparse's own refusals
            code = exc.code
    return code, out.getvalue(), err.getvalue(), time.perf_counter() - t0


def _finite_json(text):
    def bad(constant):
        raise AssertionError(f"non-finite number {constant} in JSON")
    return json.loads(text, parse_constant=bad)


def _check(argv):
    code, out, err, seconds = _run(argv)
    assert code in (0, 2, 3), (argv, code, err)
    budget = float(argv[1]) if argv[0] == "--max-seconds" else 60
    assert "Traceback" not in err and seconds < budget + 1, (argv, seconds)
    if code == 2:
        assert len(err.strip().splitlines()) == 1 and out == "", (argv, err)
    if code in (0, 3) and out:
        _finite_json(out)
    return code


@settings(max_examples=60, deadline=None)
@given(kt=WILD, n=WILD, phi=WILD, m=WILD)
def test_approx_and_thresholds_never_break(kt, n, phi, m):
    _check(["approx", "--kt", kt, "--n", n, "--phi", phi, "--m", m, "--json"])
    _check(["thresholds", "--m", m, "--json"])


@settings(max_examples=40, deadline=None)
@given(kt=st.one_of(WILD, PLAUSIBLE), anchor=st.sampled_from(["--phi", "--energy", "--apex-height", "--period"]),
       value=st.one_of(WILD, st.floats(min_value=0.01, max_value=400.0)), n=st.sampled_from([1, 2, 3, "x", 0]))
def test_orbit_never_breaks(kt, anchor, value, n):
    _check(["orbit", "--kt", kt, "--n", n, anchor, value, "--json"])


def test_plausible_orbits_answer_with_finite_json():
    for kt in (50.0, 300.0, 1000.0):
        assert _check(["orbit", "--kt", kt, "--phi", math.pi / 3, "--json"]) in (0, 3)


def _mostly(plausible):
    return st.integers(0, 7).flatmap(lambda i: WILD if i == 0 else plausible)  # one in eight hostile


@settings(max_examples=8, deadline=None, phases=[Phase.explicit, Phase.reuse, Phase.generate])  # a failure as found:
# shrinking examples of a second or more each ran past five minutes
@given(kt=_mostly(PLAUSIBLE), E0=_mostly(st.floats(min_value=150.0, max_value=600.0)),
       xdot=_mostly(st.floats(-3, 3)), thetadot=_mostly(st.floats(-3, 3)),
       k_leg=_mostly(st.floats(min_value=1e3, max_value=5e4)), family=st.booleans(),
       m2=st.one_of(st.none(), _mostly(st.floats(min_value=5.0, max_value=40.0))))
def test_gait_commands_never_break_and_keep_their_time_budget(kt, E0, xdot, thetadot, k_leg, family, m2):
    # hostile input, not speed: CasADi's virtual machine (random speeds reach phase sequences whose
    # libraries would be compiled only to be cut short by the budget)
    before = os.environ.get("BOUNDING_COMPILE")
    os.environ["BOUNDING_COMPILE"] = "0"
    try:
        _gait_commands(kt, E0, xdot, thetadot, k_leg, family, m2)
    finally:  # as it was (a suite run with BOUNDING_COMPILE=0 keeps it)
        if before is None:
            del os.environ["BOUNDING_COMPILE"]
        else:
            os.environ["BOUNDING_COMPILE"] = before


def _gait_commands(kt, E0, xdot, thetadot, k_leg, family, m2=None):
    # a budget of 1.5 s: a gait that is neither refused nor found by then ends with exit 3 and its reason;
    # m2: a fore body of another mass (fore/hind asymmetry, continued from the symmetric gait)
    args = ["--E0", E0, "--xdot", xdot, "--thetadot", thetadot, "--k-leg", k_leg, "--json"]
    args += [] if m2 is None else ["--m2", m2]
    if family:
        _check(["--max-seconds", 1.5, "gait-family", "--kt-min", kt, "--kt-max", 1000.0, "--points", 2, *args])
    else:
        _check(["--max-seconds", 1.5, "gait", "--kt", kt, *args])


def test_a_spent_budget_is_one_line_and_exit_3_within_a_second_of_it():
    code, out, err, seconds = _run(["--max-seconds", 1, "gait", "--kt", 1000, "--E0", 300, "--xdot", 1.0,
                                    "--thetadot", -0.4, "--json"])
    assert code == 3 and out == "" and len(err.strip().splitlines()) == 1 and seconds < 2.0


def test_an_unrolled_jacobian_keeps_the_time_budget_while_it_is_built(monkeypatch):
    """The virtual machine's shooting Jacobian of a long unrolled graph is built in forward sweeps of COLUMNS
    directions with the budget checked before each (segments._jacobian), so no uninterruptible piece is more
    than a sweep: one AD call over the whole graph took 1.75 s unchecked (a 1.5 s gait-family command,
    fore/hind asymmetric, ran 3.75 s under load). Counted, not timed: a budget that runs out after the first
    sweep stops the build there, and the swept Jacobian equals the whole one."""
    import casadi as ca
    import numpy as np

    from bounding.gait import segments
    from bounding.numerics.budget import BudgetExceeded

    x = ca.MX.sym("x", 12)
    f = x
    for k in range(400):  # a long graph, as an unrolled flow is
        f = ca.sin(f) * ca.cos(ca.sum1(f)) + x * (k % 3)
    checks, sweeps, jtimes = [], [], ca.jtimes

    def expiring():  # the deadline passes once the first sweep is built
        checks.append(len(sweeps))
        if sweeps:
            raise BudgetExceeded(0.0)

    monkeypatch.setattr(segments, "check", expiring)
    monkeypatch.setattr(ca, "jtimes", lambda *a: sweeps.append(1) or jtimes(*a))
    try:
        segments._jacobian(f, x, by_columns=True)
        raise AssertionError("the budget did not stop the build")
    except BudgetExceeded:
        pass
    assert checks == [0, 1] and len(sweeps) == 1  # stopped before the second of 12 / COLUMNS = 3 sweeps
    monkeypatch.setattr(segments, "check", lambda: None)
    fn = ca.Function("j", [x], [ca.jacobian(f, x), segments._jacobian(f, x, by_columns=True)])
    a, b = fn(np.linspace(-1, 1, 12))
    assert np.allclose(np.array(a), np.array(b), rtol=1e-12, atol=1e-12)


def test_an_unrolled_flow_keeps_the_time_budget_while_it_is_built():
    """The virtual machine's flows are unrolled SX graphs whose building takes up to a second (a gait's phase at
    a raised step level): the build checks the budget at every step, so a command stops within its second."""
    import casadi as ca

    from bounding.numerics.budget import BudgetExceeded, time_limit
    from bounding.numerics.integrate import flow

    x = ca.SX.sym("x", 2)
    t0 = time.perf_counter()
    try:
        with time_limit(0.05):
            flow(lambda v: ca.vertcat(v[1], -ca.sin(v[0])), x, 1.0, 2000)  # about 10 s unchecked
        raise AssertionError("the budget did not stop the build")
    except BudgetExceeded:
        pass
    assert time.perf_counter() - t0 < 0.5
