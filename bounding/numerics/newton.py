"""One bounded Newton solver for every shooting system of the toolkit (it knows nothing of the models).

G(x) = 0 with G consistent and of full column rank on the unknowns solved for. Steps are Gauss-Newton
(least squares) with backtracking on max |G|, or Levenberg-Marquardt (damped normal equations, for
starts far from the root, down to max |G| = UNDAMPED_BELOW; below it Gauss-Newton); both keep the
iterate inside a feasible set (positive durations, angles in range) and stop early where a small
residual stalls (the discretized system is then inconsistent at that resolution, and the caller
refines it) or where a large one does not fall (a start off the branch).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from bounding.numerics.budget import check, iterations


UNDAMPED_BELOW = 1e-5  # max |G| below which a damped solve takes Gauss-Newton steps
STALL_BELOW = 1e-6  # max |G| below which a residual that stops falling is a stall (the discretization's floor)


@dataclass
class Solution:
    """The last accepted iterate with its evidence."""

    x: np.ndarray
    residual: float  # max |G(x)|
    iterations: int
    converged: bool  # residual <= tol
    jacobian: np.ndarray | None  # G_x at x (all columns); None where a residual alone met the tolerance (the start, or
    # a line-search trial with jacobian_at_root=False), or where the solve ended on a chord step (chord_below)
    extra: Any  # whatever evaluate() returned third, at x (None there too)
    message: str
    stalled: bool = False  # stopped by the stall rule: close to a root that this discretization cannot meet


def stalled(history, span: int = 3) -> bool:
    """The stall rule: max |G| (history: at each iterate, the current last) below STALL_BELOW and fallen by
    less than half over the last `span` steps."""
    return len(history) > span and STALL_BELOW > history[-1] > 0.5 * history[-1 - span]


def _max_abs(G) -> float:
    r = float(np.max(np.abs(G))) if np.size(G) else 0.0
    return r if math.isfinite(r) else math.inf


def solve(evaluate: Callable, x0, *, tol: float, max_iter: int = 40, free=None, feasible=None,
          residual: Callable | None = None, damped: bool = False, give_up=None, stall: bool | int = True,
          backtrack: bool = True, jacobian_at_root: bool = True, chord_below: float | None = None) -> Solution:
    """Solve G(x) = 0 from x0.

    evaluate(x) -> (G, G_x, extra); residual(x) -> G, a cheaper evaluation for the line search (default:
    evaluate) and for the start (one that meets tol returns at once, with jacobian and extra None);
    free: indices of the unknowns solved for (default all); feasible(x) -> bool keeps the iterate in the
    model's domain; damped: Levenberg-Marquardt steps while max |G| > UNDAMPED_BELOW;
    give_up = (k, level): stop when after k iterations max |G| is still above level; stall: stop when
    a residual below STALL_BELOW falls by less than half over three iterations (an int k: over k iterations; 1
    for a corrector, whose Newton steps close to its curve converge quadratically unless the
    discretization's floor is reached); backtrack=False: full Newton steps, only kept finite and feasible;
    jacobian_at_root=False: a line-search trial whose residual meets tol is the answer, without evaluate
    there (jacobian and extra None: for callers that want the root only); chord_below (with residual): a full
    step whose residual falls below chord_below times the last one is taken without a new Jacobian: the last
    one is kept, with Broyden's rank-one secant update along the step (superlinear, each step one residual
    instead of a Jacobian); a step that falls less evaluates the Jacobian there, and where the kept one's step
    does not lower the residual it is evaluated afresh and the step retried. In (0, 1); for the line search's
    steps only (not backtrack=False's full steps, nor Levenberg-Marquardt's).
    """
    if chord_below is not None and not 0 < chord_below < 1:
        raise ValueError(f"chord_below must be in (0, 1), got {chord_below!r}")
    max_iter = iterations(max_iter)
    x = np.array(x0, dtype=float)
    free = np.arange(x.size) if free is None else np.asarray(list(free), int)
    feasible = feasible or (lambda v: True)
    line = residual  # None: the line search evaluates the full system once per trial
    if residual is not None:  # a start that already meets the tolerance costs one residual, no Jacobian
        res = _max_abs(np.asarray(residual(x), float).ravel())
        if res <= tol:
            return Solution(x, res, 0, True, None, None, f"converged: residual {res:.2e} <= {tol:g} at the start")
        check()
    G, Gx, extra = _evaluated(evaluate, x)
    res = _max_abs(G)
    history, it, mu, why, did_stall, stale = [res], 0, 1e-6, "", False, False
    span = 0 if stall is False else 3 if stall is True else int(stall)
    while res > tol and it < max_iter:
        check()
        if give_up and it >= give_up[0] and res > give_up[1]:
            why = f"the residual stayed above {give_up[1]:g} after {it} iterations"
            break
        if span and stalled(history, span):
            why, did_stall = "the residual stalled (the discretization is too coarse for the tolerance)", True
            break
        J = Gx[:, free]
        if not np.all(np.isfinite(J)):
            why = "the Jacobian is not finite"
            break
        it += 1
        # Levenberg-Marquardt far from the root; near it Gauss-Newton, whose step the damping would
        # shorten along the Jacobian's small singular directions (a crawl at 1e-6 where G_w is ill-conditioned)
        trial = _damped_trial if damped and res > UNDAMPED_BELOW else _backtracking_trial if backtrack or damped \
            else _full_step
        chord = chord_below * res if chord_below is not None and line is not None else None
        out = trial(evaluate, line, x, G, J, free, feasible, res, mu, None if jacobian_at_root else tol, chord)
        if stale and (out is None or out[4] >= res):  # the kept Jacobian's step did not descend: a fresh one
            (G, Gx, extra), stale = _evaluated(evaluate, x), False
            J = Gx[:, free]  # the step, and a Broyden update after it, from the fresh one
            if not np.all(np.isfinite(J)):
                why = "the Jacobian is not finite"
                break
            out = trial(evaluate, line, x, G, J, free, feasible, res, mu, None if jacobian_at_root else tol, chord)
        if out is None:
            why = "no step reduces the residual"
            break
        stale = out[2] is None and out[4] > tol  # a chord step: the last Jacobian goes on, updated
        if stale:  # Broyden's rank-one secant update of the kept Jacobian along the step
            dx, Gx = out[0][free] - x[free], Gx.copy()
            Gx[:, free] += np.outer(out[1] - G - J @ dx, dx) / (dx @ dx)
            out = (*out[:2], Gx, extra, *out[4:])
        elif out[2] is None and jacobian_at_root:  # a chord step met the tolerance: the root's Jacobian
            out = (out[0], *_evaluated(evaluate, out[0]), *out[4:])
        x, G, Gx, extra, res, mu = out
        history.append(res)
    converged = res <= tol
    if converged:
        message = f"converged: residual {res:.2e} <= {tol:g} after {it} iterations"
    else:
        message = f"not converged: residual {res:.3e} > {tol:g} after {it} iterations" + (f" ({why})" if why else "")
    return Solution(x, res, it, converged, None if stale else Gx, None if stale else extra, message, did_stall)


def _evaluated(evaluate, x):
    """evaluate(x) as (G flat, G_x, extra), floats."""
    G, Gx, extra = evaluate(x)
    return np.asarray(G, float).ravel(), np.asarray(Gx, float), extra


def _backtracking_trial(evaluate, line, x, G, J, free, feasible, res, mu, root_below=None, chord_below=None):
    """A Gauss-Newton step, halved until max |G| falls (a step below 1e-3 is taken regardless); a trial whose
    line-search residual is at most root_below, or a full step's at most chord_below, is returned as it is (no
    Jacobian)."""
    dx = np.linalg.lstsq(J, -G, rcond=None)[0]
    step = 1.0
    while step >= 1e-4:
        check()  # each trial is an evaluation: the time budget holds between them
        xn = x.copy()
        xn[free] += step * dx
        if feasible(xn):
            Gl = np.asarray(line(xn), float).ravel() if line is not None else None
            rn = _max_abs(Gl) if line is not None else None
            if rn is not None and ((root_below is not None and rn <= root_below)
                                   or (chord_below is not None and step == 1.0 and rn <= chord_below)):
                return xn, Gl, None, None, rn, mu
            if rn is None or rn < res or step < 1e-3:
                Gn, Gxn, extra = _evaluated(evaluate, xn)
                rn = _max_abs(Gn)
                if math.isfinite(rn) and (rn < res or step < 1e-3) and np.all(np.isfinite(Gxn)):
                    return xn, Gn, Gxn, extra, rn, mu
        step *= 0.5
    return None


def _full_step(evaluate, line, x, G, J, free, feasible, res, mu, root_below=None, chord_below=None):
    """A full Gauss-Newton step, kept if it is feasible and finite."""
    xn = x.copy()
    xn[free] += np.linalg.lstsq(J, -G, rcond=None)[0]
    if not feasible(xn):
        return None
    Gn, Gxn, extra = _evaluated(evaluate, xn)
    rn = _max_abs(Gn)
    return (xn, Gn, Gxn, extra, rn, mu) if math.isfinite(rn) and np.all(np.isfinite(Gxn)) else None


def _damped_trial(evaluate, line, x, G, J, free, feasible, res, mu, root_below=None, chord_below=None):
    """A Levenberg-Marquardt step on the sum of squares; mu grows until the step is accepted. After a rejected
    trial, the next are judged by the line-search residual where there is one (the Jacobian only at the
    accepted step; the first trial, accepted on most steps, is evaluated whole at once)."""
    A, b, cost = J.T @ J, J.T @ G, float(G @ G)
    for trial in range(30):
        check()  # up to 30 trials, each an evaluation: the time budget holds between them
        dx = np.linalg.solve(A + mu * np.diag(np.diag(A) + 1e-12), -b)
        xn = x.copy()
        xn[free] += dx
        if feasible(xn):
            if line is not None and trial > 0:
                Gl = np.asarray(line(xn), float).ravel()
                cl = float(Gl @ Gl)
                if not (math.isfinite(cl) and cl < cost):
                    mu *= 4
                    continue
            Gn, Gxn, extra = evaluate(xn)
            Gn = np.asarray(Gn, float).ravel()
            cn = float(Gn @ Gn)
            if math.isfinite(cn) and cn < cost:
                return xn, Gn, np.asarray(Gxn, float), extra, _max_abs(Gn), max(mu / 5, 1e-15)
        mu *= 4
    return None
