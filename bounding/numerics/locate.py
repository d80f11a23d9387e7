"""One root and extremum locator: bracketed scalar root finding (Illinois; Brent where it stalls), and
extrema as roots of the derivative. Used for event times, thresholds, peaks, margins and special points."""
from __future__ import annotations

import math

ILLINOIS_STEPS = 16


class _Stop(Exception):
    def __init__(self, x):
        self.x = x


def bracketed_root(f, a, b, fa, fb, xtol=1e-14, ftol=0.0, max_iter=200) -> float:
    """A root of f in the bracket [a, b] (fa, fb known, of opposite signs). The Illinois regula falsi
    (superlinear on smooth functions: 5-10 evaluations, no imports); where ILLINOIS_STEPS have not met
    the tolerance (a function with a kink, such as the unit-circle Floquet test at a collision of
    multipliers, where Illinois crawls) it hands its bracket to Brent's method (scipy.optimize.brentq,
    imported only then: 0.3 s). Stops where the bracket is shorter than xtol or |f| <= ftol, or at a
    non-finite value of f; returns a point where f was evaluated."""
    if fa == 0 or fb == 0:
        return float(a if fa == 0 else b)
    x, wa, wb, kept = b, fa, fb, 0  # wa, wb: Illinois weights; kept: the end that stays put
    for k in range(max_iter):
        if k == ILLINOIS_STEPS:
            return _brent(f, a, b, fa, fb, xtol, ftol, max_iter - k)
        x = (a * wb - b * wa) / (wb - wa)
        fx = f(x)
        if abs(fx) <= ftol or not math.isfinite(fx):
            break
        if (fx > 0) == (fb > 0):  # x replaces b; a stays put
            b, fb, wb = x, fx, fx
            kept = kept + 1 if kept > 0 else 1
            wa = wa * 0.5 if kept > 1 else fa
        else:
            a, fa, wa = x, fx, fx
            kept = kept - 1 if kept < 0 else -1
            wb = wb * 0.5 if kept < -1 else fb
        if abs(b - a) < xtol:
            break
    return float(x)


def _brent(f, a, b, fa, fb, xtol, ftol, max_iter):
    from scipy.optimize import brentq

    evaluated = set()

    def g(x):
        if x == a or x == b:
            return fa if x == a else fb
        v = f(x)
        evaluated.add(x)
        if abs(v) <= ftol or not math.isfinite(v):
            raise _Stop(x)
        return v

    try:
        x = float(brentq(g, a, b, xtol=xtol, maxiter=max(max_iter, 1), disp=False))
    except _Stop as stop:
        return float(stop.x)
    if x not in evaluated:  # brentq may answer with an end of its bracket: the caller sees f there too
        f(x)
    return x


def stationary_point(derivative, a, b, xtol=1e-14):
    """The extremum of a smooth function on [a, b] as the root of its derivative there; None if the
    derivative does not change sign over the bracket (the extremum is at an end)."""
    da, db = derivative(a), derivative(b)
    if not (math.isfinite(da) and math.isfinite(db)) or da * db > 0:
        return None
    if da == 0:
        return float(a)
    if db == 0:
        return float(b)
    return bracketed_root(derivative, a, b, da, db, xtol=xtol)
