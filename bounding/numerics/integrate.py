"""Fixed-step, high-order flow maps built as CasADi SX expressions (AD-ready, no adaptive control).

Gragg-Bulirsch-Stoer: each macro step runs the explicit midpoint rule with 2, 4, ..., 12 substeps
and extrapolates in h^2 (Aitken-Neville), an explicit method of order 12. Over a flight the flexible
body model turns through at most 2 n pi of its oscillation, so a step count proportional to n keeps
the error uniform in k_t. The durations are unknowns: the right-hand side is scaled by tau and
integrated over s in [0, 1].
"""
from __future__ import annotations

from bounding.numerics.budget import check

LEVELS = (2, 4, 6, 8, 10, 12)


def gbs_step(rhs, x, h, levels=LEVELS):
    """One extrapolated midpoint step of size h for x' = rhs(x). rhs(x) is evaluated once for every level's
    first substep (37 evaluations a step instead of 42 with LEVELS; the same numbers to the bit)."""
    table = []
    f0 = rhs(x)
    for j, nj in enumerate(levels):
        hj = h / nj
        z0, z1 = x, x + hj * f0
        for _ in range(nj - 1):
            z0, z1 = z1, z0 + 2 * hj * rhs(z1)
        row = [z1]
        for k in range(1, j + 1):
            row.append(row[k - 1] + (row[k - 1] - table[j - 1][k - 1]) / ((nj / levels[j - k]) ** 2 - 1))
        table.append(row)
    return table[-1][-1]


def flow(rhs, x0, tau, steps):
    """x(tau) from x(0) = x0 under x' = rhs(x), as an SX expression. Building it unrolled takes up to a
    second: it keeps the time budget at every step (bounding.numerics.budget)."""
    h = 1.0 / steps
    scaled = lambda x: tau * rhs(x)  # noqa: E731
    x = x0
    for _ in range(steps):
        check()
        x = gbs_step(scaled, x, h)
    return x
