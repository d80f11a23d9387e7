"""Bracketed scalar root finding, shared by the closed-form analysis and the event location."""
from __future__ import annotations

import numpy as np


def illinois(f, a, b, fa, fb, xtol=1e-14, ftol=0.0, max_iter=200) -> float:
    """A root of f in the bracket [a, b] (fa, fb of opposite signs) by the Illinois regula falsi:
    it keeps the bracket and converges superlinearly."""
    c = b
    for _ in range(max_iter):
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
