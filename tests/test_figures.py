"""`bounding figures` writes Figs. 2-5 as PNG with the CSV behind each."""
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


def test_fig7_hopping_impulse_falls_with_kt_and_grows_with_jump_height(figures):
    """The paper's claims (Sec. IV-C) on the first continuation branch of hopping at E0 = 300 J."""
    first = [r for r in csv.DictReader(open(figures / "fig7.csv"))
             if r["E0"] == "300.0" and r["model"] == "flexible" and r["xdot"] == "0.0" and r["admissible"] == "True"
             and r["branch"] == "0"]
    imp = [float(r["impulse_total_vertical"]) for r in first[:8]]
    jump = [float(r["jump_height"]) for r in first[:8]]
    assert len(imp) == 8 and all(a > b for a, b in zip(imp, imp[1:]))
    assert all(a > b for a, b in zip(jump, jump[1:]))


def test_fig4_flexible_impulse_below_the_rigid_body(figures):
    rows = list(csv.DictReader(open(figures / "fig4.csv")))
    for E in ("300.0", "400.0"):
        rigid = [float(r["impulse"]) for r in rows if r["source"] == "rigid" and r["E"] == E][0]
        n1 = [float(r["impulse"]) for r in rows if r["E"] == E and r["n"] == "1" and r["source"] != "rigid"]
        assert n1 and max(n1) < rigid
