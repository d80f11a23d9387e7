"""One branch of gaits continued in k_t (bounding.continuation): pseudo-arclength in X = [w, log k_t]
from a found gait, members solved at given k_t from the traced curve, and the special points located
on it: folds, and the branch's ends (a segment's duration through zero: beyond it the phase sequence no
longer exists)."""
from __future__ import annotations

import math

import numpy as np

from bounding.buffered import buffered
from bounding.continuation import Test, point_at, trace
from bounding.gait.model import EVENTS
from bounding.gait.result import Gait
from bounding.gait.segments import durations, full_shooting, kt_direction
from bounding.gait.shooting import TOLERANCE, bordered, extra_rows, shoot
from bounding.results import Status

MAX_LEVEL = 1  # steps per phase double at most once along a branch


def _system(gait):
    """(X, level) -> (G, [G_w, G_log kt]) of the gait's shooting with its well-posedness rows."""
    cond = np.array([gait.E0, gait.xdot, gait.thetadot])
    rows, e_kt = extra_rows(gait), kt_direction(gait.dynamics)

    def system(X, level):
        kt = math.exp(X[-1])
        newton = full_shooting(gait.model, tuple(gait.segments), gait.steps * 2**level, gait.asymmetric)[0]
        G, Gw, Gkt, _ = buffered(newton)(X[:-1], cond, gait.dynamics.vector(gait.params, kt), e_kt)
        return bordered(G, Gw, Gkt * kt, rows, X[:-1])
    return system


def duration_tests(gait):
    """Durations through zero, as terminal test functions on the curve: the branch's ends."""
    names = [" and ".join(EVENTS[e] for e in seg.guards) or "mid stance" for seg in gait.segments]
    return [Test(f"duration_{k + 1}", "branch_end", (lambda X, level, t, k=k: float(X[3 + k])),
                 f"the phase before {names[k]} shrinks to nothing: the phase sequence no longer exists beyond",
                 terminal=True) for k in range(len(gait.segments))]


def trace_branch(centre: Gait, kt_lo: float, kt_hi: float) -> list:
    """The branch through a found gait, traced down to kt_lo and up to kt_hi: [curve down, curve up]."""
    X0 = np.r_[centre.w, math.log(centre.kt)]
    angles_in_range = lambda X: bool(np.all(np.abs(X[1:3]) < math.pi / 2))  # noqa: E731
    lo, hi = math.log(min(kt_lo, centre.kt)), math.log(max(kt_hi, centre.kt))
    return [trace(_system(centre), X0, lo=lo - 1e-9, hi=hi + 1e-9, direction=d, tests=duration_tests(centre), tol=TOLERANCE,
                  ds_max=0.3, feasible=angles_in_range, max_level=MAX_LEVEL) for d in (-1, +1)]


def as_guess(centre, w, level, params=None):
    """A start for the shooting: centre's gait with the unknowns w (steps doubled `level` times), at params
    (default centre's)."""
    return Gait(centre.kt, centre.E0, centre.xdot, centre.thetadot, centre.model, params or centre.params,
                np.array(w, float), centre.segments, 0.0, 0, True, steps=centre.steps * 2**level,
                asymmetric=centre.asymmetric)


def on_curve(curve, u):
    """(w, step level) interpolated on a traced curve where its parameter X[-1] equals u (the first chord
    that holds u); None where the curve does not reach u."""
    us = curve.X[:, -1]
    for i in range(len(us)):
        j = min(i + 1, len(us) - 1)
        a, b = us[i], us[j]
        if min(a, b) - 1e-12 <= u <= max(a, b) + 1e-12:
            return (point_at(curve.X, i, u) if j > i else curve.X[i, :-1].copy()), max(curve.levels[i], curve.levels[j])
    return None


def member_at(kt, curves, centre):
    """The gait at kt from the traced curves (interpolated, then solved and confirmed); not found beyond them."""
    u = math.log(kt)
    for c in curves:
        found = on_curve(c, u)
        if found is not None:
            return shoot(kt, centre.E0, centre.xdot, centre.thetadot, params=centre.params, model=centre.model,
                         guess=as_guess(centre, *found))
    c = curves[0] if u < math.log(centre.kt) else curves[1]
    ends = [sp for sp in c.specials if sp.kind == "branch_end"]
    where = ends[-1].X[-1] if ends else c.X[-1, -1]  # the located end, else the last point traced
    return Gait.not_found(kt, centre.E0, centre.xdot, centre.thetadot, centre.model, centre.params,
                          f"not on the branch continued from k_t = {centre.kt:g}: it ends at k_t = "
                          f"{math.exp(where):.6g} ({c.end})", status=Status.NO_START)


def special_point(sp, centre) -> dict:
    """A special point as a dict: kind, kt, reason, test and the family member there (the point on the
    curve: theta1(0), touchdown angles, durations, period)."""
    w = sp.X[:-1]
    member = {"kt": math.exp(sp.X[-1]), "theta1_0": float(w[0]), "touchdown_angles": [float(w[1]), float(w[2])],
              "durations": [float(v) for v in durations(w, centre.segments)],
              "period": float(np.sum(durations(w, centre.segments))),
              "phase_sequence": [EVENTS[e] for g in centre.ends for e in g]}
    return {"kind": sp.kind, "kt": math.exp(sp.X[-1]), "reason": sp.reason, "test": sp.test, "member": member}
