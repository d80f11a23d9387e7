"""Gaits judged truly: simultaneous events are one event, a liftoff that nearly grazes is not stepped over,
a branch ends where its gait stops (checked by the event-located simulation, both sides of the end), grid
points up to a located end are answered from the curve, and a user's own start or every gait at a point."""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from bounding.gait import gait_family, simulate, solve_gait
from bounding.gait.multistart import apex_condition, refine_guess, solve_gaits
from bounding.numerics.hybrid import Segment, event_groups, same_events
from bounding.parameters import PAPER, Parameters

ROBOT = Parameters().replace(m=10.4325, J=0.45132347, L=0.138, l=0.323, k_leg=7040, g=9.8)  # a published rigid robot
CASE3 = dict(E0=300.0, xdot=1.0, thetadot=-0.4)


def _events(sim):
    return event_groups(sim.segments, sim.durations)


def test_events_within_a_nanosecond_are_one_event_in_either_order():
    fore_first = (Segment((0, 0), (1,)), Segment((0, 1), (0,)), Segment((1, 1), (3,)))
    hind_first = (Segment((0, 0), (0,)), Segment((1, 0), (1,)), Segment((1, 1), (3,)))
    together = (Segment((0, 0), (0, 1)), Segment((1, 1), (3,)))
    assert event_groups(fore_first, [0.1, 1e-13, 0.2]) == [{0, 1}, {3}]
    assert same_events(fore_first, [0.1, 1e-13, 0.2], together, [0.1, 0.2])
    assert same_events(fore_first, [0.1, 5e-10, 0.2], hind_first, [0.1, 2e-10, 0.2])
    # a sequence that truly differs is still told apart: the touchdowns 1 ms apart, in the other order
    assert not same_events(fore_first, [0.1, 1e-3, 0.2], hind_first, [0.1, 1e-3, 0.2])
    assert not same_events(fore_first, [0.1, 1e-3, 0.2], together, [0.1, 0.2])


def test_a_pronk_of_a_published_rigid_robot_is_confirmed():
    """Both legs land and lift off together: the shooting's zero-length phase and the simulation's one event."""
    g = solve_gait(100.0, 71.56695, 1.0, 0.0, params=ROBOT, model="rigid", raise_on_failure=False)
    assert g.success, g.message
    assert abs(g.period - 0.3077055) < 1e-6
    assert g.checks["period_match"] < 1e-10 and g.checks["apex_return"] < 1e-9
    assert _events(g.simulation)[0] == {0, 1}  # one touchdown event of both legs


def test_a_near_grazing_liftoff_is_not_stepped_over():
    """Case 3 at k_t = 425: the hind leg's length rate at liftoff is small, and a 5 ms step crossed l and came
    back unseen; the simulation now gives the same events at any step."""
    g = solve_gait(425.0, **CASE3, raise_on_failure=False)
    assert g.success, g.message
    x0 = g.apex_state()
    coarse = simulate(x0, g.w[1:3], 425.0, PAPER, t_max=1.0, h=5e-3)
    fine = simulate(x0, g.w[1:3], 425.0, PAPER, t_max=1.0, h=2e-5)
    assert _events(coarse) == _events(fine) == event_groups(g.segments, g.durations)
    assert abs(coarse.t[-1] - g.period) < 1e-9 and abs(fine.t[-1] - g.period) < 1e-9


@pytest.fixture(scope="module")
def case3_end():
    return gait_family(**CASE3, kt_min=380.0, kt_max=430.0, points=6, floquet_crossings=False)


def test_case3_branch_ends_where_its_hind_liftoff_grazes(case3_end):
    """Fig. 7's case 3 at E0 = 300 J: the branch reached k_t = 426.38, where the hind leg's length rate at liftoff
    falls to zero (it had been reported to end at 410.475 with a first flight of zero, a point of another sheet
    the trace reached by stepping over that grazing and the fold it makes)."""
    first = [sp for sp in case3_end.special_points if sp["kind"] in ("grazing", "branch_end")]
    assert first and first[0]["kind"] == "grazing" and "hind_liftoff" in first[0]["test"]
    kt_end = first[0]["kt"]
    assert 426.3 < kt_end < 426.45
    inside = first[0]["inside"]  # the simulation from the last traced point before the end reproduces it
    assert inside["kt"] < kt_end and inside["same_events"] and inside["period_match"] < 1e-9
    assert all(g.success for g in case3_end.members if g.kt < kt_end)
    assert not case3_end.members[-1].found  # 430, beyond the end


def test_case3_gait_next_to_the_end_is_a_gait_and_beyond_it_is_not(case3_end):
    """Both sides of the located end by the event-located simulation at a 20 us step: just before it the gait
    returns to its apex with the shooting's events; beyond it the shooting's solution of that sequence (the
    other root of the liftoff guard) is rejected, since the leg reaches l earlier than that sequence says."""
    kt_end = next(sp["kt"] for sp in case3_end.special_points if sp["kind"] == "grazing")
    near = solve_gait(425.0, **CASE3, raise_on_failure=False)
    before = solve_gait(kt_end - 0.05, **CASE3, guess=near, raise_on_failure=False)
    assert before.success, before.message
    sim = simulate(before.apex_state(), before.w[1:3], before.kt, PAPER, t_max=1.0, h=2e-5)
    assert _events(sim) == event_groups(before.segments, before.durations) and abs(sim.t[-1] - before.period) < 1e-9
    beyond = solve_gait(kt_end + 0.5, **CASE3, guess=before, raise_on_failure=False)
    assert not beyond.success


def test_grid_points_up_to_a_located_end_are_answered_from_the_curve():
    """A published robot's values: the branch from k_t = 250 ends at 97.8258, and k_t = 98, between that end and
    the last point the trace accepted, had been called 'not on the branch'."""
    robot = Parameters().replace(m=18.8, J=0.53, L=0.29, l=0.67, k_leg=8000, g=9.8)
    g = solve_gait(98.0, 362.4476645585411, 1.0, 0.0, params=robot, raise_on_failure=False)
    assert g.success, g.message
    assert abs(g.period - 0.272906284069) < 1e-9


def test_every_gait_at_a_point_of_a_published_rigid_robot():
    """At 1 m/s the robot has a bounding gait of period 0.31 s and another of 0.41-0.60 s."""
    gaits = solve_gaits(100.0, 71.56695, 1.0, 0.436332313, params=ROBOT, model="rigid")
    periods = [g.period for g in gaits]
    assert periods == sorted(periods) and all(g.success for g in gaits)
    assert any(abs(T - 0.31) < 0.01 for T in periods) and any(0.41 <= T <= 0.60 for T in periods), periods
    assert len({round(T, 6) for T in periods}) == len(periods)  # each once


def test_a_users_own_start_is_refined_and_says_how_far_it_moved():
    paper = solve_gait(250.0, 300.0, 1.0, -0.4)
    guess = (paper.w[0] + 0.01, paper.w[1] - 0.01, paper.w[2] + 0.01)
    g = refine_guess(250.0, 300.0, 1.0, -0.4, guess)
    assert g.success and abs(g.period - paper.period) < 1e-10
    assert 0.005 < g.checks["guess_moved"] < 0.02 and "moved" in g.message
    state = paper.apex_state()
    E0, xdot, thetadot, theta1 = apex_condition(state, PAPER, "flexible", 250.0)
    assert abs(E0 - 300.0) < 1e-9 and (xdot, thetadot) == (1.0, -0.4) and theta1 == state[2]
    with pytest.raises(ValueError, match="posture"):
        apex_condition(state + np.r_[0, 0, 0, 0.1, 0, 0, 0, 0], PAPER, "flexible", 250.0)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "bounding.cli", *args], capture_output=True, text=True, timeout=300)


def test_cli_apex_state_and_guess_and_rigid_without_kt():
    paper = solve_gait(250.0, 300.0, 1.0, -0.4)
    state = ",".join(repr(float(v)) for v in paper.apex_state())
    angles = ",".join(repr(v) for v in paper.touchdown_angles)
    out = _cli("gait", "--kt", "250", "--apex-state", state, "--touchdown-angles", angles, "--json")
    assert out.returncode == 0, out.stderr
    assert abs(json.loads(out.stdout)["period"] - paper.period) < 1e-10
    bad = _cli("gait", "--kt", "250", "--E0", "300", "--xdot", "1", "--thetadot", "-0.4", "--guess", "1,2")
    assert bad.returncode == 2 and "--guess" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
    rigid = _cli("gait", "--model", "rigid", "--E0", "300", "--xdot", "1", "--thetadot", "-0.4", "--json")
    assert rigid.returncode == 0, rigid.stderr
    assert math.isfinite(json.loads(rigid.stdout)["period"])
    flexible = _cli("gait", "--E0", "300", "--xdot", "1", "--thetadot", "-0.4")
    assert flexible.returncode == 2 and "--kt is required" in flexible.stderr


def test_peak_vertical_grf_is_the_located_maximum_of_the_vertical_component():
    """Against a dense resampling of the cycle (a 20 us step): the located peak is at least every sample and
    within 1e-6 relative of the largest; never above the magnitude's peak."""
    g = solve_gait(250.0, 300.0, 1.0, -0.4)
    dense = simulate(g.apex_state(), g.w[1:3], 250.0, PAPER, t_max=1.0, h=2e-5)
    for leg in range(2):
        sampled = float(np.max(dense.grf[:, 2 * leg + 1]))
        assert sampled <= g.peak_grf_vertical[leg] * (1 + 1e-12)
        assert g.peak_grf_vertical[leg] - sampled < 1e-6 * sampled
        assert g.peak_grf_vertical[leg] <= g.peak_grf[leg] * (1 + 1e-12)
    assert g.as_dict()["peak_grf_vertical"] == g.peak_grf_vertical


def test_hip_offset_flags_and_D_equal_to_L_gives_todays_answer():
    from bounding.cli.main import _params, parser

    args = parser().parse_args(["gait", "--kt", "98", "--E0", "300", "--xdot", "1", "--thetadot", "0", "--D", "0.06"])
    inside = _params(args)
    assert inside.hip_offset(1) == inside.hip_offset(2) == 0.06 and not inside.symmetric
    assert inside.gait_dict(98.0)["D1"] == 0.06 and inside.gait_dict(98.0)["L1"] == PAPER.L
    sides = _params(parser().parse_args(["gait", "--kt", "98", "--E0", "300", "--xdot", "1", "--thetadot", "0",
                                         "--D1", "0.05", "--D2", "0.07"]))
    assert (sides.hip_offset(1), sides.hip_offset(2)) == (0.05, 0.07)
    at_L = _params(parser().parse_args(["gait", "--kt", "250", "--E0", "300", "--xdot", "1", "--thetadot", "-0.4",
                                        "--D", str(PAPER.L)]))
    assert at_L.symmetric
    assert solve_gait(250.0, 300.0, 1.0, -0.4, params=at_L).w.tolist() == solve_gait(250.0, 300.0, 1.0, -0.4).w.tolist()


def test_a_branch_goes_through_a_sequence_change():
    """A published robot's values: at k_t = 97.8258 the hind-first bound's double-stance-free phases vanish
    (its touchdowns and its liftoffs come together), and the branch goes on as the fore-first bound, its
    events swapped; the simulation from that point passes the touchdowns and the liftoffs each as one event."""
    robot = Parameters().replace(m=18.8, J=0.53, L=0.29, l=0.67, k_leg=8000, g=9.8)
    fam = gait_family(362.4476645585411, 1.0, 0.0, kt_min=80.0, kt_max=110.0, points=3, params=robot,
                      floquet_crossings=False)
    assert all(g.success for g in fam.members), [g.message for g in fam.members]
    first, last = fam.members[0].as_dict()["phase_sequence"], fam.members[-1].as_dict()["phase_sequence"]
    assert first[:2] == ["hind_touchdown", "fore_touchdown"] and last[:2] == ["fore_touchdown", "hind_touchdown"]
    change = [sp for sp in fam.special_points if sp["kind"] == "sequence_change"]
    assert len(change) == 1 and abs(change[0]["kt"] - 97.8258) < 1e-3
    assert change[0]["sequences"] == [first, last]
    assert change[0]["at"]["same_events"] and change[0]["at"]["period_match"] < 1e-9
    assert change[0]["inside"]["same_events"]
    assert not [sp for sp in fam.special_points if sp["kind"] == "branch_end"]


@pytest.mark.parametrize("E0,xdot,thetadot,kt", [
    (300.0, 0.0, 0.0, 397.85), (300.0, 1.0, -0.4, 331.94), (400.0, 0.0, 0.0, 61.61), (400.0, 0.0, 0.0, 88.09),
    (400.0, 0.5, -0.2, 338.82), (400.0, 1.0, -0.4, 83.80), (400.0, 0.5, -0.2, 62.16), (400.0, 1.0, -0.4, 62.20)])
def test_fig7_floquet_crossings_are_where_their_test_is_zero(E0, xdot, thetadot, kt):
    """Fig. 7's Floquet crossings, one or two of each case and energy (the +1 ones: the hop's at 61.61 and both
    bounding cases' at 62.16 and 62.20, 400 J; the others are -1; case 2's at 316.88 is test_switch.py's): the located gait's test (det(DP -+ I) on the
    non-trivial multipliers) is zero, and gaits solved 1 N m/rad to either side (from the located one, each
    confirmed by the event-located simulation) have it of opposite signs, a thousand times larger. Fig. 7's
    other five (hop 100.82 and 418.35, case 2 84.06, case 3 351.22 at 400 J) are located by the same code;
    `make paper` lists them all in fig7.csv (model "special")."""
    from bounding.numerics.sensitivity import crossing_tests

    fam = gait_family(E0, xdot, thetadot, kt_min=kt - 2, kt_max=kt + 2, points=2)
    crossings = [sp for sp in fam.special_points if sp["kind"] == "floquet_crossing"]
    assert len(crossings) == 1 and crossings[0]["kt"] == pytest.approx(kt, abs=0.005), fam.special_points
    sp = crossings[0]
    centre = solve_gait(sp["kt"], E0, xdot, thetadot, guess=fam.members[0])
    sides = [solve_gait(sp["kt"] + d, E0, xdot, thetadot, guess=centre) for d in (-1.0, 1.0)]
    assert centre.success and all(g.success for g in sides)
    name = sp["test"].split(",")[0].removeprefix("floquet_")
    here, lo, hi = (crossing_tests(g.floquet_nontrivial)[name] for g in (centre, *sides))
    assert lo * hi < 0 and abs(here) < 1e-3 * min(abs(lo), abs(hi)), (sp["test"], lo, here, hi)


def test_two_floquet_crossings_between_two_members_are_both_located():
    """The hop at 400 J has a multiplier through -1 at 88.09 and back at 100.82, both between the members at
    76.7 and 117.7 (the 8-point grid over 50-1000 that Fig. B1 seeds from): the interval's middle (95.0, its
    test of the other sign) splits them, and each trial starts from the nearest solve or the traced curve
    (from a member 20 % away Newton did not converge, and the sign change was dropped: the 16-point family
    listed only 100.82 and 419.57)."""
    fam = gait_family(400.0, 0.0, 0.0, kt_min=76.7, kt_max=117.7, points=2)
    crossings = [(round(sp["kt"], 2), sp["test"]) for sp in fam.special_points if sp["kind"] == "floquet_crossing"]
    assert crossings == [(88.09, "floquet_-1"), (100.82, "floquet_-1")], fam.special_points


def test_a_high_energy_hops_confirmation_closes_to_1e_6_with_finer_steps_where_5_ms_do_not():
    """Found by the whole-domain fuzz (seed-dependent, one make test-repeat run in twelve): the hop at 750 J,
    k_t = e^6 = 403.4 closed to only 3.5e-6 with the confirmation's 5 ms steps (its stances are short); the
    confirmation takes quarter steps there (2.4e-10, as with 2 ms or 0.25 ms)."""
    import math

    from bounding.gait import solve_gait

    g = solve_gait(math.exp(6.0), 750.0, 0.0, 0.0, raise_on_failure=False)
    assert g.success and g.checks["apex_return"] <= 1e-9 and g.checks["period_match"] < 1e-8
