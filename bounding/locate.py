"""One root and extremum locator: bracketed scalar root finding (Brent's method), and extrema as
roots of the derivative. Used for event times, thresholds, peaks, margins and special points."""
from __future__ import annotations

import math

from scipy.optimize import brentq


class _Stop(Exception):
    def __init__(self, x):
        self.x = x


def bracketed_root(f, a, b, fa, fb, xtol=1e-14, ftol=0.0, max_iter=200) -> float:
    """A root of f in the bracket [a, b] (fa, fb known, of opposite signs) by Brent's method
    (scipy.optimize.brentq: inverse quadratic interpolation safeguarded by bisection, so it converges on
    test functions with a kink too). Stops where the bracket is shorter than xtol or |f| <= ftol; at a
    non-finite value of f it stops there (the caller sees it)."""
    if fa == 0 or fb == 0:
        return float(a if fa == 0 else b)

    def g(x):
        if x == a:
            return fa
        if x == b:
            return fb
        v = f(x)
        if abs(v) <= ftol or not math.isfinite(v):
            raise _Stop(x)
        return v

    try:
        return float(brentq(g, a, b, xtol=xtol, maxiter=max_iter, disp=False))
    except _Stop as stop:
        return float(stop.x)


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
