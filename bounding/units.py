"""The units of every quantity the results name, results flattened to their scalar fields, and results as
pandas DataFrames (one row per member, the JSON's scalar keys as columns, the units in `df.attrs`)."""
from __future__ import annotations

from bounding.parameters import PAIRED

UNITS = {
    "kt": "N m/rad", "k_t": "N m/rad", "period": "s", "impulse": "N s", "energy": "J", "energy_b": "J", "E0": "J",
    "apex_height": "m", "jump_height": "m", "phi": "rad", "phi_E": "rad", "phi_Gamma": "rad", "omega": "rad/s",
    "touchdown_speed": "m/s", "margin": "m", "q0": "m, rad, m/s, rad/s", "xdot": "m/s", "thetadot": "rad/s",
    "touchdown_angles": "rad", "peak_grf": "N", "peak_grf_vertical": "N", "duty_factors": "1", "m": "kg",
    "J": "kg m^2", "L": "m", "l": "m", "D": "m", "g": "m/s^2", "k_leg": "N/m", "y_c": "m", "x_c": "m",
    "theta": "rad", "theta1": "rad", "theta2": "rad", "xdot_c": "m/s", "ydot_c": "m/s", "thetadot1": "rad/s",
    "thetadot2": "rad/s", "hind_vertical": "N s", "fore_vertical": "N s", "hind_horizontal": "N s",
    "fore_horizontal": "N s", "hind_magnitude": "N s", "fore_magnitude": "N s", "total_vertical": "N s",
    "total_magnitude": "N s", "peak_grf_hind": "N", "peak_grf_fore": "N", "hind_impulse": "N s",
    "fore_impulse": "N s", "residual": "1", "largest_floquet_modulus": "1", "integration_error": "1",
    "iterations": "1", "value": "N or N s", "kkt_residual": "1", "jump_height_rigid": "m",
}
HIDDEN = {"floquet", "definition"}  # long lists the JSON keeps; tables show their summary fields instead


def flat(d: dict, prefix: str = ""):
    """(parent.child, value) of every field of a nested result, HIDDEN ones left out."""
    for k, v in d.items():
        if k in HIDDEN:
            continue
        if isinstance(v, dict):
            yield from flat(v, f"{prefix}{k}.")
        else:
            yield f"{prefix}{k}", v


def unit(name: str) -> str:
    """The unit of a (flattened) field: its last part's, a fore/hind parameter's (m1, k_leg2) as its pair's."""
    last = name.rsplit(".", 1)[-1]
    if last not in UNITS and last[-1:] in ("1", "2") and last[:-1] in (*PAIRED, "D"):
        last = last[:-1]
    return UNITS.get(last, "")


def to_dataframe(rows):
    """A pandas DataFrame of result dicts (as_dict's): one row each, every scalar field a column (nested ones
    as parent.child), None as missing; df.attrs["units"] maps each column to its unit."""
    import pandas as pd

    flats = [{k: v for k, v in flat(r) if v is None or isinstance(v, (bool, int, float, str))} for r in rows]
    columns = list(dict.fromkeys(k for f in flats for k in f))
    df = pd.DataFrame(flats, columns=columns)
    df.attrs["units"] = {c: unit(c) for c in columns}
    return df
