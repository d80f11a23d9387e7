"""A hybrid periodic orbit is data: a list of segments, each a mode (its vector field), the guards
that end it and the reset applied at its end (after COCO's `hspo`).

`compose` runs a segment list as one CasADi expression: each segment's flow over its duration (the
durations are unknowns: the flow integrates the scaled field over s in [0, 1]), the guards that end it
appended to the residuals, then its reset. The models say what a mode, a guard and a reset are:

    model.flow(mode, X, tau, p, steps) -> X(tau)
    model.guards(X, p, u)              -> every guard value at X (u: the model's control inputs)
    model.reset(segment, X, g, p, u)   -> X after the segment's end events

The flexible body orbit is one segment (flight, guard r = 0, reset = an impact map); a gait is its
phase sequence. Changing a phase sequence means editing one list.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Hashable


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
