"""Gaits along k_t (Fig. 7): one branch of the paper's gaits (bounding.gait.branch), members at the grid's
k_t, its special points: folds, grazing touchdowns and liftoffs, and branch ends located on the traced curve, Floquet multipliers through
+1, -1 or the unit circle located between confirmed members (the Floquet matrix costs a full-cycle
Jacobian, too dear for every curve point)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bounding.numerics.continuation import SHARED_ZERO, SPECIAL_TOLERANCE, merged_into
from bounding.gait.branch import member_at, on_curve, special_point, trace_branch
from bounding.gait.measure import apex_floquet
from bounding.gait.model import validate
from bounding.gait.result import Gait
from bounding.gait.segments import located_poincare
from bounding.gait.shooting import shoot, solve_cycle
from bounding.gait.solve import REFERENCE_KT, solve_gait
from bounding.numerics.locate import bracketed_root
from bounding.parameters import PAPER, Parameters, require_kt_grid
from bounding.numerics.progress import progress as _progress
from bounding.numerics.sensitivity import crossing_tests

@dataclass
class GaitFamily:
    """Gaits over a k_t grid (one per grid point, found or not) and the special points of the branch."""

    kts: np.ndarray
    members: list
    special_points: list = field(default_factory=list)  # dicts: kind, kt, reason, test, member
    curve: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    located: list = field(default_factory=list, repr=False)  # (test, X = [w, log k_t], level, gait) of each
    # special point, where its curve's gait has the unknowns w: what curves of special points start from

    def to_dataframe(self):
        """One row per grid point's gait, found or not (its JSON's scalar fields), units in df.attrs["units"]."""
        from bounding.units import to_dataframe

        return to_dataframe([g.as_dict() for g in self.members])


def _floquet_tests(gait) -> dict:
    """Member-level test functions of Floquet crossings (det(DP - I), det(DP + I), max |lambda| - 1)."""
    return crossing_tests(gait.floquet_nontrivial) if gait.found else {}


def _multipliers_at(kt, near: Gait, w0=None):
    """(w, Floquet test functions) of the shooting solution at kt from the neighbour `near` (its unknowns, or
    w0 from a nearer solve), without the confirmation (the located point is solved and confirmed afterwards);
    the multipliers from the Poincare map at the shooting's own steps (segments.located_poincare)."""
    mdl = near.dynamics
    cond, p = np.array([near.E0, near.xdot, near.thetadot]), mdl.vector(near.params, kt)
    sol, _ = solve_cycle(near.model, near.segments, near.steps, near.w if w0 is None else w0, cond, p, max_iter=30,
                         asymmetric=near.asymmetric)
    if not sol.converged:
        return None, {}
    poincare = located_poincare(near.model, tuple(near.segments), near.steps, near.asymmetric)
    x0 = np.array(mdl.apex_of(sol.x, len(near.segments), cond, p)).ravel()
    return sol.x, crossing_tests(apex_floquet(mdl, poincare, x0, sol.x, p, len(near.segments)).nontrivial)


def _multipliers_from(kt, near: Gait, starts):
    """_multipliers_at from the first of `starts` (unknowns, None skipped) whose solve converges; (None, {})
    where none does."""
    for w0 in starts:
        if w0 is not None:
            w, tests = _multipliers_at(kt, near, w0)
            if w is not None:
                return w, tests
    return None, {}


def _floquet_crossings(fam, curves=()):
    """Floquet crossings between neighbouring found members, located by Illinois (bounding.numerics.locate) on log k_t
    (each trial a warm shooting solve and its Floquet matrix) to SPECIAL_TOLERANCE, then solved and
    confirmed there. Each interval is split at its geometric middle (one more warm solve), so that two
    crossings of one test between two members (the hop's -1 pair at 88.09 and 100.82 at 400 J) are seen.
    curves: the traced branch, whose interpolated unknowns start the solves between members."""
    def from_curve(u, segments):
        for c in curves:
            found = on_curve(c, u) if c.gait.segments == segments else None
            if found is not None:
                return found[0]
        return None

    out = []
    found = [g for g in fam.members if g.found]
    for a, b in zip(found, found[1:]):
        nodes = [(math.log(a.kt), a.w, _floquet_tests(a))]
        if b.segments == a.segments:
            mid = 0.5 * (math.log(a.kt) + math.log(b.kt))
            w, tests = _multipliers_from(math.exp(mid), a, (from_curve(mid, a.segments), a.w, b.w))
            if w is not None:
                nodes.append((mid, w, tests))
        trials = {u: w for u, w, _ in nodes}  # the solves so far, b's only in a's phase sequence
        if b.segments == a.segments:
            trials[math.log(b.kt)] = b.w
        nodes.append((math.log(b.kt), b.w, _floquet_tests(b)))
        here = []  # crossings located between a and b
        for (u0, _, ta), (u1, _, tb) in zip(nodes, nodes[1:]):
            for key, where in (("+1", "+1"), ("-1", "-1"), ("unit_circle", "the unit circle")):
                fa, fb = ta.get(key, math.nan), tb.get(key, math.nan)
                if not (math.isfinite(fa) and math.isfinite(fb) and fa * fb < 0):
                    continue
                shared = [d for d, g in here if abs(_floquet_tests(g).get(key, math.inf)) <= SHARED_ZERO] \
                    if key == "unit_circle" else []
                if shared:  # it leaves the circle through +-1 (bounding.numerics.continuation.Test.same_as)
                    out.append({**shared[0], "test": "floquet_unit_circle",
                                "reason": f"a Floquet multiplier crosses {where}"})
                    continue
                located = _located_crossing(a, key, where, u0, u1, fa, fb, trials, from_curve)
                if located is not None:
                    fam.located.append((f"floquet_{key}", np.r_[located[1].w, math.log(located[1].kt)], 0, located[1]))
                    here.append(located)
                    out.append(located[0])
    return out


def _located_crossing(a, key, where, u0, u1, fa, fb, trials, from_curve):
    """(special point, its gait) of the zero of test `key` between u0 and u1 (log k_t), or None where a trial or
    the final solve fails. Each trial starts from the nearest solve so far (trials: u -> unknowns), then from
    the traced curve (from_curve(u, segments)): a member's unknowns 10-20 % of k_t away do not always converge
    in 30 Newton steps."""
    def f(u):
        nearest = [trials[v] for v in sorted(trials, key=lambda v: abs(v - u))[:2]]
        w, tests = _multipliers_from(math.exp(u), a, nearest + [from_curve(u, a.segments)])
        if w is None or key not in tests:
            raise ArithmeticError
        trials[u] = w
        return tests[key]

    try:
        u = bracketed_root(f, u0, u1, fa, fb, xtol=SPECIAL_TOLERANCE, max_iter=40)
    except ArithmeticError:
        return None
    guess = Gait(a.kt, a.E0, a.xdot, a.thetadot, a.model, a.params, trials[u], a.segments, 0.0, 0, True,
                 steps=a.steps, asymmetric=a.asymmetric)
    g = shoot(math.exp(u), a.E0, a.xdot, a.thetadot, params=a.params, model=a.model, guess=guess)
    if not g.found:
        return None
    return {"kind": "floquet_crossing", "kt": g.kt, "reason": f"a Floquet multiplier crosses {where}",
            "test": f"floquet_{key}", "member": g.as_dict()}, g


def gait_family(E0, xdot, thetadot, *, kt_min, kt_max, points, params: Parameters = PAPER, model="flexible",
                progress=False, floquet_crossings=True) -> GaitFamily:
    """Gaits along a geometric k_t grid on one branch: a cold start at REFERENCE_KT if the range holds it
    (else at the grid's geometric middle), pseudo-arclength continuation from there both ways, members
    solved at the grid's k_t from the curve and confirmed; grid points the branch does not reach are kept
    as not found, with the reason (the branch's end, located). floquet_crossings: also locate those
    (a few warm solves each)."""
    kt_min, kt_max, points = require_kt_grid(kt_min, kt_max, points, least=2)
    validate(kt_min, E0, xdot, thetadot, params, model)
    grid = np.geomspace(kt_min, kt_max, points)
    kt0 = REFERENCE_KT if kt_min <= REFERENCE_KT <= kt_max else float(grid[int(np.argmin(np.abs(
        np.log(grid) - 0.5 * np.log(kt_min * kt_max))))])
    bar = _progress(points, f"gaits E0={E0:g} xdot={xdot:g}") if progress else None
    centre = solve_gait(kt0, E0, xdot, thetadot, params=params, model=model, raise_on_failure=False)
    fam = GaitFamily(grid, [None] * points)
    if not centre.found:
        fam.members = [Gait.not_found(float(k), E0, xdot, thetadot, model, params,
                                      f"no gait at the family's start k_t = {kt0:g}: {centre.message}",
                                      status=centre.status) for k in grid]
        if bar is not None:
            bar.close()
        return fam
    curves = trace_branch(centre, kt_min, kt_max)
    for j, kt in enumerate(grid):
        fam.members[j] = member_at(float(kt), curves, centre)
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    for c in curves:
        for sp in c.specials:
            kt = math.exp(sp.X[-1])
            if merged_into(fam.special_points, sp, kt):  # two tests vanishing at one point (R-symmetry)
                continue
            fam.located.append((sp.test.split(",")[0].strip(), sp.X, sp.level, c.gait))
            fam.special_points.append(special_point(sp, c.gait, c))
    if floquet_crossings:
        fam.special_points += _floquet_crossings(fam, curves)
    fam.special_points.sort(key=lambda s: s["kt"])
    fam.curve = np.vstack([c.X for c in curves])
    return fam


