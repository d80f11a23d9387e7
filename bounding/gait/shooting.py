"""One shooting solve of a periodic gait (Sec. IV-C): multi-segment shooting over the full cycle from a
start, confirmed by the event-located simulation and measured.

Bounding (xdot or thetadot non-zero) is an isolated solution; hopping is a one-parameter family
(gamma1 = -sigma, gamma2 = sigma; `rank_report`) and gets the extra condition gamma1 = gamma2, which
picks the member with vertical legs, as in the paper. The rigid body's apex pitch is 0 under (31), so
its theta1(0) gets the row theta1(0) = 0.
"""
from __future__ import annotations

import numpy as np

from bounding.numerics.buffered import buffered
from bounding.gait.measure import confirm_and_measure
from bounding.gait.model import model as model_of
from bounding.gait.model import validate
from bounding.gait.result import Gait
from bounding.gait.segments import STEPS, full_cycle, full_shooting, half_cycle, half_shooting, kt_direction
from bounding.gait.simulate import simulate
from bounding.gait.starts import NoStart, _free, feasible, newton_half, symmetric_start
from bounding.numerics.newton import solve

TOLERANCE = 1e-9  # max |G| of the full-cycle shooting
MAX_REFINEMENTS = 2  # doublings of the steps per phase when a nearly converged shooting stalls


def posedness_rows(n: int, hopping: bool, rigid: bool, asymmetric: bool = False) -> np.ndarray:
    """The linear rows that make the shooting well posed, on w of length n: gamma1 = gamma2 (hopping) and
    theta1(0) = 0 (the symmetric rigid body, whose pitch (31) fixes; free with asymmetry). They do not
    depend on the parameters."""
    eye = np.eye(n)
    rows = ([eye[1] - eye[2]] if hopping else []) + ([eye[0]] if rigid and not asymmetric else [])
    return np.array(rows).reshape(-1, n)


def well_posed(fn, rows: np.ndarray, d: np.ndarray):
    """(w, cond, p) -> (G, G_w, extra) of the shooting system fn (full_shooting's, along d) plus the
    `posedness_rows` rows."""
    call = buffered(fn)

    def evaluate(w, cond, p):
        G, Gw, _, X = call(w, cond, p, d)
        return np.r_[G, rows @ w], np.vstack([Gw, rows]), X
    return evaluate


def bordered(G, G_w, G_u, rows, w):
    """A shooting system continued in one parameter u, with its well-posedness rows: ([G; rows w],
    [[G_w, G_u]; [rows, 0]])."""
    return np.r_[G, rows @ w], np.vstack([np.column_stack([G_w, G_u]), np.hstack([rows, np.zeros((len(rows), 1))])])


def residual_slope(residual, w, cond_of, u, p, h) -> np.ndarray:
    """dG/du of the full-cycle shooting's residual (segments.full_shooting's third function) at the
    conditions cond_of(u), by central differences of step h: the conditions' column, which the compiled
    Jacobian does not carry."""
    call = buffered(residual)
    return (np.ravel(call(w, cond_of(u + h), p)[0]) - np.ravel(call(w, cond_of(u - h), p)[0])) / (2 * h)


def extra_rows(gait) -> np.ndarray:
    """The `posedness_rows` of a gait."""
    return posedness_rows(len(gait.w), gait.xdot == 0 and gait.thetadot == 0, gait.model == "rigid", gait.asymmetric)


def solve_cycle(model, segments, steps, w, cond, p, max_iter=60, asymmetric=False, give_up=None):
    """(Solution, poincare) of the full-cycle shooting with its well-posedness rows from w: Levenberg-Marquardt
    within the feasible set (bounding.numerics.newton; give_up as there)."""
    newton, poincare, residual = full_shooting(model, tuple(segments), steps, asymmetric)
    rows = posedness_rows(len(w), cond[1] == 0 and cond[2] == 0, model == "rigid", asymmetric)
    system, G = well_posed(newton, rows, kt_direction(model_of(model, asymmetric))), buffered(residual)
    sol = solve(lambda v: system(v, cond, p), w, tol=TOLERANCE, max_iter=max_iter,
                feasible=lambda v: feasible(v, len(segments)), damped=True, stall=False, give_up=give_up,
                residual=lambda v: np.r_[G(v, cond, p)[0], rows @ v])
    return sol, poincare


def _start(kt, E0, xdot, thetadot, params, model, guess, steps, cond, p, progress):
    """(segments, w) to shoot from, or a Gait that says why there is none."""
    hopping = xdot == 0 and thetadot == 0
    if isinstance(guess, Gait) and guess.segments:  # a neighbour: its own segment list, its half cycle first
        segments, w = tuple(guess.segments), np.array(guess.w, float)
        half = None if guess.asymmetric else half_cycle(segments, w)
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
        return sim.segments, np.r_[theta1, g1, g2, sim.durations]
    try:
        segments, w = symmetric_start(kt, E0, xdot, thetadot, params, model, progress)
    except NoStart as exc:
        return Gait.not_found(kt, E0, xdot, thetadot, model, params, str(exc))
    return segments, np.array(w, float)


def shoot(kt, E0, xdot, thetadot, *, params, model, guess=None, steps=STEPS, progress=False, max_iter=60,
          give_up=None, confirm=True) -> Gait:
    """The gait from a start: a neighbouring Gait (its segment list; its half cycle first), a guess
    (theta1(0), gamma1, gamma2) whose simulation gives the segment list, or None (`symmetric_start`);
    max_iter: the shooting's Levenberg-Marquardt iterations at each step level; give_up = (k, level): stop
    where after k of them max |G| is still above level (bounding.numerics.newton.solve).
    A neighbour in the fore/hind asymmetric model (Gait.asymmetric) is solved in that model, by the full
    cycle only. confirm=False: the converged unknowns alone, neither simulated nor measured (status
    not_converged: no gait yet; a warm start's intermediate step). Never raises on a failed solve: the Gait
    says what happened."""
    kt, E0, xdot, thetadot = validate(kt, E0, xdot, thetadot, params, model)
    asymmetric = isinstance(guess, Gait) and guess.asymmetric
    if not (asymmetric or params.symmetric):
        raise ValueError("fore/hind asymmetric parameters need a start in the asymmetric model "
                         "(bounding.gait.asymmetry.continued_to_asymmetric reaches one from the symmetric gait)")
    p, cond = model_of(model, asymmetric).vector(params, kt), np.array([E0, xdot, thetadot])
    if isinstance(guess, Gait):
        steps = max(steps, guess.steps)
    start = _start(kt, E0, xdot, thetadot, params, model, guess, steps, cond, p, progress)
    if isinstance(start, Gait):
        return start
    segments, w = start
    for level in range(MAX_REFINEMENTS + 1):  # the steps per phase double while the flow's error stalls Newton
        sol, poincare = solve_cycle(model, segments, steps, w, cond, p, max_iter=max_iter, asymmetric=asymmetric,
                                    give_up=give_up)
        if sol.converged or sol.residual > 1e-5 or level == MAX_REFINEMENTS:
            break
        w, steps = sol.x, steps * 2  # nearly converged: go on from there with a finer flow
    gait = Gait(kt, E0, xdot, thetadot, model, params, sol.x, tuple(segments), sol.residual, sol.iterations,
                sol.converged, steps=steps, asymmetric=asymmetric)
    if not gait.converged:
        gait.message = f"gait at k_t = {kt} did not converge: residual {sol.residual:.3e} > {TOLERANCE:g} after " \
                       f"{sol.iterations} iterations"
        gait.w = None
        return gait
    if not confirm:
        gait.message = "converged, not confirmed by the simulation (a warm start's step)"
        return gait
    confirm_and_measure(gait, poincare)
    return gait
