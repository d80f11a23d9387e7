"""Readable output: a result as an aligned table of name, value (6 significant digits) and unit; a family
as one row per member. What the JSON holds as null (a quantity that does not exist) shows as "-"."""
from __future__ import annotations

import math

UNITS = {
    "kt": "N m/rad", "k_t": "N m/rad", "period": "s", "impulse": "N s", "energy": "J", "energy_b": "J", "E0": "J",
    "apex_height": "m", "jump_height": "m", "phi": "rad", "phi_E": "rad", "phi_Gamma": "rad", "omega": "rad/s",
    "touchdown_speed": "m/s", "margin": "m", "q0": "m, rad, m/s, rad/s", "xdot": "m/s", "thetadot": "rad/s",
    "touchdown_angles": "rad", "peak_grf": "N", "duty_factors": "1", "m": "kg", "J": "kg m^2", "L": "m", "l": "m",
    "g": "m/s^2", "k_leg": "N/m", "y_c": "m", "x_c": "m", "theta1": "rad", "theta2": "rad", "xdot_c": "m/s",
    "ydot_c": "m/s", "thetadot1": "rad/s", "thetadot2": "rad/s", "hind_vertical": "N s", "fore_vertical": "N s",
    "hind_horizontal": "N s", "fore_horizontal": "N s", "total_vertical": "N s", "total_magnitude": "N s",
    "peak_grf_hind": "N", "peak_grf_fore": "N", "hind_impulse": "N s", "fore_impulse": "N s",
}
HIDDEN = {"floquet", "definition"}  # long lists the JSON keeps; the table shows their summary fields instead

ORBIT_COLUMNS = ("kt", "branch", "period", "impulse", "energy", "apex_height", "phi", "stability", "status")
GAIT_COLUMNS = ("kt", "period", "jump_height", "duty_factors", "peak_grf", "impulse.hind_vertical",
                "impulse.fore_vertical", "largest_floquet_modulus", "stability", "status")


def value_text(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(value_text(x) for x in v) + "]" if v else "none"
    return str(v)


def _flat(d: dict, prefix: str = ""):
    for k, v in d.items():
        if k in HIDDEN:
            continue
        if isinstance(v, dict):
            yield from _flat(v, f"{prefix}{k}.")
        else:
            yield f"{prefix}{k}", v


def _unit(name: str) -> str:
    return UNITS.get(name.rsplit(".", 1)[-1], "")


def _aligned(rows: list[list[str]]) -> str:
    # a long cell (a message) does not widen its column: it runs past the units instead
    widths = [max([len(r[i]) for r in rows if len(r[i]) <= 40] or [0]) for i in range(len(rows[0]))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows)


def result_table(d: dict) -> str:
    """One result: a row per quantity (nested ones as parent.child)."""
    return _aligned([[k, value_text(v), _unit(k)] for k, v in _flat(d)])


def family_table(rows: list[dict], columns) -> str:
    """A family: one row per member, the given columns (parent.child reaches into nested results)."""
    if not rows:
        return "(no member)"
    flat = [dict(_flat(r)) for r in rows]
    cols = [c for c in columns if any(c in f for f in flat)]
    head = [f"{c} [{_unit(c)}]" if _unit(c) and _unit(c) != "1" else c for c in cols]
    return _aligned([head] + [[value_text(f.get(c)) for c in cols] for f in flat])


def special_table(points: list[dict]) -> str:
    """Special points of a family: kind, where, why."""
    if not points:
        return "(no special point)"
    return _aligned([["kind", "kt [N m/rad]", "test", "reason"]] +
                    [[p["kind"], value_text(p["kt"]), str(p.get("test", "")), str(p.get("reason", ""))] for p in points])
