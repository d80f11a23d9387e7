"""Codimension-one curves in two parameters by minimally augmented continuation, for either model.

A special point of a one-parameter family (a fold in k_t, a Floquet multiplier at +1 or -1, a grazing
event, a phase of zero duration) is one equation g = 0 more than the family's system G = 0. With the
second parameter free, X = [z, log k_t, u] (u the second parameter as the model maps it: log E, log E0,
xdot) solves the augmented system [G(X); g(X)] = 0, one equation fewer than unknowns: a curve, traced by the
pseudo-arclength continuation of bounding.numerics.continuation in u. A model supplies G with its
Jacobian and g; dg/dX is taken by forward differences here. On the way the codimension-two points are
located: a turn of the curve in u (for fold curves a cusp, where two folds meet) and where it leaves the
box in k_t or u. Seeds that lie on a curve already traced are not traced again."""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import numpy as np

from bounding.numerics.continuation import Test, on_row, trace
from bounding.numerics.pool import parallel_map

CURVE_TOLERANCE = 1e-9  # max |[G; g]| at every curve point
REUSE = 1e-4  # augmented(reuse=REUSE): the defining row is differenced again once X has moved this far (relative);
# closer, within one corrector's iterations, the last row serves (a chord step: linear convergence at a rate of
# about the change of the row). Only where the row is dear (a Floquet matrix an unknown): on case 3's grazing
# curve (a cheap row) the slower corrector shortened the steps, 112 points in 142 s against 26 in 42 s
SAME_CURVE = 1e-5  # a seed whose log k_t is within this of a traced curve's at its u lies on it (families
# locate their special points to 1e-8 in k_t; two curves of one kind at one u are far further apart)


@dataclass
class Plane:
    """The (k_t, second parameter) box a model's curves are traced in, and how its points are read."""

    axis: str  # the second parameter's name in every point ("energy", "E0", "xdot")
    kt: tuple  # (lo, hi), N m/rad
    span: tuple  # (lo, hi) of the second parameter, in its own unit
    to_u: Callable = math.log  # the second parameter -> u = X[-1]
    from_u: Callable = math.exp
    feasible: Callable = lambda X: True  # noqa: E731 - where the model's unknowns mean something
    max_level: int = 0  # the model's finest discretization level
    confirmed: tuple = ()  # kinds whose curves hold confirmed members only: each half ends before its first
    # point whose member (the model's answer there, with .success) is not one (not those of an existence edge,
    # a grazing or a phase's end, whose members lie on the edge itself)
    unit: str = ""
    label: str = ""  # the second parameter in messages (default: axis)

    def at(self, X) -> dict:
        return {"kt": math.exp(X[-2]), self.axis: self.from_u(X[-1])}


class Seed(NamedTuple):
    """A special point located on a one-parameter family, to start a curve from: its kind, X = [z, log k_t,
    u], the model's level there, the family's test that located it (two seeds of one kind but different
    tests lie on different curves) and what the model needs to set up the curve's system (its gait)."""

    kind: str
    X: np.ndarray
    level: int
    test: str = ""
    context: object = None


@dataclass
class SpecialCurve:
    """One curve of special points of one kind: its points (k_t, the second parameter, the member there),
    how it ends, its codimension-two points."""

    kind: str
    axis: str
    points: list = field(default_factory=list)  # dicts: kt, <axis>, residual, defining, member
    ends: list = field(default_factory=list)  # dicts: reason, kt, <axis>
    codim2: list = field(default_factory=list)  # dicts: kind, reason, kt, <axis>
    system: object = field(default=None, repr=False)  # the augmented system (X, level) -> ([G; g], J)
    X: np.ndarray = field(default=None, repr=False)  # the traced points [z, log k_t, u]
    levels: list = field(default_factory=list, repr=False)
    plane: Plane = field(default=None, repr=False)

    def at(self, value: float) -> list:
        """The curve's k_t where the second parameter is `value`: each crossing, corrected onto the curve."""
        u, out = self.plane.to_u(value), []
        for a, b, level in zip(self.X, self.X[1:], np.maximum(self.levels[:-1], self.levels[1:])):
            if min(a[-1], b[-1]) <= u <= max(a[-1], b[-1]) and a[-1] != b[-1]:
                on = on_level(self.system, a, b, u, int(level))
                if on is not None and not any(abs(on[-2] - math.log(k)) < 1e-9 for k in out):
                    out.append(math.exp(on[-2]))  # a traced point at u itself ends one segment and starts the next
        return out

    at_energy = at  # the flexible body's second parameter

    def as_dict(self) -> dict:
        return {"kind": self.kind,
                "points": [{k: (v.as_dict() if k == "member" else v) for k, v in p.items()} for p in self.points],
                "ends": self.ends, "codim2": self.codim2}


class SpecialCurves(list):
    """The curves found, with the seeds they came from and those that could not be followed."""

    def __init__(self, curves=(), seeds=()):
        super().__init__(curves)
        self.seeds = list(seeds)
        self.unfollowed = []  # seeds whose curve could not be continued, with the reason
        self.families = []  # (the second parameter's value, the one-parameter family the seeds came from)

    def as_dict(self) -> dict:
        return {"curves": [c.as_dict() for c in self], "seeds": self.seeds, "unfollowed": self.unfollowed}

    def to_dataframe(self):
        """One row per curve point (kind, curve index, kt, the second parameter, residual, defining, the
        member's scalar fields as member.*), units in df.attrs["units"]."""
        from bounding.units import to_dataframe

        return to_dataframe([{"kind": c["kind"], "curve": i, **p} for i, c in enumerate(self.as_dict()["curves"])
                             for p in c["points"]])


def augmented(evaluate, g, reuse: float = 0.0, g_row=None):
    """(X, level) -> ([G; g], [J; dg/dX]) with dg/dX by forward differences (h = 1e-7 relative: the row's error,
    about 1e-7 of it, slows the corrector's Newton steps only to a contraction of that size, and it halves
    the evaluations of g, each a Floquet matrix or a bordered solve: 80 % of a Floquet curve's time with
    central differences); NaN where G or g cannot be evaluated (a corrector's trial far from the curve: the
    solver then shortens its step). reuse: see REUSE (0: a fresh row at every evaluation). g_row: g on a
    coarser discretization, whose differences make the row (its error, far below the row's own, slows the
    corrector no more; the residual is g's)."""
    def safe(X, level, fn=g):
        try:
            return fn(X, level)
        except (np.linalg.LinAlgError, ValueError, ArithmeticError):
            return math.nan

    size = []  # rows of G, from the first evaluation (at the seed)
    last = {}  # the row's gradient where it was last differenced: (level, X, grad)

    def system(X, level):
        if not (np.all(np.isfinite(X)) and np.all(np.abs(X[-2:]) < 50)):  # a trial far off: no model there
            rows = (size[0] if size else X.size - 1) + 1
            return np.full(rows, math.nan), np.full((rows, X.size), math.nan)
        G, J = evaluate(X, level)
        size[:] = [G.size]
        if not (np.all(np.isfinite(G)) and np.all(np.isfinite(J))):
            return np.r_[G, math.nan], np.vstack([J, np.full(X.size, math.nan)])
        g0 = safe(X, level)
        ref = last.get("at")
        if reuse and ref is not None and ref[0] == level and \
                np.max(np.abs(X - ref[1]) / np.maximum(np.abs(ref[1]), 1.0)) < reuse:
            return np.r_[G, g0], np.vstack([J, ref[2]])  # a corrector's later iterations: the chord's row
        h = 1e-7 * np.maximum(np.abs(X), 1.0)
        row, base = (g_row, safe(X, level, g_row)) if g_row is not None else (g, g0)
        grad = np.array([(safe(X + hi * e, level, row) - base) / hi for hi, e in zip(h, np.eye(X.size))])
        if np.all(np.isfinite(grad)):
            last["at"] = (level, X.copy(), grad)
        return np.r_[G, g0], np.vstack([J, grad])

    def values(X, level):  # [G; g] alone, where no Newton step follows (a traced point's report): no row
        return np.r_[evaluate(X, level)[0], safe(X, level)]
    system.values = values
    return system


def bordered_fold(evaluate, X0, level):
    """g of a fold in k_t: s of the bordered system `[[Q^T G_z, b], [c^T, 0]] [v; s] = [0; 1]` (Q an
    orthonormal basis of the range of [G_z, G_log kt] at the seed X0, b, c the singular vectors of Q^T G_z's
    least singular value there): s is zero exactly where G_z loses rank."""
    nz = X0.size - 2
    _, J = evaluate(X0, level)
    Q = np.linalg.svd(J[:, :nz + 1], full_matrices=False)[0][:, :nz]
    U, _, Vt = np.linalg.svd(Q.T @ J[:, :nz])
    b, c = U[:, -1], Vt[-1]

    def g(X, lev):
        A = Q.T @ evaluate(X, lev)[1][:, :nz]
        return float(np.linalg.solve(np.block([[A, b[:, None]], [c[None, :], np.zeros((1, 1))]]),
                                     np.r_[np.zeros(nz), 1.0])[-1])
    return g


def on_level(system, Xa, Xb, u, level):
    """The curve's point where X[-1] = u, between Xa and Xb (Xb = Xa: at Xa's own u): continuation.on_row to
    CURVE_TOLERANCE; None where it does not converge."""
    return on_row(system, Xa, Xb, Xa.size - 1, u, level, CURVE_TOLERANCE)


def passes(X, level, rows, system) -> bool:
    """Does the traced curve (rows, its system) pass through the seed X: corrected onto the curve at the
    seed's u between two rows that bracket it, is it the seed, to SAME_CURVE in log k_t?"""
    for a, b in zip(rows, rows[1:]):
        if min(a[-1], b[-1]) <= X[-1] <= max(a[-1], b[-1]) and a[-1] != b[-1]:
            on = on_level(system, a, b, X[-1], level)
            if on is not None and abs(on[-2] - X[-2]) < SAME_CURVE:
                return True
    return False


def traced(kind, system, member, X0, level, plane: Plane) -> SpecialCurve:
    """One curve through the seed X0, both ways in u, until it leaves the box (the point where it does
    located on it); member(X, level) the family member at each curve point (with .as_dict())."""
    seed = on_level(system, X0, X0, X0[-1], level)  # the family located it to its own tolerance
    X0 = X0 if seed is None else seed
    k_lo, k_hi = math.log(plane.kt[0]), math.log(plane.kt[1])
    box = Test("box", "leaves_box", lambda X, lev, t: min(X[-2] - k_lo, k_hi - X[-2]),
               "the curve leaves the box in k_t", terminal=True,
               row=lambda Xa, Xb: (Xa.size - 2, k_lo if Xb[-2] < k_lo else k_hi))
    u_lo, u_hi = sorted((plane.to_u(plane.span[0]), plane.to_u(plane.span[1])))
    label = plane.label or plane.axis
    show = lambda u: f"{label} = {plane.from_u(u):.6g}{(' ' + plane.unit) if plane.unit else ''}"  # noqa: E731
    halves = [trace(system, X0, lo=u_lo, hi=u_hi, direction=d, tests=[box], tol=CURVE_TOLERANCE, ds=0.05,
                    ds_max=0.2, level=level, max_level=plane.max_level, feasible=plane.feasible, show=show)
              for d in (-1, +1)]
    curve = SpecialCurve(kind, plane.axis, system=system, plane=plane)
    rows, levels = [], []
    for k, half in enumerate(halves):
        X, lev = list(half.X), list(half.levels)
        end = next((sp for sp in half.specials if sp.kind in ("leaves_box", "branch_end")), None)
        if end is not None:
            curve.ends.append({"reason": end.reason} | plane.at(end.X))
        elif len(X) > 1 and not u_lo <= X[-1][-1] <= u_hi:  # stopped outside the range in u: its crossing
            u = u_lo if X[-1][-1] < u_lo else u_hi
            edge = on_level(system, X[-2], X[-1], u, lev[-1])
            X[-1:] = [edge] if edge is not None else []
            lev = lev[:len(X)]
            where = f"{plane.from_u(u):g}{(' ' + plane.unit) if plane.unit else ''}"
            curve.ends.append({"reason": f"the curve leaves the box in {label} at {where}"} | plane.at(X[-1])
                              if edge is not None else {"reason": f"the curve leaves the box in {label}"}
                              | plane.at(X[-1]))
        else:
            curve.ends.append({"reason": half.end} | plane.at(X[-1]))
        found, first = [None] * len(X), None
        if kind in plane.confirmed:  # the members from the seed out, up to the first that is not confirmed
            for i, (x, lv) in enumerate(zip(X, lev)):
                found[i] = member(x, lv)
                if i > 0 and not found[i].success:
                    first = i
                    break
        if first is not None:  # past here its points solve [G; g] = 0 but are not gaits
            where = ", ".join(f"{name} {v:.6g}" for name, v in plane.at(X[first]).items())
            why = found[first].message
            X, lev, found = X[:first], lev[:first], found[:first]
            curve.ends[-1] = {"reason": f"its points stop being confirmed gaits: the next, at {where}, is not: "
                                        f"{why}"} | plane.at(X[-1])
            specials = [sp for sp in half.specials if sp.after is not None and sp.after < first - 1]
        else:
            specials = half.specials
        for sp in specials:
            if sp.kind == "fold" and u_lo <= sp.X[-1] <= u_hi:  # the curve turns back in u, inside the box (a last
                # step may cross the box's edge in u and turn beyond it)
                curve.codim2.append(({"kind": "cusp", "reason": "two folds of the k_t family meet and vanish"}
                                     if kind == "fold" else {"kind": "turn", "reason": "two special points of "
                                                             "the k_t family meet and vanish"}) | plane.at(sp.X))
        rows.append((X[::-1], lev[::-1], found[::-1]) if k == 0 else (X[1:], lev[1:], found[1:]))
        levels.append(lev)
    for x, lev, m in zip(*(rows[0][j] + rows[1][j] for j in range(3))):
        H = system.values(x, lev)
        curve.points.append(plane.at(x) | {"residual": float(np.max(np.abs(H[:-1]))), "defining": float(H[-1]),
                                           "member": member(x, lev) if m is None else m})
    curve.X, curve.levels = np.array([*rows[0][0], *rows[1][0]]), [*rows[0][1], *rows[1][1]]
    return curve


def trace_seeds(seeds, problem_for, plane: Plane) -> SpecialCurves:
    """The curves through the seeds (Seed); problem_for(seed) -> (the augmented system, member(X, level)).
    A seed on a curve of its kind and test already traced is skipped; one whose curve could not leave it is
    kept in `unfollowed`, with the reason. Seeds of one kind and test are traced in order (the skip), those of
    different ones side by side over the cores (bounding.numerics.pool; the same curves, in seed order)."""
    out = SpecialCurves(seeds=[{"kind": s.kind, "test": s.test or s.kind} | plane.at(s.X) for s in seeds])
    groups = {}  # (kind, test) -> the indices of its seeds
    for i, seed in enumerate(seeds):
        groups.setdefault((seed.kind, seed.test), []).append(i)
    job = next(_ids)
    _jobs[job] = seeds, problem_for, plane  # the workers are forked with it: closures need no pickling
    try:
        results = parallel_map(_trace_group, [(job, indices) for indices in groups.values()])
    finally:
        del _jobs[job]
    for i, curve in sorted((r for group in results for r in group), key=lambda r: r[0]):
        if len(curve.points) > 1:
            curve.plane, curve.system = plane, _Lazy(problem_for, seeds[i])
            out.append(curve)
        else:
            out.unfollowed.append({"kind": seeds[i].kind} | plane.at(seeds[i].X) | {"reason": curve.ends[0]["reason"]})
    return out


_jobs = {}  # job number -> (seeds, problem_for, plane) of each trace_seeds running (in any thread)
_ids = itertools.count()


def _trace_group(item) -> list:
    """[(seed index, its curve)] of one kind and test's seeds, each skipped that lies on a curve traced before
    it; the curves without their system and plane (closures: trace_seeds gives them back)."""
    job, indices = item
    seeds, problem_for, plane = _jobs[job]
    done = []
    for i in indices:
        seed = seeds[i]
        if any(passes(seed.X, seed.level, c.X, c.system) for _, c in done):
            continue
        system, member = problem_for(seed)
        done.append((i, traced(seed.kind, system, member, seed.X, seed.level, plane)))
    for _, curve in done:
        curve.system = curve.plane = None
    return done


class _Lazy:
    """A traced curve's augmented system, set up again on first use (SpecialCurve.at) in the process that asks."""

    def __init__(self, problem_for, seed):
        self.problem_for, self.seed, self._system = problem_for, seed, None

    def __call__(self, X, level):
        if self._system is None:
            self._system = self.problem_for(self.seed)[0]
        return self._system(X, level)
