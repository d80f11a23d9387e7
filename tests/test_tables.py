"""Results for analysis: families and gait lists as pandas DataFrames (one row per member, the JSON's scalar
keys as columns, units in df.attrs), --csv writing the same table, the atlas as a labelled xarray Dataset,
and every row of the human table with its unit."""
import math
import pathlib

import pandas as pd
import pytest

import bounding as bd
from bounding.cli.main import main
from bounding.units import unit


@pytest.fixture(scope="module")
def gaits():
    return bd.gait_family(E0=300, xdot=1.0, thetadot=-0.4, kt_min=200, kt_max=300, points=3)


def test_a_gait_family_is_a_dataframe_of_its_json(gaits):
    df = gaits.to_dataframe()
    rows = [g.as_dict() for g in gaits.members]
    assert len(df) == 3 and list(df["kt"]) == [r["kt"] for r in rows]
    assert list(df["period"]) == [r["period"] for r in rows] and list(df["success"]) == [True] * 3
    assert df["impulse.hind_vertical"].iloc[1] == rows[1]["impulse"]["hind_vertical"]
    assert df.attrs["units"]["kt"] == "N m/rad" and df.attrs["units"]["period"] == "s"
    assert df.attrs["units"]["impulse.hind_vertical"] == "N s" and df.attrs["units"]["parameters.m1"] == "kg"
    assert "touchdown_angles" not in df.columns  # a list, not a scalar


def test_an_orbit_family_and_the_csv_are_the_same_table(tmp_path, capsys):
    fam = bd.orbit_family(n=1, energy=300, kt_min=200, kt_max=400, points=3)
    df = fam.to_dataframe()
    assert len(df) == 3 and df.attrs["units"]["energy"] == "J" and set(df["branch"]) == {o.branch for o in fam.orbits}
    path = tmp_path / "fam.csv"
    assert main(["family", "--n", "1", "--energy", "300", "--kt-min", "200", "--kt-max", "400", "--points", "3",
                 "--csv", str(path)]) == 0
    capsys.readouterr()
    back = pd.read_csv(path)
    assert list(back.columns) == list(df.columns)
    for c in ("kt", "period", "impulse", "energy"):
        assert back[c].tolist() == pytest.approx(df[c].tolist(), rel=1e-15)


def test_a_gait_list_is_a_dataframe():
    found = bd.solve_gaits(model="rigid", E0=300, xdot=1.0, thetadot=-0.4, max_gaits=2)
    df = found.to_dataframe()
    assert len(df) == len(found) >= 1 and list(df["period"]) == sorted(df["period"])


def test_the_atlas_opens_as_a_labelled_dataset(tmp_path, capsys):
    import matplotlib

    matplotlib.use("Agg")
    store = str(tmp_path / "a.zarr")
    assert main(["atlas", "--model", "flexible", "--n", "1", "--energy", "280:320:2", "--kt", "100:400:3", "--store",
                 store, "--scheduler", "synchronous", "--json"]) == 0
    capsys.readouterr()
    ds = bd.open_atlas(store)
    assert ds.kt.attrs["units"] == "N m/rad" and ds.kt.attrs["long_name"] == "spine stiffness k_t"
    assert ds.energy.attrs["long_name"] == "flight energy E" and ds.period.attrs["units"] == "s"
    mesh = ds.period.plot()
    assert "[N m/rad]" in mesh.axes.get_xlabel() + mesh.axes.get_ylabel()
    assert all(math.isfinite(v) for v in ds.period.values.ravel())


def test_every_parameter_row_of_the_table_has_its_unit():
    assert [unit(f"parameters.{n}") for n in ("m1", "m2", "J1", "L2", "k_leg2", "D1", "k_t", "g")] == \
        ["kg", "kg", "kg m^2", "m", "N/m", "m", "N m/rad", "m/s^2"]


def test_a_gaits_trajectory_is_its_cycle_with_phases_and_grf(tmp_path, capsys):
    """Gait.trajectory: one cycle from the apex (t from 0 to the period), the phases in the gait's order, a
    leg's GRF zero exactly outside its stance and below its located peak inside it (within 1 % at 400
    steps); bounding plot gait draws it, with the same table as CSV beside the PNG."""
    import numpy as np
    from PIL import Image

    g = bd.solve_gait(kt=250, E0=300, xdot=1.0, thetadot=-0.4)
    df = g.trajectory(400)
    assert df["t"].iloc[0] == 0 and df["t"].iloc[-1] == pytest.approx(g.period, rel=1e-9)
    order = [p for i, p in enumerate(df["phase"]) if i == 0 or p != df["phase"].iloc[i - 1]]
    assert order == ["flight", "fore stance", "double stance", "hind stance", "flight"]
    for k, leg in enumerate(("hind", "fore")):
        down = df["phase"].isin([f"{leg} stance", "double stance"])
        mag = np.hypot(df[f"grf_{leg}_x"], df[f"grf_{leg}_y"])
        assert (mag[~down] == 0).all() and (mag[down].iloc[1:-1] > 0).all()
        assert mag.max() <= g.peak_grf[k] + 1e-9 and mag.max() > 0.99 * g.peak_grf[k]
    assert df.attrs["units"]["y_c"] == "m" and df.attrs["units"]["grf_hind_y"] == "N"
    png = tmp_path / "gait.png"
    assert main(["plot", "gait", "--kt", "250", "--E0", "300", "--xdot", "1.0", "--thetadot", "-0.4", "--out",
                 str(png)]) == 0
    capsys.readouterr()
    with Image.open(png) as im:
        assert im.size[0] > 800 and im.size[1] > 800
    back = pd.read_csv(tmp_path / "gait.csv")
    assert list(back.columns) == list(df.columns) and len(back) == len(df)
    own = tmp_path / "own" / "gait.png"  # the gait draws itself: the same picture and table as the command's
    assert g.plot(own) == own and (own.parent / "gait.csv").read_bytes() == (tmp_path / "gait.csv").read_bytes()
    with Image.open(own) as a, Image.open(png) as b:
        assert a.size == b.size
    shown = g.animate(tmp_path / "gait.gif", strides=1, fps=8)
    with Image.open(shown["path"]) as im:  # str, as in the JSON
        assert im.format == "GIF" and im.n_frames == shown["frames"] > 3


def test_an_orbits_trajectory_is_its_flight_between_touchdowns_and_plot_orbit_draws_it(tmp_path, capsys):
    """Orbit.trajectory: one period from the touchdown, the feet on the ground (-r(q) = 0, eq. (2)) at both ends
    and above it inside, the state at the end the impact map's pre-image of the start (same position); bounding
    plot orbit draws it with the same table as CSV."""
    import numpy as np

    o = bd.solve_orbit(300.0, n=1, energy=300.0)
    df = o.trajectory(200)
    assert len(df) == 201 and df["t"].iloc[-1] == pytest.approx(o.period, rel=1e-12)
    feet = df["feet_height"].to_numpy()
    assert abs(feet[0]) < 1e-9 and abs(feet[-1]) < 1e-9 and (feet[1:-1] > 0).all()
    assert np.allclose(df[["y", "theta"]].iloc[-1], df[["y", "theta"]].iloc[0], atol=1e-9)
    assert df.attrs["units"]["thetadot"] == "rad/s"
    png = tmp_path / "orbit.png"
    assert main(["plot", "orbit", "--kt", "300", "--n", "1", "--energy", "300", "--out", str(png), "--samples", "200"]) == 0
    capsys.readouterr()
    back = pd.read_csv(tmp_path / "orbit.csv")
    assert list(back.columns) == list(df.columns) and np.allclose(back.to_numpy(), df.to_numpy(), rtol=1e-15, atol=0)
    assert png.stat().st_size > 20_000
    own = tmp_path / "own" / "orbit.png"  # the orbit draws itself, as the command does
    assert o.plot(own, samples=200) == own and pd.read_csv(own.parent / "orbit.csv").equals(back)
    shown = o.animate(tmp_path / "orbit.gif", periods=1, fps=8)
    assert shown["frames"] >= 3 and pathlib.Path(shown["path"]).stat().st_size > 0
