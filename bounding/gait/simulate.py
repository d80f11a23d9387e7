"""Event-located simulation of the bounding gait model: the check that a shooting solution is a gait.

It runs bounding.numerics.hybrid.simulate (the one event-located simulation of both models) with the gait's
events: each step one order-12 extrapolated midpoint step, each event located by Illinois (bounding.numerics.locate) on
the step length and its reset applied. Run free, it discovers the phase sequence (the cold and guessed
starts); the caller compares its segments with those of a shooting solution.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bounding.numerics.buffered import buffered
from bounding.gait.model import EVENTS, NQUAD, RATES
from bounding.gait.model import model as model_of
from bounding.numerics.hybrid import simulate as run
from bounding.parameters import PAPER, Parameters


@dataclass
class Simulation:
    """A hybrid trajectory: samples, the phases passed and the events that ended them."""

    t: np.ndarray
    X: np.ndarray  # rows: augmented states
    stance: np.ndarray  # rows: the stance flags in force at each sample
    events: list  # (time, event name)
    phases: list  # stance flags of each phase, in order
    durations: list
    status: str  # "apex", "t_max", "fell", "bottom"
    grf: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    segments: tuple = ()  # the Segments passed (mode and the events that ended it)


def _crossings(g_old, g_new, stance, flight_apex):
    """Events whose guard changed sign in the right direction over a step."""
    hits = []
    for i in range(2):
        if stance[i] == 0 and g_old[i] > 0 >= g_new[i]:
            hits.append(i)  # touchdown i: hip height falls to l cos(gamma_i)
        if stance[i] == 1 and g_old[2 + i] < 0 <= g_new[2 + i]:
            hits.append(2 + i)  # liftoff i: length returns to l
    if flight_apex and stance[0] == 0 and stance[1] == 0 and g_old[4] > 0 >= g_new[4]:
        hits.append(4)
    return hits


class _Events:
    """The gait model's events for bounding.numerics.hybrid.simulate: touchdowns of swinging legs, liftoffs of loaded
    legs, the apex (terminal) once both legs have had their stance; a touchdown pins its foot."""

    def __init__(self, mdl, p, gamma, stance, stop_at_apex, stop_at_bottom=False, strides=1):
        self.mdl, self.p, self.gamma = mdl, p, gamma
        self.start, self.stop_at_apex = {i for i in range(2) if stance[i] == 1}, stop_at_apex
        self.stop_at_bottom, self.strides = stop_at_bottom, strides

    def advance(self, mode, X, h):
        return buffered(self.mdl.advance)(X, h, self.p, mode, self.gamma)

    def guards(self, X):  # the five guards, then the hip heights for the stop rule
        return buffered(self.mdl.event_values)(X, self.p, self.gamma)[0]

    def crossed(self, mode, g_old, g_new, events):
        apexes = [k for k, (_, e) in enumerate(events) if e == 4]
        since = events[apexes[-1] + 1:] if apexes else events  # this stride's events
        touched = (set() if apexes else self.start) | {e for _, e in since if e < 2}
        return _crossings(g_old, g_new, mode, self.stop_at_apex and touched == {0, 1})  # after both stances (IV-C)

    def turned(self, mode, g_old, g_new, events):
        """(guard, its rate's index) of the touchdown and liftoff guards that stayed on their side over a step while
        their rate turned inside it: a swing hip at its lowest, a stance leg at its longest, where the guard may
        have crossed and crossed back (a near-grazing liftoff) unseen at the step's ends."""
        out = []
        for i in range(2):
            td, lo = RATES[i], RATES[2 + i]
            if mode[i] == 0 and g_old[i] > 0 and g_new[i] > 0 and g_old[td] < 0 < g_new[td]:
                out.append((i, td))
            if mode[i] == 1 and g_old[2 + i] < 0 and g_new[2 + i] < 0 and g_old[lo] > 0 > g_new[lo]:
                out.append((2 + i, lo))
        return out

    def jump(self, mode, X, together):
        st, X = list(mode), X.copy()
        feet = buffered(self.mdl.guard)(X, self.p, self.gamma)[1]
        for e in together:
            if e < 2:  # touchdown: pin the foot at hip_x + l sin(gamma_i)
                X[self.mdl.nx + e] = feet[e]
                st[e] = 1.0
            elif e < 4:  # liftoff: the leg swings back to gamma_i
                st[e - 2] = 0.0
            # the apex between two strides changes nothing
        return tuple(st), X

    def terminal(self, together):  # the apex that ends the last stride (run counts the events before this one)
        self.apexes = getattr(self, "apexes", 0) + (4 in together)
        return 4 in together and self.apexes >= self.strides

    def stop(self, mode, X, g):
        if X[1] <= 0 or g[5] <= 0 or g[6] <= 0:
            return "fell"
        if self.stop_at_bottom and any(mode) and X[self.mdl.nq + 1] >= 0:
            return "bottom"  # the COM has turned upwards in a stance: the lowest point is behind this step
        return None


def simulate(x0, gamma, kt, params: Parameters = PAPER, model="flexible", stance=(0, 0), feet=(0.0, 0.0),
             t_max=2.0, h=2e-3, stop_at_apex=True, min_time=1e-6, stop_at_bottom=False, asymmetric=None, strides=1):
    """Event-located simulation (bounding.numerics.hybrid.simulate) from x0 with touchdown angles gamma, until the
    apex after `strides` strides (or t_max, or a fall; stop_at_bottom: the step after the COM turns upwards in a
    stance).
    asymmetric: in the fore/hind asymmetric model (default: where the parameters are asymmetric)."""
    mdl = model_of(model, (not params.symmetric) if asymmetric is None else asymmetric)
    p, legs = mdl.vector(params, kt), mdl.leg_lengths(params)
    gamma = np.asarray(gamma, float)
    for i, gi in enumerate(gamma):
        if not -math.pi / 2 < gi < math.pi / 2:
            raise ValueError(f"touchdown angle gamma{i + 1} must be in (-pi/2, pi/2), got {gi!r}")
    X = np.concatenate([np.asarray(x0, float), feet, np.zeros(NQUAD)])
    hips0 = np.array(mdl.guard(X, p, gamma)[2]).ravel()
    for i in range(2):
        hip_y = float(hips0[2 * i + 1])
        if stance[i] == 0 and hip_y - legs[i] * math.cos(gamma[i]) < -1e-12:
            raise ValueError(f"the {'hind' if i == 0 else 'fore'} swing foot starts below the ground "
                             f"(hip height {hip_y:.4g} m < l cos(gamma) = {legs[i] * math.cos(gamma[i]):.4g} m)")
    traj = run(_Events(mdl, p, gamma, stance, stop_at_apex, stop_at_bottom, strides), X, tuple(float(v) for v in stance), t_max=t_max, h=h,
               min_time=min_time)
    status = "apex" if traj.status == "terminal" else traj.status
    phases = [seg.mode for seg in traj.segments] + ([traj.modes[-1]] if status != "apex" else [])
    Xs, sts = np.array(traj.X), np.array(traj.modes, float)
    grf = np.array(mdl.grf.map(len(Xs))(Xs.T, np.tile(p[:, None], (1, len(Xs))), sts.T)).T  # one mapped call
    return Simulation(np.array(traj.t), Xs, sts, [(t, EVENTS[e]) for t, e in traj.events], phases, traj.durations,
                      status, grf, tuple(traj.segments))
