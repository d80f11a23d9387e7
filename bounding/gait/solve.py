"""Periodic gaits (Sec. IV-C) by multi-segment shooting over the full cycle, confirmed by simulation.

Bounding (xdot or thetadot non-zero) is an isolated solution; hopping is a one-parameter family
(gamma1 = -sigma, gamma2 = sigma; `rank_report`) and gets the extra condition gamma1 = gamma2, which
picks the member with vertical legs, as in the paper. The rigid body's apex pitch is 0 under (31), so
its theta1(0) gets the row theta1(0) = 0.
"""
from __future__ import annotations

import math

import numpy as np

from bounding.gait.measure import confirm_and_measure
from bounding.gait.model import model as model_of
from bounding.gait.model import validate
from bounding.gait.result import Gait
from bounding.gait.segments import STEPS, full_cycle, full_shooting, half_cycle, half_shooting, segments_from_events
from bounding.gait.simulate import simulate
from bounding.gait.starts import NoStart, _free, feasible, newton_half, symmetric_start
from bounding.newton import solve
from bounding.parameters import PAPER, Parameters
from bounding.results import Status

TOLERANCE = 1e-9  # max |G| of the full-cycle shooting
REFERENCE_KT = 250.0  # N m/rad: where a cold solve that misses the paper's branch is continued from
MAX_REFINEMENTS = 2  # doublings of the steps per phase when a nearly converged shooting stalls
MAX_PITCH_JUMP = 0.08  # rad of theta1(0) between neighbours: more is another branch


class GaitNotFound(RuntimeError):
    """Raised by solve_gait(raise_on_failure=True); carries the Gait with its status and message."""

    def __init__(self, gait):
        super().__init__(gait.message)
        self.gait, self.residual, self.iterations = gait, gait.residual, gait.iterations


def well_posed(fn, hopping: bool, rigid: bool):
    """(w, cond, p) -> (G, G_w, extra) of the shooting system plus the rows that make it well posed:
    gamma1 = gamma2 (hopping) and theta1(0) = 0 (rigid body)."""
    def evaluate(w, cond, p):
        G, Gw, _, X = fn(w, cond, p)
        G, Gw = [np.array(G).ravel()], [np.array(Gw)]
        for on, row in ((hopping, {1: 1.0, 2: -1.0}), (rigid, {0: 1.0})):
            if on:
                r = np.zeros((1, len(w)))
                for i, v in row.items():
                    r[0, i] = v
                G.append(r @ w)
                Gw.append(r)
        return np.concatenate(G), np.vstack(Gw), X
    return evaluate


def extra_rows(gait) -> np.ndarray:
    """The well-posedness rows of `well_posed` as a matrix (they do not depend on the parameters)."""
    rows = []
    if gait.xdot == 0 and gait.thetadot == 0:
        rows.append(np.eye(len(gait.w))[1] - np.eye(len(gait.w))[2])
    if gait.model == "rigid":
        rows.append(np.eye(len(gait.w))[0])
    return np.array(rows).reshape(-1, len(gait.w))


def on_paper_branch(gait: Gait) -> bool:
    """Found, admissible, and (flexible body) the joint oscillating once a cycle, as Sec. IV-C assumes."""
    return gait.found and gait.admissible and (gait.model == "rigid" or gait.checks.get("joint_oscillations") == 1)


def solve_gait(kt, E0, xdot, thetadot, *, params: Parameters = PAPER, model="flexible", guess=None,
               steps=STEPS, raise_on_failure=True, progress=False) -> Gait:
    """The periodic gait at (k_t, E0, xdot_c(0), thetadot1(0)), converged to a periodicity residual <=
    TOLERANCE and confirmed by the event-located simulation.

    guess: a neighbouring Gait, or (theta1(0), gamma1, gamma2) whose simulation gives the phase sequence;
    by default `symmetric_start` (the paper's branch: the body joint oscillates once a cycle). A cold
    solve whose start does not give a gait of the paper's branch is continued in k_t from the cold gait at
    REFERENCE_KT (Fig. 6's k_t) instead, and says so in its message.
    """
    gait = _solve(kt, E0, xdot, thetadot, params=params, model=model, guess=guess, steps=steps, progress=progress)
    if guess is None and not on_paper_branch(gait) and kt != REFERENCE_KT:
        ref = _solve(REFERENCE_KT, E0, xdot, thetadot, params=params, model=model, progress=progress)
        if on_paper_branch(ref):
            cont = continue_to(float(kt), ref, depth=8)
            if cont.found:
                cont.message += f" (continued in k_t from the cold gait at k_t = {REFERENCE_KT:g})"
                gait = cont
            else:
                gait.message += f"; continuation from k_t = {REFERENCE_KT:g} failed too: {cont.message}"
    if raise_on_failure and not gait.found:
        raise GaitNotFound(gait)
    return gait


def _start(kt, E0, xdot, thetadot, params, model, guess, steps, cond, p, progress):
    """(segments, w) to shoot from, or a Gait that says why there is none."""
    hopping = xdot == 0 and thetadot == 0
    if isinstance(guess, Gait) and guess.segments:  # a neighbour: its own segment list, its half cycle first
        segments, w = tuple(guess.segments), np.array(guess.w, float)
        half = half_cycle(segments, w)
        if half is not None:  # square, three phases instead of five
            key, wh = half
            free = _free(model, angles=not hopping) + list(range(3, len(wh)))
            wh, res = newton_half(half_shooting(model, key, max(steps, guess.steps)), wh, cond, p, free)
            if res <= 1e-10:
                w = full_cycle(key, wh)[1]
        return segments, w
    if guess is not None:
        theta1, g1, g2 = guess
        x0 = np.array(model_of(model).apex(theta1, E0, xdot, thetadot, p)).ravel()
        try:
            sim = simulate(x0, [g1, g2], kt, params, model, t_max=3.0)
        except ValueError:  # the guess starts with a swing foot below the ground
            sim = None
        if sim is None or sim.status != "apex":
            return Gait.not_found(kt, E0, xdot, thetadot, model, params, "the initial guess does not return to an "
                                  f"apex ({sim.status if sim else 'its swing foot starts below the ground'}) at k_t = {kt}")
        return segments_from_events(sim.phases, sim.events), np.r_[theta1, g1, g2, sim.durations]
    try:
        segments, w = symmetric_start(kt, E0, xdot, thetadot, params, model, progress)
    except NoStart as exc:
        return Gait.not_found(kt, E0, xdot, thetadot, model, params, str(exc))
    return segments, np.array(w, float)


def _solve(kt, E0, xdot, thetadot, *, params, model, guess=None, steps=STEPS, progress=False) -> Gait:
    """One shooting solve from a start (module doc); never raises on a failed solve."""
    kt, E0, xdot, thetadot = validate(kt, E0, xdot, thetadot, params, model)
    p, cond = params.vector(kt), np.array([E0, xdot, thetadot])
    if isinstance(guess, Gait):
        steps = max(steps, guess.steps)
    start = _start(kt, E0, xdot, thetadot, params, model, guess, steps, cond, p, progress)
    if isinstance(start, Gait):
        return start
    segments, w = start
    for level in range(MAX_REFINEMENTS + 1):  # the steps per phase double while the flow's error stalls Newton
        newton, _, poincare = full_shooting(model, segments, steps)
        system = well_posed(newton, xdot == 0 and thetadot == 0, model == "rigid")
        sol = solve(lambda v: system(v, cond, p), w, tol=TOLERANCE, max_iter=60, feasible=feasible, damped=True,
                    stall=False)
        if sol.converged or sol.residual > 1e-5 or level == MAX_REFINEMENTS:
            break
        steps *= 2
    gait = Gait(kt, E0, xdot, thetadot, model, params, sol.x, tuple(segments), sol.residual, sol.iterations,
                sol.converged, steps=steps)
    if not gait.converged:
        gait.message = f"gait at k_t = {kt} did not converge: residual {sol.residual:.3e} > {TOLERANCE:g} after " \
                       f"{sol.iterations} iterations"
        gait.w = None
        return gait
    confirm_and_measure(gait, poincare)
    return gait


def continue_to(kt, last: Gait, depth=4) -> Gait:
    """From a found gait to k_t, halving the step in log k_t (up to `depth` times) where a warm start fails;
    a solve whose theta1(0) jumps by more than MAX_PITCH_JUMP has left the branch (OFF_BRANCH)."""
    gait = _solve(kt, last.E0, last.xdot, last.thetadot, params=last.params, model=last.model, guess=last)
    if gait.found and abs(gait.w[0] - last.w[0]) > MAX_PITCH_JUMP:
        gait.message = f"the warm start jumped to another branch (theta1(0) {last.w[0]:.3f} -> {gait.w[0]:.3f})"
        gait.status = Status.OFF_BRANCH
    if gait.found or depth == 0:
        return gait
    half = continue_to(math.sqrt(kt * last.kt), last, depth - 1)
    if not half.found:
        return gait
    return continue_to(kt, half, depth - 1)
