"""Fore/hind asymmetry (issue 11): the asymmetric derivation reduces to the paper's model, conserves E_b in
every phase, and its gaits (reached by continuation from the paper's) are smooth in the split, balance
momentum and are confirmed by the event-located simulation."""
import json

import casadi as ca
import numpy as np
import pytest

import generated.bounding_gait as GS
import generated.bounding_gait_asymmetric as GA
import generated.bounding_gait_rigid as GRS
import generated.bounding_gait_rigid_asymmetric as GRA
from bounding.studies.asymmetry_figure import R_MAX, split_parameters
from bounding.gait import gait_sensitivities, rank_report, solve_gait
from bounding.gait.asymmetry import Homotopy, lift, trace_homotopy
from bounding.gait.shooting import shoot
from bounding.parameters import GAIT_INDEX, INDEX, PAPER

pytestmark = pytest.mark.xdist_group("asymmetry")
RNG = np.random.default_rng(11)


def _equal(p_sym):
    """The asymmetric model's p with both sides at the symmetric p's values."""
    names = {"m1": "m", "m2": "m", "J1": "J", "J2": "J", "L1": "L", "L2": "L", "l1": "l", "l2": "l",
             "k_leg1": "k_leg", "k_leg2": "k_leg", "k_t": "k_t", "g": "g", "D1": "L", "D2": "L"}  # D = L: the paper's hips
    return np.array([p_sym[INDEX[names[n]]] for n in GAIT_INDEX])


def _random_inputs(fn, p_sym):
    args = []
    for i in range(fn.n_in()):
        name, n = fn.name_in(i), fn.size1_in(i)
        args.append(p_sym if name == "p" else (RNG.integers(0, 2, n).astype(float) if name == "stance"
                                              else RNG.uniform(-0.6, 0.6, n) + (0.8 if name == "x" else 0)))
    return args


@pytest.mark.parametrize("sym, asym", [(GS, GA), (GRS, GRA)], ids=["flexible", "rigid"])
@pytest.mark.parametrize("name", ["dynamics", "legs", "touchdown", "grf", "energy", "coms"])
def test_equal_fore_and_hind_parameters_give_the_papers_functions(sym, asym, name):
    f_sym, f_asym = getattr(sym, name), getattr(asym, name)
    for _ in range(30):
        p = np.r_[RNG.uniform(50, 1000), RNG.uniform(5, 30), RNG.uniform(0.05, 0.5), RNG.uniform(0.1, 0.3),
                  RNG.uniform(0.4, 0.8), RNG.uniform(2e3, 2e4), 9.81]
        args = _random_inputs(f_sym, p)
        got = f_asym(*[_equal(a) if f_sym.name_in(i) == "p" else a for i, a in enumerate(args)])
        want = f_sym(*args)
        for g, w in zip(got if isinstance(got, tuple) else [got], want if isinstance(want, tuple) else [want]):
            g, w = np.array(g), np.array(w)
            assert np.allclose(g, w, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(w).max()))


def test_the_asymmetric_apex_under_31_is_the_papers():
    p = PAPER.vector(250.0)
    for th1, E0, xd, thd in RNG.uniform([-0.5, 250, -1, -1], [0.5, 400, 1, 1], (10, 4)):
        want = np.array(GS.apex_state(th1, E0, xd, thd, p)).ravel()
        got = np.array(GA.apex_state(th1, E0, xd, thd, _equal(p), [-th1, thd])).ravel()
        assert np.allclose(got, want, rtol=1e-13, atol=1e-13)
        rigid = np.array(GRA.apex_state(0.0, E0, xd, thd, _equal(p))).ravel()
        assert np.allclose(rigid, np.array(GRS.apex_state(0.0, E0, xd, thd, p)).ravel(), rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("mod", [GA, GRA], ids=["flexible", "rigid"])
def test_every_phase_conserves_E_b_with_asymmetry(mod):
    nx = mod.dynamics.size1_in(0)
    x, p, feet, st = ca.SX.sym("x", nx), ca.SX.sym("p", mod.dynamics.size1_in(1)), ca.SX.sym("feet", 2), \
        ca.SX.sym("s", 2)
    M, f = mod.dynamics(x, p, feet, st)
    xdot = ca.vertcat(x[nx // 2:], ca.solve(M, f))
    E = mod.energy(x, p, feet, st)
    rate = ca.Function("rate", [x, p, feet, st], [ca.jtimes(E, x, xdot), ca.norm_2(ca.gradient(E, x)) *
                                                  ca.norm_2(xdot)])
    for mode in ((0, 0), (1, 0), (0, 1), (1, 1)):
        for _ in range(10):
            pv = PAPER.gait_vector(RNG.uniform(50, 1000)) * np.r_[1, RNG.uniform(0.7, 1.3, 10), 1,
                                                                  RNG.uniform(0.2, 1.0, 2)]  # hips inside: D < L
            xv = np.r_[RNG.uniform(-0.1, 0.1), RNG.uniform(0.45, 0.6), RNG.uniform(-0.4, 0.4, nx // 2 - 2),
                       RNG.uniform(-1, 1, nx // 2)]
            dE, scale = (float(v) for v in rate(xv, pv, RNG.uniform(-0.3, 0.3, 2), mode))
            assert abs(dE) <= 1e-11 * scale


@pytest.fixture(scope="module")
def bounding_case():
    """Case 2 of Fig. 6 (k_t = 250, E0 = 300 J), and its branch along the mass split to R_MAX."""
    sym = solve_gait(250.0, 300.0, 0.5, -0.2)
    line = Homotopy(PAPER.gait_vector(250.0), split_parameters(PAPER, "m", R_MAX).gait_vector(250.0))
    return sym, line, trace_homotopy(sym, line, [0.0, 1 / 3, 1.0])


def test_the_symmetric_limit_equals_the_papers_gait(bounding_case):
    sym, _, _ = bounding_case
    same = lift(sym)  # solved again in the asymmetric model at equal parameters
    assert same.asymmetric and same.success
    assert abs(same.period - sym.period) <= 1e-9
    for key in ("hind_vertical", "fore_vertical", "total_vertical"):
        assert abs(same.impulse[key] - sym.impulse[key]) <= 1e-9
    assert np.allclose(same.peak_grf, sym.peak_grf, rtol=0, atol=1e-9)


def test_asymmetric_gaits_are_confirmed_and_balance_momentum(bounding_case):
    _, _, branch = bounding_case
    for g in branch.members:
        assert g.success and g.checks["same_phase_sequence"] and g.checks["period_match"] < 1e-8, g.message
        M = g.params.m1 + g.params.m2
        assert abs(g.impulse["total_vertical"] - M * g.params.g * g.period) <= 1e-8 * M * g.params.g * g.period
        assert abs(g.impulse["hind_horizontal"] + g.impulse["fore_horizontal"]) <= 1e-8
    heavy = branch.members[-1]
    assert heavy.params.m2 > heavy.params.m1 and heavy.impulse["fore_vertical"] > heavy.impulse["hind_vertical"]


def test_the_gait_moves_smoothly_with_the_mass_split(bounding_case):
    """The implicit-function derivative along the mass split matches central finite differences."""
    _, line, branch = bounding_case
    g = branch.members[1]  # r = 0.55
    d = line.direction  # dp/ds
    ift = gait_sensitivities(g, directions={"split": d})
    h = 1e-3  # the solves converge to |G| ~ 1e-10 and the smallest singular value of G_w is ~ 1e-3: smaller h is noise
    from bounding.gait.asymmetry import parameters_of

    s = 1 / 3
    sides = [shoot(g.kt, g.E0, g.xdot, g.thetadot, params=parameters_of(line.at(s + e)), model=g.model, guess=g)
             for e in (h, -h)]
    assert all(x.success for x in sides)
    fd_T = (sides[0].period - sides[1].period) / (2 * h)
    assert abs(ift["period"]["split"] - fd_T) <= 1e-3 * abs(fd_T)
    for leg, key in ((0, "hind"), (1, "fore")):
        fd = (sides[0].impulse[f"{key}_vertical"] - sides[1].impulse[f"{key}_vertical"]) / (2 * h)
        assert abs(ift[f"impulse_{key}_vertical"]["split"] - fd) <= 1e-3 * abs(fd)
        fd = (sides[0].peak_grf[leg] - sides[1].peak_grf[leg]) / (2 * h)
        assert abs(ift[f"peak_grf_{key}"]["split"] - fd) <= 1e-3 * abs(fd)


def test_an_asymmetric_neighbour_at_other_parameters_is_continued_to_the_gait_a_cold_solve_finds(bounding_case):
    """solve_gait from a gait of the asymmetric model 3 % away in k_t and 0.4 kg in m2: the homotopy in p from it
    (k_t included) reaches the gait the cold solve (the paper's gait at the means, continued) finds. A Newton
    solve from such a neighbour stalled at a residual of 2e-6 (60 iterations at each of three step levels:
    the full-cycle system is overdetermined and ill-conditioned) and answered not_converged where a gait is."""
    _, _, branch = bounding_case
    g = branch.members[1]
    target, kt = g.params.replace(m2=g.params.m2 - 0.4), g.kt * 1.03
    warm = solve_gait(kt, g.E0, g.xdot, g.thetadot, params=target, guess=g)
    cold = solve_gait(kt, g.E0, g.xdot, g.thetadot, params=target)
    assert warm.success and cold.success and warm.asymmetric and warm.kt == kt
    assert warm.segments == cold.segments and np.allclose(warm.w, cold.w, rtol=0, atol=1e-8)
    assert np.array_equal(warm.p, cold.p) and "continued from the gait at k_t = " in warm.message


def test_a_users_own_start_is_used_with_fore_and_hind_values(capsys):
    """A start (theta1(0), gamma1, gamma2) with asymmetric parameters is the start of the gait at the means,
    which is then continued: one near the paper's gait gives it (the cold solve's, to 1e-8); one that does
    not return to an apex is answered not found, with that reason (it was ignored: the cold gait came back);
    `bounding gait --guess` takes it so."""
    params = PAPER.replace(m2=18.0)
    cold = solve_gait(250.0, 300.0, 0.5, -0.2, params=params)
    near = solve_gait(250.0, 300.0, 0.5, -0.2, params=params, guess=(-0.51, 0.6, -0.52))
    assert near.success and np.allclose(near.w, cold.w, rtol=0, atol=1e-8)
    bad = solve_gait(250.0, 300.0, 0.5, -0.2, params=params, guess=(1.2, -1.2, 1.2), raise_on_failure=False)
    assert not bad.found and "the initial guess" in bad.message, bad.message
    from bounding.cli.main import main  # the command's --guess: refused before ("need a start in the asymmetric model")

    assert main(["gait", "--kt", "250", "--E0", "300", "--xdot", "0.5", "--thetadot", "-0.2", "--m2", "18",
                 "--guess=-0.51,0.6,-0.52", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["success"] and "from the guess, the solution moved 0.023 rad" in out["message"]


def test_asymmetric_bounding_is_isolated_and_the_hop_keeps_its_family(bounding_case):
    _, _, branch = bounding_case
    report = rank_report(branch.members[-1])
    assert report["family_dimension"] == 0 and report["unknowns"] == 3 + len(branch.members[-1].segments) + 2
    hop = solve_gait(250.0, 300.0, 0.0, 0.0, params=PAPER.replace(m1=16.4, m2=20.4))
    assert hop.success and len(hop.segments) == 5  # the legs no longer touch down and lift off together
    assert rank_report(hop)["family_dimension"] == 1 and hop.w[1] == pytest.approx(hop.w[2], abs=1e-9)


def test_lift_keeps_a_symmetric_gait(bounding_case):
    sym, _, _ = bounding_case
    g = lift(sym)
    assert g.asymmetric and np.allclose(g.w[-2:], [-sym.w[0], sym.thetadot], atol=1e-9)


def test_the_issues_command_returns_a_confirmed_asymmetric_gait(capsys):
    """`bounding gait --m1 16.4 --m2 20.4 --kt 250 --E0 300 --xdot 0.5 --thetadot -0.2 --json` (in this
    process: the console script is tested in tests/test_cli.py)."""
    from bounding.cli.main import main

    cmd = ["gait", "--m1", "16.4", "--m2", "20.4", "--kt", "250", "--E0", "300", "--xdot", "0.5", "--thetadot",
           "-0.2", "--json"]
    assert main(cmd) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["success"] and d["asymmetric"] and d["parameters"]["m1"] == 16.4 and d["parameters"]["m2"] == 20.4
    assert len(d["apex_state"]) == 8 and d["apex_state"][5] == 0.0 and d["apex_state"][4] == 0.5
    assert d["impulse"]["fore_vertical"] > d["impulse"]["hind_vertical"] and len(d["peak_grf"]) == 2
    assert main(cmd[:-1] + ["--L2", "0.6"]) == 2
    err = capsys.readouterr().err
    assert err.strip().count("\n") == 0 and "--L2" in err


@pytest.fixture(scope="module")
def fig8(tmp_path_factory):
    """`bounding figures --quick --only 8`: bounding case 2's mass split at k_t = 250 and the rigid body's, three
    ratios (make paper: all three cases at k_t = 100, 250, 500, seven ratios, and the other splits)."""
    from bounding.cli.main import main

    out = tmp_path_factory.mktemp("fig8")
    assert main(["figures", "--out", str(out), "--quick", "--only", "8"]) == 0
    return out


def test_fig8_png_and_csv_and_its_finding(fig8):
    """The README's finding, on the CSV: with more mass at the front the fore leg takes the larger vertical
    impulse, and the flexible body's peak GRF stays below the rigid body's (its symmetric gait here: its
    branch folds at a split of 0.54) at every split."""
    import csv

    png = fig8 / "fig8.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    rows = [r for r in csv.DictReader(open(fig8 / "fig8.csv")) if r["status"] == "success"]
    assert all(r[k] not in ("nan", "inf") for r in rows for k in r)
    assert {(r["xdot"], r["thetadot"], r["model"]) for r in rows} == {("0.5", "-0.2", "flexible")} and len(rows) == 3
    rigid = solve_gait(250.0, 300.0, 0.5, -0.2, model="rigid")
    for r in rows:
        assert abs(float(r["momentum_balance_residual"])) < 1e-7
        assert max(float(r["peak_grf_hind"]), float(r["peak_grf_fore"])) < min(rigid.peak_grf)
        if float(r["ratio"]) > 0.5:
            assert float(r["impulse_fore_vertical"]) > float(r["impulse_hind_vertical"])


def test_the_atlas_takes_the_fore_and_hind_parameters_as_axes():
    from bounding.studies import atlas as AT
    from bounding.cli.main import parser

    args = parser().parse_args(["atlas", "--model", "gait", "--E0", "300", "--xdot", "0.5", "--thetadot-ratio", "-0.4",
                                "--kt", "200:300:2", "--m2", "18.4:20.4:3", "--k-leg1", "9000", "--store", "x.zarr"])
    spec = AT.spec_from_args(args)
    assert list(spec.axes["m2"]) == [18.4, 19.4, 20.4] and spec.fixed["parameters"] == {"k_leg1": 9000.0}
    params = AT._params(spec, {"m2": 20.4})
    assert (params.m1, params.m2, params.k_leg1, params.k_leg2) == (18.4, 20.4, 9000.0, 8000.0)
    with pytest.raises(ValueError, match="--m2"):
        AT.spec_from_args(parser().parse_args(["atlas", "--model", "flexible", "--energy", "300", "--kt", "200:300:2",
                                               "--m2", "20", "--store", "x.zarr"]))


def test_models_without_asymmetry_refuse_unequal_fore_and_hind_values():
    from bounding.flexible.orbit import solve_orbit

    with pytest.raises(ValueError, match="fore and hind values of m differ"):
        solve_orbit(500.0, 1, phi=1.5, params=PAPER.replace(m1=16.4, m2=20.4))
    assert PAPER.replace(m=20.0).symmetric and PAPER.replace(m=20.0).m2 == 20.0  # the sides follow m


def test_hip_offset_moves_the_legs_only_and_equals_the_paper_at_D_equal_L():
    from bounding.gait.model import model

    at_L = PAPER.replace(D=PAPER.L)
    assert at_L.symmetric and at_L.gait_vector(250.0)[-2:].tolist() == [PAPER.L, PAPER.L]
    inside = PAPER.replace(D=0.06)
    assert not inside.symmetric and not inside.papers_layout
    mdl = model("flexible", asymmetric=True)
    x = np.r_[0.0, 0.5, -0.3, 0.3, 1.0, 0.0, -0.4, -0.4]
    hips_L = np.array(mdl.guard(np.r_[x, 0, 0, np.zeros(6)], mdl.vector(PAPER, 250.0), [0.2, -0.2])[2]).ravel()
    hips_D = np.array(mdl.guard(np.r_[x, 0, 0, np.zeros(6)], mdl.vector(inside, 250.0), [0.2, -0.2])[2]).ravel()
    # each hip moves (L - D) along its body toward its COM: the hind hip forward, the fore hip back
    step = PAPER.L - 0.06
    assert np.allclose(hips_D[:2] - hips_L[:2], step * np.r_[np.cos(-0.3), np.sin(-0.3)], atol=1e-14)
    assert np.allclose(hips_D[2:] - hips_L[2:], -step * np.r_[np.cos(0.3), np.sin(0.3)], atol=1e-14)
    assert np.allclose(mdl.coms(x, mdl.vector(inside, 250.0)), mdl.coms(x, mdl.vector(PAPER, 250.0)), atol=1e-15)


def test_a_leg_stiffness_split_ends_where_the_hind_liftoff_grazes():
    """Case 2 at k_t = 250, E0 = 300 J along the leg-stiffness split: the branch runs to a fold at ratio
    0.52333, turns back, and ends where the hind liftoff grazes, at ratio 0.515672 (it had gone on past it,
    through unknowns whose liftoff rate is negative, to a branch end at 0.518127). Every traced point has
    positive crossing rates, the last one's liftoff rate is zero, and a gait of the returning sheet next to
    the end is confirmed by the event-located simulation."""
    from bounding.gait.asymmetry import Homotopy, parameters_of, trace_homotopy
    from bounding.gait.branch import as_guess, grazing_tests
    from bounding.gait.shooting import shoot
    from bounding.studies.asymmetry_figure import R_MAX, split_parameters

    start = solve_gait(250.0, 300.0, 0.5, -0.2)
    line = Homotopy(PAPER.gait_vector(250.0), split_parameters(PAPER, "k_leg", R_MAX).gait_vector(250.0))
    branch = trace_homotopy(start, line, [0.2])
    ratio = {sp["kind"]: round(0.5 + sp["s"] * (R_MAX - 0.5), 6) for sp in branch.special_points}
    assert ratio["grazing"] == 0.515672 and "branch_end" not in ratio, branch.special_points
    folds = [round(0.5 + sp["s"] * (R_MAX - 0.5), 5) for sp in branch.special_points if sp["kind"] == "fold"]
    assert 0.52333 in folds
    (gait, curve), = branch.pieces
    rates = np.array([[t.fn(X, 0, 0) for t in grazing_tests(gait, line.at)] for X in curve.X])
    assert np.all(rates[:-1] > 0) and abs(rates[-1]).min() < 1e-8, rates[-3:]
    returning = curve.X[-3]  # past the fold, two points before the end
    assert returning[-1] < curve.X[:, -1].max() - 0.01
    params = parameters_of(line.at(returning[-1]))
    near = shoot(250.0, 300.0, 0.5, -0.2, params=params, model="flexible",
                 guess=as_guess(gait, returning[:-1], curve.levels[-3], params=params))
    assert near.success, near.message
