"""`bounding figures --quick --only 6 7`: Figs. 6-7 (the gait model) as PNG with the CSV behind each, on the
quick mode's coarse grids; the paper's impulse and GRF claims and the special points on them."""
import csv

import pytest

from bounding.cli.main import main
from tests.test_figures_flexible import png_and_csv


pytestmark = pytest.mark.xdist_group("gait")  # with test_gait.py: one worker, whose cold starts they share


@pytest.fixture(scope="module")
def figures(tmp_path_factory):
    """Figs. 6-7 (the gait model); tests/test_figures_flexible.py draws Figs. 2-5 on the other worker."""
    out = tmp_path_factory.mktemp("figures")
    assert main(["figures", "--out", str(out), "--quick", "--only", "6", "7"]) == 0
    return out


@pytest.mark.parametrize("k", [6, 7])
def test_png_and_csv(figures, k):
    png_and_csv(figures, k)


CASES = [("0.0", "0.0"), ("0.5", "-0.2"), ("1.0", "-0.4")]


def _fig7(figures, E0, xdot, thetadot, model):
    return [r for r in csv.DictReader(open(figures / "fig7.csv")) if r["E0"] == E0 and r["xdot"] == xdot
            and r["thetadot"] == thetadot and r["model"] == model and r["admissible"] == "True"]


@pytest.mark.parametrize("E0", ["300.0", "400.0"])
@pytest.mark.parametrize("xdot,thetadot", CASES)
def test_fig7_impulse_falls_with_kt_and_grows_with_jump_height(figures, E0, xdot, thetadot):
    """The paper's claims (Sec. IV-C) on the nonlinear bounding gait model, all three cases, both energies."""
    rows = sorted(_fig7(figures, E0, xdot, thetadot, "flexible"), key=lambda r: float(r["kt"]))
    imp = [float(r["impulse_total_vertical"]) for r in rows]
    jump = [float(r["jump_height"]) for r in rows]
    assert len(rows) >= 6
    assert all(a > b for a, b in zip(imp, imp[1:]))  # falls as k_t grows
    by_jump = [i for _, i in sorted(zip(jump, imp))]
    assert all(a < b for a, b in zip(by_jump, by_jump[1:]))  # grows with the jump height


@pytest.mark.parametrize("E0", ["300.0", "400.0"])
@pytest.mark.parametrize("xdot,thetadot", CASES)
def test_fig7_flexible_impulse_below_the_rigid_body(figures, E0, xdot, thetadot):
    rigid = _fig7(figures, E0, xdot, thetadot, "rigid")
    flexible = [float(r["impulse_total_vertical"]) for r in _fig7(figures, E0, xdot, thetadot, "flexible")]
    assert len(rigid) == 1 and flexible
    assert max(flexible) < float(rigid[0]["impulse_total_vertical"])


def _peak(r):
    return max(float(r["peak_grf_hind"]), float(r["peak_grf_fore"]))


@pytest.mark.parametrize("E0", ["300.0", "400.0"])
@pytest.mark.parametrize("xdot,thetadot", CASES)
def test_fig7_flexible_body_lowers_the_maximum_grf_against_the_rigid_body(figures, E0, xdot, thetadot):
    """Finding (i) of the authors' earlier study, on the nonlinear gait model: at equal energy every gait
    of the flexible body has a smaller peak GRF than the rigid body's."""
    rigid = _fig7(figures, E0, xdot, thetadot, "rigid")
    flexible = [_peak(r) for r in _fig7(figures, E0, xdot, thetadot, "flexible")]
    assert len(rigid) == 1 and len(flexible) >= 6
    assert max(flexible) < _peak(rigid[0])


@pytest.mark.parametrize("E0", ["300.0", "400.0"])
@pytest.mark.parametrize("xdot,thetadot", CASES)
def test_fig7_stiffer_body_has_a_smaller_maximum_grf_than_a_highly_flexible_one(figures, E0, xdot, thetadot):
    """Finding (ii): the stiffest gait of the branch has a smaller peak GRF than the most flexible (k_t = 50)."""
    rows = sorted(_fig7(figures, E0, xdot, thetadot, "flexible"), key=lambda r: float(r["kt"]))
    assert float(rows[0]["kt"]) == 50.0 and float(rows[-1]["kt"]) > 300
    assert _peak(rows[-1]) < _peak(rows[0])


def test_fig7_special_points_are_listed_and_the_bounding_branches_end(figures):
    """Each bounding branch ends where its hind leg's liftoff grazes l (the shooting's curve folds there too)."""
    rows = [r for r in csv.DictReader(open(figures / "fig7.csv")) if r["model"] == "special"]
    ends = {(r["E0"], r["xdot"]) for r in rows if r["special_point"] in ("branch_end", "grazing")}
    assert ends == {(E0, xd) for E0 in ("300.0", "400.0") for xd in ("0.5", "1.0")}
    # each end checked by the event-located simulation from the last traced point before it
    assert all(r["reproduced_before_it"] == "True" for r in rows
               if r["special_point"] in ("branch_end", "grazing", "sequence_change"))
    assert all(r["special_point"] and r["note"] for r in rows)


@pytest.mark.parametrize("xdot,thetadot", CASES[1:])
def test_fig7_bounding_peak_grf_is_not_monotone_at_400_J(figures, xdot, thetadot):
    """Where the model qualifies finding (ii) (README): at E0 = 400 J the bounding gaits' peak GRF first falls,
    then rises with k_t (its maximum is inside the range), before it falls again."""
    rows = sorted(_fig7(figures, "400.0", xdot, thetadot, "flexible"), key=lambda r: float(r["kt"]))
    peaks = [_peak(r) for r in rows]
    inner = max(range(len(peaks)), key=lambda i: peaks[i])
    assert 0 < inner < len(peaks) - 1 and peaks[inner] > peaks[0]


def test_no_csv_holds_nan_or_infinity(figures):
    for data in figures.glob("*.csv"):
        text = data.read_text().lower()
        assert "nan" not in text and "inf" not in text.replace("info", ""), data.name
