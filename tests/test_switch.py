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


class _Bar:
    """A progress bar that records its postfixes (bounding.numerics.progress's, on a terminal)."""

    def __init__(self, *args):
        self.postfixes = []

    def set_postfix_str(self, text):
        self.postfixes.append(text)

    def update(self, n):
        pass

    def close(self):
        pass


def test_at_the_hops_plus_one_crossing_a_branch_parting_its_touchdowns_is_born(capsys, monkeypatch):
    """The hop at 400 J, k_t 61.6059: a multiplier passes through +1 (its eigenvector pitches the body). In the hop's
    own phase sequence the gaits at its touchdown angles (legs vertical) are the hop family alone; with its
    simultaneous touchdowns and liftoffs parted (the inserted phases of duration 0) the system's null space is
    two-dimensional, and a branch of bounding gaits at those angles is born there, going down in k_t: forward
    (fore leg first, xdot > 0) in one half, its mirror image backward in the other. Each member returns to its
    apex in the event-located simulation after one stride, through the branch's five phases, not the hop's three."""
    import bounding.gait.switch as switch

    bars = []
    monkeypatch.setattr(switch, "progress_bar", lambda *a: bars.append(_Bar()) or bars[-1])
    code = main(["gait-family", "--E0", "400", "--xdot", "0", "--thetadot", "0", "--kt-min", "55", "--kt-max", "68",
                 "--points", "2", "--switch", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    (b,) = out["switched"]
    assert b["kind"] == "branch" and b["success"] and b["at"]["kt"] == pytest.approx(61.6059, abs=1e-3)
    traced = [float(p.split("traced to k_t ")[1]) for p in bars[0].postfixes if "traced to" in p]  # the bar's k_t
    assert bars[0].postfixes[0].startswith("floquet_+1 at k_t 61.60") and len(traced) > 5 and min(traced) < 56
    assert b["message"].startswith("a branch parting the simultaneous events is born"), b["message"]
    assert len(b["neighbours"]) == 2 and all(abs(e["member"]["xdot"]) < 1e-7 for e in b["neighbours"])  # hops
    assert sorted(e["reason"][:14] for e in b["ends"]) == ["left the range"] * 2  # both halves reach --kt-min
    first = {(m["phase_sequence"][0], m["xdot"] > 0) for m in b["members"] if abs(m["xdot"]) > 1e-3}
    assert first == {("fore_touchdown", True), ("hind_touchdown", False)}  # forward and its mirror
    for m in b["members"]:
        assert m["success"] and m["strides"] == 1 and m["kt"] <= b["at"]["kt"] + 1e-6
        assert np.allclose(m["touchdown_angles"], b["touchdown_angles"], rtol=0, atol=1e-9)
        x0 = np.array(m["apex_state"])
        run = simulate(x0, m["touchdown_angles"], m["kt"], PAPER, h=1e-3, t_max=1.0, strides=1)
        assert run.status == "apex" and np.max(np.abs(run.X[-1][1:8] - x0[1:8])[[0, 1, 2, 3, 5, 6]]) < 1e-6
        assert len(run.phases) == 5  # the touchdowns parted
    low = min(b["members"], key=lambda m: m["kt"])
    assert low["kt"] < 56 and abs(low["xdot"]) > 0.5 and low["thetadot"] * low["xdot"] < 0  # pitching as it bounds


def test_at_the_hops_minus_one_crossing_period_two_gaits_rocking_fore_and_aft_are_born(capsys):
    """The hop at 300 J, k_t 397.852 (Fig. 7): a multiplier crosses -1 (then meets another and leaves onto the unit
    circle). In the hop's phase sequence the two-stride system keeps its rank (no period-2 gait of that sequence);
    its eigenvector pitches the body, and with the hop's simultaneous events parted the system's null space is
    two-dimensional: period-2 gaits are born there, going down in k_t, whose strides part the events in opposite
    orders (one leads with the hind leg, the next with the fore leg: the body rocks, its pitch rate changing sign
    from stride to stride, forward speed near 0), a half and its mirror image. From each member's apex the
    event-located simulation returns after two strides, through ten phases, and not after one."""
    code = main(["gait-family", "--E0", "300", "--xdot", "0", "--thetadot", "0", "--kt-min", "396", "--kt-max",
                 "399", "--points", "2", "--switch", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    (b,) = out["switched"]
    assert b["kind"] == "period_doubled" and b["success"] and b["at"]["kt"] == pytest.approx(397.852, abs=1e-3)
    assert b["message"].startswith("a branch parting the simultaneous events is born"), b["message"]
    assert sorted(e["reason"][:14] for e in b["ends"]) == ["left the range"] * 2  # both halves reach --kt-min
    assert {tuple(m["phase_sequence"][:2]) for m in b["members"]} == {("hind_touchdown", "fore_touchdown"),
                                                                       ("fore_touchdown", "hind_touchdown")}
    section = [1, 4, 6]  # y_c, xdot_c, thetadot1 of the apex state
    for m in b["members"]:
        assert m["success"] and m["strides"] == 2 and m["kt"] <= b["at"]["kt"] + 1e-6
        x0 = np.array(m["apex_state"])
        one = simulate(x0, m["touchdown_angles"], m["kt"], PAPER, h=1e-3, t_max=1.0, strides=1)
        two = simulate(x0, m["touchdown_angles"], m["kt"], PAPER, h=1e-3, t_max=1.0, strides=2)
        assert one.status == two.status == "apex" and len(two.phases) == 10
        assert np.max(np.abs(two.X[-1][1:8] - x0[1:8])[[0, 1, 2, 3, 5, 6]]) < 1e-6
        if abs(m["thetadot"]) > 0.1:  # away from the crossing: after one stride the pitch rate has changed sign
            assert one.X[-1][6] * x0[6] < 0 and np.max(np.abs(one.X[-1][section] - x0[section])) > 0.1


def test_the_hops_period_two_point_at_400_j_is_told_from_the_period_one_by_its_first_strides_closure():
    """The hop at 400 J, k_t 88.0850 (a Floquet -1 crossing): the two-stride system drops rank (its second-smallest
    singular value with unit columns 1e-10 of the largest). The first point 0.01 along the period-2 direction (16
    steps a phase: Newton to its floor, 1.5e-9) has strides whose durations differ by less than 1e-6 s (mirror
    images: the spine bends one way, then the other), which a test on durations had taken for the period-1 gait
    run twice; its first stride leaves the one-stride shooting 2.8e-4 (the crossing's period-1 gait: 1e-10).
    The branch from it, traced at 32 steps and confirmed member by member, is in docs/models.md (41 s of gcc)."""
    import math

    from bounding.gait import solve_gait
    from bounding.gait.crossing import is_period_two
    from bounding.gait.switch import period_two_direction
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
    assert is_period_two(one, X[:n], X[n:n + 2], math.exp(X[-1]))  # yet the first stride does not close
    assert not is_period_two(one, two.w, (0.0, 0.0), g.kt)  # the period-1 gait run twice closes
