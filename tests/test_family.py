"""Continuation along k_t: folds followed, every member a converged orbit of the requested family."""
import math

import numpy as np
import pytest

from bounding.flexible import approx as AP
from bounding.flexible.family import family
from bounding.studies.sweep import sweep

pytestmark = pytest.mark.xdist_group("flexible")  # with Figs. 2-5: one worker builds the flows of n = 1, 2 once


def test_n2_family_at_fixed_energy_follows_the_fold():
    fam = family(2, energy=300.0, kt_min=150.0, kt_max=1000.0, points=25)
    assert fam.orbits
    for o in fam.orbits:
        assert o.converged and o.residual <= 1e-10 and o.n_observed == 2
        assert o.energy == pytest.approx(300.0, rel=1e-10)
    kts = [o.kt for o in fam.orbits]
    doubles = [k for k in set(kts) if kts.count(k) == 2]
    assert len(doubles) >= 10, "both branches of the fold"
    assert len({o.branch for o in fam.orbits}) >= 2
    # at the stiff end both branches sit near the two roots of (18)
    top = sorted((o for o in fam.orbits if o.kt == max(kts)), key=lambda o: o.phi)
    roots = [s.phi for s in AP.at_energy(300.0, max(kts), 2)]
    assert np.allclose([o.phi for o in top], roots, atol=0.05)


def test_n1_family_impulse_falls_with_kt_and_matches_the_approximation_when_stiff():
    fam = family(1, energy=300.0, kt_min=80.0, kt_max=1000.0, points=20)
    assert not fam.missing
    dp = [o.impulse for o in fam.orbits]
    assert np.all(np.diff(dp) < 0)
    stiff = fam.orbits[-1]
    assert stiff.impulse == pytest.approx(AP.at_energy(300.0, stiff.kt, 1)[0].impulse, rel=0.03)


def test_fixed_phi_family():
    fam = family(1, phi=1.2, kt_min=100.0, kt_max=1000.0, points=10)
    assert len(fam.orbits) == 10 and all(abs(o.phi - 1.2) < 1e-9 for o in fam.orbits)
    assert np.all(np.diff([o.period for o in fam.orbits]) < 0)  # T falls as k_t grows (Fig. 3)


def test_sweep_runs_families_in_parallel_and_returns_them_in_order():
    tasks = [("family", dict(n=1, phi=phi, kt_min=300.0, kt_max=600.0, points=4)) for phi in (1.0, 1.5)]
    out = sweep(tasks, workers=2)
    assert [round(f.value, 6) for f in out] == [1.0, 1.5]
    assert all(len(f.orbits) == 4 for f in out)


@pytest.mark.parametrize("kw,name", [(dict(kt_min=100.0, kt_max=50.0, points=5), "kt_max"),
                                     (dict(kt_min=-1.0, kt_max=50.0, points=5), "kt_min"),
                                     (dict(kt_min=10.0, kt_max=50.0, points=1), "points")])
def test_bad_family_input(kw, name):
    with pytest.raises(ValueError, match=name):
        family(1, energy=300.0, **kw)


def test_special_points_are_located_on_the_curve_not_read_off_the_grid():
    """The n = 2 fold at E = 300 J from two different grids agrees to 1e-6 relative in k_t; at the located
    grazing point the highest mid-flight r is zero."""
    a = family(2, energy=300.0, kt_min=150.0, kt_max=1000.0, points=25)
    b = family(2, energy=300.0, kt_min=120.0, kt_max=900.0, points=7)
    folds = [[s["kt"] for s in f.special_points if s["kind"] == "fold"] for f in (a, b)]
    assert len(folds[0]) == 1 and folds[0][0] == pytest.approx(folds[1][0], rel=1e-6)
    assert not any(abs(o.kt - folds[0][0]) < 1e-3 * o.kt for o in a.orbits)  # not a grid point
    grazing = [s for s in a.special_points if s["kind"] == "grazing"]
    assert grazing and all(abs(s["member"].margin) < 1e-8 for s in grazing)
    for s in a.special_points:
        assert s["member"].found and s["reason"]


def test_a_point_on_a_traced_curve_is_the_quadratic_through_three_points_and_the_chord_across_a_fold():
    """continuation.point_at: exact on a curve quadratic in u (from either neighbour), linear on the chord where
    u turns back next to it (a fold between the points)."""
    from bounding.numerics.continuation import point_at

    u = np.array([0.0, 0.3, 0.7, 1.2])
    X = np.column_stack([2 * u ** 2 - u + 1, np.sin(u), u])
    for i, at in ((0, 0.1), (1, 0.5), (2, 1.0)):
        assert point_at(X, i, at)[0] == pytest.approx(2 * at ** 2 - at + 1, rel=1e-13)
    fold = np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 0.5]])
    assert point_at(fold, 0, 0.5)[0] == pytest.approx(0.5, rel=1e-13)


def test_a_corrector_that_stalls_at_its_discretization_floor_raises_the_level_at_once():
    """continuation.trace: two rows that disagree by 5e-10 at level 0 (an inconsistent discretization, like
    the shooting's coarse flow) and agree at level 1. The corrector gives up after one step that does not
    halve the residual, and the trace moves to level 1 at once (formerly: 12 iterations a trial and the
    step halved nine times first, about 120 evaluations)."""
    from bounding.numerics.continuation import trace

    calls = []

    def system(X, level):
        calls.append(level)
        z, u = X
        gap = 5e-10 if level == 0 else 0.0
        return np.array([z - u, z - u + gap]), np.array([[1.0, -1.0], [1.0, -1.0]])

    curve = trace(system, np.array([1.0, 1.0]), lo=0.9, hi=3.0, tol=1e-10, max_level=1)
    assert curve.X[-1, 1] > 3.0 and curve.levels[-1] == 1 and curve.levels[1] == 1
    assert calls.count(0) <= 4 and len(calls) < 60


def test_both_members_next_to_a_fold_are_cut_where_one_step_of_the_trace_straddles_it():
    """The atlas line E = 323.23 J (100 k_t from 20 to 1000): k_t = 37.6367 lies just below the fold at
    37.645, and one step of the trace runs across the fold with both ends on one side of it. The located
    fold is a point of the curve for the cut, so both members there are found (one was missing before)."""
    energy = 200 + 200 * 61 / 99  # the atlas energy axis 200:400:100, line 61
    fam = family(1, energy=energy, kt_min=20.0, kt_max=1000.0, points=100)
    kt = fam.kts[np.argmin(np.abs(fam.kts - 37.6367))]
    fold = [s["kt"] for s in fam.special_points if s["kind"] == "fold" and abs(s["kt"] - kt) < 0.01 * kt]
    assert fold and kt < fold[0]
    here = sorted((o for o in fam.orbits if o.kt == kt), key=lambda o: o.phi)
    assert len(here) == 3 and all(o.admissible for o in here)
    assert here[1].phi == pytest.approx(2.0459, abs=1e-3) and here[2].phi == pytest.approx(2.0861, abs=1e-3)


def test_a_special_point_where_two_tests_vanish_names_both_whichever_a_trace_met_first():
    """R-symmetry ends two phases of a gait at one k_t; which duration's zero the trace locates first is
    round-off. The point keeps both tests and both reasons, sorted, so the answer does not depend on it."""
    from bounding.numerics.continuation import SpecialPoint, merged_into

    reasons = {"duration_2": "the phase before apex shrinks to nothing",
               "duration_5": "the phase before fore_touchdown shrinks to nothing"}
    outcomes = []
    for first, second in (("duration_2", "duration_5"), ("duration_5", "duration_2")):
        found = [{"kind": "branch_end", "kt": 410.0, "test": first, "reason": reasons[first]}]
        sp = SpecialPoint("branch_end", second, np.zeros(3), 0, reasons[second])
        assert merged_into(found, sp, 410.0 * (1 + 1e-7)) and merged_into(found, sp, 410.0)
        assert not merged_into(found, sp, 411.0)  # elsewhere: a point of its own
        assert not merged_into(found, SpecialPoint("fold", second, np.zeros(3), 0, "k_t turns back"), 410.0)
        outcomes.append(found)
    assert outcomes[0] == outcomes[1] and outcomes[0][0]["test"] == "duration_2, duration_5"
    assert outcomes[0][0]["reason"] == "; ".join(reasons.values())


def test_the_continuations_dg_dkt_is_the_central_difference_of_g_in_kt():
    """shooting's continuation function takes G_z and dG/dk_t from one sweep (k_t a symbol of its own bound to
    p[k_t]): dG/dk_t against central differences of G, and G_z against the Newton function's."""
    from bounding.flexible.orbit import solve_orbit
    from bounding.flexible.shooting import functions

    o = solve_orbit(300.0, 1, energy=320.0)
    fs = functions(o.impact, o.anchor, o.n, o.level)
    z = o.z + 1e-3  # off the orbit
    G, G_z, G_kt = fs.continuation(z, o.p, o.anchor_value)
    h = 1e-4 * o.kt
    fd = (fs.newton(z, o.params.vector(o.kt + h), o.anchor_value)[0]
          - fs.newton(z, o.params.vector(o.kt - h), o.anchor_value)[0]) / (2 * h)
    assert np.max(np.abs(G_kt.ravel() - fd.ravel())) < 1e-7 * max(1.0, np.max(np.abs(fd)))
    assert np.max(np.abs(fd)) > 1e-6  # k_t does move G
    G_n, G_zn, _ = fs.newton(z, o.p, o.anchor_value)
    assert np.array_equal(G, G_n) and np.allclose(G_z, G_zn, rtol=1e-12, atol=1e-14)  # other C: round-off


def _crossing_tests(orbit) -> dict:
    from bounding.numerics.sensitivity import crossing_tests

    return crossing_tests([v for i, v in enumerate(orbit.floquet)
                           if i not in (orbit.family_multiplier, orbit.section_multiplier)])


@pytest.mark.parametrize("n", [1, 2])
def test_every_special_point_of_fig4_is_what_it_says(n):
    """Fig. 4's special points at E = 300 J, each checked for what its kind claims, on the traced curve and on
    the orbit there (which the event-located simulation reproduces, unless a foot crosses the ground
    mid-flight). Each lies on the curve inside one step of the trace, between two traced points a and b: a
    fold where k_t turns back in that step; a Floquet crossing where its test (det(DP -+ I) on the
    non-trivial multipliers, or max |lambda| - 1) is zero, changing sign between the orbits re-solved at a
    and b (where the multipliers of a pair collide at -+1 they sit sqrt(test) off it, so the test, not the
    multipliers, is what is zero); grazing where the highest mid-flight r is zero."""
    from bounding.flexible.orbit import refine

    fam = family(n, energy=300.0, kt_min=20.0, kt_max=1000.0, points=6)
    kinds = [s["kind"] for s in fam.special_points]
    assert {"fold", "floquet_crossing"} <= set(kinds) and (n == 1 or "grazing" in kinds)
    X = fam.curve[:, :6]

    def step_of(m):
        """The step (a, a + 1) of the trace whose chord the point lies on."""
        d = np.linalg.norm(X - np.r_[m.z, math.log(m.kt)], axis=1)
        excess = d[:-1] + d[1:] - np.linalg.norm(np.diff(X, axis=0), axis=1)  # 0 on the chord of a step
        a = int(np.argmin(excess))
        assert excess[a] < 0.05 * np.linalg.norm(X[a + 1] - X[a]), m.kt  # on the curve, inside a step
        return a

    fold_steps = {step_of(s["member"]) for s in fam.special_points if s["kind"] == "fold"}
    for s in fam.special_points:
        m = s["member"]
        assert m.found and m.converged and m.residual < 1e-9, s
        # the simulation reproduces the orbit, or touches down early where the foot crosses the ground mid-flight
        assert m.violations in ([], ["foot_below_ground_in_flight"],
                                ["foot_below_ground_in_flight", "period_not_reproduced"]), s
        a = step_of(m)
        kt_a, kt_b = math.exp(X[a, 5]), math.exp(X[a + 1, 5])
        if s["kind"] == "fold":
            assert (kt_a - m.kt) * (kt_b - m.kt) > 0, (kt_a, m.kt, kt_b)  # k_t turned back in the step
        elif a not in fold_steps:
            assert (kt_a - m.kt) * (kt_b - m.kt) < 0, (kt_a, m.kt, kt_b)  # k_t passed through it
        if s["kind"] == "floquet_crossing":
            ends = [refine(math.exp(X[j, 5]), n, "paper", "energy", 300.0, m.params, X[j, :5]) for j in (a, a + 1)]
            assert all(e.found for e in ends)
            name = s["test"].split(",")[0].removeprefix("floquet_")
            here, (ta, tb) = _crossing_tests(m)[name], (_crossing_tests(e)[name] for e in ends)
            assert ta * tb < 0 and abs(here) < 1e-4 * max(abs(ta), abs(tb)), (s["test"], ta, here, tb)
        if s["kind"] == "grazing":
            assert abs(m.margin) < 1e-8


def test_a_family_from_the_domains_least_kt_steps_past_it_only_on_trial_points():
    """k_t's input domain starts at 1e-3 N m/rad; the continuation's corrector may try a point below it (it had
    ended the family with a refusal naming k_t, a flag the user never typed)."""
    fam = family(1, energy=300.0, kt_min=1e-3, kt_max=1000.0, points=5)
    assert not fam.missing and fam.kts[0] == 1e-3 and all(o.found for o in fam.orbits)
