"""Gaits along k_t (Fig. 7): one branch of the paper's gaits by pseudo-arclength continuation
(bounding.continuation) in X = [w, log k_t], members cut at the grid's k_t and confirmed. Special
points: folds and the branch's ends (a segment's duration through zero: the phase sequence stops
existing there) located on the curve; Floquet multipliers through +1, -1 or the unit circle located
between confirmed members (the Floquet matrix costs a full-cycle Jacobian, too dear for every curve point)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bounding.continuation import SPECIAL_TOLERANCE, Test, trace
from bounding.gait.model import EVENTS, section_indices
from bounding.gait.model import model as model_of
from bounding.gait.model import validate
from bounding.gait.result import Gait
from bounding.gait.segments import full_shooting
from bounding.gait.solve import REFERENCE_KT, TOLERANCE, _solve, extra_rows, solve_gait, well_posed
from bounding.gait.starts import feasible
from bounding.parameters import PAPER, Parameters, require_kt_grid
from bounding.progress import progress as _progress
from bounding.results import Status
from bounding.locate import illinois
from bounding.newton import solve
from bounding.sensitivity import crossing_tests, floquet, return_map_jacobian

MAX_LEVEL = 1  # steps per phase double at most once along a branch


@dataclass
class GaitFamily:
    """Gaits over a k_t grid (one per grid point, found or not) and the special points of the branch."""

    kts: np.ndarray
    members: list
    special_points: list = field(default_factory=list)  # dicts: kind, kt, reason, test, member
    curve: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))


def _system(gait):
    """(X, level) -> (G, [G_w, G_log kt]) of the gait's shooting with its well-posedness rows."""
    cond = np.array([gait.E0, gait.xdot, gait.thetadot])
    rows = extra_rows(gait)

    def system(X, level):
        kt = math.exp(X[-1])
        newton = full_shooting(gait.model, tuple(gait.segments), gait.steps * 2**level)[0]
        G, Gw, Gkt, _ = (np.array(v) for v in newton(X[:-1], cond, gait.params.vector(kt)))
        G = np.r_[G.ravel(), rows @ X[:-1]]
        J = np.vstack([np.hstack([Gw, Gkt * kt]), np.hstack([rows, np.zeros((len(rows), 1))])])
        return G, J
    return system


def _tests(gait):
    """Durations through zero, as terminal test functions on the curve: the branch's ends."""
    names = [" and ".join(EVENTS[e] for e in seg.guards) or "mid stance" for seg in gait.segments]
    return [Test(f"duration_{k + 1}", "branch_end", (lambda X, level, t, k=k: float(X[3 + k])),
                 f"the phase before {names[k]} shrinks to nothing: the phase sequence no longer exists beyond",
                 terminal=True) for k in range(len(gait.segments))]


def _floquet_tests(gait) -> dict:
    """Member-level test functions of Floquet crossings (det(DP - I), det(DP + I), max |lambda| - 1)."""
    if not gait.found or not gait.floquet.size:
        return {}
    return crossing_tests(floquet(np.diag(gait.floquet), section_zero=False, family_one=True).nontrivial)


def _multipliers_at(kt, near: Gait):
    """(w, Floquet test functions) of the shooting solution at kt from the neighbour `near`, without the
    confirmation (the located point is solved and confirmed afterwards)."""
    cond, p = np.array([near.E0, near.xdot, near.thetadot]), near.params.vector(kt)
    newton, _, poincare = full_shooting(near.model, tuple(near.segments), near.steps)
    system = well_posed(newton, near.xdot == 0 and near.thetadot == 0, near.model == "rigid")
    sol = solve(lambda v: system(v, cond, p), near.w, tol=TOLERANCE, max_iter=30, feasible=feasible, damped=True,
                stall=False)
    if not sol.converged:
        return None, {}
    w = sol.x
    mdl = model_of(near.model)
    x0 = np.array(mdl.apex(w[0], *cond, p)).ravel()
    S_s, S_t, C_s, C_t = (np.array(v) for v in poincare(x0, w[1:3], w[3:], p))
    DP = return_map_jacobian(S_s, S_t, C_s, C_t)[:, section_indices(mdl.nq)]
    return w, crossing_tests(floquet(DP, section_zero=False, family_one=True).nontrivial)


def _floquet_crossings(fam):
    """Floquet crossings between neighbouring found members, located by the Illinois method on log k_t
    (each trial a warm shooting solve and its Floquet matrix) to SPECIAL_TOLERANCE, then solved and
    confirmed there."""
    out = []
    found = [g for g in fam.members if g.found]
    for a, b in zip(found, found[1:]):
        ta, tb = _floquet_tests(a), _floquet_tests(b)
        for key, where in (("+1", "+1"), ("-1", "-1"), ("unit_circle", "the unit circle")):
            fa, fb = ta.get(key, math.nan), tb.get(key, math.nan)
            if not (math.isfinite(fa) and math.isfinite(fb) and fa * fb < 0):
                continue
            trials = {}

            def f(u, a=a, key=key):
                w, tests = _multipliers_at(math.exp(u), a)
                if w is None or key not in tests:
                    raise ArithmeticError
                trials[u] = w
                return tests[key]

            try:
                u = illinois(f, math.log(a.kt), math.log(b.kt), fa, fb, xtol=SPECIAL_TOLERANCE, max_iter=40)
            except ArithmeticError:
                continue
            guess = Gait(a.kt, a.E0, a.xdot, a.thetadot, a.model, a.params, trials[u], a.segments, 0.0, 0, True,
                         steps=a.steps)
            g = _solve(math.exp(u), a.E0, a.xdot, a.thetadot, params=a.params, model=a.model, guess=guess)
            if g.found:
                out.append({"kind": "floquet_crossing", "kt": g.kt, "reason": f"a Floquet multiplier crosses {where}",
                            "test": f"floquet_{key}", "member": g.as_dict()})
    return out


def gait_family(E0, xdot, thetadot, *, kt_min, kt_max, points, params: Parameters = PAPER, model="flexible",
                progress=False, floquet_crossings=True) -> GaitFamily:
    """Gaits along a geometric k_t grid on one branch: a cold start at REFERENCE_KT if the range holds it
    (else at the grid's geometric middle), pseudo-arclength continuation from there both ways, members
    solved at the grid's k_t from the curve and confirmed; grid points the branch does not reach are kept
    as not found, with the reason (the branch's end, located). floquet_crossings: also locate those
    (a few warm solves each)."""
    kt_min, kt_max, points = require_kt_grid(kt_min, kt_max, points, least=1)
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
        return fam
    system, tests = _system(centre), _tests(centre)
    X0 = np.r_[centre.w, math.log(kt0)]
    lo, hi = math.log(kt_min), math.log(kt_max)
    angles_in_range = lambda X: bool(np.all(np.abs(X[1:3]) < math.pi / 2))  # noqa: E731
    curves = [trace(system, X0, lo=lo - 1e-9, hi=hi + 1e-9, direction=d, tests=tests, tol=TOLERANCE, ds_max=0.3,
                    feasible=angles_in_range, max_level=MAX_LEVEL) for d in (-1, +1)]
    for j, kt in enumerate(grid):
        fam.members[j] = _member(float(kt), curves, centre)
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    for c in curves:
        for sp in c.specials:
            kt = math.exp(sp.X[-1])
            same = [s for s in fam.special_points if s["kind"] == sp.kind and abs(s["kt"] - kt) <= 1e-6 * kt]
            if same:  # two test functions vanishing at one point (R: the first and last flights end together)
                same[0]["test"] += f", {sp.test}"
                continue
            fam.special_points.append(_special(sp, centre))
    if floquet_crossings:
        fam.special_points += _floquet_crossings(fam)
    fam.special_points.sort(key=lambda s: s["kt"])
    fam.curve = np.vstack([c.X for c in curves])
    return fam


def _as_guess(centre, w, level):
    g = Gait(centre.kt, centre.E0, centre.xdot, centre.thetadot, centre.model, centre.params, np.array(w, float),
             centre.segments, 0.0, 0, True, steps=centre.steps * 2**level)
    return g


def _member(kt, curves, centre):
    """The gait at kt from the traced curves (interpolated, then solved and confirmed); not found beyond them."""
    u = math.log(kt)
    for c in curves:
        us = c.X[:, -1]
        for i in range(len(us) - 1):
            a, b = us[i], us[i + 1]
            if min(a, b) - 1e-12 <= u <= max(a, b) + 1e-12:
                s = (u - a) / (b - a) if b != a else 0.0
                w = (1 - s) * c.X[i, :-1] + s * c.X[i + 1, :-1]
                guess = _as_guess(centre, w, max(c.levels[i], c.levels[i + 1]))
                return _solve(kt, centre.E0, centre.xdot, centre.thetadot, params=centre.params, model=centre.model,
                              guess=guess)
        if abs(us[0] - u) < 1e-12:
            return _solve(kt, centre.E0, centre.xdot, centre.thetadot, params=centre.params, model=centre.model,
                          guess=_as_guess(centre, c.X[0, :-1], c.levels[0]))
    c = curves[0] if u < math.log(centre.kt) else curves[1]
    return Gait.not_found(kt, centre.E0, centre.xdot, centre.thetadot, centre.model, centre.params,
                          f"not on the branch continued from k_t = {centre.kt:g}: it ends at k_t = "
                          f"{math.exp(c.X[-1, -1]):.6g} ({c.end})", status=Status.NO_START)


def _special(sp, centre) -> dict:
    """A special point as a dict: kind, kt, reason, test and the family member there (the point on the
    curve: theta1(0), touchdown angles, durations, period)."""
    w = sp.X[:-1]
    member = {"kt": math.exp(sp.X[-1]), "theta1_0": float(w[0]), "touchdown_angles": [float(w[1]), float(w[2])],
              "durations": [float(v) for v in w[3:]], "period": float(np.sum(w[3:])),
              "phase_sequence": [EVENTS[e] for g in centre.ends for e in g]}
    return {"kind": sp.kind, "kt": math.exp(sp.X[-1]), "reason": sp.reason, "test": sp.test, "member": member}
