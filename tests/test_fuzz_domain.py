"""The whole input domain, not only its edges: random valid inputs drawn within the ranges the commands state
(k_t log-uniform over [1e-3, 1e5] N m/rad, the anchors within the ranges computed at that k_t and n, the model
parameters within theirs), through the command line in-process. Every answer exits 0 or 3 with finite JSON;
an exit 3 says why (its status and message); an exit 0 is a solution whose residual meets the tolerance and
whose confirmation by the event-located simulation passed.

The seed and the number of examples are in pytest's header (`fuzz: ...`): BOUNDING_FUZZ_SEED repeats a run,
BOUNDING_FUZZ_EXAMPLES sets its length (`make fuzz`: 400 a test)."""
import math

import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from bounding.flexible.anchors import apex_range, period_range
from bounding.flexible.approx import energy_floor
from bounding.parameters import DOMAIN, PAPER, Parameters
from tests.conftest import FUZZ_EXAMPLES, FUZZ_SEED
from tests.test_fuzz import _finite_json, _run

FUZZ = settings(max_examples=FUZZ_EXAMPLES, deadline=None, derandomize=False,
                suppress_health_check=[HealthCheck.too_slow])
BUDGET = 20.0  # s a command: past it, exit 3 with its reason
GAIT_BUDGET = 5.0 if FUZZ_EXAMPLES < 50 else 30.0  # s a gait (a cold solve far from the paper's cases: seconds)


def log_uniform(name):
    """Log-uniform within the stated range, its ends included: exp(log(1e5)) is 100000.00000000001, outside it
    (that value, drawn at the range's end, failed one run of make test-repeat), so the draw is clipped."""
    lo, hi, _ = DOMAIN[name]
    lo = lo if lo > 0 else 1e-3
    return st.floats(min_value=math.log(lo), max_value=math.log(hi)).map(lambda v: min(max(math.exp(v), lo), hi))


def within(lo, hi, u):
    """The point u in (0, 1) of the open range (lo, hi)."""
    return lo + (hi - lo) * min(max(u, 1e-6), 1 - 1e-6)


def _answer(argv, budget=BUDGET):
    """(exit code, JSON) of a command that must answer: 0 or 3 with finite JSON, or 3 with its reason."""
    code, out, err, seconds = _run(["--max-seconds", budget, *argv])
    assert code in (0, 3), (argv, code, err)
    assert "Traceback" not in err and seconds < budget + 5, (argv, seconds)
    if code == 3:
        assert err.strip(), argv  # the reason, on stderr
    return code, (_finite_json(out) if out else None)


@seed(FUZZ_SEED)
@FUZZ
@given(kt=log_uniform("k_t"), n=st.integers(1, 4), anchor=st.sampled_from(["phi", "energy", "apex-height", "period"]),
       u=st.floats(0, 1), m=st.floats(0.5, 2.0), L=st.floats(0.5, 1.5))
def test_orbits_over_the_domain_answer_truly(kt, n, anchor, u, m, L):
    params = PAPER.replace(m=PAPER.m * m, L=PAPER.L * L)
    if anchor == "phi":
        value = within(1e-6, math.pi - 1e-6, u)
    elif anchor == "energy":
        floor = energy_floor(kt, params)
        value = floor * (1 + 2 * u) + 1e-6 * floor
    else:
        value = within(*(apex_range if anchor == "apex-height" else period_range)(kt, n, params), u)
    code, out = _answer(["orbit", "--kt", kt, "--n", n, f"--{anchor}", value, "--m", params.m, "--L", params.L,
                         "--json"])
    if code == 0:
        assert out["success"] and out["residual"] <= 1e-9 and out["status"] == "success", out
    elif out is not None:
        assert not out["success"] and out["message"], out


@seed(FUZZ_SEED)
@settings(FUZZ, max_examples=max(2, FUZZ_EXAMPLES // 3))
@given(kt=st.floats(math.log(20.0), math.log(2000.0)).map(math.exp), E0=st.floats(0, 1), xdot=st.floats(0, 1.5),
       ratio=st.floats(-0.6, 0.0), k_leg=st.floats(0.6, 1.5))
def test_gaits_over_the_papers_range_answer_truly(kt, E0, xdot, ratio, k_leg):
    """E0 from just above 2 m g l to 2.5 times the paper's 300 J, speeds to 1.5 m/s, pitch rates as Fig. 7's."""
    params = PAPER.replace(k_leg=PAPER.k_leg * k_leg)
    E = params.ground_energy * 1.02 + E0 * (750.0 - params.ground_energy * 1.02)
    code, out = _answer(["gait", "--kt", kt, "--E0", E, "--xdot", xdot, "--thetadot", ratio * xdot,
                         "--k-leg", params.k_leg, "--json"], GAIT_BUDGET)
    if code == 0:
        assert out["success"] and out["residual"] <= 1e-9, out
        checks = out["checks"]
        assert checks["same_phase_sequence"] and checks["period_match"] < 1e-8, checks
        assert checks["apex_return"] <= 1e-6, checks  # the simulation returns to the apex it started from
    elif out is not None:
        assert not out["success"] and out["message"], out


@seed(FUZZ_SEED)
@settings(FUZZ, max_examples=max(2, FUZZ_EXAMPLES // 4))
@given(kt=st.floats(math.log(20.0), math.log(500.0)).map(math.exp), n=st.integers(1, 2), u=st.floats(0, 1))
def test_families_over_the_domain_answer_truly(kt, n, u):
    E = energy_floor(kt, Parameters()) * (1.02 + u)
    code, out = _answer(["family", "--n", n, "--energy", E, "--kt-min", kt, "--kt-max", 2 * kt, "--points", 3,
                         "--partial", "--json"])
    for row in out or []:
        assert row["residual"] <= 1e-9 and row["energy"] == pytest.approx(E, rel=1e-8), row
