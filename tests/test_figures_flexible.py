"""`bounding figures --quick --only 2 3 4 5`: Figs. 2-5 (the flexible body model) as PNG with the CSV behind
each, on the quick mode's coarse grids; the paper's claims and the special points on them."""
import csv

import pytest

from bounding.cli.main import main

pytestmark = pytest.mark.xdist_group("flexible")  # one worker builds the module's figures once


@pytest.fixture(scope="module")
def figures(tmp_path_factory):
    out = tmp_path_factory.mktemp("figures_flexible")
    assert main(["figures", "--out", str(out), "--quick", "--only", "2", "3", "4", "5"]) == 0
    return out


def png_and_csv(folder, k):
    png, data = folder / f"fig{k}.png", folder / f"fig{k}.csv"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000
    rows = list(csv.DictReader(open(data)))
    assert len(rows) > 20
    if k <= 5:
        assert {r["source"] for r in rows} >= {"approx", "nonlinear"}


@pytest.mark.parametrize("k", [2, 3, 4, 5])
def test_png_and_csv(figures, k):
    png_and_csv(figures, k)


def test_fig4_flexible_impulse_below_the_rigid_body(figures):
    rows = list(csv.DictReader(open(figures / "fig4.csv")))
    for E in ("300.0", "400.0"):
        rigid = [float(r["impulse"]) for r in rows if r["source"] == "rigid" and r["E"] == E][0]
        n1 = [float(r["impulse"]) for r in rows if r["E"] == E and r["n"] == "1" and r["source"] != "rigid"]
        assert n1 and max(n1) < rigid


def test_fig4_special_points_are_listed(figures):
    rows = [r for r in csv.DictReader(open(figures / "fig4.csv")) if r["source"] == "special"]
    kinds = {(r["E"], r["n"], r["special_point"]) for r in rows}
    assert {("300.0", "2", "fold"), ("400.0", "2", "fold"), ("300.0", "2", "grazing")} <= kinds


def test_no_csv_holds_nan_or_infinity(figures):
    for data in figures.glob("*.csv"):
        text = data.read_text().lower()
        assert "nan" not in text and "inf" not in text.replace("info", ""), data.name
