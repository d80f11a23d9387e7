"""One pseudo-arclength continuation for every family, with special points located on the curve.

A family is the curve G(z, u) = 0 in X = [z, u] (u = log k_t here). From an accepted point the
predictor steps along the tangent t (the null vector of [G_z, G_u], oriented as before); the corrector
is bounding.numerics.newton on G = 0 plus t . (Y - X_pred) = 0, so folds in u are followed, not jumped. Each accepted
point carries test functions (COCO's events): a sign change between two points is a special point,
located by Illinois (bounding.numerics.locate) on the chord between them, each trial corrected back onto the curve,
until u is known to `SPECIAL_TOLERANCE`. The fold's test function is the tangent's u component; models
add their own (Floquet crossings, grazing, a duration through zero). A test marked terminal ends the
branch where it vanishes (the phase sequence stops existing there).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import numpy as np

from bounding.numerics.budget import check
from bounding.numerics.locate import bracketed_root
from bounding.numerics.newton import solve

SPECIAL_TOLERANCE = 1e-7  # in u = log k_t: 1e-7 relative in k_t
TEST_ROUNDOFF = 1e-13  # |test function| below which it is zero (the tests are of order 1e-3 to 10 elsewhere):
# where it changes sign between two such values, the curve sits on its zero (it creeps through a degenerate
# point) and the nearer of the two is the special point
LOCATE_DS_MIN = 1e-4  # a step whose sign change could not be located is halved down to this, then the
# nearer of its two points is taken
SHARED_ZERO = 1e-3  # |test| at another test's located zero below which that zero is taken as this test's too


@dataclass
class SpecialPoint:
    """A located special point on a traced curve: kind, which test, where, and why it matters."""

    kind: str  # "fold", "floquet_crossing", "grazing", "branch_end"
    test: str
    X: np.ndarray
    level: int
    reason: str
    theta: float = 0.0  # where on the chord of its step it was found (0: the earlier point)
    after: int | None = None  # the index in Curve.X of the point before it (the last point where its step ends
    # the trace); None: found elsewhere
    beyond: object = None  # what the branch goes on as past this point, in the model's words (a sequence change)


@dataclass
class Curve:
    """The accepted points of one traced branch, their step levels, and its special points."""

    X: np.ndarray
    levels: list
    specials: list = field(default_factory=list)
    end: str = ""  # why the trace stopped


@dataclass
class Test:
    """A test function on the curve: name, kind of special point, fn(X, level, tangent) -> float, reason."""

    name: str
    kind: str
    fn: Callable
    reason: str
    terminal: bool = False
    same_as: tuple = ()  # tests whose located zero, where they change sign in the same step and this test
    # nearly vanishes there (SHARED_ZERO), is taken as this test's: for a test with a kink there
    row: Callable | None = None  # (Xa, Xb) -> (i, value) for a test that is X[i] - value where it changes sign
    # (a box's edge): its zero is one Newton solve with that row appended, not a bracketed search


def tangent(J, prev=None):
    """The unit null vector of J (n x (n+1)), oriented like prev."""
    t = np.linalg.svd(J)[2][-1]
    if prev is not None and t @ prev < 0:
        t = -t
    return t


def point_at(X: np.ndarray, i: int, u: float) -> np.ndarray:
    """The curve's point where its parameter X[:, -1] equals u, on the chord from point i to i + 1: the
    quadratic in u through the chord and its neighbouring point on either side where u runs the same way
    over all three (no fold between them); the chord itself otherwise. Returns X[:, :-1] there."""
    us = X[:, -1]
    a, b = us[i], us[i + 1]
    if a == b:
        return X[i, :-1].copy()
    for idx in ((i, i + 1, i + 2), (i - 1, i, i + 1)):
        if idx[0] < 0 or idx[2] >= len(us) or (us[idx[2]] - us[idx[1]]) * (us[idx[1]] - us[idx[0]]) <= 0:
            continue
        x0, x1, x2 = us[list(idx)]
        weights = ((u - x1) * (u - x2) / ((x0 - x1) * (x0 - x2)), (u - x0) * (u - x2) / ((x1 - x0) * (x1 - x2)),
                   (u - x0) * (u - x1) / ((x2 - x0) * (x2 - x1)))
        return sum(wk * X[k, :-1] for wk, k in zip(weights, idx))
    w = (u - a) / (b - a)
    return (1 - w) * X[i, :-1] + w * X[i + 1, :-1]


FOLD = Test("fold", "fold", lambda X, level, t: float(t[-1]), "k_t turns back: two members of the family meet")


def merged_into(found: list, sp: SpecialPoint, kt: float) -> bool:
    """Is sp (at k_t = kt) a special point already in `found` (dicts with kind, kt, test, reason): the same
    kind within 1e-6 in k_t, reached by two traces or where two tests vanish together (R-symmetry ends two
    phases at once)? If so its test and reason join that point's, in sorted order (which test's zero a
    trace meets first is round-off)."""
    same = [s for s in found if s["kind"] == sp.kind and abs(s["kt"] - kt) <= 1e-6 * kt]
    if not same:
        return False
    point = same[0]
    point["test"] = ", ".join(sorted(set(point["test"].split(", ")) | {sp.test}))
    point["reason"] = "; ".join(sorted(set(point["reason"].split("; ")) | {sp.reason}))
    return True


class Correction(NamedTuple):
    """A corrector's answer: the point, J = [G_z, G_u] there and its iterations where it converged; its
    last residual either way, and whether it stalled (its residual stopped falling below
    newton.STALL_BELOW: the discretization, not the step, is too coarse for the tolerance)."""

    Y: np.ndarray | None
    J: np.ndarray | None
    iterations: int
    residual: float
    stalled: bool = False


def _correct(system, Y, Xp, t, scale, level, tol, max_iter=12) -> Correction:
    """The corrector: bounding.numerics.newton on [G(Y) = 0, t . (Y - Xp) / scale = 0], full Newton steps, given up
    where one step does not halve a residual below newton.STALL_BELOW (a quadratic corrector that stops
    falling there has met its discretization's floor: more iterations cannot help)."""
    def evaluate(Y):
        G, J = system(Y, level)
        return np.concatenate([G, [t @ ((Y - Xp) / scale)]]), np.vstack([J, t / scale]), J

    in_domain = lambda Y: bool(np.all(np.isfinite(Y)) and abs(Y[-1]) < 700)  # noqa: E731
    sol = solve(evaluate, Y, tol=tol, max_iter=max_iter, feasible=in_domain, stall=1, backtrack=False)
    if sol.converged:
        return Correction(sol.x, sol.extra, sol.iterations, sol.residual)
    return Correction(None, None, sol.iterations, sol.residual, sol.stalled)


class _OffCurve(Exception):
    pass


def arclength_scale(X) -> np.ndarray:
    """The unknowns' scale in the pseudo-arclength: |X|, at least 1e-2, and 1 for the parameter u = X[-1]."""
    return np.concatenate([np.maximum(np.abs(np.asarray(X, float)[:-1]), 1e-2), [1.0]])


def trace(system, X0, *, lo, hi, direction=+1, tests=(), tol=1e-10, ds=0.05, ds_max=0.2, ds_min=1e-6,
          max_steps=2000, level=0, max_level=0, feasible=None, max_folds=12, show=None, scale=None,
          on_point=None) -> Curve:
    """Pseudo-arclength continuation from X0 until u = X[-1] leaves [lo, hi].

    The predictor is second order: a step ds along the tangent t plus ds^2 / 2 times the tangent's change per
    unit step over the last step (the curve's bend), in the scaled unknowns. Against the tangent alone: Fig. B1's
    case-2 panel 45.6 -> 30.5 s in one process, a grazing curve's corrector 6.3 -> 5.9 iterations a point and 25
    -> 15 points; and it goes on through a crossing of two curves of one defining function where the tangent
    step had turned onto the other (docs/validation.md, errata 11).
    system(X, level) -> (G, J = [G_z, G_u]). Where the corrector stalls close to the curve (its residual
    stops falling below newton.STALL_BELOW), the level (the model's discretization) is raised at once, up to
    max_level; where it fails otherwise, the step is halved, and the level raised once the step is below
    1e-4, before the branch is declared ended.
    tests: Test functions evaluated at every accepted point; FOLD is always among them.
    max_folds: a curve that folds back more often than this inside the range (it zigzags, as the flexible
    body's families do near the energy floor) is traced no further: the branch ends there, with that reason.
    show: u as the user reads it, in messages (default k_t = exp(u)).
    scale: the unknowns' scale in the arclength (default arclength_scale(X0)).
    on_point(X): called at every accepted point (a progress bar's).
    """
    show = show or (lambda u: f"{math.exp(u):.6g}")
    tests = (FOLD,) + tuple(tests)
    scale = arclength_scale(X0) if scale is None else np.asarray(scale, float)
    feasible = feasible or (lambda X: True)
    X = np.array(X0, float)
    _, J = system(X, level)
    t = tangent(J * scale)
    if t[-1] * direction < 0:
        t = -t
    points, levels, values = [X.copy()], [level], [[f.fn(X, level, t) for f in tests]]
    curve = Curve(np.zeros((0, X.size)), [])
    end = f"left the range [{show(lo)}, {show(hi)}]"
    steps, bend = 0, None
    while steps < max_steps and lo - 1e-12 <= X[-1] <= hi + 1e-12:
        check()
        steps += 1
        Xp = X + (ds * t if bend is None else ds * t + 0.5 * ds**2 * bend) * scale
        out = _correct(system, Xp.copy(), Xp, t, scale, level, tol)
        if out.stalled and level < max_level:  # the flow, not the step, is too coarse here
            level += 1
            continue
        if out.Y is None or not feasible(out.Y):
            ds *= 0.5
            if ds < 1e-4 and level < max_level:
                level, ds = level + 1, 0.05
            elif ds < ds_min:
                end = "the corrector fails with ever smaller steps: the branch ends here"
                curve.specials.append(SpecialPoint("branch_end", "corrector", X.copy(), level, end))
                break
            continue
        Y, J, its = out.Y, out.J, out.iterations
        t_new = tangent(J * scale, t)
        vals = [f.fn(Y, level, t_new) for f in tests]
        found, unlocated = [], False
        changed = [k for k, f in enumerate(tests) if math.isfinite(values[-1][k]) and math.isfinite(vals[k])
                   and values[-1][k] * vals[k] < 0]
        for k in sorted(changed, key=lambda k: bool(tests[k].same_as)):  # the tests others may share first
            f, fa, fb = tests[k], values[-1][k], vals[k]
            shared = [sp for sp, _ in found if sp.test in f.same_as
                      and abs(f.fn(sp.X, sp.level, t_new)) <= SHARED_ZERO]  # f nearly vanishes there too
            if shared:
                sp = SpecialPoint(f.kind, f.name, shared[0].X, shared[0].level, f.reason, shared[0].theta)
            elif max(abs(fa), abs(fb)) <= TEST_ROUNDOFF:  # both points are zeros to round-off: the nearer one
                sp = SpecialPoint(f.kind, f.name, (X if abs(fa) < abs(fb) else Y).copy(), level, f.reason,
                                  0.0 if abs(fa) < abs(fb) else 1.0)
            else:
                sp = (f.row and _row_point(system, X, Y, level, tol, f)) or \
                    _locate(system, X, Y, t, scale, level, tol, f, fa, fb) or \
                    _locate_on_step(system, X, Y, ds, t, scale, level, tol, f, fa, fb)
            if sp is None and ds > LOCATE_DS_MIN:  # not located in this step: a shorter step, rather than a
                unlocated = True  # sign change passed over unreported
                break
            if sp is None:  # the step is as short as it gets: the nearer point, to the step's length
                sp = SpecialPoint(f.kind, f.name, (X if abs(fa) < abs(fb) else Y).copy(), level,
                                  f.reason + " (located to the step's length only)", 0.0 if abs(fa) < abs(fb) else 1.0)
            found.append((sp, f.terminal))
        if unlocated:
            ds *= 0.5
            continue
        for sp, _ in found:
            sp.after = len(points) - 1
        terminal = [sp.theta for sp, term in found if term]
        if terminal:  # the branch ends at its first terminal point: nothing beyond it belongs to it
            first = min(terminal)
            curve.specials += [sp for sp, _ in found if sp.theta <= first + 1e-9]
            end = next(sp.reason for sp, term in found if term and sp.theta == first)
            break
        curve.specials += [sp for sp, _ in found]
        if sum(sp.kind == "fold" for sp in curve.specials) > max_folds:
            end = f"the curve folds back more than {max_folds} times inside the range: traced no further"
            curve.specials.append(SpecialPoint("branch_end", "fold_limit", Y.copy(), level, end))
            X = Y
            points.append(X.copy())
            levels.append(level)
            break
        bend = (t_new - t) / ds
        X, t = Y, t_new
        points.append(X.copy())
        levels.append(level)
        values.append(vals)
        if on_point is not None:
            on_point(X)
        if its <= 3:
            ds = min(ds * 1.5, ds_max)
    curve.X, curve.levels, curve.end = np.array(points), levels, end
    curve.specials.sort(key=lambda s: s.X[-1])
    return curve


def on_row(system, Xa, Xb, i, value, level, tol):
    """The curve's point where X[i] = value, between Xa and Xb (from Xa where X[i] is the same at both): Newton on
    the system with that row appended, from the chord's crossing; None where it does not converge."""
    theta = (value - Xa[i]) / (Xb[i] - Xa[i]) if Xb[i] != Xa[i] else 0.0
    row = np.eye(Xa.size)[i]

    def evaluate(Z):
        G, J = system(Z, level)
        return np.r_[G, Z[i] - value], np.vstack([J, row]), None
    sol = solve(evaluate, Xa + theta * (Xb - Xa), tol=tol, max_iter=20)
    return sol.x if sol.converged else None


def _row_point(system, Xa, Xb, level, tol, test):
    """The zero of a test that is X[i] - value (Test.row) between two accepted points (on_row), or None."""
    i, value = test.row(Xa, Xb)
    Z = on_row(system, Xa, Xb, i, value, level, tol)
    return None if Z is None else SpecialPoint(test.kind, test.name, Z, level, test.reason,
                                               (value - Xa[i]) / (Xb[i] - Xa[i]))


def _locate_on_step(system, Xa, Xb, ds, t, scale, level, tol, test, fa, fb):
    """The zero of a test function between two accepted points, bracketed on the predictor's arclength: the
    trial at fraction theta of the step is corrected in the hyperplane orthogonal to the tangent t at Xa, as
    the step itself was (theta = 1 gives Xb). Where the chord's hyperplanes fail: a test that vanishes at a
    fold's tip, where the chord's hyperplane touches the curve (a grazing event folds the branch there)."""
    return _located(system, Xa, Xb, t, scale, level, tol, test, fa, fb,
                    lambda theta: (Xa + theta * ds * t * scale, t))


def _locate(system, Xa, Xb, t, scale, level, tol, test, fa, fb):
    """The zero of a test function between two accepted points: bounding.numerics.locate on the chord fraction (to
    |test| <= TEST_ROUNDOFF or the chord fraction's tolerance), each trial corrected onto the curve in the
    hyperplane orthogonal to the chord."""
    chord = (Xb - Xa) / scale
    chord /= np.linalg.norm(chord)
    return _located(system, Xa, Xb, t, scale, level, tol, test, fa, fb,
                    lambda theta: (Xa + theta * (Xb - Xa), chord))


def _located(system, Xa, Xb, t, scale, level, tol, test, fa, fb, trial):
    """The special point where test changes sign between Xa and Xb, bracketed on theta in [0, 1]: trial(theta)
    -> (predicted point, normal of the hyperplane its correction stays in); None where a trial leaves the
    curve."""
    found = {}

    def f(theta):
        Xp, normal = trial(theta)
        out = _correct(system, Xp.copy(), Xp, normal, scale, level, tol)
        if out.Y is None:
            raise _OffCurve
        value = test.fn(out.Y, level, tangent(out.J * scale, t))
        if not math.isfinite(value):
            raise _OffCurve
        found[theta] = out.Y
        return value

    du = abs(Xb[-1] - Xa[-1])
    try:
        theta = bracketed_root(f, 0.0, 1.0, fa, fb, xtol=min(1e-6, SPECIAL_TOLERANCE / du) if du else 1e-6,
                               ftol=TEST_ROUNDOFF, max_iter=60)
    except _OffCurve:
        return None
    if theta not in found:
        return None
    return SpecialPoint(test.kind, test.name, found[theta], level, test.reason, theta)
