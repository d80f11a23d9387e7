"""`solve_gait`: the periodic gait at (k_t, E0, xdot_c(0), thetadot1(0)), cold or from a neighbour.

Bounding (xdot or thetadot non-zero) is an isolated solution; hopping is a one-parameter family
(gamma1 = -sigma, gamma2 = sigma; `rank_report`) and gets the extra condition gamma1 = gamma2, which
picks the member with vertical legs, as in the paper (bounding.gait.shooting). A cold solve whose start
does not land on the paper's branch is continued along k_t (bounding.gait.branch) from the cold gait at
REFERENCE_KT instead.
"""
from __future__ import annotations

import numpy as np

from bounding.gait.asymmetry import continued_to_asymmetric
from bounding.gait.branch import member_at, trace_branch
from bounding.gait.model import model as model_of
from bounding.gait.result import Gait
from bounding.gait.segments import STEPS
from bounding.gait.shooting import shoot
from bounding.parameters import PAPER, Parameters
from bounding.results import Status

REFERENCE_KT = 250.0  # N m/rad: where a cold solve that misses the paper's branch is continued from


class GaitNotFound(RuntimeError):
    """Raised by solve_gait(raise_on_failure=True); carries the Gait with its status and message."""

    def __init__(self, gait):
        super().__init__(gait.message)
        self.gait, self.residual, self.iterations = gait, gait.residual, gait.iterations


def on_paper_branch(gait: Gait) -> bool:
    """Found, admissible, and (flexible body) the joint oscillating once a cycle, as Sec. IV-C assumes."""
    return gait.found and gait.admissible and (gait.model == "rigid" or gait.checks.get("joint_oscillations") == 1)


def solve_gait(kt, E0, xdot, thetadot, *, params: Parameters = PAPER, model="flexible", guess=None,
               steps=STEPS, raise_on_failure=True, progress=False, give_up=None) -> Gait:
    """The periodic gait at (k_t, E0, xdot_c(0), thetadot1(0)), converged to a periodicity residual <=
    TOLERANCE and confirmed by the event-located simulation.

    guess: a neighbouring Gait, or (theta1(0), gamma1, gamma2) whose simulation gives the phase sequence;
    by default `symmetric_start` (the paper's branch: the body joint oscillates once a cycle). A cold
    solve whose start does not give a gait of the paper's branch is continued in k_t from the cold gait at
    REFERENCE_KT (Fig. 6's k_t) instead, and says so in its message. Fore/hind asymmetric parameters
    (Parameters.symmetric False): the gait at the pairs' means (from the guess, where one is given) continued
    to them (bounding.gait.asymmetry), unless the guess is a gait of the asymmetric model; a guess of the asymmetric
    model at other parameters (k_t among them) and the same (E0, xdot, thetadot) is continued to these along
    the homotopy in p. give_up = (k, level): the shooting stops where after k iterations its residual is still
    above level (bounding.numerics.newton; a warm start that will not converge, said sooner).
    """
    if isinstance(guess, Gait) and guess.asymmetric and guess.found and (guess.E0, guess.xdot, guess.thetadot) == \
            (E0, xdot, thetadot) and not np.array_equal(guess.p, model_of(model, True).vector(params, kt)):
        gait = continued_to_asymmetric(guess, params, kt)  # an asymmetric neighbour at other parameters
        if raise_on_failure and not gait.found:
            raise GaitNotFound(gait)
        return gait
    if not params.symmetric and not (isinstance(guess, Gait) and guess.asymmetric):
        sym = solve_gait(kt, E0, xdot, thetadot, params=params.mean(), model=model, guess=guess,  # the user's start
                         raise_on_failure=False, progress=progress)  # (or a symmetric neighbour) at the means
        gait = continued_to_asymmetric(sym, params)
        if raise_on_failure and not gait.found:
            raise GaitNotFound(gait)
        return gait
    gait = shoot(kt, E0, xdot, thetadot, params=params, model=model, guess=guess, steps=steps, progress=progress,
                 give_up=give_up)
    if guess is None and not on_paper_branch(gait) and kt != REFERENCE_KT:
        ref = shoot(REFERENCE_KT, E0, xdot, thetadot, params=params, model=model, progress=progress)
        if on_paper_branch(ref):
            cont = member_at(float(kt), trace_branch(ref, kt, kt), ref)
            if cont.found:
                cont.message += f" (continued in k_t from the cold gait at k_t = {REFERENCE_KT:g})"
                gait = cont
            else:
                gait.message += f"; continuation from k_t = {REFERENCE_KT:g} failed too: {cont.message}"
    if guess is None and gait.found and gait.admissible and not on_paper_branch(gait):  # not the paper's
        gait.status = Status.OFF_BRANCH
        gait.message = (f"the cold start found a gait whose body joint oscillates "
                        f"{gait.checks.get('joint_oscillations')} times a cycle, not the paper's branch; "
                        + gait.message)
    if raise_on_failure and not gait.found:
        raise GaitNotFound(gait)
    return gait


