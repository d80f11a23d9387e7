"""Branch switching (bounding.gait.switch, gait-family --switch, bd.switch_branch): the period-2 gaits born at
case 2's Floquet -1 crossing (k_t 316.88 at 300 J, Fig. 7), and what its +1 crossing at 400 J (k_t 62.16)
has, each checked by the event-located simulation from the gaits' apexes, not by the shooting that found
them."""
import json

import numpy as np
import pytest

import bounding as bd

from bounding.cli.main import main
from bounding.gait.simulate import simulate
from bounding.parameters import PAPER

pytestmark = pytest.mark.xdist_group("switch")  # one worker: the module's fixture is computed once


@pytest.fixture(scope="module")
def switched(tmp_path_factory):
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(["gait-family", "--E0", "300", "--xdot", "0.5", "--thetadot", "-0.2", "--kt-min", "310",
                     "--kt-max", "317.2", "--points", "2", "--switch", "--json"])
    assert code == 0
    return json.loads(out.getvalue())


def test_the_family_lists_the_period_doubled_branch_born_at_its_minus_one_crossing(switched):
    assert list(switched) == ["members", "special_points", "switched"]
    (b,) = switched["switched"]
    assert b["kind"] == "period_doubled" and b["success"] and b["at"]["test"] == "floquet_-1"
    assert b["at"]["kt"] == pytest.approx(316.8789, abs=1e-3)
    kts = [m["kt"] for m in b["members"]]
    assert len(kts) >= 6 and min(kts) < b["at"]["kt"] < max(kts)  # both sides of the crossing
    assert all(m["strides"] == 2 and m["success"] and m["touchdown_angles"] == b["touchdown_angles"]
               for m in b["members"])
    below, above = sorted(b["ends"], key=lambda e: e["kt"])  # one half ends, the other reaches --kt-max
    assert below["kt"] == pytest.approx(316.4389, abs=1e-3) and below["reason"].startswith("the phase before")
    assert below["inside"]["same_events"] and below["inside"]["apex_return"] < 1e-6  # simulated before the end
    assert above["kt"] >= 317.2 and above["reason"].startswith("left the range")


def test_a_period_two_member_returns_after_two_strides_and_not_after_one(switched):
    """From each member's apex, the event-located simulation (1 ms steps) at its touchdown angles: back to
    the apex after two strides, elsewhere after one; its period twice that of one stride of neither."""
    (b,) = switched["switched"]
    section = [1, 4]  # y_c and xdot_c of the apex state (x_c, y_c, theta1, theta2, xdot_c, ydot_c, ...)
    for m in b["members"]:
        x0 = np.array(m["apex_state"])
        one = simulate(x0, m["touchdown_angles"], m["kt"], PAPER, h=1e-3, t_max=1.0, strides=1)
        two = simulate(x0, m["touchdown_angles"], m["kt"], PAPER, h=1e-3, t_max=1.0, strides=2)
        assert one.status == two.status == "apex"
        assert np.max(np.abs(two.X[-1][1:8] - x0[1:8])[[0, 1, 2, 3, 5, 6]]) < 1e-6  # ydot_c is 0 at both
        assert np.max(np.abs(one.X[-1][section] - x0[section])) > 1e-4  # not the period-1 gait run twice
        assert two.t[-1] == pytest.approx(m["period"], abs=1e-6)
        assert m["largest_floquet_modulus"] > 1.0 and m["stability"] == "unstable"


def test_at_the_plus_one_crossing_no_other_branch_passes_at_its_touchdown_angles(capsys):
    """Case 2 at 400 J, k_t 62.16 (Fig. 7): there a multiplier passes through +1. The gaits at the
    crossing's touchdown angles form one curve through it (no second branch at those angles): its two
    neighbours along the curve are gaits at exactly those angles, on either side of the crossing's k_t, and
    each returns to its apex in the event-located simulation."""
    code = main(["gait-family", "--E0", "400", "--xdot", "0.5", "--thetadot", "-0.2", "--kt-min", "58", "--kt-max",
                 "66", "--points", "2", "--switch", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    (b,) = out["switched"]
    assert b["kind"] == "branch" and not b["success"] and b["at"]["test"] == "floquet_+1"
    assert b["at"]["kt"] == pytest.approx(62.1645, abs=1e-3) and b["message"].startswith("no other branch passes")
    kts = sorted(e["kt"] for e in b["ends"])
    assert len(kts) == 2 and kts[0] < b["at"]["kt"] < kts[1]
    for e in b["ends"]:
        m = e["member"]
        assert e["success"] and np.allclose(m["touchdown_angles"], b["touchdown_angles"], rtol=0, atol=1e-9)
        x0 = np.array(m["apex_state"])
        run = simulate(x0, m["touchdown_angles"], m["kt"], PAPER, h=1e-3, t_max=1.0, strides=1)
        assert run.status == "apex" and np.max(np.abs(run.X[-1][1:8] - x0[1:8])[[0, 1, 2, 3, 5, 6]]) < 1e-6
    (sp,) = [s for s in out["special_points"] if s["test"] == "floquet_+1"]
    again = bd.switch_branch(sp)  # the keyword API from the special point's JSON: the same answer
    assert again.kind == "branch" and not again.success and again.message.startswith("no other branch passes")


def test_at_the_hops_plus_one_crossing_the_gaits_at_its_angles_are_the_hops(capsys):
    """The hop at 400 J, k_t 70.2206: a multiplier passes through +1. At its touchdown angles (legs vertical) the
    one-stride system, its columns of unit length, has a one-dimensional null space (the next singular values
    2e-3 of the largest, the same at k_t 70.72: nothing vanishes at the crossing; with the unknowns' scale
    alone, whose floor of 1e-2 shortens the hop's zero speed and pitch-rate columns, they were 1e-6 and read as
    a three-dimensional one): the curve through it is the hop family, both neighbours hops (zero speed and
    pitch rate, to 1e-7: case 2 has 0.5 m/s and -0.2 rad/s), each returning to its apex in the simulation."""
    code = main(["gait-family", "--E0", "400", "--xdot", "0", "--thetadot", "0", "--kt-min", "65", "--kt-max", "75",
                 "--points", "2", "--switch", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    (b,) = out["switched"]
    assert b["kind"] == "branch" and not b["success"] and b["at"]["kt"] == pytest.approx(70.2206, abs=1e-3)
    assert b["message"].startswith("no other branch passes"), b["message"]
    kts = sorted(e["kt"] for e in b["ends"])
    assert len(kts) == 2 and kts[0] < b["at"]["kt"] < kts[1]
    for e in b["ends"]:
        m = e["member"]
        assert e["success"] and abs(m["xdot"]) < 1e-7 and abs(m["thetadot"]) < 1e-7  # zero to the solve's tolerance
        x0 = np.array(m["apex_state"])
        run = simulate(x0, m["touchdown_angles"], m["kt"], PAPER, h=1e-3, t_max=1.0, strides=1)
        assert run.status == "apex" and np.max(np.abs(run.X[-1][1:8] - x0[1:8])[[0, 1, 2, 3, 5, 6]]) < 1e-6


def test_at_the_hops_minus_one_pair_no_period_two_gait_is_born_in_its_phase_sequence(capsys):
    """The hop at 300 J, k_t 396.80 (Fig. 7): a pair of multipliers meets at -1 and leaves onto the unit circle.
    At its touchdown angles the two-stride system keeps its rank there (its second-smallest singular value,
    columns of unit length, 1.45e-4 of the largest, as at k_t 394 and 380): no period-2 gait of the hop's
    phase sequence is born, said at once. The pair's eigenvector (the whole body's pitch rate) parts the
    hop's simultaneous touchdowns: from the apex moved along it the event-located simulation's stride has
    another phase sequence, which a period-2 gait born along it would have."""
    from bounding.gait import solve_gait
    from bounding.gait.model import section_indices
    from bounding.gait.segments import located_poincare
    from bounding.numerics.buffered import buffered
    from bounding.numerics.sensitivity import return_map_jacobian

    code = main(["gait-family", "--E0", "300", "--xdot", "0", "--thetadot", "0", "--kt-min", "390", "--kt-max",
                 "400", "--points", "2", "--switch", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    (b,) = out["switched"]
    assert b["kind"] == "period_doubled" and not b["success"] and not b["members"]
    assert b["at"]["kt"] == pytest.approx(396.801, abs=1e-3) and "keeps its rank" in b["message"], b["message"]
    g = solve_gait(b["at"]["kt"], 300.0, 0.0, 0.0)
    K, mdl, on = len(g.segments), g.dynamics, section_indices(g.dynamics.nq)
    cond, p = np.array([g.E0, 0.0, 0.0]), mdl.vector(g.params, g.kt)
    x0 = np.array(mdl.apex_of(g.w, K, cond, p)).ravel()
    DP = return_map_jacobian(*buffered(located_poincare(g.model, tuple(g.segments), g.steps))(x0, g.w[1:3],
                                                                                             g.w[3:3 + K], p))
    values, vectors = np.linalg.eig(DP)
    pair = np.argsort(np.abs(values + 1))[:2]
    assert np.all(np.abs(values[pair] + 1) < 2e-3)  # the pair at -1
    v = vectors[:, pair[0]].real
    assert abs(v[4]) > 0.7 and abs(v[5]) > 0.7 and v[4] * v[5] > 0  # thetadot1 = thetadot2: the body's pitch rate
    x = x0.copy()
    x[on] += 1e-2 * v
    run = simulate(x, list(g.w[1:3]), g.kt, PAPER, h=1e-3, t_max=1.0, strides=1)
    assert run.status == "apex" and len(run.segments) > K  # the touchdowns parted: more phases than the hop's


def test_the_hops_period_two_point_at_400_j_is_told_from_the_period_one_by_its_first_strides_closure():
    """The hop at 400 J, k_t 88.0850 (a Floquet -1 crossing): the two-stride system drops rank (its second-smallest
    singular value with unit columns 1e-10 of the largest). The first point 0.01 along the period-2 direction (16
    steps a phase: Newton to its floor, 1.5e-9) has strides whose durations differ by less than 1e-6 s (mirror
    images: the spine bends one way, then the other), which a test on durations had taken for the period-1 gait
    run twice; its first stride leaves the one-stride shooting 2.8e-4 (the crossing's period-1 gait: 1e-10).
    The branch from it, traced at 32 steps and confirmed member by member, is in docs/models.md (41 s of gcc)."""
    import math

    from bounding.gait import solve_gait
    from bounding.gait.switch import _period_two, period_two_direction
    from bounding.numerics.newton import solve

    g = solve_gait(88.0850444140726, 400.0, 0.0, 0.0)
    one, two, system, X0, scale, s, v = period_two_direction(g)
    assert v is not None and s[-2] < 1e-8 * s[0]
    K, n = len(g.segments), len(two.w)

    def on_branch(Y):
        H, JY = system(Y, 0)
        return np.r_[H, v @ ((Y - X0) / scale) - 1e-2], np.vstack([JY, v / scale]), None

    sol = solve(on_branch, X0 + 1e-2 * v * scale, tol=1e-9, max_iter=12)
    X = sol.x
    assert sol.residual < 1e-8 and abs(X[n + 1]) > 1e-5 and X[n + 1] == pytest.approx(-X[n - 1], rel=1e-6)
    assert np.max(np.abs(X[3:3 + K] - X[3 + K:3 + 2 * K])) < 1e-6  # durations alike
    assert _period_two(one, X[:n], X[n:n + 2], math.exp(X[-1]))  # yet the first stride does not close
    assert not _period_two(one, two.w, (0.0, 0.0), g.kt)  # the period-1 gait run twice closes
