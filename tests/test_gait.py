"""The bounding gait model (Fig. 1(a)): derivation checks, hybrid simulation, periodic hopping."""
import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp

import generated.bounding_gait as GG
from bounding import gait as GT
from bounding.parameters import PAPER
from bounding.results import Status
from tests import paper as P

RNG = np.random.default_rng(31)
pytestmark = pytest.mark.xdist_group("gait")  # with test_figures.py: one worker, whose cold starts they share


def qdd(x, p, feet=(0.0, 0.0), stance=(0, 0)):
    M, f = GG.dynamics(x, p, feet, stance)
    return np.linalg.solve(np.array(M), np.array(f).ravel())


def test_flight_reduces_to_eq1_under_the_constraint_of_sec2b():
    f1b = sp.lambdify((P.y, P.theta, P.ydot, P.thetadot, P.k_t, P.m, P.J, P.L, P.l, P.g), sp.solve(P.eq1b, P.thetaddot)[0])
    for _ in range(100):
        kt, th, thd, yd = RNG.uniform(50, 1000), RNG.uniform(-0.8, 0.8), RNG.uniform(-10, 10), RNG.uniform(-2, 2)
        p = PAPER.vector(kt)
        x = [0.0, 0.8, -th, th, 0.0, yd, -thd, thd]  # theta1 = -theta2 = -theta, xdot_c = 0
        a = qdd(x, p)
        assert a[0] == pytest.approx(0, abs=1e-10)  # the COM stays on its vertical
        assert a[1] == pytest.approx(-PAPER.g, rel=1e-12)  # (1a)
        assert a[2] == pytest.approx(-a[3], rel=1e-12, abs=1e-10)  # the constraint is invariant
        assert a[3] == pytest.approx(f1b(0.8, th, yd, thd, kt, *[PAPER.m, PAPER.J, PAPER.L, PAPER.l, PAPER.g]), rel=1e-12)


@pytest.mark.parametrize("stance", [(0, 0), (1, 0), (0, 1), (1, 1)])
def test_every_phase_conserves_E_b(stance):
    mdl = GT.model("flexible")
    X, p, st = ca.SX.sym("X", 16), ca.SX.sym("p", 7), ca.SX.sym("s", 2)
    dE = ca.Function("dE", [X, p, st], [ca.mtimes(ca.jacobian(mdl.energy(X, p, st), X), mdl.rhs(X, p, st))])
    for _ in range(50):
        p_ = PAPER.vector(RNG.uniform(50, 1000))
        x = np.concatenate([RNG.uniform(-1, 1, 1), RNG.uniform(0.5, 0.7, 1), RNG.uniform(-0.5, 0.5, 2),
                            RNG.uniform(-2, 2, 4), RNG.uniform(-0.5, 0.5, 2), np.zeros(6)])
        E = float(mdl.energy(x, p_, stance))
        assert abs(float(dE(x, p_, stance))) <= 1e-9 * abs(E) * 10


@pytest.fixture(scope="module")
def hop():
    return GT.solve_gait(250.0, 300.0, 0.0, 0.0)


def test_hopping_gait_converges_and_is_confirmed(hop):
    assert hop.converged and hop.residual <= 1e-9 and hop.admissible and hop.success
    assert hop.violations == [] and hop.flags == [] and hop.status == Status.SUCCESS
    assert hop.checks["same_phase_sequence"] and hop.checks["period_match"] < 1e-8
    assert hop.checks["energy_drift"] <= 1e-9
    assert hop.touchdown_angles == pytest.approx([0.0, 0.0], abs=1e-9)  # the paper's member: vertical legs
    assert hop.impulse["total_vertical"] == pytest.approx(2 * PAPER.m * PAPER.g * hop.period, rel=1e-8)
    assert hop.impulse["hind_vertical"] == pytest.approx(hop.impulse["fore_vertical"], rel=1e-8)
    assert hop.duty_factors[0] == pytest.approx(hop.duty_factors[1], rel=1e-8)
    d = hop.as_dict()
    assert d["success"] is True and d["status"] == "success" and d["violations"] == [] and d["flags"] == []
    assert len(d["apex_state"]) == 8 and d["parameters"]["k_t"] == 250.0
    for key in ("period", "jump_height", "touchdown_angles", "apex", "phase_sequence", "duty_factors", "peak_grf",
                "impulse", "energy_b", "residual", "converged", "admissible", "floquet"):
        assert key in d
    assert set(d["apex"]) == {"y_c", "theta1", "theta2", "xdot_c", "thetadot1", "thetadot2"}
    assert {"hind_vertical", "fore_vertical", "hind_horizontal", "fore_horizontal", "total_vertical",
            "total_magnitude"} <= set(d["impulse"])


def test_hopping_is_a_one_parameter_family(hop):
    r = GT.rank_report(hop)
    assert r["family_dimension"] == 1 and r["singular_values"][-1] < 1e-8 * r["singular_values"][0]


def test_energy_b_matches_eq32(hop):
    a = hop.apex
    E32 = 300.0 + PAPER.m * a["xdot_c"] ** 2 + (PAPER.J + PAPER.m * PAPER.L**2 * math.cos(a["theta1"]) ** 2) * a["thetadot1"] ** 2
    assert hop.energy_b == pytest.approx(E32, rel=1e-12)


def test_warm_start_from_a_neighbour(hop):
    g = GT.solve_gait(260.0, 300.0, 0.0, 0.0, guess=hop)
    assert g.converged and g.admissible and g.iterations <= 8


def test_simulation_falls_and_says_so():
    mdl = GT.model("flexible")
    x0 = np.array(mdl.apex(0.0, 260.0, 0.0, 0.0, PAPER.vector(5.0))).ravel()
    sim = GT.simulate(x0, [1.2, -1.2], 5.0, t_max=3.0)  # legs splayed almost flat: the body reaches the ground
    assert sim.status == "fell"


@pytest.mark.parametrize("kwargs,name", [(dict(E0=200.0), "E0"), (dict(kt=-1.0), "k_t"), (dict(xdot=math.nan), "xdot")])
def test_bad_gait_input(kwargs, name):
    kw = dict(kt=250.0, E0=300.0, xdot=0.0, thetadot=0.0) | kwargs
    with pytest.raises(ValueError, match=name):
        GT.solve_gait(kw["kt"], kw["E0"], kw["xdot"], kw["thetadot"])


def test_bad_touchdown_angle_and_foot_below_ground():
    mdl = GT.model("flexible")
    x0 = np.array(mdl.apex(0.0, 300.0, 0.0, 0.0, PAPER.vector(250.0))).ravel()
    with pytest.raises(ValueError, match="gamma1"):
        GT.simulate(x0, [2.0, 0.0], 250.0)
    low = x0.copy()
    low[1] = 0.3  # hips below l: the swing feet would start in the ground
    with pytest.raises(ValueError, match="below the ground"):
        GT.simulate(low, [0.0, 0.0], 250.0)


@pytest.mark.parametrize("name,key,x0", [("k_t", "kt", 250.0), ("k_leg", "k_leg", 8000.0), ("m", "m", 18.4),
                                         ("J", "J", 0.18), ("L", "L", 0.19), ("E0", "E0", 300.0)])
def test_gait_sensitivities_match_central_finite_differences(hop, name, key, x0):
    """Period, hind vertical impulse and hind peak GRF (magnitude and vertical) against central differences of
    re-solved hops, in the parameters and in E0."""
    S = GT.gait_sensitivities(hop)

    def solve(x):
        kt = x if key == "kt" else 250.0
        prm = PAPER if key in ("kt", "E0") else PAPER.replace(**{key: x})
        return GT.solve_gait(kt, x if key == "E0" else 300.0, 0.0, 0.0, params=prm, guess=hop)

    h = 1e-4 * x0  # central differences: truncation ~1e-8 relative, above the solver's 1e-9 residual noise
    a, b = solve(x0 + h), solve(x0 - h)
    assert S["period"][name] == pytest.approx((a.period - b.period) / (2 * h), rel=1e-5, abs=1e-12)
    fd = (a.impulse["hind_vertical"] - b.impulse["hind_vertical"]) / (2 * h)
    assert S["impulse_hind_vertical"][name] == pytest.approx(fd, rel=1e-5, abs=1e-9)
    assert S["peak_grf_hind"][name] == pytest.approx((a.peak_grf[0] - b.peak_grf[0]) / (2 * h), rel=1e-4)
    fd = (a.peak_grf_vertical[0] - b.peak_grf_vertical[0]) / (2 * h)
    assert S["peak_grf_vertical_hind"][name] == pytest.approx(fd, rel=1e-4)


def test_the_paper_branch_is_the_hop_whose_joint_oscillates_once(hop):
    """Sec. IV-C assumes one body-joint oscillation a cycle; at k_t = 250, E0 = 300 J other hops exist too."""
    assert hop.checks["joint_oscillations"] == 1
    found = GT.hops(250.0, 300.0)
    periods = [2 * (w[3] + w[4]) for w in found]
    assert len(found) >= 3 and periods[0] == pytest.approx(hop.period, rel=1e-8)
    assert periods[1] > 4 * periods[0]  # the others are long hops, the joint swinging 3-5 times


@pytest.fixture(scope="module")
def bounds():
    return {case: GT.solve_gait(250.0, 300.0, *case) for case in ((0.5, -0.2), (1.0, -0.4))}


@pytest.mark.parametrize("case", [(0.5, -0.2), (1.0, -0.4)])
def test_the_papers_bounding_gaits_are_found_and_confirmed(bounds, case):
    g = bounds[case]
    assert g.converged and g.residual <= 1e-9 and g.admissible
    assert g.checks["same_phase_sequence"] and g.checks["period_match"] < 1e-8 and g.checks["energy_drift"] <= 1e-9
    assert g.as_dict()["phase_sequence"] == ["fore_touchdown", "hind_touchdown", "fore_liftoff", "hind_liftoff", "apex"]
    assert g.checks["joint_oscillations"] == 1
    assert GT.rank_report(g)["family_dimension"] == 0  # isolated, unlike hopping
    # momentum balance over a cycle, and the reversor R: both legs carry the same vertical impulse
    assert g.impulse["total_vertical"] == pytest.approx(2 * PAPER.m * PAPER.g * g.period, rel=1e-8)
    assert g.impulse["hind_horizontal"] == pytest.approx(-g.impulse["fore_horizontal"], rel=1e-7)
    assert g.impulse["hind_vertical"] == pytest.approx(g.impulse["fore_vertical"], rel=1e-7)
    assert g.apex["xdot_c"] == case[0] and g.apex["thetadot1"] == case[1] == g.apex["thetadot2"]
    assert g.apex["theta2"] == -g.apex["theta1"]


def test_bounding_swing_foot_in_the_ground_is_flagged_not_hidden(bounds):
    """The fore leg lifts off first and swings at once to gamma2 < 0 while the hind leg still pushes: its
    foot is then below the ground (the paper's swing-leg rule). Reported, and the gait kept."""
    g = bounds[(1.0, -0.4)]
    d = g.as_dict()
    assert d["swing_foot_below_ground"] is True and min(d["checks"]["swing_clearance_after_liftoff"]) < -0.01
    assert "flagged" in d["message"] and d["flags"] == ["swing_foot_below_ground_after_liftoff"]
    assert d["violations"] == [] and d["success"] is True  # a flag, not a violation


def test_bounding_gait_matches_an_independent_scipy_simulation(bounds):
    """The apex state returns to itself under the SciPy model of the baseline (DOP853 with events)."""
    from bench import gait_baseline as GB

    g = bounds[(0.5, -0.2)]
    mdl = GT.model("flexible")
    x0 = np.array(mdl.apex(g.w[0], 300.0, 0.5, -0.2, PAPER.vector(250.0))).ravel()
    x1, T = GB.next_apex(x0, PAPER.vector(250.0), g.touchdown_angles)
    assert T == pytest.approx(g.period, abs=1e-8)
    assert np.max(np.abs(mdl.section(x1) - mdl.section(x0))) < 1e-7


def _scipy_multipliers(g, kt, E0, xdot, thetadot):
    """(ours, the SciPy model's) multipliers of gait g's apex map, sorted: the eigenvalues of its Jacobian by
    central differences of the SciPy model's map (DOP853 with events, rtol 1e-12, bench.gait_baseline) along the
    section's coordinates."""
    from bench import gait_baseline as GB
    from bounding.gait.model import section_indices

    mdl, p = GT.model("flexible"), PAPER.vector(kt)
    x0 = np.array(mdl.apex(g.w[0], E0, xdot, thetadot, p)).ravel()
    on, h = section_indices(4), 1e-5
    columns = []
    for i in on:
        ends = [mdl.section(GB.next_apex(x0 + s * h * np.eye(x0.size)[i], p, g.touchdown_angles)[0]) for s in (1, -1)]
        columns.append((ends[0] - ends[1]) / (2 * h))
    return np.sort_complex(np.asarray(g.floquet)), np.sort_complex(np.linalg.eigvals(np.column_stack(columns)))


def test_bounding_floquet_multipliers_match_the_scipy_apex_map_by_central_differences(bounds):
    """The multipliers of the apex-to-apex map (touchdown angles fixed) against the eigenvalues of its
    Jacobian by central differences of the SciPy model's map: an independent check of the compiled Poincare
    map and its step count."""
    ours, fd = _scipy_multipliers(bounds[(0.5, -0.2)], 250.0, 300.0, 0.5, -0.2)
    assert ours.size == fd.size == 6 and np.max(np.abs(ours - fd)) < 1e-6  # 3e-8 measured
    assert np.min(np.abs(fd - 1)) < 1e-5  # energy's trivial 1 among them


def test_the_hops_multipliers_match_the_scipy_apex_map_whose_perturbations_part_its_touchdowns():
    """The hop's multipliers at 400 J, k_t 70.2206, against central differences of the SciPy model's apex map, as
    for bounding above. A perturbation that pitches the hop parts its simultaneous touchdowns and liftoffs; the
    map is smooth there (each leg's force is zero at its event), and its Jacobian is that of the events split.
    With both events on one duration (their least-squares time) the multipliers were 0.9999 and 1.04 +- 0.73i, a
    +1 crossing that is not there: the map has 0.42 +- 0.53i and 1.85; and with the map at half the shooting's
    steps they were 1.4e-4 off (errata 12)."""
    ours, fd = _scipy_multipliers(GT.solve_gait(70.2206, 400.0, 0.0, 0.0), 70.2206, 400.0, 0.0, 0.0)
    assert ours.size == fd.size == 6 and np.max(np.abs(ours - fd)) < 1e-5, (ours, fd)
    assert np.sort(np.abs(fd - 1))[1] > 0.5  # one multiplier at 1 (energy's), the next 0.79 away: no +1 crossing


def test_bounding_sensitivities_match_central_finite_differences(bounds):
    g = bounds[(0.5, -0.2)]
    S = GT.gait_sensitivities(g)
    h = 1e-4 * 250.0
    a, b = (GT.solve_gait(250.0 + d, 300.0, 0.5, -0.2, guess=g) for d in (h, -h))
    assert S["period"]["k_t"] == pytest.approx((a.period - b.period) / (2 * h), rel=1e-5)
    for leg, name in enumerate(("hind", "fore")):
        assert S[f"peak_grf_{name}"]["k_t"] == pytest.approx((a.peak_grf[leg] - b.peak_grf[leg]) / (2 * h), rel=1e-4)
    fd = (a.impulse["total_magnitude"] - b.impulse["total_magnitude"]) / (2 * h)
    total = S["impulse_hind_magnitude"]["k_t"] + S["impulse_fore_magnitude"]["k_t"]
    assert total == pytest.approx(fd, rel=1e-5)


def test_a_cold_solve_that_misses_the_branch_is_continued_from_the_reference_kt(hop):
    """At k_t = 1000 the theta1(0) scan finds only long hops; the paper's one is reached from k_t = 250."""
    g = GT.solve_gait(1000.0, 300.0, 0.0, 0.0)
    assert g.success and g.checks["joint_oscillations"] == 1
    assert "continued in k_t" in g.message and g.period < hop.period / 1.5


def test_jump_height_is_the_located_minimum_of_y_c(hop):
    """The lowest COM height is located as the root of ydot_c, not read off samples: a dense event-located
    simulation never goes below it, and its lowest sample is within its sampling error above it."""
    sim = hop.simulated(h=hop.period / 4000)
    lowest = hop.apex["y_c"] - hop.jump_height
    assert sim.X[:, 1].min() >= lowest - 1e-12
    assert sim.X[:, 1].min() - lowest < 1e-8


def test_gait_not_found_carries_no_numbers():
    g = GT.solve_gait(250.0, 300.0, 0.5, -0.2, guess=(0.3, 1.2, -1.2), raise_on_failure=False)
    d = g.as_dict()
    if not g.found:
        assert d["success"] is False and d["period"] is None and d["peak_grf"] is None and d["apex_state"] is None
        assert d["status"] in ("not_converged", "no_start", "off_branch") and d["message"]
    else:  # converged somewhere: then it is measured, with its verdict
        assert d["period"] is not None and isinstance(d["violations"], list)


def test_gait_family_locates_where_the_bounding_branch_ends(bounds):
    """Case 2 at E0 = 300 J: the branch ends where the hind leg's liftoff grazes its natural length (its length
    rate there falls to zero), at 598.84 with every phase still of
    positive duration; the grid point beyond it is reported not found, with the reason. (It had been reported
    to end at 588.37 with a first flight of zero, on the other sheet past the unlocated grazing.)"""
    fam = GT.gait_family(300.0, 0.5, -0.2, kt_min=250.0, kt_max=700.0, points=2)
    ends = [s for s in fam.special_points if s["kind"] in ("branch_end", "grazing")]
    assert len(ends) == 1 and ends[0]["kind"] == "grazing" and "hind_liftoff" in ends[0]["test"]
    assert 598.8 < ends[0]["kt"] < 598.9 and "grazes" in ends[0]["reason"]
    assert min(ends[0]["member"]["durations"]) > 1e-3
    first, last = fam.members
    assert first.success and first.period == pytest.approx(bounds[(0.5, -0.2)].period, rel=1e-9)
    assert not last.found and "ends at k_t" in last.message and last.as_dict()["period"] is None


def test_the_E0_floor_is_derived_from_the_gait_model_and_equals_the_flexible_bodys():
    """E0's lower bound: the apex (31) with both hips at height l (vertical legs touching), minimised over
    theta1, from the gait model's own derivation; it equals the flexible body model's energy floor (the
    model at rest on its feet), lies below 2 m g l, and is where the CLI refuses."""
    from bounding.flexible import approx as AP
    from bounding.gait.model import energy_floor, validate

    for kt in (20.0, 250.0, 1000.0):
        floor, _ = energy_floor(kt, PAPER)
        assert floor == pytest.approx(AP.energy_floor(kt, PAPER), rel=1e-12) and floor < PAPER.ground_energy
    floor = energy_floor(250.0, PAPER)[0]
    validate(250.0, floor + 1e-6, 0.0, 0.0, PAPER, "flexible")
    with pytest.raises(ValueError, match=r"E0_floor\(k_t = 250\)"):
        validate(250.0, floor - 1e-6, 0.0, 0.0, PAPER, "flexible")
    with pytest.raises(ValueError, match="2 m g l"):
        validate(250.0, PAPER.ground_energy - 1e-6, 0.0, 0.0, PAPER, "rigid")
