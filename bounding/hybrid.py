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

from bounding.budget import check
from bounding.locate import bracketed_root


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
    (bounding.locate) on the step length (to 1e-14 s), events within 1e-9 s of the first go with it, and
    model.jump applies the reset and picks the next mode. The model (numeric, not CasADi expressions) provides:

        advance(mode, X, h) -> (X after a step h, all guard values there)
        advance_many(mode, X, h) -> (rows X, rows guards) after each of several steps h (optional: the
            steps in one call; a step's result is advance's)
        guards(X) -> all guard values
        crossed(mode, g_old, g_new, events) -> guard indices that crossed in their direction
        jump(mode, X, guards) -> (mode, X)     terminal(guards) -> bool     stop(mode, X, g) -> reason | None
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
        hits = model.crossed(mode, g, gn, traj.events) if t + h - t_seg > min_time else []
        if hits:
            located = sorted((_locate(model, mode, X, h, e, g[e], gn[e]), e) for e in hits)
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
        X, g, t = Xn, gn, t + h
        traj.t.append(t), traj.X.append(X.copy()), traj.modes.append(mode)
        reason = model.stop(mode, X, g)
        if reason:
            traj.status = reason
            break
    if traj.status != "terminal":
        traj.durations.append(t - t_seg)
    return traj


def _locate(model, mode, X, h, e, g0, g1):
    """The step length s in (0, h] at which guard e vanishes (bounding.locate)."""
    return bracketed_root(lambda s: float(model.advance(mode, X, s)[1][e]), 0.0, h, g0, g1,
                    xtol=1e-14, ftol=1e-15, max_iter=100)


def reproduces(traj: Trajectory, segments, period: float, tol: float = 1e-8) -> list:
    """Violations of a shooting solution that the simulation from its start does not reproduce."""
    out = []
    if [(s.mode, s.guards) for s in traj.segments] != [(s.mode, s.guards) for s in segments]:
        out.append("event_sequence_not_reproduced")
    if traj.status != "terminal" or not abs(traj.t[-1] - period) <= tol:
        out.append("period_not_reproduced")
    return out
