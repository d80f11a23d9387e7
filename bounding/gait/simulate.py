"""Event-located simulation of the bounding gait model: the check that a shooting solution is a gait.

Each step is one order-12 extrapolated midpoint step; where a guard changes sign (in the direction of
its event) the event time is located by the Illinois method on the step length, and the reset applied.
Run free, it discovers the phase sequence (the cold and guessed starts); the caller compares it with
the segment list of a shooting solution.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bounding.gait.model import EVENTS, NQUAD
from bounding.gait.model import model as model_of
from bounding.locate import illinois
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
    status: str  # "apex", "t_max", "fell"
    grf: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))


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


def simulate(x0, gamma, kt, params: Parameters = PAPER, model="flexible", stance=(0, 0), feet=(0.0, 0.0),
             t_max=2.0, h=2e-3, stop_at_apex=True, min_time=1e-6):
    """Event-located simulation from x0 with touchdown angles gamma, until the next apex (or t_max).

    Each step is one order-12 extrapolated midpoint step; where a guard changes sign the event time is
    found by the Illinois method on the step length to 1e-13 s, and the reset applied (touchdown: the
    foot is pinned at hip_x + l sin(gamma_i); liftoff: the leg swings back to gamma_i).
    """
    mdl = model_of(model)
    p = params.vector(kt)
    gamma = np.asarray(gamma, float)
    for i, gi in enumerate(gamma):
        if not -math.pi / 2 < gi < math.pi / 2:
            raise ValueError(f"touchdown angle gamma{i + 1} must be in (-pi/2, pi/2), got {gi!r}")
    nx = mdl.nx
    X = np.concatenate([np.asarray(x0, float), feet, np.zeros(NQUAD)])
    st = np.array(stance, float)
    g, _, hips0 = (np.array(v).ravel() for v in mdl.guard(X, p, gamma)[:3])
    for i in range(2):
        hip_y = float(hips0[2 * i + 1])
        if st[i] == 0 and hip_y - params.l * math.cos(gamma[i]) < -1e-12:
            raise ValueError(f"the {'hind' if i == 0 else 'fore'} swing foot starts below the ground "
                             f"(hip height {hip_y:.4g} m < l cos(gamma) = {params.l * math.cos(gamma[i]):.4g} m)")
    ts, Xs, sts, events, phases, durations = [0.0], [X.copy()], [st.copy()], [], [tuple(st)], []
    touched = {i for i in range(2) if st[i] == 1}
    t, t_phase = 0.0, 0.0
    status = "t_max"
    while t < t_max:
        Xn = np.array(mdl.step(X, h, p, st)).ravel()
        gn = np.array(mdl.guard(Xn, p, gamma)[0]).ravel()
        # the section counts only once both legs have had their stance (Sec. IV-C)
        hits = _crossings(g, gn, st, stop_at_apex and touched == {0, 1}) if t + h - t_phase > min_time else []
        if hits:
            # earliest event in (0, h]; others at the same instant (within 1e-12 s) go with it
            located = sorted((_locate(mdl, X, p, st, gamma, e, h, g[e], gn[e]), e) for e in hits)
            s = located[0][0]
            together = [e for se, e in located if se - s <= 1e-9]
            X = np.array(mdl.step(X, s, p, st)).ravel()
            t += s
            ts.append(t)
            Xs.append(X.copy())
            sts.append(st.copy())
            durations.append(t - t_phase)
            t_phase = t
            if 4 in together:
                events.append((t, EVENTS[4]))
                status = "apex"
                break
            for e in together:
                events.append((t, EVENTS[e]))
                if e < 2:  # touchdown: pin the foot
                    X[nx + e] = float(np.array(mdl.guard(X, p, gamma)[1]).ravel()[e])
                    st[e] = 1.0
                    touched.add(e)
                else:
                    st[e - 2] = 0.0
            phases.append(tuple(st))
            g = np.array(mdl.guard(X, p, gamma)[0]).ravel()
            ts.append(t)
            Xs.append(X.copy())
            sts.append(st.copy())
            continue
        X, g, t = Xn, gn, t + h
        ts.append(t)
        Xs.append(X.copy())
        sts.append(st.copy())
        hips = np.array(mdl.guard(X, p, gamma)[2]).ravel()
        if X[1] <= 0 or hips[1] <= 0 or hips[3] <= 0:
            status = "fell"
            break
    if status != "apex":
        durations.append(t - t_phase)
    Xs, sts = np.array(Xs), np.array(sts)
    grf = np.array([np.array(mdl.grf(Xi, p, si)).ravel() for Xi, si in zip(Xs, sts)])
    return Simulation(np.array(ts), Xs, sts, events, phases, durations, status, grf)


def _locate(mdl, X, p, st, gamma, e, h, g0, g1):
    """Illinois regula falsi for the step length s in (0, h] at which guard e vanishes."""
    def guard(s):
        return float(np.array(mdl.guard(np.array(mdl.step(X, s, p, st)).ravel(), p, gamma)[0]).ravel()[e])

    return illinois(guard, 0.0, h, g0, g1, xtol=1e-14, ftol=1e-15, max_iter=100)
