"""A hybrid periodic orbit is data: a list of segments, each a mode (its vector field), the guards
that end it and the reset applied at its end (after COCO's `hspo`).

`compose` runs a segment list as one CasADi expression: each segment's flow over its duration (the
durations are unknowns: the flow integrates the scaled field over s in [0, 1]), the guards that end it
appended to the residuals, then its reset. The models say what a mode, a guard and a reset are:

    model.flow(mode, X, tau, p, steps) -> X(tau)
    model.guards(X, p, u)              -> every guard value at X (u: the model's control inputs)
    model.reset(segment, X, g, p, u)   -> X after the segment's end events

The flexible body orbit is one segment (flight, guard r = 0, reset = an impact map); a gait is its
phase sequence. Changing a phase sequence means editing one list. `simulate` is the one event-located
simulation of both models, and `reproduces` compares it with a shooting solution's segment list.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Hashable

import numpy as np

from bounding.numerics.budget import check
from bounding.numerics.locate import bracketed_root


@dataclass(frozen=True)
class Segment:
    """One mode of a hybrid orbit, the guards (indices into the model's guard vector) whose zero ends
    it, and the reset applied there (named by the model; None: the state passes on unchanged)."""

    mode: Hashable
    guards: tuple
    reset: Hashable = None


def compose(model, segments, x0, durations, p, u, steps, residuals: list, before_reset: list | None = None):
    """The state after every segment from x0 (segment k lasting durations[k], `steps` steps each); the
    guards that end each segment are appended to residuals, and (if given) the states just before each
    reset to before_reset."""
    X = x0
    for k, seg in enumerate(segments):
        X = model.flow(seg.mode, X, durations[k], p, steps)
        g = model.guards(X, p, u)
        residuals.extend(g[i] for i in seg.guards)
        if before_reset is not None:
            before_reset.append(X)
        X = model.reset(seg, X, g, p, u)
    return X


@dataclass
class Trajectory:
    """An event-located simulation: samples (time, state, mode), the events that ended each segment
    (time, guard indices), the segments passed and their durations, and why it stopped."""

    t: list
    X: list
    modes: list
    events: list  # (time, guard index)
    segments: list  # Segment(mode, guards that ended it) of every completed segment
    durations: list
    status: str  # "terminal" (a terminal event), "t_max", or the model's own stop reason


def simulate(model, x0, mode, *, t_max: float, h: float, min_time: float = 1e-6) -> Trajectory:
    """The one event-located simulation of a hybrid model, from x0 in `mode` until a terminal event,
    t_max or the model's stop rule. Each step is model.advance(mode, X, h) (or comes from advance_many,
    several in one call); where a guard crosses in its direction the event time is located by Illinois
    (bounding.numerics.locate) on the step length (to 1e-14 s), events within 1e-9 s of the first go with it, and
    model.jump applies the reset and picks the next mode. The model (numeric, not CasADi expressions) provides:

        advance(mode, X, h) -> (X after a step h, all guard values there)
        advance_many(mode, X, h) -> (rows X, rows guards) after each of several steps h (optional: the
            steps in one call; a step's result is advance's)
        guards(X) -> all guard values
        crossed(mode, g_old, g_new, events) -> guard indices that crossed in their direction
        jump(mode, X, guards) -> (mode, X)     terminal(guards) -> bool     stop(mode, X, g) -> reason | None
        turned(mode, g_old, g_new, events) -> [(guard, index of its rate)] (optional): guards on their side at
            both ends of a step whose rate turned inside it; each is checked at that turning point, so that a
            guard that crossed and crossed back within the step is not missed
    """
    X, t, t_seg = np.array(x0, float), 0.0, 0.0
    g = np.asarray(model.guards(X), float)
    traj = Trajectory([0.0], [X.copy()], [mode], [], [], [], "t_max")
    ahead = []  # steps computed ahead (advance_many) from the current state, in this mode
    while t < t_max:
        check()
        if not ahead:
            ahead = list(zip(*model.advance_many(mode, X, h))) if hasattr(model, "advance_many") else \
                [model.advance(mode, X, h)]
            ahead.reverse()
        Xn, gn = ahead.pop()
        dt = h
        hits = model.crossed(mode, g, gn, traj.events) if t + h - t_seg > min_time else []
        if not hits and hasattr(model, "turned") and t + h - t_seg > min_time:
            hidden = _hidden(model, mode, X, h, g, gn, traj.events)  # crossed and crossed back inside the step
            if hidden is not None:
                dt, (Xn, gn), ahead = hidden[0], hidden[1], []
                hits = model.crossed(mode, g, gn, traj.events)
        if hits:
            located = sorted((_locate(model, mode, X, dt, e, g[e], gn[e]), e) for e in hits)
            s = located[0][0]
            together = tuple(sorted(e for se, e in located if se - s <= 1e-9))
            X, t = model.advance(mode, X, s)[0], t + s
            traj.t.append(t), traj.X.append(X.copy()), traj.modes.append(mode)
            traj.events += [(t, e) for e in together]
            traj.segments.append(Segment(mode, together))
            traj.durations.append(t - t_seg)
            t_seg = t
            if model.terminal(together):
                traj.status = "terminal"
                break
            mode, X = model.jump(mode, X, together)
            g, ahead = np.asarray(model.guards(X), float), []
            traj.t.append(t), traj.X.append(X.copy()), traj.modes.append(mode)
            continue
        X, g, t = Xn, gn, t + dt
        traj.t.append(t), traj.X.append(X.copy()), traj.modes.append(mode)
        reason = model.stop(mode, X, g)
        if reason:
            traj.status = reason
            break
    if traj.status != "terminal":
        traj.durations.append(t - t_seg)
    return traj


def _hidden(model, mode, X, h, g0, g1, events):
    """(s, advance(mode, X, s)) at the earliest turning point s in (0, h) of a guard's rate (model.turned) where
    that guard has crossed; None where none has. A guard that crosses and crosses back within one step shows
    the same sign at both ends of it (a liftoff with the leg's length rate near zero)."""
    best = None
    for e, r in model.turned(mode, g0, g1, events):
        s = bracketed_root(lambda s: float(model.advance(mode, X, s)[1][r]), 0.0, h, g0[r], g1[r], xtol=1e-14,
                           ftol=0.0, max_iter=100)
        out = model.advance(mode, X, s)
        if e in model.crossed(mode, g0, out[1], events) and (best is None or s < best[0]):
            best = (s, out)
    return best


def _locate(model, mode, X, h, e, g0, g1):
    """The step length s in (0, h] at which guard e vanishes (bounding.numerics.locate)."""
    return bracketed_root(lambda s: float(model.advance(mode, X, s)[1][e]), 0.0, h, g0, g1,
                    xtol=1e-14, ftol=1e-15, max_iter=100)


SIMULTANEOUS = 1e-9  # s: events this close in time are one event, in whichever order they are met


def event_groups(segments, durations, tol: float = SIMULTANEOUS) -> list:
    """The events that end a segment list, in time order, as sets: the guards of consecutive segment ends
    whose times lie within tol of the group's first are one set (two touchdowns tol apart are one event,
    in either order; a segment shorter than tol is no phase)."""
    groups, t, first = [], 0.0, None
    for seg, tau in zip(segments, durations):
        t += float(tau)
        if groups and t - first <= tol:
            groups[-1] |= set(seg.guards)
        else:
            groups.append(set(seg.guards))
            first = t
    return groups


def same_events(segments_a, durations_a, segments_b, durations_b, tol: float = SIMULTANEOUS) -> bool:
    """Do two segment lists pass the same events in the same order, events within tol of each other counted
    as one (event_groups), from the same first mode?"""
    if not segments_a or not segments_b or segments_a[0].mode != segments_b[0].mode:
        return not segments_a and not segments_b
    return event_groups(segments_a, durations_a, tol) == event_groups(segments_b, durations_b, tol)


def reproduces(traj: Trajectory, segments, durations, tol: float = 1e-8) -> list:
    """Violations of a shooting solution (its segment list and their durations) that the simulation from its
    start does not reproduce: the same events (those within SIMULTANEOUS of each other as one, same_events)
    and the period."""
    out = []
    if not same_events(traj.segments, traj.durations, segments, durations):
        out.append("event_sequence_not_reproduced")
    if traj.status != "terminal" or not abs(traj.t[-1] - float(np.sum(durations))) <= tol:
        out.append("period_not_reproduced")
    return out
