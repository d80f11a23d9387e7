"""Curves of special points (bounding curves, bd.special_curves) over (k_t, E) for the flexible body and
over (k_t, E0) for the gait model: each point satisfies its defining condition, each curve passes through
the special points the one-parameter k_t families locate at energies it was not seeded from, and a cusp is
where two folds of the families meet."""
import json
import math
import pathlib
from types import SimpleNamespace

import numpy as np
import pytest

import bounding as bd
from bounding.cli.main import main, parser
from bounding.flexible.family import family

BOX = dict(kt="100:1000", E0="250:450")


@pytest.fixture(scope="module")
def n2():
    return bd.special_curves(model="flexible", n=2, seeds=2, **BOX)


@pytest.mark.xdist_group("curves_n2")  # one worker: the n = 2 curves computed once
def test_every_point_meets_its_defining_condition_and_is_an_orbit(n2):
    assert sorted(c.kind for c in n2) == ["floquet_+1", "floquet_-1", "fold", "grazing"]
    for c in n2:
        assert len(c.points) >= 8
        for p in c.points:
            assert p["residual"] <= 1e-8 and abs(p["defining"]) <= 1e-8, (c.kind, p)
            assert p["member"].converged and p["member"].energy == pytest.approx(p["energy"], rel=1e-9)
            assert 100 - 1e-9 <= p["kt"] <= 1000 + 1e-9 and 250 - 1e-9 <= p["energy"] <= 450 + 1e-9


@pytest.mark.xdist_group("curves_n2")
@pytest.mark.parametrize("energy", [300.0, 400.0])
def test_the_curves_pass_through_the_families_special_points(n2, energy):
    """Seeded at 316.7 and 383.3 J; at 300 and 400 J each curve meets its kind's special point of the k_t
    family (Fig. 4's, located along that family by its own tests) to 1e-6 in k_t."""
    fam = family(2, energy=energy, kt_min=100.0, kt_max=1000.0, points=8)
    for c in n2:
        name = {"fold": "fold", "grazing": "grazing", "floquet_+1": "floquet_+1", "floquet_-1": "floquet_-1"}[c.kind]
        theirs = [s["kt"] for s in fam.special_points if s["test"].split(",")[0] == name]
        ours = c.at_energy(energy)
        assert len(theirs) == 1 and len(ours) == 1, (c.kind, theirs, ours)
        assert ours[0] == pytest.approx(theirs[0], rel=1e-6), c.kind


def test_a_cusp_is_where_two_folds_of_the_family_meet():
    """n = 1: the fold curve turns back in E at a cusp near (k_t 42.7, E 271.3 J): a family 2 J above it has
    two folds close to it, one 2 J below has none there."""
    curves = bd.special_curves(model="flexible", n=1, kt="20:1000", E0="250:450", kinds=["fold"], seeds=1)
    (fold,) = curves
    (cusp,) = fold.codim2
    assert cusp["kind"] == "cusp" and cusp["kt"] == pytest.approx(42.71, abs=0.01)
    assert cusp["energy"] == pytest.approx(271.31, abs=0.01)
    for dE, count in ((2.0, 2), (-2.0, 0)):
        fam = family(1, energy=cusp["energy"] + dE, kt_min=30.0, kt_max=60.0, points=4)
        assert len([s for s in fam.special_points if s["kind"] == "fold"]) == count, dE
        assert len(fold.at_energy(cusp["energy"] + dE)) == count


def test_the_command_prints_the_curves_as_json(capsys):
    code = main(["curves", "--model", "flexible", "--n", "2", "--over", "kt,E0", "--kt", "100:1000", "--E0",
                 "250:450", "--kinds", "grazing", "--seeds", "1", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and list(out) == ["curves", "seeds", "unfollowed"]
    (c,) = out["curves"]
    assert c["kind"] == "grazing" and {"kt", "energy", "member"} <= set(c["points"][0])
    assert [e["reason"] for e in c["ends"]] == ["the curve leaves the box in E at 250 J",
                                                "the curve leaves the box in E at 450 J"]
    assert all(math.isfinite(p["kt"]) for p in c["points"])


@pytest.fixture(scope="module")
def case2_grazing():
    """The hind liftoff's grazing of case 2 (xdot 0.5 m/s, thetadot -0.2 rad/s) continued over E0 in
    [290, 310] J from the gait family at 300 J (the branch's upper end in k_t, Fig. 7)."""
    return bd.special_curves(model="gait", kt="400:800", E0="290:310", xdot=0.5, thetadot=-0.2,
                             kinds=["grazing"], seeds=1)


@pytest.mark.xdist_group("curves_case2_grazing")  # one worker: the grazing curve computed once
def test_a_gait_curve_holds_its_condition_and_meets_the_families_grazing_at_other_energies(case2_grazing):
    from bounding.gait.family import gait_family

    (c,) = case2_grazing
    assert c.kind == "grazing" and len(c.points) >= 3
    assert all(p["residual"] <= 1e-8 and abs(p["defining"]) <= 1e-8 and p["member"].found for p in c.points)
    assert [e["reason"] for e in c.ends] == ["the curve leaves the box in E0 at 290 J",
                                             "the curve leaves the box in E0 at 310 J"]
    for E0 in (306.0,):  # a family at an energy the curve was not seeded at
        fam = gait_family(E0, 0.5, -0.2, kt_min=400, kt_max=800, points=4, floquet_crossings=False)
        (sp,) = [s for s in fam.special_points if s["kind"] == "grazing"]
        (kt,) = c.at(E0)
        assert abs(kt - sp["kt"]) <= 1e-6 * sp["kt"], (E0, kt, sp["kt"])


@pytest.mark.xdist_group("curves_case2_grazing")
def test_the_grazing_curve_bounds_where_the_seed_family_has_gaits_and_fig_b1_draws_both(case2_grazing, tmp_path):
    """Fig. B1's panel from the same curves: the seed family (300 J, 8 k_t from 400 to 800) has a gait at
    exactly the grid points below the grazing curve's k_t there (598.84, the branch's end), and the figure's
    CSV holds every curve point and every family member."""
    import csv

    from bounding.studies.existence_figure import fig_b1, plain

    ((E0, fam),) = case2_grazing.families
    (edge,) = case2_grazing[0].at(E0)
    assert E0 == 300.0 and edge == pytest.approx(598.84, abs=0.01)
    assert [g.success for g in fam.members] == [g.kt < edge for g in fam.members]
    assert 0 < sum(g.success for g in fam.members) < len(fam.members)
    png = fig_b1(tmp_path, [("case 2", "E0", plain(case2_grazing))])
    assert png.stat().st_size > 20_000
    rows = list(csv.DictReader(open(tmp_path / "figB1.csv")))
    assert len([r for r in rows if r["what"] == "grazing"]) == len(case2_grazing[0].points)
    members = [r for r in rows if r["what"] == "family"]
    assert [r["found"] for r in members] == [str(g.success) for g in fam.members]


@pytest.mark.xdist_group("curves_case2_grazing")
def test_the_grazing_curve_bounds_the_atlas_cell_by_cell_at_an_energy_it_was_not_seeded_at(case2_grazing, tmp_path):
    """The existence region against `bounding atlas --model gait` (case 2 at E0 = 306 J, which does not seed
    the curve; 8 k_t from 250 to 800): every cell below the curve's k_t at that energy holds a gait of the
    branch, none above it does."""
    import xarray as xr

    from bounding.studies import atlas as AT

    store = str(tmp_path / "edge.zarr")
    spec = AT.spec_from_args(parser().parse_args(["atlas", "--model", "gait", "--E0", "306", "--kt",
                                                  "250:800:8", "--xdot", "0.5", "--thetadot", "-0.2", "--store",
                                                  store]))
    assert AT.build(spec, store, scheduler="synchronous")["failed"] == 0
    ds = xr.open_zarr(store).load()
    (c,) = case2_grazing
    (E0,) = ds["E0"].values
    (edge,) = c.at(float(E0))
    found = list(ds["success"].values.ravel() == 1)
    assert len(found) == 8 and found == [kt < edge for kt in ds["kt"].values], (E0, edge, found)
    assert 0 < sum(found) < len(found)


def test_the_gait_curves_command_names_the_plane_its_flags_need(capsys):
    base = ["curves", "--model", "gait", "--kt", "400:800"]
    assert main([*base, "--E0", "280:320", "--thetadot", "-0.2"]) == 2
    assert "--xdot must be one number with --over kt,E0" in capsys.readouterr().err
    assert main([*base, "--over", "kt,xdot", "--E0", "300", "--xdot", "0.3:0.6", "--thetadot", "-0.2"]) == 2
    assert "give --thetadot-ratio, not --thetadot" in capsys.readouterr().err
    assert main(["curves", "--model", "flexible", "--over", "kt,xdot", "--kt", "400:800", "--E0", "300"]) == 2
    assert "the flexible body has no forward speed" in capsys.readouterr().err


def test_the_rigid_bodys_k_t_families_seed_no_curve_and_it_says_why(capsys):
    """--model rigid: the rigid body's gait at 400 J (case 2) is the same at every k_t of its family, so no
    special point is located along it, no curve is seeded, and the command says so (exit 3, one line)."""
    code = main(["curves", "--model", "rigid", "--kt", "50:1000", "--E0", "350:450", "--xdot", "0.5", "--thetadot",
                 "-0.2", "--seeds", "1", "--json"])
    out, err = capsys.readouterr()
    assert code == 3 and json.loads(out)["curves"] == [] and json.loads(out)["seeds"] == []
    lines = [ln for ln in err.splitlines() if "bounding: --kt has no effect" not in ln]
    assert len(lines) == 1 and "its gaits do not depend on k_t" in lines[0], err
    from bounding.gait import gait_family

    fam = gait_family(400.0, 0.5, -0.2, kt_min=50.0, kt_max=1000.0, points=3, model="rigid")
    assert all(g.success for g in fam.members) and not fam.special_points
    assert np.ptp([g.period for g in fam.members]) < 1e-9 and np.ptp([g.w[1] for g in fam.members]) < 1e-9


def test_a_curve_over_the_speed_meets_the_family_at_a_speed_it_was_not_seeded_at():
    """Over (k_t, xdot) at E0 = 300 J along thetadot1 / xdot = -0.4 rad/m: the Floquet -1 curve seeded at 0.55 m/s
    (the box's middle) passes, at 0.5 m/s, through case 2's crossing that the k_t family at 300 J locates
    (Fig. 7's 316.88) to 1e-6 in k_t; its members hold -1 to 1e-8."""
    from bounding.gait.family import gait_family

    (c,) = bd.special_curves(model="gait", over="xdot", kt="305:330", E0=300.0, xdot="0.5:0.6",
                             thetadot_ratio=-0.4, kinds=["floquet_-1"], seeds=1)
    assert all(abs(p["defining"]) <= 1e-8 and p["member"].found for p in c.points)
    assert [e["reason"] for e in c.ends] == ["the curve leaves the box in xdot at 0.5 m/s",
                                             "the curve leaves the box in xdot at 0.6 m/s"]
    fam = gait_family(300.0, 0.5, -0.2, kt_min=315.0, kt_max=318.0, points=2)
    (sp,) = [s for s in fam.special_points if s["test"] == "floquet_-1"]
    (kt,) = c.at(0.5)
    assert abs(kt - sp["kt"]) <= 1e-6 * sp["kt"] and kt == pytest.approx(316.88, abs=0.005)


def test_a_floquet_curve_ends_where_its_points_stop_being_gaits():
    """Over (k_t, xdot) at E0 = 300 J along thetadot1 / xdot = -0.4 rad/m, the -1 curve seeded at 1.25 m/s turns
    back at xdot 1.3226 (k_t 365.02: two -1 crossings of the k_t family meet). Past the turn its points still
    solve [G; g] = 0, but from xdot 1.25 down they are not gaits (the event-located simulation does not
    reproduce their event sequence; at 0.823 m/s such a point lay at k_t 370.32, where the family's gait is
    confirmed and its one -1 crossing over 300-420 is at 324.885):
    the curve ends at its last confirmed point, saying which point is not one, and every point it keeps has a
    confirmed gait. Before, it ran on to 0.25 m/s with ten rejected points."""
    (c,) = bd.special_curves(model="gait", over="xdot", kt="300:420", E0=300.0, xdot="1.1:1.4",
                             thetadot_ratio=-0.4, kinds=["floquet_-1"], seeds=1)
    assert all(p["member"].success and abs(p["defining"]) <= 1e-8 for p in c.points)
    box, edge = sorted(c.ends, key=lambda e: e["kt"])
    assert box["reason"] == "the curve leaves the box in xdot at 1.1 m/s"
    assert edge["reason"].startswith("its points stop being confirmed gaits: the next, at kt 379")
    assert "the event-located simulation rejects it" in edge["reason"]
    assert 1.25 < edge["xdot"] < 1.31 and edge["kt"] > 365.1  # past the turn, on its way back
    (turn,) = c.codim2
    assert turn["kind"] == "turn" and turn["xdot"] == pytest.approx(1.32265, abs=1e-4)
    assert turn["kt"] == pytest.approx(365.02, abs=0.01)


def test_a_curve_ends_before_its_first_point_whose_member_is_not_confirmed():
    """numerics.curves.traced on a toy curve (z = u, log k_t = 5 + u / 2, u in [-1, 1]) whose members are not
    confirmed from u = 0.3 on: the half that rises ends at its last point below 0.3, naming the next one and
    why; the other half leaves the box at u = -1."""
    from types import SimpleNamespace

    from bounding.numerics.curves import Plane, augmented, traced

    def evaluate(X, level):
        return np.array([X[0] - X[2]]), np.array([[1.0, 0.0, -1.0]])

    system = augmented(evaluate, lambda X, level: X[1] - 5.0 - 0.5 * X[2])
    member = lambda X, level: SimpleNamespace(success=bool(X[2] < 0.3), message=f"rejected at u = {X[2]:.3g}",  # noqa
                                              as_dict=dict)
    plane = Plane("u", (math.exp(3.0), math.exp(7.0)), (-1.0, 1.0), to_u=float, from_u=float, confirmed=("toy",))
    c = traced("toy", system, member, np.array([0.0, 5.0, 0.0]), 0, plane)
    us = [p["u"] for p in c.points]
    assert all(p["member"].success for p in c.points) and max(us) < 0.3 and min(us) == pytest.approx(-1.0)
    up = max(c.ends, key=lambda e: e["u"])
    assert up["reason"].startswith("its points stop being confirmed gaits: the next, at kt ")
    assert "is not: rejected at u = " in up["reason"] and up["u"] == pytest.approx(max(us))


def test_seeds_of_different_kinds_are_traced_side_by_side_and_give_the_curves_of_one_process(monkeypatch):
    """numerics.curves.trace_seeds over the cores (toy lines log k_t = 5 + c u of two kinds, their closures
    never pickled): the curves, their points and order are those of one process; a second seed of one kind on
    its curve is skipped, a seed of the other kind where the lines cross is not."""
    from bounding.numerics import pool
    from bounding.numerics.curves import Plane, Seed, augmented, trace_seeds

    def problem_for(seed):
        c = 0.5 if seed.kind == "a" else -0.25

        def evaluate(X, level):
            return np.array([X[0] - X[2]]), np.array([[1.0, 0.0, -1.0]])
        member = lambda X, level: SimpleNamespace(success=True, as_dict=dict)  # noqa: E731
        return augmented(evaluate, lambda X, level: X[1] - 5.0 - c * X[2]), member

    plane = Plane("u", (math.exp(3.0), math.exp(7.0)), (-1.0, 1.0), to_u=float, from_u=float)
    seeds = [Seed("a", np.array([0.0, 5.0, 0.0]), 0, "a"), Seed("b", np.array([0.0, 5.0, 0.0]), 0, "b"),
             Seed("a", np.array([0.4, 5.2, 0.4]), 0, "a"), Seed("b", np.array([0.2, 4.95, 0.2]), 0, "b")]
    parallel = trace_seeds(seeds, problem_for, plane)
    monkeypatch.setattr(pool, "cores", lambda: 1)
    serial = trace_seeds(seeds, problem_for, plane)
    assert [c.kind for c in parallel] == ["a", "b"] and len(parallel) == len(serial) == 2
    for p, s in zip(parallel, serial):
        assert np.array_equal(p.X, s.X) and p.ends == s.ends
        assert [q["kt"] for q in p.points] == [q["kt"] for q in s.points]
    assert parallel[1].at(0.5) == pytest.approx([math.exp(5.0 - 0.125)], rel=1e-9)  # its system set up again


def test_a_turn_located_beyond_the_boxs_edge_is_not_listed(monkeypatch):
    """A trace's last step crosses the box's edge in u, and a fold located on that step can lie beyond it (case
    2's Fig. B1 panel listed a turn at 472.6 J with its box ending at 450 J): numerics.curves.traced lists the
    turns inside the box only (two halves of a toy line, each with a fold found on its last step: at u = 0.5,
    inside, and at u = 1.2, beyond the edge at 1)."""
    from bounding.numerics import curves as NC
    from bounding.numerics.continuation import Curve, SpecialPoint

    def fake_trace(system, X0, *, direction, **kw):
        u = np.array([0.0, 0.6, 1.1]) * direction
        X = np.column_stack([u, 5.0 + u, u])
        turn = SpecialPoint("fold", "fold", np.array([0.0, 5.0, 0.5 if direction < 0 else 1.2]), 0, "a fold", 0.5, 1)
        return Curve(X, [0, 0, 0], [turn], "left the range")
    monkeypatch.setattr(NC, "trace", fake_trace)
    system = SimpleNamespace(values=lambda X, level: np.zeros(2))
    plane = NC.Plane("u", (math.exp(3.0), math.exp(7.0)), (-1.0, 1.0), to_u=float, from_u=float)
    member = lambda X, level: SimpleNamespace(success=True, as_dict=dict)  # noqa: E731
    monkeypatch.setattr(NC, "on_level", lambda system, Xa, Xb, u, level: Xa.copy() if Xb[-1] == Xa[-1]
                        else Xa + (Xb - Xa) * (u - Xa[-1]) / (Xb[-1] - Xa[-1]))  # the chord's point at u
    curve = NC.traced("floquet_-1", system, member, np.array([0.0, 5.0, 0.0]), 0, plane)
    assert [c["u"] for c in curve.codim2] == [0.5]


def test_the_hops_period_doubling_curve_has_a_multiplier_at_minus_one_and_meets_the_family_elsewhere():
    """The hop's Floquet -1 crossing (k_t 397.85 at 300 J, Fig. 7) continued over E0 in [298, 302] J: each
    member's own multipliers (from its confirmation) hold -1, and the curve meets the crossing the family
    locates at 301 J by bisection on its members."""
    from bounding.gait.family import gait_family

    (c,) = bd.special_curves(model="gait", kt="250:600", E0="298:302", xdot=0.0, thetadot=0.0,
                             kinds=["floquet_-1"], seeds=1)
    assert len(c.points) >= 3 and all(abs(p["defining"]) <= 1e-8 and p["member"].found for p in c.points)
    assert all(min(abs(np.asarray(p["member"].floquet) + 1)) < 1e-6 for p in c.points)
    fam = gait_family(301.0, 0.0, 0.0, kt_min=350, kt_max=450, points=3)
    (sp,) = [s for s in fam.special_points if s["test"] == "floquet_-1"]
    (kt,) = c.at(301.0)
    assert abs(kt - sp["kt"]) <= 1e-6 * sp["kt"]


def test_the_hops_minus_one_curve_goes_on_through_where_another_minus_one_curve_crosses_it():
    """The hop's -1 curve that leaves the k_t box at 337 J, seeded at 350 J, crosses another -1 curve (two
    multipliers at -1 there: the 415 J family's crossings below k_t 125 are 101.36 and 106.43, the 435 J
    family's 113.11 and 115.20, the lower one the other curve's first). It goes on through the crossing to the
    450 J family's lower crossing (117.66); a tangent predictor had turned it onto the other curve there, to
    the upper one (123.93), so Fig. B1 had two curves ending at 123.93 and none at 117.66 (docs/validation.md, errata 11)."""
    from bounding.gait.family import gait_family

    curves = bd.special_curves(model="gait", kt="50:1000", E0="250:450", xdot=0.0, thetadot=0.0,
                               kinds=["floquet_-1"], seeds=1)
    (low,) = [c for c in curves if any(e["kt"] <= 50 + 1e-9 for e in c.ends)]
    (top,) = [e for e in low.ends if e["E0"] == pytest.approx(450.0)]
    fam = gait_family(450.0, 0.0, 0.0, kt_min=105, kt_max=135, points=3)
    lower, upper = sorted(s["kt"] for s in fam.special_points if s["test"] == "floquet_-1")
    assert abs(top["kt"] - lower) <= 1e-6 * lower and upper - lower > 5.0
    assert all(abs(p["defining"]) <= 1e-8 and p["member"].found for p in low.points)


def test_the_atlas_curves_pass_through_every_floquet_crossing_its_lines_locate_and_are_drawn(tmp_path):
    """Fig. A1's check on a small atlas (three energies, eight k_t): its lines locate their Floquet crossings
    one energy at a time; the curves continued in E from other energies pass through each to 1e-6 in k_t,
    and plot_store draws them over the maps (make paper draws Fig. A1 the same way, on its 11 x 25 grid)."""
    import xarray as xr

    from bounding.flexible.curves import special_curves
    from bounding.parameters import PAPER
    from bounding.studies import atlas as AT
    from bounding.studies.atlas_plot import FIGA1_ENERGY, FIGA1_KT, plot_store
    from bounding.studies.atlas_store import KINDS as ATLAS_KINDS

    fixed = {k: v for k, v in PAPER.as_dict().items() if k != "k_t" and v is not None}
    spec = AT.AtlasSpec("flexible", {"energy": np.array([260.0, 330.0, 390.0]), "kt": np.geomspace(*FIGA1_KT, 8)},
                        {"parameters": fixed, "n": 1, "impact": "paper"})
    store = str(tmp_path / "small.zarr")
    assert AT.build(spec, store, scheduler="synchronous")["failed"] == 0
    curves = special_curves(1, kt=FIGA1_KT, energy=FIGA1_ENERGY, kinds=("floquet_+1", "floquet_-1"), seeds=2)
    ds = xr.open_zarr(store).load()
    code = ATLAS_KINDS.index("floquet_crossing")
    checked = 0
    for i, E in enumerate(ds["energy"].values):
        for kt in ds["special_kt"].values[i][ds["special_kind"].values[i] == code]:
            ours = [k for c in curves for k in c.at_energy(float(E))]
            assert ours and min(abs(k - kt) for k in ours) <= 1e-6 * kt, (E, kt, ours)
            checked += 1
    assert checked >= 4
    lines = [(c.kind, [p["kt"] for p in c.points], [p["energy"] for p in c.points]) for c in curves]
    (png,) = plot_store(store, str(tmp_path), name="small", curves=lines)
    assert pathlib.Path(png).stat().st_size > 10_000


def test_the_grazing_curve_over_the_leg_stiffness_meets_fig7s_end_at_the_papers_k_leg(capsys):
    """The design plane (k_t, k_leg) of case 3 at 300 J (`bounding curves --over kt,k_leg`): the hind liftoff's
    grazing curve, seeded at k_leg = 7000 N/m, leaves the box at the paper's k_leg = 8000 through the end Fig. 7's
    family locates there (k_t = 426.38), and the end moves to a stiffer spine with stiffer legs."""
    code = main(["curves", "--model", "gait", "--over", "kt,k_leg", "--kt", "50:1000", "--k-leg", "6000:8000",
                 "--E0", "300", "--xdot", "1.0", "--thetadot", "-0.4", "--kinds", "grazing", "--seeds", "1", "--json"])
    assert code == 0
    (curve,) = json.loads(capsys.readouterr().out)["curves"]
    assert all(p["residual"] < 1e-8 and abs(p["defining"]) < 1e-8 for p in curve["points"])
    (end,) = [e for e in curve["ends"] if e["reason"] == "the curve leaves the box in k_leg at 8000 N/m"]
    assert end["k_leg"] == pytest.approx(8000.0, rel=1e-12) and end["kt"] == pytest.approx(426.38, abs=0.01)
    kts = [p["kt"] for p in sorted(curve["points"], key=lambda p: p["k_leg"])]
    assert all(a < b for a, b in zip(kts, kts[1:]))
    with pytest.raises(TypeError, match="k_leg='A:B'"):
        bd.special_curves(model="gait", kt="50:1000", E0=300, xdot=1.0, thetadot=-0.4, over="k_leg")
