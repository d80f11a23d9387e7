"""Design by optimisation (bounding optimize, bd.optimize): exact gradients against central differences, the
optimum against a dense scan of the gait family, and an optimum on a bound (here the branch's end) said so."""
import json

import numpy as np
import pytest

import bounding as bd
from bounding.cli.main import main
from bounding.gait import gait_family, solve_gait
from bounding.parameters import PAPER
from bounding.studies.design_problem import DesignProblem, gradient_check


@pytest.mark.parametrize("objective", ["peak_grf", "peak_grf_vertical", "impulse", "max_floquet"])
def test_the_gradients_are_the_central_differences(objective):
    """d(objective)/d(log k_t, log k_leg, log E0) from the implicit function theorem against central differences
    of converged gaits (h = 1e-4 in the logs), case 3 at k_t = 250, E0 = 300 J."""
    gait = solve_gait(250.0, 300.0, 1.0, -0.4)
    y = np.log([250.0, PAPER.k_leg, 300.0])
    problem = DesignProblem(300.0, 1.0, -0.4, ("kt", "k_leg", "E0"), objective, PAPER, "flexible", [(y, gait)])
    assert gradient_check(problem, y) < 1e-6


def test_the_gradients_in_the_fore_and_hind_values_are_the_central_differences():
    """The same in the fore/hind asymmetric model (case 2 at k_t = 250, E0 = 300 J, m2 = 18, k_leg2 = 8500, the
    hips at D1 = D2 = L = 0.19 m, the paper's layout), in m2 and D2, of both legs' peaks and of the two largest
    Floquet moduli, each side of every central difference a gait continued there along the homotopy in p.
    Extrapolated (Richardson, h = 1e-4 and 5e-5): the plain central difference's O(h^2) error is 7e-5 relative
    in D2 at h = 1e-4, falling 100-fold at h = 1e-5, where the solves' noise is 1e-5 in k_t."""
    params = PAPER.replace(m2=18.0, k_leg2=8500.0)
    gait = solve_gait(250.0, 300.0, 0.5, -0.2, params=params)
    assert gait.success and gait.asymmetric
    y = np.log([18.0, 0.19])
    problem = DesignProblem(300.0, 0.5, -0.2, ("m2", "D2"), "peak_grf", params, "flexible", [(y, gait)],
                            max_floquet=10.0)
    assert gradient_check(problem, y, extrapolated=True) < 1e-5


def test_the_fore_mass_that_makes_the_gait_least_unstable_and_where_its_branch_folds():
    """Case 2 at k_t = 250, E0 = 300 J, the fore body's mass m2 in [14, 18.4] kg (the hind's 18.4, where the
    search starts): the largest Floquet modulus is least inside, where a multiplier near -1.29 and one near +1.29
    have equal moduli (a kink of max_floquet); gaits solved 0.02 kg either side (continued from it) are less
    stable. Below, the branch along m2 folds near 16.06 kg: the search stays above it,
    and the homotopy from the means finds no gait at 15.9 kg."""
    design = bd.optimize(E0=300, xdot=0.5, thetadot=-0.2, vary="m2", bounds={"m2": (14.0, 18.4)},
                         objective="max_floquet", scan_points=4)
    assert design.success and design.kkt_residual < 1e-5, design.message
    m2, value = design.x["m2"], design.value
    assert 16.1 < m2 < 16.4 and 1.2 < value < 1.36 and len(design.active) == 2  # both moduli active: interior
    moduli = sorted(abs(design.gait.floquet_nontrivial))
    assert moduli[-1] == pytest.approx(moduli[-2], rel=1e-6) == pytest.approx(value, rel=1e-12)
    assert all(s["value"] >= value for s in design.as_dict()["scan"])
    for side in (-0.02, 0.02):
        g = solve_gait(250.0, 300.0, 0.5, -0.2, params=PAPER.replace(m2=m2 + side), guess=design.gait)
        assert g.success and g.largest_floquet_modulus > value
    assert min(s["x"]["m2"] for s in design.as_dict()["scan"]) > 16.0  # the scan along m2 stops at the fold
    beyond = solve_gait(250.0, 300.0, 0.5, -0.2, params=PAPER.replace(m2=15.9), raise_on_failure=False)
    assert not beyond.found and "folds back" in beyond.message


def test_a_stability_constraint_below_the_least_max_floquet_is_infeasible_and_says_where_the_least_is(capsys):
    """Case 2 at 300 J: no gait of the branch has all its multipliers inside |lambda| <= 1.05. The command says
    so (status infeasible, exit 3, one line on stderr) with its evidence, the least max_floquet and where;
    gaits solved independently at 0.1 % either side of it are less stable, and the one there has it."""
    code = main(["optimize", "--E0", "300", "--xdot", "0.5", "--thetadot", "-0.2", "--bounds", "kt=250:1000",
                 "--scan-points", "4", "--constraint", "max_floquet<=1.05", "--json"])
    out, err = capsys.readouterr()
    design = json.loads(out)
    assert code == 3 and design["status"] == "infeasible" and design["x"] == {} and design["value"] is None
    assert len(err.splitlines()) == 1 and "max_floquet <= 1.05" in err and design["constraint"] == "max_floquet<=1.05"
    least, kt = design["evidence"]["least_max_floquet"], design["evidence"]["at"]["kt"]
    assert 1.05 < least < 1.2 and 250 < kt < 1000 and design["evidence"]["kkt_residual"] < 1e-6
    there = solve_gait(kt, 300.0, 0.5, -0.2)
    assert there.largest_floquet_modulus == pytest.approx(least, rel=1e-9)
    for side in (0.999, 1.001):
        assert solve_gait(kt * side, 300.0, 0.5, -0.2, guess=there).largest_floquet_modulus > least


def test_the_hops_least_max_floquet_at_400_J_is_at_the_bound_and_says_so():
    """The hop at 400 J: its largest Floquet modulus falls with k_t over the whole range (a complex pair of its
    multipliers turns into two real ones on the way, which changes how many distinct moduli there are), so
    the least is at the upper bound and the design says so; a gait solved 1 % softer has a larger one."""
    design = bd.optimize(E0=400, xdot=0.0, thetadot=0.0, vary="kt", bounds={"kt": (50, 1000)}, scan_points=4,
                         objective="max_floquet")
    assert design.success and design.x["kt"] == pytest.approx(1000.0, rel=1e-12), design.message
    assert design.active[0] == "kt at its upper bound 1000"
    assert design.value == pytest.approx(design.gait.largest_floquet_modulus, rel=1e-12)
    softer = solve_gait(990.0, 400.0, 0.0, 0.0, guess=design.gait)
    assert softer.largest_floquet_modulus > design.value > 1.0


def test_two_variables_k_t_and_e0_the_least_max_floquet_is_a_minimum_in_k_t_on_the_energy_bound():
    """Case 2 over k_t in [250, 400] and E0 in [290, 310] J: the largest Floquet modulus is least at E0's lower
    bound (the design says so) and at an interior k_t there; gaits solved independently 0.1 % either side in
    k_t, and 1 J above in E0, have larger ones."""
    design = bd.optimize(E0=300, xdot=0.5, thetadot=-0.2, vary="kt,E0", bounds={"kt": (250, 400), "E0": (290, 310)},
                         objective="max_floquet", scan_points=4)
    assert design.success and design.kkt_residual < 1e-6, design.message
    assert design.x["E0"] == pytest.approx(290.0, rel=1e-12) and "E0 at its lower bound 290" in design.active
    kt = design.x["kt"]
    assert 250 < kt < 400 and not any(a.startswith("kt at") for a in design.active)
    for at in ((kt * 0.999, 290.0), (kt * 1.001, 290.0), (kt, 291.0)):
        g = solve_gait(*at, 0.5, -0.2, guess=design.gait)
        assert g.largest_floquet_modulus > design.value, at


def test_a_binding_stability_constraint_is_active_at_the_optimum():
    """Case 2 at 300 J: the peak GRF falls with k_t while the largest Floquet modulus grows past k_t = 323, so
    max_floquet <= 1.15 stops the search where the modulus is 1.15, short of the bound (590; the branch
    ends at 598.84): a gait solved 0.1 % stiffer has a smaller peak GRF and a modulus above 1.15."""
    design = bd.optimize(E0=300, xdot=0.5, thetadot=-0.2, vary="kt", bounds={"kt": (250, 590)}, scan_points=4,
                         constraint="max_floquet<=1.15")
    assert design.success and design.kkt_residual < 1e-5, design.message
    assert any(a.startswith("max_floquet <= 1.15") for a in design.active) and design.x["kt"] < 589
    assert design.gait.largest_floquet_modulus == pytest.approx(1.15, abs=1e-6)
    stiffer = solve_gait(design.x["kt"] * 1.001, 300.0, 0.5, -0.2, guess=design.gait)
    assert stiffer.largest_floquet_modulus > 1.15 and max(stiffer.peak_grf) < design.value


def test_an_optimum_at_the_branchs_end_is_the_scans_least_and_says_so():
    """Case 3 at 300 J: the peak GRF falls along the whole branch, so its least is at the branch's end, the
    hind liftoff's grazing at k_t = 426.38, and the design says so; a dense scan of the family (continued
    member to member up to the end) has its least at its last point, equal to the optimum's to 0.01 N."""
    design = bd.optimize(E0=300, xdot=1.0, thetadot=-0.4, vary="kt", bounds={"kt": (250, 1000)}, scan_points=4)
    assert design.success and design.kkt_residual < 1e-5, design.message
    assert design.x["kt"] == pytest.approx(426.38, abs=0.01)
    assert design.active[0].startswith("kt at the branch's end (grazing at k_t = 426.38")
    scan = gait_family(300.0, 1.0, -0.4, kt_min=415.0, kt_max=design.x["kt"], points=4, floquet_crossings=False)
    peaks = [max(g.peak_grf) for g in scan.members if g.success]
    assert len(peaks) == 4 and int(np.argmin(peaks)) == 3
    assert design.value == pytest.approx(peaks[-1], abs=0.01)
    assert design.gait.success and max(design.gait.peak_grf) == pytest.approx(design.value, rel=1e-12)


def test_with_k_leg_free_the_least_peak_lies_on_the_end_that_k_leg_moves():
    """Case 2 at 300 J, k_t in [50, 1000] and k_leg in [4000, 16000]: the branch's end (the hind liftoff's
    grazing, at k_t = 598.84 for the paper's k_leg) moves with k_leg, and the least peak GRF lies on it at the
    softest legs. Checked against a family we did not steer: the k_t branch at that k_leg (gait_family, its end
    located by the family's own grazing test) ends at the optimum's k_t to 1e-5, and every member of it loads
    the feet more. The derivative along the end (its curve's tangent, the implicit function theorem on the
    augmented system) against central differences of gaits solved on it."""
    import math

    from bounding.gait.segments import full_shooting
    from bounding.numerics.buffered import buffered
    from bounding.studies.branch_end import EndCurve

    design = bd.optimize(E0=300, xdot=0.5, thetadot=-0.2, vary="kt,k_leg", bounds={"k_leg": (4000, 16000)})
    assert design.success and design.gait.success, design.message
    assert design.x["k_leg"] == pytest.approx(4000.0, rel=1e-9)
    assert design.active[0].startswith("kt at the branch's end (the hind liftoff grazes")
    assert "k_leg at its lower bound 4000" in design.active
    fam = gait_family(300.0, 0.5, -0.2, kt_min=50.0, kt_max=1000.0, points=6, params=PAPER.replace(k_leg=4000.0),
                      floquet_crossings=False)
    (end,) = [s for s in fam.special_points if s["kind"] == "grazing"]
    assert design.x["kt"] == pytest.approx(end["kt"], rel=1e-5)
    assert all(max(g.peak_grf) > design.value for g in fam.members if g.success)
    gait = design.gait
    rates = np.ravel(buffered(full_shooting(gait.model, tuple(gait.segments), gait.steps)[2])(
        gait.w, np.array([gait.E0, gait.xdot, gait.thetadot]), gait.p)[1])
    tau = float(rates[-1])
    assert 0 < tau < 1e-2  # the end's event is the cycle's last liftoff, crossed slowly there
    curve = EndCurve(gait, end["test"].split(",")[0], "peak_grf")
    assert curve.tau == pytest.approx(tau, rel=1e-9)  # the curve's level: that event's rate at the optimum
    u, h = math.log(4400.0), 1e-4
    fd = (curve.value(u + h) - curve.value(u - h)) / (2 * h)
    assert curve.gradient(u) == pytest.approx(fd, rel=1e-6)
    assert fd > 0  # softer legs, lower peaks along the end: the bound is the optimum
    impulse = EndCurve(gait, end["test"].split(",")[0], "impulse")  # the quadratures' derivatives too
    fd = (impulse.value(u + h) - impulse.value(u - h)) / (2 * h)
    assert impulse.gradient(u) == pytest.approx(fd, rel=1e-6)


def test_several_minima_are_each_found_and_the_interior_one_agrees_with_a_dense_scan_refined():
    """Case 3 at 400 J (Fig. 7's non-monotone line): the peak GRF has an interior local minimum near k_t = 81.5
    (KKT residual below 1e-6) and its least at the branch's end, k_t = 432.60; a local search from each of
    the scan's local minima finds both. A dense scan brackets the interior one within its spacing, and
    Brent's method on the bracket (gait solves only, no gradient) meets it to 1e-6 relative."""
    from scipy.optimize import minimize_scalar

    design = bd.optimize(E0=400, xdot=1.0, thetadot=-0.4, vary="kt", bounds={"kt": (50, 1000)}, scan_points=8)
    assert design.success and design.x["kt"] == pytest.approx(432.60, abs=0.01), design.message
    assert design.active[0].startswith("kt at the branch's end (grazing")
    inner = [m for m in design.local_minima if 60 < m["x"]["kt"] < 110]
    assert len(inner) == 1 and inner[0]["value"] > design.value and inner[0]["kkt_residual"] < 1e-6
    assert not inner[0]["active"][0].startswith("kt at"), inner[0]["active"]
    scan = gait_family(400.0, 1.0, -0.4, kt_min=74.0, kt_max=90.0, points=6, floquet_crossings=False)
    members = [g for g in scan.members if g.success]
    i = int(np.argmin([max(g.peak_grf) for g in members]))
    assert members[i - 1].kt < inner[0]["x"]["kt"] < members[i + 1].kt
    near = {"gait": members[i]}

    def peak(kt):
        near["gait"] = solve_gait(kt, 400.0, 1.0, -0.4, guess=near["gait"])
        return max(near["gait"].peak_grf)

    brent = minimize_scalar(peak, bounds=(members[i - 1].kt, members[i + 1].kt), method="bounded",
                            options={"xatol": 1e-9})
    assert brent.x == pytest.approx(inner[0]["x"]["kt"], rel=1e-6)
    assert inner[0]["value"] <= brent.fun + 1e-9


def test_the_command_prints_the_design_as_json(capsys):
    """Case 3 given by its ratio thetadot1(0) / xdot_c(0) = -0.4 rad/m at 1 m/s (thetadot1(0) = -0.4 rad/s)."""
    code = main(["optimize", "--model", "gait", "--objective", "impulse", "--vary", "kt", "--bounds", "kt=240:260",
                 "--E0", "300", "--xdot", "1.0", "--thetadot-ratio", "-0.4", "--scan-points", "3", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0, out["message"]
    assert {"success", "status", "message", "x", "value", "active", "kkt_residual", "iterations", "evaluations",
            "gait", "local_minima"} <= set(out)
    assert out["x"]["kt"] == pytest.approx(260, rel=1e-9) and out["active"] == ["kt at its upper bound 260"]
    assert out["gait"]["success"] and out["gait"]["thetadot"] == -0.4  # the impulse falls with k_t (Fig. 7): its least is at the upper bound


@pytest.mark.parametrize("argv,says", [
    (["--vary", "kt", "--bounds", "k_leg=1:2"], "--bounds names k_leg, which --vary does not"),
    (["--model", "rigid", "--vary", "kt"], "--vary kt: the rigid body has no spine spring"),
    (["--vary", "kt", "--bounds", "kt=50"], "--bounds takes NAME=LO:HI"),
    (["--thetadot-ratio", "-0.4"], "give --thetadot or --thetadot-ratio (one of them)"),
    (["--vary", "kt,E0"], "--vary E0 needs its bounds: --bounds E0=LO:HI"),
    (["--vary", "E0", "--bounds", "E0=310:320"], "--E0 300 (the scan's energy, where the search starts) must lie in"),
    (["--vary", "m2"], "--vary m2 needs its bounds: --bounds m2=LO:HI"),
    (["--vary", "m2,E0", "--bounds", "m2=15:19,E0=290:310"], "--vary E0 with fore/hind values: not offered"),
    (["--vary", "k_leg,k_leg2", "--bounds", "k_leg2=4000:9000"], "--vary k_leg with k_leg1 or k_leg2"),
    (["--vary", "m3"], "--vary must name some of kt, k_leg, E0, m1, m2"),
    (["--constraint", "max_floqet<=2"], "--constraint takes max_floquet<=X with X in (0, inf), got 'max_floqet<=2'"),
    (["--constraint", "max_floquet<=-1"], "--constraint takes max_floquet<=X with X in (0, inf)"),
    (["--constraint", "max_floquet<=nan"], "--constraint takes max_floquet<=X with X in (0, inf)"),
])
def test_bad_designs_are_refused_in_one_line(capsys, argv, says):
    code = main(["optimize", *argv, "--E0", "300", "--xdot", "1", "--thetadot", "-0.4"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and says in err, err


def test_a_search_past_an_end_in_k_leg_is_kept_on_the_branch_and_the_end_bracketed():
    """bounding.studies.branch_end.shrink and located_end on a branch that has gaits for k_leg >= 4345 only (a
    stand-in problem whose gait() refuses below it, as the hop's at k_t = 1000, 300 J does): a trial at 4000
    moves the lower bound halfway to the nearest gait met, and an answer on that bound is moved out to the end,
    bracketed to END_GAP in log k_leg, the bound named as the end with the nearest value refused."""
    import math

    from bounding.studies import branch_end as BE
    from bounding.studies.design_problem import OffBranch

    end = math.log(4345.0)

    class Branch:
        known = [(np.log([1000.0, 6000.0]), None)]

        def gait(self, y, cold=True):
            if y[1] < end:
                raise OffBranch(f"no confirmed gait at k_leg = {math.exp(y[1]):.6g}", np.array(y, float))
            return object()

    problem, vary = Branch(), ("kt", "k_leg")
    lo, hi, lower, upper, past = np.log([50.0, 4000.0]), np.log([1000.0, 16000.0]), {}, {}, {}
    try:
        problem.gait(np.log([1000.0, 4000.0]))
    except OffBranch as exc:
        assert BE.shrink(exc, problem, vary, lo, hi, lower, upper, past)
    assert lo[1] == pytest.approx(0.5 * (math.log(4000.0) + math.log(6000.0)))
    assert lo[0] == pytest.approx(math.log(50.0)) and hi[1] == pytest.approx(math.log(16000.0))  # the others kept
    y = np.array([math.log(1000.0), lo[1]])  # the search's answer on the moved bound
    assert BE.located_end(y, problem, vary, lo, hi, past, lower, upper)
    assert end <= lo[1] < end + BE.END_GAP and end - BE.END_GAP < past[("k_leg", 0)] < end
    assert lower["k_leg"].startswith("the branch's end in k_leg (no confirmed gait below it: at 434")
    assert not BE.located_end(np.array([math.log(1000.0), lo[1]]), problem, vary, lo, hi, past, lower, upper)


def test_an_end_met_at_another_k_t_is_not_claimed_where_the_search_ends():
    """The branch's end in k_leg moves with k_t (here: gaits for k_leg >= 4345 at k_t >= 500 only, all k_leg below):
    a trial refused at k_t 1000 shrinks the box, but where the search then ends at k_t 100 on the moved bound,
    the refused k_leg is tried there first: a gait, so no end is claimed there and the box is the one before
    the shrink again (the 400 J bounding case with k_leg free had claimed one at k_t 81.5, k_leg 7843, where
    gaits are confirmed down to 7500 N/m)."""
    import math

    from bounding.studies import branch_end as BE
    from bounding.studies.design_problem import OffBranch

    class Branch:
        known = [(np.log([1000.0, 6000.0]), None)]

        def gait(self, y, cold=True):
            if y[0] >= math.log(500.0) and y[1] < math.log(4345.0):
                raise OffBranch(f"no confirmed gait at k_leg = {math.exp(y[1]):.6g}", np.array(y, float))
            return object()

    problem, vary = Branch(), ("kt", "k_leg")
    lo, hi, lower, upper, past = np.log([50.0, 4000.0]), np.log([1000.0, 16000.0]), {}, {}, {}
    box = (lo.copy(), hi.copy(), dict(lower), dict(upper))
    try:
        problem.gait(np.log([1000.0, 4000.0]))
    except OffBranch as exc:
        assert BE.shrink(exc, problem, vary, lo, hi, lower, upper, past)
    assert lo[1] > math.log(4000.0) and "k_leg" in lower
    y = np.array([math.log(100.0), lo[1]])  # the search's answer on the moved bound, at another k_t
    assert BE.located_end(y, problem, vary, lo, hi, past, lower, upper, box)  # the box restored: search again
    assert lo[1] == pytest.approx(math.log(4000.0)) and ("k_leg", 0) not in past and lower.get("k_leg") is None


def test_the_hops_branch_in_k_leg_ends_where_its_touchdowns_graze_at_the_apex():
    """The 300 J hop at k_t = 1000 (the k_leg-free search's answer sits there): as k_leg falls the flight before
    touchdown shrinks, and the branch ends where the touchdowns' descent rate is zero, the apex at touchdown
    height. located_graze finds that k_leg by Newton on the curve's augmented system (k_t held); the
    shooting from the neighbouring gait brackets it independently: it converges at 4341 and not at 4340 (the
    branch folds there: no solution beyond it to simulate). Next to the end the simulation confirms some of the
    converged gaits and rejects others (a swing foot, snapped to its touchdown angle at liftoff, starts below
    the ground and touches down at once): the search's answer is its last confirmed gait, 4344.8."""
    from bounding.studies.branch_end import located_graze

    far = solve_gait(1000.0, 300.0, 0.0, 0.0, params=PAPER.replace(k_leg=4400.0))
    near = solve_gait(1000.0, 300.0, 0.0, 0.0, params=PAPER.replace(k_leg=4341.0), guess=far)
    below = solve_gait(1000.0, 300.0, 0.0, 0.0, params=PAPER.replace(k_leg=4340.0), guess=near,
                       raise_on_failure=False)
    assert near.found and not below.found and "did not converge" in below.message
    value, reason = located_graze(far, "k_leg", np.log(4000.0), np.log(4400.0))
    assert 4340.0 < value < 4341.0 and "grazes" in reason  # the hop's four events graze at once: one is named
    assert near.durations[0] < 1e-4 < far.durations[0]  # the flight before touchdown: 0.08 ms, against 1.6 ms
    assert located_graze(far, "k_leg", np.log(4350.0), np.log(4400.0)) is None  # none inside a range without it
