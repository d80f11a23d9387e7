"""Curves of special points (bounding curves, bd.special_curves) over (k_t, E) for the flexible body and
over (k_t, E0) for the gait model: each point satisfies its defining condition, each curve passes through
the special points the one-parameter k_t families locate at energies it was not seeded from, and a cusp is
where two folds of the families meet."""
import json
import math

import numpy as np
import pytest

import bounding as bd
from bounding.cli.main import main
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
    [280, 320] J from the gait family at 300 J (the branch's upper end in k_t, Fig. 7)."""
    return bd.special_curves(model="gait", kt="400:800", E0="280:320", xdot=0.5, thetadot=-0.2,
                             kinds=["grazing"], seeds=1)


def test_a_gait_curve_holds_its_condition_and_meets_the_families_grazing_at_other_energies(case2_grazing):
    from bounding.gait.family import gait_family

    (c,) = case2_grazing
    assert c.kind == "grazing" and len(c.points) >= 3
    assert all(p["residual"] <= 1e-8 and abs(p["defining"]) <= 1e-8 and p["member"].found for p in c.points)
    assert [e["reason"] for e in c.ends] == ["the curve leaves the box in E0 at 280 J",
                                             "the curve leaves the box in E0 at 320 J"]
    for E0 in (315.0,):  # a family at an energy the curve was not seeded at
        fam = gait_family(E0, 0.5, -0.2, kt_min=400, kt_max=800, points=4, floquet_crossings=False)
        (sp,) = [s for s in fam.special_points if s["kind"] == "grazing"]
        (kt,) = c.at(E0)
        assert abs(kt - sp["kt"]) <= 1e-6 * sp["kt"], (E0, kt, sp["kt"])


def test_the_gait_curves_command_names_the_plane_its_flags_need(capsys):
    base = ["curves", "--model", "gait", "--kt", "400:800"]
    assert main([*base, "--E0", "280:320", "--thetadot", "-0.2"]) == 2
    assert "--xdot must be one number with --over kt,E0" in capsys.readouterr().err
    assert main([*base, "--over", "kt,xdot", "--E0", "300", "--xdot", "0.3:0.6", "--thetadot", "-0.2"]) == 2
    assert "give --thetadot-ratio, not --thetadot" in capsys.readouterr().err
    assert main(["curves", "--model", "flexible", "--over", "kt,xdot", "--kt", "400:800", "--E0", "300"]) == 2
    assert "the flexible body has no forward speed" in capsys.readouterr().err


def test_the_hops_period_doubling_curve_has_a_multiplier_at_minus_one_and_meets_the_family_elsewhere():
    """The hop's Floquet -1 crossing (k_t 396.8 at 300 J, Fig. 7) continued over E0 in [295, 305] J: each
    member's own multipliers (from its confirmation) hold -1, and at 303 J the curve meets the crossing the
    family locates there by bisection on its members."""
    from bounding.gait.family import gait_family

    (c,) = bd.special_curves(model="gait", kt="250:600", E0="295:305", xdot=0.0, thetadot=0.0,
                             kinds=["floquet_-1"], seeds=1)
    assert len(c.points) >= 3 and all(abs(p["defining"]) <= 1e-8 and p["member"].found for p in c.points)
    assert all(min(abs(np.asarray(p["member"].floquet) + 1)) < 1e-6 for p in c.points)
    fam = gait_family(303.0, 0.0, 0.0, kt_min=250, kt_max=600, points=8)
    (sp,) = [s for s in fam.special_points if s["test"] == "floquet_-1"]
    (kt,) = c.at(303.0)
    assert abs(kt - sp["kt"]) <= 1e-6 * sp["kt"]


def test_fig_a1s_curves_pass_through_every_floquet_crossing_its_atlas_lines_locate(tmp_path, monkeypatch):
    """Fig. A1 (quick grid): the atlas's lines locate their Floquet crossings one energy at a time; the curves
    drawn over them, continued in E from other energies, pass through each to 1e-6 in k_t."""
    import csv

    import xarray as xr

    from bounding.flexible import curves as FC
    from bounding.parameters import PAPER
    from bounding.studies.atlas_plot import fig_a1
    from bounding.studies.atlas_store import KINDS as ATLAS_KINDS

    drawn, real = [], FC.special_curves
    monkeypatch.setattr(FC, "special_curves", lambda *a, **k: drawn.append(real(*a, **k)) or drawn[-1])
    fig_a1(tmp_path, PAPER, quick=True, say=lambda *a: None)
    rows = list(csv.DictReader(open(tmp_path / "figA1_curves.csv")))
    assert {r["kind"] for r in rows} == {"fold", "floquet_+1", "floquet_-1"}
    assert all(abs(float(r["defining"])) <= 1e-8 for r in rows)
    (curves,) = drawn
    floquet = [c for c in curves if c.kind.startswith("floquet")]
    ds = xr.open_zarr(tmp_path / "figA1.zarr").load()
    code = ATLAS_KINDS.index("floquet_crossing")
    checked = 0
    for i, E in enumerate(ds["energy"].values):
        for kt in ds["special_kt"].values[i][ds["special_kind"].values[i] == code]:
            ours = [k for c in floquet for k in c.at_energy(float(E))]
            assert ours and min(abs(k - kt) for k in ours) <= 1e-6 * kt, (E, kt, ours)
            checked += 1
    assert checked >= 6
