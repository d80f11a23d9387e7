"""Curves of special points over (k_t, E) for the flexible body (bounding curves, bd.special_curves): each
point satisfies its defining condition, each curve passes through the special points the one-parameter k_t
families locate at energies it was not seeded from, and a cusp is where two folds of the families meet."""
import json
import math

import pytest

import bounding as bd
from bounding.cli.main import main
from bounding.flexible.family import family

BOX = dict(kt="100:1000", E0="250:450")


@pytest.fixture(scope="module")
def n2():
    return bd.special_curves(model="flexible", n=2, seeds=2, **BOX)


def test_every_point_meets_its_defining_condition_and_is_an_orbit(n2):
    assert sorted(c.kind for c in n2) == ["floquet_+1", "floquet_-1", "fold", "grazing"]
    for c in n2:
        assert len(c.points) >= 8
        for p in c.points:
            assert p["residual"] <= 1e-8 and abs(p["defining"]) <= 1e-8, (c.kind, p)
            assert p["member"].converged and p["member"].energy == pytest.approx(p["energy"], rel=1e-9)
            assert 100 - 1e-9 <= p["kt"] <= 1000 + 1e-9 and 250 - 1e-9 <= p["energy"] <= 450 + 1e-9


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
