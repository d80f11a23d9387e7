"""Codimension-one curves of the flexible body model (Secs. II-III) over (k_t, E): where its families in k_t
fold, where a Floquet multiplier is at +1 or -1, and where the feet graze the ground mid-flight, each
continued in the energy as a curve, not read off a grid of families.

Each curve is traced by the pseudo-arclength continuation of bounding.numerics.continuation in
X = [z, log k_t, log E] on a minimally augmented system: the shooting system G(z; k_t, E) = 0 of the energy
anchor with one defining function g(X) = 0 appended,
- fold: s of the bordered system `[[Q^T G_z, b], [c^T, 0]] [v; s] = [0; 1]` (Q an orthonormal basis of the
  range of [G_z, G_log kt] at the seed, b, c the singular vectors of Q^T G_z's least singular value there:
  s is zero exactly where G_z loses rank, the family's fold in k_t);
- Floquet +1 / -1: (l1 -+ 1)(l2 -+ 1) of the non-trivial pair: DP's multipliers are 0 (the section), 1
  (the energy) and l1, l2, so with e1 = trace DP and e3 the sum of its principal 3x3 minors (l1 l2) these
  are e3 - e1 + 2 and e3 + e1, smooth where the multipliers cannot be told apart (at +1 three of them meet);
- grazing: the highest mid-flight r (flight_margin).
G's derivatives are the compiled shooting Jacobian's (its energy column from the anchor row), g's by
central differences. Seeds are the special points located along one-parameter families at a few energies;
a seed on a curve already traced is not traced again. On the way the codimension-two points are located:
a turn of the curve in E (for fold curves a cusp, where two folds meet), and where it leaves the box.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bounding.flexible.family import family
from bounding.flexible.orbit import MAX_LEVEL, TOLERANCE, flight_margin, refine, return_map_jacobian_from
from bounding.flexible.shooting import functions
from bounding.numerics.continuation import Test, trace
from bounding.numerics.newton import solve
from bounding.flexible import approx as AP
from bounding.parameters import DOMAIN, PAPER, Parameters, require_n

KINDS = ("fold", "floquet_+1", "floquet_-1", "grazing")
CURVE_TOLERANCE = 1e-9  # max |[G; g]| at every curve point
SAME_CURVE = 1e-5  # a seed whose log k_t is within this of a traced curve's at its energy lies on it (the
# family locates its special points to 1e-8 in k_t; two curves of one kind at one energy are far further apart)


@dataclass
class SpecialCurve:
    """One curve of special points of one kind: its points (k_t, E, the orbit there) and how it ends."""

    kind: str
    points: list = field(default_factory=list)  # dicts: kt, energy, residual, defining, member (an Orbit)
    ends: list = field(default_factory=list)  # dicts: reason, kt, energy
    codim2: list = field(default_factory=list)  # dicts: kind, reason, kt, energy
    system: object = field(default=None, repr=False)  # the augmented system (X, level) -> ([G; g], J)
    X: np.ndarray = field(default=None, repr=False)  # the traced points [z, log k_t, log E]
    levels: list = field(default_factory=list, repr=False)  # their step levels

    def at_energy(self, energy: float) -> list:
        """The curve's k_t at this energy: each crossing of it, corrected onto the curve there."""
        u, out = math.log(energy), []
        for a, b, level in zip(self.X, self.X[1:], np.maximum(self.levels[:-1], self.levels[1:])):
            if min(a[6], b[6]) <= u <= max(a[6], b[6]) and a[6] != b[6]:
                on = _on_boundary(self.system, a, b, u, int(level))
                if on is not None:
                    out.append(math.exp(on[5]))
        return out

    def as_dict(self) -> dict:
        return {"kind": self.kind,
                "points": [{"kt": p["kt"], "energy": p["energy"], "residual": p["residual"],
                            "defining": p["defining"], "member": p["member"].as_dict()} for p in self.points],
                "ends": self.ends, "codim2": self.codim2}


class SpecialCurves(list):
    """The curves found, with the seeds they came from."""

    def __init__(self, curves=(), seeds=()):
        super().__init__(curves)
        self.seeds = list(seeds)
        self.unfollowed = []  # seeds whose curve could not be continued, with the reason

    def as_dict(self) -> dict:
        return {"curves": [c.as_dict() for c in self], "seeds": self.seeds, "unfollowed": self.unfollowed}

    def to_dataframe(self):
        """One row per curve point (kind, curve index, kt, energy, residual, defining, the orbit's scalar
        fields as member.*), units in df.attrs["units"]."""
        from bounding.units import to_dataframe

        return to_dataframe([{"kind": c["kind"], "curve": i, **p} for i, c in enumerate(self.as_dict()["curves"])
                             for p in c["points"]])


def _shooting(impact, n, params):
    """(X, level) -> (G, [G_z, G_log kt, G_log E]) of the energy anchor at X = [z, log k_t, log E]."""
    def evaluate(X, level):
        kt, E = math.exp(X[5]), math.exp(X[6])
        G, Gz, Gkt = functions(impact, "energy", n, level).continuation(X[:5], params.vector(kt, domain=False), E)
        G_logE = np.zeros_like(G)
        G_logE[-1] = -(G[-1] + 1.0)  # the anchor row (E(q0) - E) / E, times E
        return G, np.column_stack([Gz, Gkt * kt, G_logE])
    return evaluate


def _defining(kind, evaluate, X0, impact, n, params):
    """g(X, level) of a kind, set up at the seed X0 (the fold's bordering)."""
    if kind == "fold":
        _, J = evaluate(X0, 0)
        Q = np.linalg.svd(J[:, :6], full_matrices=False)[0][:, :5]  # the range of [G_z, G_log kt]
        U, _, Vt = np.linalg.svd(Q.T @ J[:, :5])
        b, c = U[:, -1], Vt[-1]

        def g(X, level):
            A = Q.T @ evaluate(X, level)[1][:, :5]
            return float(np.linalg.solve(np.block([[A, b[:, None]], [c[None, :], np.zeros((1, 1))]]),
                                         np.r_[np.zeros(5), 1.0])[-1])
        return g
    if kind in ("floquet_+1", "floquet_-1"):
        sign = 1.0 if kind == "floquet_-1" else -1.0

        def g(X, level):  # (l1 -+ 1)(l2 -+ 1) of the non-trivial pair, from DP's invariants (module doc)
            coefficients = np.poly(return_map_jacobian_from(evaluate(X, level)[1][:, :5])).real
            e1, e3 = -coefficients[1], -coefficients[3]
            return float(e3 + sign * e1 + (0.0 if sign > 0 else 2.0))
        return g

    def g(X, level):  # grazing
        p = params.vector(math.exp(X[5]), domain=False)
        path, r = functions(impact, "energy", n, level).record(X[:5], p)
        margin = flight_margin(X[4], p, path, r.ravel())[0]
        return -1.0 if margin is None else margin
    return g


def _augmented(evaluate, g):
    """(X, level) -> ([G; g], [[G_z, G_log kt, G_log E]; dg/dX]) with dg/dX by central differences; NaN
    where g cannot be evaluated (a corrector's trial far from the curve: the solver then shortens its step)."""
    def safe(X, level):
        try:
            return g(X, level)
        except (np.linalg.LinAlgError, ValueError):
            return math.nan

    def system(X, level):
        if not (np.all(np.isfinite(X)) and abs(X[5]) < 50 and abs(X[6]) < 50):  # a trial far off: no model there
            return np.full(7, math.nan), np.full((7, X.size), math.nan)
        G, J = evaluate(X, level)
        if not (np.all(np.isfinite(G)) and np.all(np.isfinite(J))):
            return np.r_[G, math.nan], np.vstack([J, np.full(X.size, math.nan)])
        h = 1e-7 * np.maximum(np.abs(X), 1.0)
        grad = np.array([(safe(X + hi * e, level) - safe(X - hi * e, level)) / (2 * hi)
                         for hi, e in zip(h, np.eye(X.size))])
        return np.r_[G, safe(X, level)], np.vstack([J, grad])
    return system


def _seeds(n, kts, energies, impact, params, kinds):
    """(kind, X0, level) of every special point of the k_t families at the given energies."""
    out = []
    for E in energies:
        fam = family(n, energy=float(E), kt_min=kts[0], kt_max=kts[1], points=8, impact=impact, params=params)
        for sp in fam.special_points:
            test = sp["test"].split(",")[0].strip()
            kind = {"fold": "fold", "grazing": "grazing", "floquet_+1": "floquet_+1",
                    "floquet_-1": "floquet_-1"}.get(test)
            if kind in kinds and sp["member"].found:
                m = sp["member"]
                out.append((kind, np.r_[m.z, math.log(m.kt), math.log(E)], m.level))
    return out


def _passes(X, level, rows, system) -> bool:
    """Does the traced curve (rows, its system) pass through the seed X: corrected onto the curve at the seed's
    energy between two rows that bracket it, is it the seed, to SAME_CURVE in log k_t and z?"""
    for a, b in zip(rows, rows[1:]):
        if min(a[6], b[6]) <= X[6] <= max(a[6], b[6]) and a[6] != b[6]:
            on = _on_boundary(system, a, b, X[6], level)
            if on is not None and abs(on[5] - X[5]) < SAME_CURVE:
                return True
    return False


def special_curves(n=1, *, kt, energy, kinds=KINDS, seeds=3, impact="paper", params: Parameters = PAPER,
                   progress=False) -> SpecialCurves:
    """The curves of special points of the flexible body's k_t families over the box kt = (lo, hi) N m/rad,
    energy = (lo, hi) J (module doc), seeded at `seeds` energies evenly across the box."""
    n = require_n(n)
    lower, upper, unit = DOMAIN["k_t"]
    kt_lo, kt_hi = (float(v) for v in kt)
    if not lower <= kt_lo < kt_hi <= upper:
        raise ValueError(f"k_t must be a range A:B with {lower:g} <= A < B <= {upper:g} {unit}, "
                         f"got {kt_lo:g}:{kt_hi:g}")
    E_lo, E_hi = (float(v) for v in energy)
    floor = AP.energy_floor(kt_lo, params)
    if not (math.isfinite(E_lo) and math.isfinite(E_hi) and floor < E_lo < E_hi):
        raise ValueError(f"E0 must be a range A:B with E_floor(k_t = {kt_lo:g}) = {floor:.6g} J < A < B (the "
                         f"energy floor at the box's least k_t), got {E_lo:g}:{E_hi:g}")
    unknown = set(kinds) - set(KINDS)
    if unknown:
        raise ValueError(f"kinds must be among {', '.join(KINDS)}, got {', '.join(sorted(unknown))}")
    energies = np.linspace(E_lo, E_hi, seeds + 2)[1:-1] if seeds > 1 else [0.5 * (E_lo + E_hi)]
    found = _seeds(n, (kt_lo, kt_hi), energies, impact, params, kinds)
    out = SpecialCurves(seeds=[{"kind": k, "kt": math.exp(X[5]), "energy": math.exp(X[6])} for k, X, _ in found])
    traced = []  # (kind, curve rows, its augmented system)
    evaluate = _shooting(impact, n, params)
    for kind, X0, level in found:
        if any(k == kind and _passes(X0, level, rows, system) for k, rows, system in traced):
            continue  # on a curve already traced from another seed
        curve, rows, system = _traced(kind, evaluate, X0, level, (kt_lo, kt_hi), (E_lo, E_hi), impact, n, params)
        traced.append((kind, rows, system))
        if len(curve.points) > 1:
            out.append(curve)
        else:  # the corrector could not leave the seed
            out.unfollowed.append({"kind": kind, "kt": math.exp(X0[5]), "energy": math.exp(X0[6]),
                                   "reason": curve.ends[0]["reason"]})
    return out


def _on_boundary(system, Xa, Xb, u, level):
    """The curve's point where log E = u, between Xa and Xb (Xb = Xa: at Xa's own energy): Newton on the
    augmented system with that row appended, from the chord's crossing."""
    theta = (u - Xa[6]) / (Xb[6] - Xa[6]) if Xb[6] != Xa[6] else 0.0
    row = np.eye(7)[6]

    def evaluate(X):
        H, J = system(X, level)
        return np.r_[H, X[6] - u], np.vstack([J, row]), None

    sol = solve(evaluate, Xa + theta * (Xb - Xa), tol=CURVE_TOLERANCE, max_iter=20)
    return sol.x if sol.converged else None


def _traced(kind, evaluate, X0, level, kts, Es, impact, n, params):
    """One curve through the seed X0, both ways in E, until it leaves the box (the point where it does
    located on it)."""
    g = _defining(kind, evaluate, X0, impact, n, params)
    system = _augmented(evaluate, g)
    seed = _on_boundary(system, X0, X0, X0[6], level)  # the family located it to its own tolerance
    X0 = X0 if seed is None else seed
    box = Test("box", "leaves_box", lambda X, lev, t: min(X[5] - math.log(kts[0]), math.log(kts[1]) - X[5]),
               "the curve leaves the box in k_t", terminal=True)
    u_lo, u_hi = math.log(Es[0]), math.log(Es[1])
    halves = [trace(system, X0, lo=u_lo, hi=u_hi, direction=d, tests=[box], tol=CURVE_TOLERANCE, ds=0.05,
                    ds_max=0.2, level=level, max_level=MAX_LEVEL, feasible=lambda X: X[4] > 0,
                    show=lambda u: f"E = {math.exp(u):.6g} J")
              for d in (-1, +1)]
    curve = SpecialCurve(kind)
    at = lambda x: {"kt": math.exp(x[5]), "energy": math.exp(x[6])}  # noqa: E731
    rows, levels = [], []
    for k, half in enumerate(halves):
        X, lev = list(half.X), list(half.levels)
        end = next((sp for sp in half.specials if sp.kind in ("leaves_box", "branch_end")), None)
        if end is not None:
            curve.ends.append({"reason": end.reason} | at(end.X))
        elif len(X) > 1 and not u_lo <= X[-1][6] <= u_hi:  # stopped outside the range in E: its crossing
            u = u_lo if X[-1][6] < u_lo else u_hi
            edge = _on_boundary(system, X[-2], X[-1], u, lev[-1])
            X[-1:] = [edge] if edge is not None else []
            lev = lev[:len(X)]
            curve.ends.append({"reason": f"the curve leaves the box in E at {math.exp(u):g} J"} | at(X[-1])
                              if edge is not None else {"reason": "the curve leaves the box in E"} | at(X[-1]))
        else:
            curve.ends.append({"reason": half.end} | at(X[-1]))
        for sp in half.specials:
            if sp.kind == "fold":  # the curve turns back in E
                curve.codim2.append(({"kind": "cusp", "reason": "two folds of the k_t family meet and vanish"}
                                     if kind == "fold" else {"kind": "turn", "reason": "two special points of "
                                                             "the k_t family meet and vanish"}) | at(sp.X))
        rows.append((X[::-1], lev[::-1]) if k == 0 else (X[1:], lev[1:]))
    for x, lev in zip([*rows[0][0], *rows[1][0]], [*rows[0][1], *rows[1][1]]):
        kt, E = math.exp(x[5]), math.exp(x[6])
        H = system(x, lev)[0]
        curve.points.append({"kt": kt, "energy": E, "residual": float(np.max(np.abs(H[:-1]))),
                             "defining": float(H[-1]),
                             "member": refine(kt, n, impact, "energy", E, params, x[:5], level=lev)})
    curve.system, curve.X, curve.levels = system, np.array([*rows[0][0], *rows[1][0]]), [*rows[0][1], *rows[1][1]]
    return curve, curve.X, system
