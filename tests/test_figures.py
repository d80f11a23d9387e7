"""`bounding figures` writes Figs. 2-7 as PNG with the CSV behind each; the paper's claims on them."""
import csv

import pytest

from bounding.cli import main


@pytest.fixture(scope="module")
def figures(tmp_path_factory):
    out = tmp_path_factory.mktemp("figures")
    assert main(["figures", "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize("k", [2, 3, 4, 5, 6, 7])
def test_png_and_csv(figures, k):
    png, data = figures / f"fig{k}.png", figures / f"fig{k}.csv"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    rows = list(csv.DictReader(open(data)))
    assert len(rows) > 20
    if k <= 5:
        assert {r["source"] for r in rows} >= {"approx", "nonlinear"}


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


def test_fig4_flexible_impulse_below_the_rigid_body(figures):
    rows = list(csv.DictReader(open(figures / "fig4.csv")))
    for E in ("300.0", "400.0"):
        rigid = [float(r["impulse"]) for r in rows if r["source"] == "rigid" and r["E"] == E][0]
        n1 = [float(r["impulse"]) for r in rows if r["E"] == E and r["n"] == "1" and r["source"] != "rigid"]
        assert n1 and max(n1) < rigid
