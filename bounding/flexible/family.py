"""Families of periodic orbits along k_t at a fixed anchor (Figs. 3 and 4), by continuation.

Nonlinear families are traced by the pseudo-arclength continuation of bounding.numerics.continuation in
X = [z, log k_t], so folds (the non-unique phi of n = 2 at fixed E) are followed, not jumped. The traced
curve is then cut at every requested k_t of the grid (each crossing corrected by Gauss-Newton at that
k_t), giving zero, one or several orbits per grid point, each tagged with its branch. Special points
are located on the curve: folds, Floquet multipliers through +1, -1 or the unit circle, grazing (the
highest mid-flight r through 0: the edge of admissibility) and the branch's ends.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bounding.flexible import approx as AP
from bounding.numerics.continuation import Test, merged_into, point_at, trace
from bounding.flexible.anchors import initial_guess, validate_anchor
from bounding.flexible.orbit import MAX_LEVEL, TOLERANCE, flight_margin, refine, return_map_jacobian_from
from bounding.flexible.shooting import IMPACTS, functions
from bounding.parameters import PAPER, Parameters, require_kt_grid, require_n
from bounding.numerics.progress import progress as _progress
from bounding.numerics.sensitivity import crossing_tests, floquet


@dataclass
class Family:
    """Orbits of one anchor (kind, value) and n, over a k_t grid; `curve` is the traced [z, k_t] path."""

    n: int
    anchor: str
    value: float
    impact: str
    kts: np.ndarray
    orbits: list = field(default_factory=list)  # Orbit objects, each with .branch set
    missing: list = field(default_factory=list)  # grid k_t with no orbit found
    curve: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))  # rows [z, log k_t, step level]
    special_points: list = field(default_factory=list)  # dicts: kind, kt, reason, test, member (an Orbit)

    @property
    def members(self) -> list:
        """The orbits found (the name a GaitFamily uses)."""
        return self.orbits

    def to_dataframe(self):
        """One row per orbit (its JSON's scalar fields and its branch), units in df.attrs["units"]."""
        from bounding.units import to_dataframe

        return to_dataframe([dict(o.as_dict(), branch=o.branch) for o in self.orbits])


def _system(impact, kind, n, params, value):
    """(X, level) -> (G, [G_z, dG/dlog k_t]) at X = [z, log k_t]. The last answer is kept: the test
    functions read G_z at the point the corrector has just accepted."""
    last = {}

    def system(X, level):
        key = (X.tobytes(), level)
        if key not in last:
            kt = math.exp(X[5])
            G, Gz, Gkt = functions(impact, kind, n, level).continuation(X[:5], params.vector(kt, domain=False), value)
            J = np.column_stack([Gz, Gkt * kt])
            G.setflags(write=False), J.setflags(write=False)  # shared by the corrector and the tests
            last.clear()
            last[key] = G, J
        return last[key]
    return system


def _tests(system, impact, kind, n, params):
    """Test functions along the curve of `system` (a _system): Floquet crossings (from the shooting Jacobian)
    and grazing (the located highest mid-flight r; -1 where r has no interior maximum)."""
    cache = {}

    def multipliers(X, level):
        key = (X.tobytes(), level)
        if key not in cache:
            Gz = system(X, level)[1][:, :5]
            cache[key] = crossing_tests(floquet(return_map_jacobian_from(Gz), section_zero=True,
                                                family_one=True).nontrivial)
        return cache[key]

    def grazing(X, level, t):
        p = params.vector(math.exp(X[5]), domain=False)
        path, r = functions(impact, kind, n, level).record(X[:5], p)
        margin = flight_margin(X[4], p, path, r.ravel())[0]
        return -1.0 if margin is None else margin

    # a multiplier that leaves the unit circle where a +-1 test changes sign leaves it through +-1: that
    # zero is the unit-circle test's too (max |lambda| - 1 has a square-root kink there, slow to locate)
    tests = [Test(f"floquet_{key}", "floquet_crossing", (lambda X, level, t, key=key: multipliers(X, level).get(key, math.nan)),
                  f"a Floquet multiplier crosses {where}", same_as=same)
             for key, where, same in (("+1", "+1", ()), ("-1", "-1", ()),
                                      ("unit_circle", "the unit circle", ("floquet_+1", "floquet_-1")))]
    tests.append(Test("grazing", "grazing", grazing, "the feet graze the ground mid-flight: the edge of admissibility"))
    tests.append(Test("flight_duration", "branch_end", lambda X, level, t: float(X[4]),
                      "the flight shrinks to zero duration", terminal=True))
    return tests


def trace_family(n, anchor, value, start_z, kt_start, kt_lo, kt_hi, impact="paper", params=PAPER, direction=+1,
                 level=0):
    """The curve of the family through start_z at kt_start until log k_t leaves [kt_lo, kt_hi]."""
    system = _system(impact, anchor, n, params, value)
    return trace(system, np.concatenate([start_z, [math.log(kt_start)]]), lo=math.log(kt_lo), hi=math.log(kt_hi),
                 direction=direction, tests=_tests(system, impact, anchor, n, params), tol=TOLERANCE, level=level,
                 max_level=MAX_LEVEL, feasible=lambda X: X[4] > 0)


def _with_folds(c) -> np.ndarray:
    """Rows [X, level] of the traced points with the located folds inserted where they lie: a step across a
    fold may have both ends on one side of a grid k_t that the curve crosses twice next to the fold."""
    rows = [np.r_[x, level] for x, level in zip(c.X, c.levels)]
    ends = {x.tobytes() for x in c.X}  # a fold taken at a traced point (round-off there) adds no point
    folds = [s for s in c.specials if s.kind == "fold" and s.after is not None and s.X.tobytes() not in ends]
    for sp in sorted(folds, key=lambda s: (s.after, s.theta), reverse=True):
        rows.insert(sp.after + 1, np.r_[sp.X, sp.level])
    return np.array(rows)


def _cut(c, kts, n, anchor, value, impact, params, bar=None):
    """Orbits where the traced curve (its folds included) crosses each grid k_t, corrected at that k_t."""
    curve = _with_folds(c)
    us = np.log(kts)
    out = []
    seg_dir = np.sign(np.diff(curve[:, 5]))
    # a branch changes where log k_t turns back (a fold)
    branch_of_seg = np.concatenate([[0], np.cumsum(seg_dir[1:] * seg_dir[:-1] < 0)])
    for i in range(len(curve) - 1):
        a, b = curve[i, 5], curve[i + 1, 5]
        for j, u in enumerate(us):
            if min(a, b) <= u <= max(a, b):
                z0 = point_at(curve[:, :6], i, u)
                level = int(max(curve[i, 6], curve[i + 1, 6]))
                orbit = refine(float(kts[j]), n, impact, anchor, value, params, z0, level=level)
                if not orbit.found:  # includes orbits that left the family of n oscillations
                    continue
                orbit.branch = int(branch_of_seg[i])
                out.append((j, orbit))
                if bar is not None:
                    bar.update(1)
    out.sort(key=lambda x: (x[0], x[1].branch))
    return [o for _, o in out]


def family(n: int, *, energy=None, phi=None, kt_min: float, kt_max: float, points: int, impact="paper",
           params: Parameters = PAPER, progress: bool = False) -> Family:
    """The nonlinear family at fixed energy (Fig. 4) or fixed phi (Fig. 3) on a geometric k_t grid.

    progress: show a bar of the orbits found (on a terminal only).
    """
    n = require_n(n)
    kt_min, kt_max, points = require_kt_grid(kt_min, kt_max, points, least=2)
    if impact not in IMPACTS:
        raise ValueError(f"impact must be one of {tuple(IMPACTS)}, got {impact!r}")
    if (energy is None) == (phi is None):
        raise ValueError("give exactly one of energy, phi")
    anchor, value = ("energy", energy) if energy is not None else ("phi", phi)
    value = validate_anchor(anchor, value, params, kt_min, n)
    kts = np.geomspace(kt_min, kt_max, points)
    fam = Family(n, anchor, value, impact, kts)
    # Start at the stiff end, where (17) is closest to the nonlinear model, and trace towards kt_min;
    # then restart from (17) at the first grid k_t that no curve reached, until every one was tried.
    curves, tried = [], set()
    for j in range(len(kts) - 1, -1, -1):
        if j in tried or any(_covers(c, kts[j]) for c in curves):
            continue
        tried.add(j)
        for o in _starts(n, anchor, value, kts[j], params, impact):
            if not any(_on_curve(o.z, kts[j], c) for c in curves):
                curves.append(trace_family(n, anchor, value, o.z, kts[j], kt_min, kt_max, impact, params,
                                           direction=-1, level=o.level))
    fam.curve = np.vstack([np.column_stack([c.X, c.levels]) for c in curves]) if curves else fam.curve
    seen = []
    bar = _progress(len(kts), f"family n={n} {anchor}={value:g}") if progress else None
    for k, c in enumerate(curves):
        for o in _cut(c, kts, n, anchor, value, impact, params, bar):
            o.branch += 100 * k
            if not any(abs(o.kt - s.kt) <= 1e-12 * o.kt and np.allclose(o.z, s.z, rtol=1e-7, atol=1e-9) for s in seen):
                seen.append(o)
    if bar is not None:
        bar.close()
    fam.orbits = sorted(seen, key=lambda o: (o.kt, o.branch))
    got = {o.kt for o in fam.orbits}
    fam.missing = [float(k) for k in kts if float(k) not in got]
    for c in curves:
        for sp in c.specials:
            kt = math.exp(sp.X[5])
            if merged_into(fam.special_points, sp, kt):  # reached by two traces (a fold joins them), or two tests
                continue
            member = refine(kt, n, impact, anchor, value, params, sp.X[:5], level=sp.level)
            fam.special_points.append({"kind": sp.kind, "kt": kt, "reason": sp.reason, "test": sp.test,
                                       "member": member})
    fam.special_points.sort(key=lambda s: s["kt"])
    return fam


def _covers(curve, kt):
    u = math.log(kt)
    return bool(curve.X[:, 5].min() - 1e-12 <= u <= curve.X[:, 5].max() + 1e-12)


def _starts(n, anchor, value, kt, params, impact):
    """Converged orbits of the family at kt, from every approximate solution (17) there."""
    if anchor == "phi":
        guesses = [initial_guess(kt, n, anchor, value, params)]
    else:
        below = value <= AP.energy_floor(kt, params)  # no orbit at this k_t (its floor is above the grid's least)
        guesses = [] if below else [np.concatenate([a.q0, [a.period]]) for a in AP.at_energy(value, kt, n, params)]
    out = []
    for z0 in guesses:
        orbit = refine(kt, n, impact, anchor, value, params, z0)
        if orbit.found:
            out.append(orbit)
    return out


def _on_curve(z, kt, curve):
    near = np.abs(curve.X[:, 5] - math.log(kt)) < 1e-9
    return bool(np.any(near) and np.any(np.all(np.isclose(curve.X[near, :5], z, rtol=1e-6, atol=1e-8), axis=1)))


def approx_family(n: int, *, energy=None, phi=None, kts, params: Parameters = PAPER) -> list:
    """The approximate solutions (17) over a k_t grid: at fixed phi one each, at fixed E every root."""
    out = []
    for kt in kts:
        if phi is not None:
            out.append(AP.approx(kt, n, phi, params))
        else:
            out.extend(AP.at_energy(energy, kt, n, params))
    return out
