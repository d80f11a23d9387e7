"""One branch of gaits continued in k_t (bounding.continuation): pseudo-arclength in X = [w, log k_t]
from a found gait, members solved at given k_t from the traced curve, and the special points located
on it: folds, and the branch's ends (a segment's duration through zero, or a touchdown or liftoff that
only grazes its guard: beyond either the phase sequence is no gait). A located end closes the curve."""
from __future__ import annotations

import math

import numpy as np

from bounding.buffered import buffered
from bounding.continuation import Test, point_at, trace
from bounding.gait.model import EVENTS
from bounding.gait.result import Gait
from bounding.gait.segments import durations, full_shooting, kt_direction, transversal_events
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


GRAZES = {0: "the hind hip's descent at its touchdown stops: the hind foot only grazes the ground",
          1: "the fore hip's descent at its touchdown stops: the fore foot only grazes the ground",
          2: "the hind leg's length rate at its liftoff falls to zero: the leg only grazes its natural length",
          3: "the fore leg's length rate at its liftoff falls to zero: the leg only grazes its natural length"}


def grazing_tests(gait):
    """The crossing rate of every touchdown and liftoff (segments.transversality: positive where the event
    crosses its guard as it must), as terminal test functions on the curve: where one falls to zero the
    event only grazes its guard, and beyond it the shooting's unknowns are no gait of this sequence (the
    leg would have lifted off, or the foot touched down, earlier than the sequence says)."""
    cond = np.array([gait.E0, gait.xdot, gait.thetadot])
    last = {}  # the rates at the last point asked: every test of a point from one evaluation

    def rate(X, level, t, j):
        key = (X.tobytes(), level)
        if key not in last:
            residual = full_shooting(gait.model, tuple(gait.segments), gait.steps * 2**level, gait.asymmetric)[2]
            last.clear()
            last[key] = buffered(residual)(X[:-1], cond, gait.dynamics.vector(gait.params, math.exp(X[-1])))[1]
        return float(last[key][j])

    return [Test(f"transversality_{k + 1}_{EVENTS[e]}", "grazing", (lambda X, level, t, j=j: rate(X, level, t, j)),
                 GRAZES[e] + ": the phase sequence is no gait beyond", terminal=True, same_as=("fold",))
            for j, (k, e) in enumerate(transversal_events(gait.segments))]  # a grazing folds the curve: one point


def trace_branch(centre: Gait, kt_lo: float, kt_hi: float) -> list:
    """The branch through a found gait, traced down to kt_lo and up to kt_hi: [curve down, curve up]."""
    X0 = np.r_[centre.w, math.log(centre.kt)]
    angles_in_range = lambda X: bool(np.all(np.abs(X[1:3]) < math.pi / 2))  # noqa: E731
    lo, hi = math.log(min(kt_lo, centre.kt)), math.log(max(kt_hi, centre.kt))
    curves = [trace(_system(centre), X0, lo=lo - 1e-9, hi=hi + 1e-9, direction=d, tol=TOLERANCE, ds_max=0.3,
                    tests=duration_tests(centre) + grazing_tests(centre), feasible=angles_in_range,
                    max_level=MAX_LEVEL) for d in (-1, +1)]
    for c in curves:  # a located end closes the curve: the grid points before it are answered from the curve
        ends = [sp for sp in c.specials if sp.kind in ("branch_end", "grazing") and sp.after == len(c.X) - 1]
        if ends:
            c.X, c.levels = np.vstack([c.X, ends[-1].X]), c.levels + [ends[-1].level]
    return curves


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
    ends = [sp for sp in c.specials if sp.kind in ("branch_end", "grazing")]
    where = ends[-1].X[-1] if ends else c.X[-1, -1]  # the located end, else the last point traced
    return Gait.not_found(kt, centre.E0, centre.xdot, centre.thetadot, centre.model, centre.params,
                          f"not on the branch continued from k_t = {centre.kt:g}: it ends at k_t = "
                          f"{math.exp(where):.6g} ({c.end})", status=Status.NO_START)


def special_point(sp, centre, curve=None) -> dict:
    """A special point as a dict: kind, kt, reason, test and the family member there (the point on the
    curve: theta1(0), touchdown angles, durations, period); for an end (grazing, branch_end) on a traced
    curve, the event-located simulation from the last traced point before it (`simulated`: at the end itself
    the simulation cannot tell a grazing from a miss)."""
    w = sp.X[:-1]
    member = {"kt": math.exp(sp.X[-1]), "theta1_0": float(w[0]), "touchdown_angles": [float(w[1]), float(w[2])],
              "durations": [float(v) for v in durations(w, centre.segments)],
              "period": float(np.sum(durations(w, centre.segments))),
              "phase_sequence": [EVENTS[e] for g in centre.ends for e in g]}
    out = {"kind": sp.kind, "kt": math.exp(sp.X[-1]), "reason": sp.reason, "test": sp.test, "member": member}
    if sp.kind in ("grazing", "branch_end") and curve is not None and sp.after is not None:
        out["inside"] = simulated(curve.X[sp.after], centre)
    return out


def simulated(X, centre) -> dict:
    """The event-located simulation (1 ms steps) from the shooting's unknowns at the curve point X = [w, log k_t]:
    does it pass the shooting's events (those within SIMULTANEOUS of each other as one) and return to the apex
    after the shooting's period?"""
    from bounding.gait.simulate import simulate
    from bounding.hybrid import event_groups

    w, kt = X[:-1], math.exp(X[-1])
    cond = [centre.E0, centre.xdot, centre.thetadot]
    mdl = centre.dynamics
    p = mdl.vector(centre.params, kt)
    x0 = np.array(mdl.apex_of(w, len(centre.segments), cond, p)).ravel()
    tau = durations(w, centre.segments)
    try:
        sim = simulate(x0, w[1:3], kt, centre.params, centre.model, t_max=3 * float(np.sum(tau)) + 0.1, h=1e-3,
                       asymmetric=centre.asymmetric)
    except ValueError as exc:
        return {"kt": kt, "same_events": False, "period_match": None, "status": str(exc)}
    same = sim.status == "apex" and event_groups(sim.segments, sim.durations) == event_groups(centre.segments, tau)
    return {"kt": kt, "same_events": bool(same), "status": sim.status,
            "period_match": float(abs(sim.t[-1] - np.sum(tau))) if sim.status == "apex" else None}
