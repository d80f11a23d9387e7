"""The keyword API at the top (`import bounding as bd`): the same answers as the modules it calls, names as
the CLI's flags, keyword-only past the first few, nothing heavy imported until used."""
import subprocess
import sys

import numpy as np
import pytest

import bounding as bd
from bounding.flexible.family import family
from bounding.gait import solve_gait
from bounding.flexible.orbit import solve_orbit
from bounding.parameters import PAPER


def test_import_bounding_loads_neither_casadi_nor_numpy():
    code = "import sys, bounding; print('casadi' in sys.modules, 'numpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.split() == ["False", "False"], out.stderr


def test_the_keyword_api_gives_the_modules_answers():
    assert bd.solve_gait(kt=250, E0=300, xdot=1.0, thetadot=-0.4).w.tolist() == \
        solve_gait(250.0, 300.0, 1.0, -0.4).w.tolist()
    assert bd.solve_orbit(kt=500, energy=250).z.tolist() == solve_orbit(500.0, 1, energy=250.0).z.tolist()
    fam = bd.orbit_family(n=1, energy=300, kt_min=400, kt_max=1000, points=3)
    assert [o.z.tolist() for o in fam.orbits] == \
        [o.z.tolist() for o in family(1, energy=300.0, kt_min=400.0, kt_max=1000.0, points=3).orbits]
    heavy = bd.solve_gait(kt=250, E0=300, xdot=1.0, thetadot=-0.4, m=19.0)
    assert heavy.success and heavy.params == PAPER.replace(m=19.0)
    assert bd.Parameters is type(PAPER) and bd.PAPER is PAPER and isinstance(heavy, bd.Gait)


def test_the_keyword_api_refuses_what_it_does_not_take():
    with pytest.raises(TypeError, match="positional"):
        bd.solve_gait(250, 300, 1.0, -0.4, "rigid")
    with pytest.raises(TypeError, match="mass"):
        bd.solve_gait(kt=250, E0=300, xdot=1.0, thetadot=-0.4, mass=3.0)
    with pytest.raises(TypeError, match="needs kt"):
        bd.solve_gait(E0=300, xdot=1.0, thetadot=-0.4)
    with pytest.raises(AttributeError):
        bd.no_such_thing  # noqa: B018


@pytest.mark.xdist_group("flexible")
def test_the_keyword_atlas_is_the_commands(tmp_path):
    import xarray as xr

    summary = bd.atlas(model="flexible", n=1, energy=(250, 300, 2), kt=(400, 800, 3), store=tmp_path / "a.zarr",
                       scheduler="synchronous")
    assert summary["points"] == 6 and not summary["failed"]
    ds = xr.open_zarr(tmp_path / "a.zarr")
    one = solve_orbit(float(ds.kt[0]), 1, energy=250.0)
    assert np.isclose(float(ds["period"].isel(energy=0, kt=0)), one.period, rtol=1e-9)


def test_bd_atlas_is_the_keyword_function_whatever_was_imported_before():
    import bounding.studies.atlas as module  # a submodule of bounding.studies: it cannot shadow bd.atlas
    from bounding.api import atlas

    assert bd.atlas is atlas and module.build is not atlas
    import bounding.studies.atlas  # noqa: F401  (again, after bd.atlas was read)

    assert bd.atlas is atlas
