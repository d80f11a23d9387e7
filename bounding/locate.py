"""One root and extremum locator: bracketed scalar root finding (the Illinois method), and extrema as
roots of the derivative. Used for event times, thresholds, peaks, margins and special points."""
from __future__ import annotations

import math

import numpy as np


def illinois(f, a, b, fa, fb, xtol=1e-14, ftol=0.0, max_iter=200) -> float:
    """A root of f in the bracket [a, b] (fa, fb of opposite signs) by the Illinois regula falsi:
    it keeps the bracket and converges superlinearly."""
    c = b
    for _ in range(max_iter):
        if fb == fa:
            break
        c = b - fb * (b - a) / (fb - fa)
        fc = f(c)
        if abs(fc) <= ftol or abs(b - a) < xtol:
            break
        if np.sign(fc) == np.sign(fb):
            fa *= 0.5
        else:
            a, fa = b, fb
        b, fb = c, fc
    return float(c)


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
    return illinois(derivative, a, b, da, db, xtol=xtol)
