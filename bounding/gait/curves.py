"""Codimension-one curves of the bounding gait model (Sec. IV-C; the rigid body of Sec. IV-B too) over
(k_t, E0) at fixed xdot_c(0) and thetadot1(0) / xdot_c(0), over (k_t, xdot_c(0)) at fixed E0 and that
ratio, or over (k_t, k_leg) at fixed E0, xdot_c(0) and thetadot1(0) (a design plane: spine and legs): where
its k_t branches fold, end (a phase's duration through zero), graze (a touchdown or liftoff
whose crossing rate falls to zero) or have a Floquet multiplier at +1 or -1, each continued in the second
parameter (bounding.numerics.curves) from the special points of gait families at a few of its values.

X = [w, log k_t, u] with u = log E0, xdot_c(0) or log k_leg; the system is the gait's full-cycle shooting with
its well-posedness rows (as along a branch), its u column by central differences of the shooting's residual.
The defining functions: the bordered fold function; the duration w[3 + k]; the crossing rate T_j of the
event (segments.transversality); for Floquet crossings q(+1) and q(-1) of the apex return map's
characteristic polynomial p(l) = (l - 1) q(l) (the trivial 1 of energy divided out: q(+1) = p'(1),
q(-1) = -p(-1) / 2; smooth where multipliers meet, as at +1 with the trivial one)."""
from __future__ import annotations

import math

import numpy as np

from bounding.gait.branch import MAX_LEVEL, as_guess
from bounding.gait.family import gait_family
from bounding.gait.model import EVENTS, validate
from bounding.gait.segments import coarse_poincare, full_shooting, kt_direction, located_poincare, transversal_events
from bounding.gait.shooting import bordered, extra_rows, shoot
from bounding.numerics.buffered import buffered
from bounding.numerics.curves import REUSE, Plane, Seed, SpecialCurves, augmented, bordered_fold, trace_seeds
from bounding.numerics.pool import parallel_map
from bounding.numerics.sensitivity import return_map_jacobian
from bounding.parameters import DOMAIN, PAPER, Parameters

KINDS = ("fold", "branch_end", "grazing", "floquet_+1", "floquet_-1")
AXES = ("E0", "xdot", "k_leg")


def _kind(test: str) -> str | None:
    if test == "fold" or test in ("floquet_+1", "floquet_-1"):
        return test
    if test.startswith("duration_"):
        return "branch_end"
    if test.startswith("transversality_"):
        return "grazing"
    return None


class Axis:
    """The plane's second parameter u as the gait sees it: conditions(u) = [E0, xdot_c(0), thetadot1(0)] and
    p(X), the model's parameter vector at X = [w, log k_t, u] (k_leg = exp(u) on the design plane)."""

    def __init__(self, gait, axis, ratio=0.0):
        self.gait, self.axis, self.ratio = gait, axis, ratio

    def conditions(self, u):
        g = self.gait
        if self.axis == "E0":
            return np.array([math.exp(u), g.xdot, g.thetadot])
        if self.axis == "xdot":
            return np.array([g.E0, u, self.ratio * u])
        return np.array([g.E0, g.xdot, g.thetadot])

    def params(self, u) -> Parameters:
        return self.gait.params.replace(k_leg=math.exp(u)) if self.axis == "k_leg" else self.gait.params

    def p(self, X):
        return self.gait.dynamics.vector(self.params(X[-1]), math.exp(X[-2]), domain=False)


def _shooting(gait, axis: Axis):
    """(X, level) -> ([G; rows w], [[G_w, G_log kt, G_u]; [rows, 0, 0]]) at X = [w, log k_t, u]."""
    rows, e_kt = extra_rows(gait), kt_direction(gait.dynamics)

    def evaluate(X, level):
        w, kt, u = X[:-2], math.exp(X[-2]), X[-1]
        newton, _, residual = full_shooting(gait.model, tuple(gait.segments), gait.steps * 2**level, gait.asymmetric)
        G, Gw, Gkt, _ = buffered(newton)(w, axis.conditions(u), axis.p(X), e_kt)
        h, e = 1e-6 * max(1.0, abs(u)), np.eye(X.size)[-1]  # G_u: central differences of the shooting's residual
        side = [np.ravel(buffered(residual)(w, axis.conditions(Y[-1]), axis.p(Y))[0]) for Y in (X + h * e, X - h * e)]
        H, J = bordered(G, Gw, Gkt * kt, rows, w)
        return H, np.column_stack([J, np.r_[(side[0] - side[1]) / (2 * h), np.zeros(len(rows))]])
    return evaluate


def _defining(seed, evaluate, axis: Axis):
    """g(X, level) of the seed's kind and test (module doc)."""
    gait = seed.context
    if seed.kind == "fold":
        return bordered_fold(evaluate, seed.X, seed.level)
    if seed.kind == "branch_end":
        k = int(seed.test.split("_")[1]) - 1
        return lambda X, level: float(X[3 + k])
    if seed.kind == "grazing":
        names = [f"transversality_{k + 1}_{EVENTS[e]}" for k, e in transversal_events(gait.segments)]
        if seed.test not in names:
            raise ValueError(f"the gait at k_t = {gait.kt:.6g} has no event {seed.test} in its phase sequence")
        j = names.index(seed.test)

        def rate(X, level):
            residual = full_shooting(gait.model, tuple(gait.segments), gait.steps * 2**level, gait.asymmetric)[2]
            return float(np.ravel(buffered(residual)(X[:-2], axis.conditions(X[-1]), axis.p(X))[1])[j])
        return rate
    return floquet_test(gait, seed.kind, axis, located_poincare)


def floquet_test(gait, kind, axis: Axis, poincare_of):
    """q(X, level) of a Floquet curve (module doc), the apex map's Jacobian from poincare_of(model, segments,
    steps, asymmetric): located_poincare (multipliers to about 1e-12) for the residual, or _coarse_poincare's
    for the differenced row."""
    K, sign = len(gait.segments), 1.0 if kind == "floquet_+1" else -1.0

    def q(X, level):
        w = X[:-2]
        poincare = poincare_of(gait.model, tuple(gait.segments), gait.steps * 2**level, gait.asymmetric)
        p = axis.p(X)
        x0 = np.array(gait.dynamics.apex_of(w, K, axis.conditions(X[-1]), p)).ravel()
        c = np.poly(return_map_jacobian(*buffered(poincare)(x0, w[1:3], w[3:3 + K], p))).real
        return float(np.polyval(np.polyder(c), 1.0)) if sign > 0 else float(-np.polyval(c, -1.0) / 2)
    return q


def _coarse_poincare(model, segments, steps, asymmetric):
    """The Poincare pieces at segments.COARSE_STEPS a phase for a Floquet curve's differenced row at any of its
    steps: the row's error slows the corrector only (case 2's low-k_t -1 curve at 32 steps: 45 -> 57 corrector
    iterations at 127 instead of 218 ms, 10.5 -> 8.0 s)."""
    return coarse_poincare(model, segments, asymmetric)


def _member(gait, axis: Axis):
    def member(X, level):
        E0, xdot, thetadot = (float(v) for v in axis.conditions(X[-1]))
        guess = as_guess(gait, X[:-2], level)
        return shoot(math.exp(X[-2]), E0, xdot, thetadot, params=axis.params(X[-1]), model=gait.model, guess=guess)
    return member


def gait_curves(*, kt, over="E0", span, E0=None, xdot=None, thetadot=None, thetadot_ratio=None,
                kinds=KINDS, seeds=3, params: Parameters = PAPER, model="flexible") -> SpecialCurves:
    """The curves of special points of the gait model's k_t branches over kt = (lo, hi) N m/rad and the
    second parameter `over` ("E0": span in J, at fixed xdot and thetadot (or thetadot_ratio * xdot);
    "xdot": span in m/s, at fixed E0 and thetadot1(0) = thetadot_ratio * xdot; "k_leg": span in N/m, at fixed
    E0, xdot and thetadot), seeded from gait families at `seeds` values evenly across the span (module doc)."""
    if over not in AXES:
        raise ValueError(f"over must be kt,E0, kt,xdot or kt,k_leg, got kt,{over}")
    if over == "k_leg" and not params.k_leg1 == params.k_leg2 == params.k_leg:
        raise ValueError("over kt,k_leg takes one leg stiffness for both legs: k_leg1 and k_leg2 equal to k_leg")
    lower, upper, unit = DOMAIN["k_t"]
    kt_lo, kt_hi = (float(v) for v in kt)
    if not (lower <= kt_lo < kt_hi <= upper):
        raise ValueError(f"k_t must be a range A:B with {lower:g} <= A < B <= {upper:g} {unit}, got {kt_lo:g}:{kt_hi:g}")
    lo, hi = (float(v) for v in span)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi and (over == "xdot" or lo > 0)):
        raise ValueError(f"{over} must be a range A:B with {'' if over == 'xdot' else '0 < '}A < B, got {lo:g}:{hi:g}")
    unknown = set(kinds) - set(KINDS)
    if unknown:
        raise ValueError(f"kinds must be among {', '.join(KINDS)}, got {', '.join(sorted(unknown))}")
    if over in ("E0", "k_leg"):
        if thetadot is None:
            thetadot = (thetadot_ratio or 0.0) * xdot
        ratio = thetadot / xdot if xdot else 0.0
    else:
        ratio = float(thetadot_ratio or 0.0)
    values = np.linspace(lo, hi, seeds + 2)[1:-1] if seeds > 1 else [0.5 * (lo + hi)]
    found, families, rows = [], [], []
    logged = over in ("E0", "k_leg")  # u = log of the value
    for v in values:
        E0_v, xdot_v, thetadot_v = {"E0": (v, xdot, thetadot), "xdot": (E0, v, ratio * v),
                                    "k_leg": (E0, xdot, thetadot)}[over]
        at = params.replace(k_leg=float(v)) if over == "k_leg" else params
        validate(kt_lo, E0_v, xdot_v, thetadot_v, at, model)
        rows.append((E0_v, xdot_v, thetadot_v, kt_lo, kt_hi, at, model,
                     bool({"floquet_+1", "floquet_-1"} & set(kinds))))
    for v, fam in zip(values, parallel_map(_seed_family, rows)):  # side by side over the cores
        families.append((float(v), fam))
        ends = [X[-1] for test, X, _, _ in fam.located if _kind(test) in ("grazing", "branch_end")]
        for test, X, level, gait in fam.located:
            kind = _kind(test)
            if kind == "fold" and any(abs(X[-1] - e) < 1e-6 for e in ends):
                continue  # the fold a grazing or an end makes of the curve (branch.grazing_tests): that one's curve
            if kind in kinds:
                u = math.log(v) if logged else float(v)
                found.append(Seed(kind, np.r_[X, u], level, test, gait))
    plane = Plane(over, (kt_lo, kt_hi), (lo, hi), unit={"E0": "J", "xdot": "m/s", "k_leg": "N/m"}[over],
                  to_u=math.log if logged else float, from_u=math.exp if logged else float,
                  feasible=lambda X: bool(np.all(np.abs(X[1:3]) < math.pi / 2)), max_level=MAX_LEVEL,
                  confirmed=("fold", "floquet_+1", "floquet_-1"))
    out = trace_seeds(found, lambda seed: curve_problem(seed, over, ratio), plane)
    out.families = families
    return out


def _seed_family(row):
    """The k_t family a plane's seeds come from, at one value of its second parameter (gait_curves)."""
    E0, xdot, thetadot, kt_lo, kt_hi, params, model, floquet = row
    return gait_family(E0, xdot, thetadot, kt_min=kt_lo, kt_max=kt_hi, points=8, params=params, model=model,
                       floquet_crossings=floquet)


def curve_problem(seed: Seed, over: str, ratio: float = 0.0):
    """(the augmented system (X, level) -> ([G; g], J), member(X, level) -> the gait there) of the seed's
    curve on the plane (k_t, `over`), X = [w, log k_t, u] (module doc)."""
    axis = Axis(seed.context, over, ratio)
    evaluate = _shooting(seed.context, axis)
    floquet = seed.kind.startswith("floquet")  # a Floquet matrix an unknown: the dear row
    coarse = floquet_test(seed.context, seed.kind, axis, _coarse_poincare) if floquet else None
    return (augmented(evaluate, _defining(seed, evaluate, axis), REUSE if floquet else 0.0, coarse),
            _member(seed.context, axis))
