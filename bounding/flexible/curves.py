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
central differences; the tracing, seeding and codimension-two points are bounding.numerics.curves'. Seeds
are the special points located along one-parameter families at a few energies.
"""
from __future__ import annotations

import math

import numpy as np

from bounding.flexible import approx as AP
from bounding.flexible.family import family
from bounding.flexible.orbit import MAX_LEVEL, flight_margin, refine, return_map_jacobian_from
from bounding.flexible.shooting import functions
from bounding.numerics.curves import (CURVE_TOLERANCE, SAME_CURVE, Plane, Seed, SpecialCurve, SpecialCurves,
                                      augmented,
                                      bordered_fold, trace_seeds)
from bounding.parameters import DOMAIN, PAPER, Parameters, require_n

__all__ = ["KINDS", "CURVE_TOLERANCE", "SAME_CURVE", "SpecialCurve", "SpecialCurves", "special_curves"]

KINDS = ("fold", "floquet_+1", "floquet_-1", "grazing")


def _shooting(impact, n, params):
    """(X, level) -> (G, [G_z, G_log kt, G_log E]) of the energy anchor at X = [z, log k_t, log E]."""
    def evaluate(X, level):
        kt, E = math.exp(X[5]), math.exp(X[6])
        G, Gz, Gkt = functions(impact, "energy", n, level).continuation(X[:5], params.vector(kt, domain=False), E)
        G_logE = np.zeros_like(G)
        G_logE[-1] = -(G[-1] + 1.0)  # the anchor row (E(q0) - E) / E, times E
        return G, np.column_stack([Gz, Gkt * kt, G_logE])
    return evaluate


def _defining(kind, evaluate, X0, level, impact, n, params):
    """g(X, level) of a kind, set up at the seed X0 (the fold's bordering)."""
    if kind == "fold":
        return bordered_fold(evaluate, X0, 0)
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


def _seeds(n, kts, energies, impact, params, kinds):
    """The Seed of every special point of the k_t families at the given energies."""
    out = []
    for E in energies:
        fam = family(n, energy=float(E), kt_min=kts[0], kt_max=kts[1], points=8, impact=impact, params=params)
        for sp in fam.special_points:
            kind = sp["test"].split(",")[0].strip()
            if kind in kinds and sp["member"].found:
                m = sp["member"]
                out.append(Seed(kind, np.r_[m.z, math.log(m.kt), math.log(E)], m.level, kind))
    return out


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
    evaluate = _shooting(impact, n, params)
    plane = Plane("energy", (kt_lo, kt_hi), (E_lo, E_hi), unit="J", label="E", feasible=lambda X: X[4] > 0,
                  max_level=MAX_LEVEL)

    def problem(seed):
        g = _defining(seed.kind, evaluate, seed.X, seed.level, impact, n, params)
        return augmented(evaluate, g), lambda x, lev: refine(math.exp(x[5]), n, impact, "energy", math.exp(x[6]),
                                                             params, x[:5], level=lev)
    return trace_seeds(found, problem, plane)
