"""Readable output: a result as an aligned table of name, value (6 significant digits) and unit; a family
as one row per member. What the JSON holds as null (a quantity that does not exist) shows as "-"."""
from __future__ import annotations

import math

from bounding.units import flat as _flat
from bounding.units import unit as _unit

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
