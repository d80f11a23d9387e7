"""One branch of gaits continued in k_t (bounding.numerics.continuation): pseudo-arclength in X = [w, log k_t]
from a found gait, members solved at given k_t from the traced curve, and the special points located
on it: folds, and the branch's ends (a segment's duration through zero, or a touchdown or liftoff that
only grazes its guard: beyond either the phase sequence is no gait). A located end closes the curve."""
from __future__ import annotations

import math

import numpy as np

from bounding.numerics.buffered import buffered
from bounding.numerics.continuation import Test, point_at, trace
from bounding.gait.model import EVENTS
from bounding.gait.result import Gait
from bounding.gait.segments import durations, full_shooting, kt_direction, swap, transversal_events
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
        G, Gw, Gkt, _ = buffered(newton)(X[:-1], cond, gait.dynamics.vector(gait.params, kt, domain=False), e_kt)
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


def crossing_rates(gait) -> np.ndarray:
    """The crossing rates of a gait's touchdowns and liftoffs (segments.transversality, in the order of
    transversal_events, as grazing_tests): positive where each event crosses its guard as it must."""
    residual = full_shooting(gait.model, tuple(gait.segments), gait.steps, gait.asymmetric)[2]
    return np.ravel(buffered(residual)(gait.w, np.array([gait.E0, gait.xdot, gait.thetadot]), gait.p)[1])


def grazing_tests(gait, p_of=None):
    """The crossing rate of every touchdown and liftoff (segments.transversality: positive where the event
    crosses its guard as it must), as terminal test functions on the curve: where one falls to zero the
    event only grazes its guard, and beyond it the shooting's unknowns are no gait of this sequence (the
    leg would have lifted off, or the foot touched down, earlier than the sequence says). p_of(u): the
    parameter vector at the curve's parameter u = X[-1] (default: the gait's at k_t = exp(u))."""
    cond = np.array([gait.E0, gait.xdot, gait.thetadot])
    p_of = p_of or (lambda u: gait.dynamics.vector(gait.params, math.exp(u), domain=False))
    last = {}  # the rates at the last point asked: every test of a point from one evaluation

    def rate(X, level, t, j):
        key = (X.tobytes(), level)
        if key not in last:
            residual = full_shooting(gait.model, tuple(gait.segments), gait.steps * 2**level, gait.asymmetric)[2]
            last.clear()
            last[key] = buffered(residual)(X[:-1], cond, p_of(X[-1]))[1]
        return float(last[key][j])

    return [Test(f"transversality_{k + 1}_{EVENTS[e]}", "grazing", (lambda X, level, t, j=j: rate(X, level, t, j)),
                 GRAZES[e] + ": the phase sequence is no gait beyond", terminal=True, same_as=("fold",))
            for j, (k, e) in enumerate(transversal_events(gait.segments))]  # a grazing folds the curve: one point


MAX_SEQUENCE_CHANGES = 4  # phase-sequence changes followed along one direction of a branch


def angles_in_range(X) -> bool:
    """Are the touchdown angles of the unknowns X (w[1:3] first) inside (-pi/2, pi/2), where a leg can land?"""
    return bool(np.all(np.abs(X[1:3]) < math.pi / 2))


def _traced(gait: Gait, X0, lo, hi, direction):
    """One direction of the branch of gait's phase sequence from X0 = [w, log k_t]; a located end closes the
    curve (the grid points before it are answered from the curve). The curve knows its gait (`gait`)."""
    c = trace(_system(gait), X0, lo=lo - 1e-9, hi=hi + 1e-9, direction=direction, tol=TOLERANCE, ds_max=0.3,
              tests=duration_tests(gait) + grazing_tests(gait), feasible=angles_in_range, max_level=MAX_LEVEL)
    ends = [sp for sp in c.specials if sp.kind in ("branch_end", "grazing") and sp.after == len(c.X) - 1]
    if ends:
        c.X, c.levels = np.vstack([c.X, ends[-1].X]), c.levels + [ends[-1].level]
    c.gait, c.direction = gait, direction
    return c


def _next_sequence(c):
    """(gait, X0) of the neighbouring phase sequence where curve c ended with phases of zero duration between
    events of different legs (two touchdowns or two liftoffs that swap order: segments.swap); None elsewhere."""
    ends = [sp for sp in c.specials if sp.kind == "branch_end" and sp.test.startswith("duration_")
            and sp.after == len(c.X) - 2]  # the step that ended the trace: R-symmetry ends two phases at once
    if not ends:
        return None
    end = ends[0]
    if any(np.max(np.abs(sp.X - end.X)) > 1e-6 for sp in ends):
        return None  # phases ending at different points of the step: no one neighbouring sequence
    segments, w = tuple(c.gait.segments), end.X[:-1]
    for k in sorted({int(t.split("_")[1]) - 1 for sp in ends for t in sp.test.split(", ")}):
        swapped = swap(segments, w, k)
        if swapped is None:
            return None
        segments, w = swapped
    g = c.gait
    gait = Gait(math.exp(end.X[-1]), g.E0, g.xdot, g.thetadot, g.model, g.params, w, segments, 0.0, 0, True,
                steps=g.steps * 2**end.level, asymmetric=g.asymmetric)
    return gait, np.r_[w, end.X[-1]], end


def trace_branch(centre: Gait, kt_lo: float, kt_hi: float) -> list:
    """The branch through a found gait, traced down to kt_lo and up to kt_hi: [curve down, curve up], then
    the curves of each neighbouring phase sequence where one ended in a sequence change: where phases
    between events of different legs shrink to nothing and the branch goes on with those events swapped
    (a sequence_change, with both sequences); its end is kept a branch_end where the swapped sequence does
    not go on (its first traced point has a negative duration, or it does not leave the end)."""
    X0 = np.r_[centre.w, math.log(centre.kt)]
    lo, hi = math.log(min(kt_lo, centre.kt)), math.log(max(kt_hi, centre.kt))
    curves = [_traced(centre, X0, lo, hi, d) for d in (-1, +1)]
    for d, c in zip((-1, +1), list(curves)):
        for _ in range(MAX_SEQUENCE_CHANGES):
            nxt = _next_sequence(c)
            if nxt is None:
                break
            gait, X1, end = nxt
            new = _traced(gait, X1, lo, hi, d)
            if len(new.X) < 2 or np.any(durations(new.X[1, :-1], gait.segments) < 0) or \
                    abs(new.X[-1, -1] - X1[-1]) < 1e-9:
                break  # the neighbouring sequence does not go on: the end stays an end
            for sp in (sp for sp in c.specials if sp.kind == "branch_end" and sp.after == end.after):
                sp.kind = "sequence_change"
                sp.reason = (sp.reason.split(":")[0] + ": the events on either side swap order and the branch goes "
                             "on with the phase sequence " + " -> ".join(EVENTS[e] for s in gait.segments
                                                                          for e in s.guards))
                sp.beyond = [EVENTS[e] for s in gait.segments for e in s.guards]
            curves.append(new)
            c = new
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
    """The gait at kt from the traced curves (interpolated, then solved and confirmed, in the phase sequence of
    the curve that holds kt); not found beyond them."""
    u = math.log(kt)
    for c in curves:
        found = on_curve(c, u)
        if found is not None:
            g = c.gait  # the curve's own phase sequence (trace_branch)
            return shoot(kt, g.E0, g.xdot, g.thetadot, params=g.params, model=g.model, guess=as_guess(g, *found))
    way = -1 if u < math.log(centre.kt) else +1
    c = [c for c in curves if c.direction == way][-1]  # the last piece traced that way
    ends = [sp for sp in c.specials if sp.kind in ("branch_end", "grazing")]
    where = ends[-1].X[-1] if ends else c.X[-1, -1]  # the located end, else the last point traced
    return Gait.not_found(kt, centre.E0, centre.xdot, centre.thetadot, centre.model, centre.params,
                          f"not on the branch continued from k_t = {centre.kt:g}: it ends at k_t = "
                          f"{math.exp(where):.6g} ({c.end})", status=Status.NO_START)


def special_point(sp, centre, curve=None) -> dict:
    """A special point as a dict: kind, kt, reason, test and the family member there (the point on the
    curve: theta1(0), touchdown angles, durations, period); for an end (grazing, branch_end, sequence_change)
    on a traced curve, the event-located simulation from the last traced point before it (`inside`: at a
    grazing itself the simulation cannot tell a graze from a miss) and, where phases vanish, from the point
    itself (`at`: their events come within SIMULTANEOUS of each other); a sequence_change has both
    `sequences`."""
    w = sp.X[:-1]
    member = {"kt": math.exp(sp.X[-1]), "theta1_0": float(w[0]), "touchdown_angles": [float(w[1]), float(w[2])],
              "durations": [float(v) for v in durations(w, centre.segments)],
              "period": float(np.sum(durations(w, centre.segments))),
              "phase_sequence": [EVENTS[e] for g in centre.ends for e in g]}
    out = {"kind": sp.kind, "kt": math.exp(sp.X[-1]), "reason": sp.reason, "test": sp.test, "member": member}
    if sp.kind == "sequence_change":
        out["sequences"] = [member["phase_sequence"], sp.beyond]
    if sp.kind in ("grazing", "branch_end", "sequence_change") and curve is not None and sp.after is not None:
        out["inside"] = simulated(curve.X[sp.after], centre)
    if sp.kind in ("branch_end", "sequence_change") and sp.test.startswith("duration_"):
        out["at"] = simulated(sp.X, centre)  # the vanished phases: events within SIMULTANEOUS of each other
    return out


def simulated(X, centre) -> dict:
    """The event-located simulation (1 ms steps) from the shooting's unknowns at the curve point X = [w, log k_t]:
    does it pass the shooting's events (those within SIMULTANEOUS of each other as one) and return to the apex
    after the shooting's period?"""
    from bounding.gait.simulate import simulate
    from bounding.numerics.hybrid import event_groups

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
