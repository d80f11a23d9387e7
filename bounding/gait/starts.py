"""Cold starts of the paper's gaits, from the model's reversing symmetry R (bounding.gait.segments).

Hops with vertical legs come from a scan of theta1(0) (`hops`; several exist, and the paper's is the
one whose body joint oscillates once a cycle, the shortest). Bounding gaits branch off the hopping
family (gamma1 = -sigma, gamma2 = sigma) where the Lyapunov-Schmidt condition
psi^T dG/d(xdot, thetadot) = 0 holds (psi: the left null vector of the half cycle's Jacobian), and are
continued from there to the requested speed.
"""
from __future__ import annotations

import functools
import math

import numpy as np

from bounding.numerics.buffered import buffered
from bounding.gait.model import model as model_of
from bounding.gait.model import validate
from bounding.gait.segments import STEPS, full_cycle, half_shooting
from bounding.gait.simulate import simulate
from bounding.numerics.newton import solve
from bounding.parameters import PAPER, Parameters
from bounding.numerics.progress import progress as _progress
from bounding.results import Status

MAX_SPLAY = 0.8  # rad: how far along the hopping family (gamma1 = -sigma, gamma2 = sigma) a branch is sought


class NoStart(RuntimeError):
    """No starting point: the scan found no hop, or no bounding branch reaches the requested speed."""

    status = Status.NO_START


def feasible(w, n_segments=None) -> bool:
    """Positive durations (the n_segments after the angles; default all the rest) and touchdown angles in
    (-pi/2, pi/2)."""
    tau = w[3:] if n_segments is None else w[3:3 + n_segments]
    return bool(np.all(tau > 0) and np.all(np.abs(w[1:3]) < math.pi / 2))


CHORD_BELOW = 0.25  # a half-cycle step that cuts |G| fourfold keeps its Jacobian, Broyden-updated (bounding.numerics.newton)


def newton_half(fns, w, cond, p, free, tol=1e-11, max_iter=30):
    """The half cycle's Newton solve on the unknowns `free`; gives up early when six steps leave
    |G| > 1e-3 (a start off the branch). Returns (w, max |G|)."""
    G, G_w = buffered(fns[0]), buffered(fns[1])
    sol = solve(lambda v: (*G_w(v, cond, p), None), w, tol=tol, max_iter=max_iter, free=free, feasible=feasible,
                residual=lambda v: G(v, cond, p)[0], give_up=(6, 1e-3), stall=False, jacobian_at_root=False,
                chord_below=CHORD_BELOW)
    return sol.x, sol.residual


def _free(model, *, angles):
    """Unknowns of the half cycle: theta1(0) (not for the rigid body, whose apex pitch is 0), the angles
    if they are free, the durations."""
    return ([] if model == "rigid" else [0]) + ([1, 2] if angles else [])


def hops(kt, E0, params: Parameters = PAPER, model="flexible", progress=False) -> tuple:
    """Every hop with vertical legs found from a scan of theta1(0), as half cycles [theta1(0), 0, 0,
    tau_flight, tau_half_stance], shortest period first. Such a hop is also mirror-symmetric, so theta1(0)
    is its one unknown and thetadot1 = 0 at the bottom of the stance its one condition: the scan brackets
    sign changes of that rate along event-located simulations (so each touchdown is the first one), and
    Newton on the half cycle refines each."""
    kt, E0, _, _ = validate(kt, E0, 0.0, 0.0, params, model)
    return _hops(kt, E0, params, model, progress)


def _hops(kt, E0, params, model, progress=False):
    """The scan of `hops`, cached per process (whether it shows progress or not)."""
    key = (kt, E0, params, model)
    if key not in _HOPS:
        _HOPS[key] = _scan_hops(kt, E0, params, model, progress)
    return _HOPS[key]


_HOPS: dict = {}


def _scan_hops(kt, E0, params, model, progress):
    mdl = model_of(model)
    nq = mdl.nq
    p, cond = params.vector(kt), np.array([E0, 0.0, 0.0])
    fn = half_shooting(model, "together", STEPS)
    free = _free(model, angles=False) + [3, 4]
    starts, previous = [], None
    thetas = [0.0] if model == "rigid" else np.linspace(-0.9, 0.9, 91)
    bar = _progress(len(thetas), "scanning hops") if progress else None
    for theta1 in thetas:
        if bar is not None:
            bar.update(1)
        x0 = np.array(mdl.apex(theta1, E0, 0.0, 0.0, p)).ravel()
        bottom = None
        try:
            sim = simulate(x0, [0.0, 0.0], kt, params, model, t_max=0.5, h=5e-3, stop_at_apex=False,
                           stop_at_bottom=True)  # the scan needs the first stance's lowest point only
            td = [t for t, name in sim.events if name.endswith("touchdown")]
            for i in range(1, len(sim.t)):
                if td and sim.t[i] > td[0] and sim.X[i - 1, nq + 1] < 0 <= sim.X[i, nq + 1]:
                    a = sim.X[i - 1, nq + 1] / (sim.X[i - 1, nq + 1] - sim.X[i, nq + 1])
                    rate = (1 - a) * sim.X[i - 1, nq + 2] + a * sim.X[i, nq + 2]  # thetadot1
                    bottom = (rate, [theta1, 0.0, 0.0, td[0], sim.t[i - 1] + a * (sim.t[i] - sim.t[i - 1]) - td[0]])
                    break
        except ValueError:
            pass
        if model == "rigid" and bottom is not None:
            starts.append(bottom[1])
        elif bottom is not None and previous is not None and bottom[0] * previous[0] <= 0:
            start = bottom[1] if abs(bottom[0]) < abs(previous[0]) else previous[1]
            if not starts or starts[-1] is not start:
                starts.append(start)
        previous = bottom
    if bar is not None:
        bar.close()
    found = []
    for start in starts:
        w, res = newton_half(fn, start, cond, p, free, max_iter=12)
        if res <= 1e-10 and not any(np.allclose(w, v, atol=1e-6) for v in found):
            found.append(w)
    return tuple(sorted(found, key=lambda v: v[3] + v[4]))


def _orientation(fn, w, cond, p, free, target, psi_prev):
    """b = psi^T dG/dcond . target on the hopping family, psi the left null vector of G_w (oriented like
    psi_prev): bounding branches leave the family where b = 0 (Lyapunov-Schmidt)."""
    Gw, Gc = buffered(fn[2])(w, cond, p)
    U = np.linalg.svd(Gw[:, free])[0]
    psi = U[:, -1]
    if psi_prev is not None and psi @ psi_prev < 0:
        psi = -psi
    return float(psi @ (Gc @ target)), psi


def _branch_point(kt, E0, xdot, thetadot, params, model, hop):
    """The member of the hopping family (gamma1 = -sigma, gamma2 = sigma) from which the bounding gaits of
    direction (xdot_c, thetadot1) branch: the zero of b(sigma) nearest the hop with vertical legs."""
    p, cond = params.vector(kt), np.array([E0, 0.0, 0.0])
    together = half_shooting(model, "together", STEPS)
    fore = half_shooting(model, "fore_first", STEPS)
    target = np.array([0.0, xdot, thetadot])
    on_family = _free(model, angles=False) + [3, 4]
    free = _free(model, angles=True) + [3, 4, 5]
    best = None
    for sign in (1.0, -1.0):
        w, b_prev, psi, s_prev = np.array(hop, float), None, None, 0.0
        for sigma in sign * np.arange(0.0, MAX_SPLAY + 1e-9, 0.04):
            w[1], w[2] = -sigma, sigma
            w, res = newton_half(together, w, cond, p, on_family)
            if res > 1e-10:
                break
            wf = np.r_[w[:4], 0.0, w[4]]
            b, psi = _orientation(fore, wf, cond, p, free, target, psi)
            if b_prev is not None and b * b_prev <= 0:
                root = s_prev - b_prev * (sigma - s_prev) / (b - b_prev)
                if best is None or abs(root) < abs(best[0]):
                    best = (root, w.copy())
                break
            b_prev, s_prev = b, sigma
    if best is None:
        return None
    sigma, w = best
    w[1], w[2] = -sigma, sigma
    w, res = newton_half(together, w, cond, p, on_family)
    return w if res <= 1e-10 else None


def _continue_in_speed(kt, E0, xdot, thetadot, params, model, w_branch, key, progress=False):
    """Natural continuation of the half cycle HALF[key] along (xdot_c, thetadot1) = s (xdot, thetadot),
    s from 0 (the branch point on the hopping family) to 1, with a secant predictor."""
    p = params.vector(kt)
    fn = half_shooting(model, key, STEPS)
    free = _free(model, angles=True) + [3, 4, 5]
    w = np.r_[w_branch[:4], 1e-6, w_branch[4]]
    path = [(0.0, w)]
    s, ds = 0.0, 0.05
    bar = _progress(100, "bounding from hopping") if progress else None
    while s < 1.0 and ds >= 1e-3:
        s_new = min(s + ds, 1.0)
        guess = path[-1][1].copy() if len(path) < 2 else \
            path[-1][1] + (path[-1][1] - path[-2][1]) * (s_new - s) / (s - path[-2][0])
        guess[4] = max(guess[4], 1e-6)
        wn, res = newton_half(fn, guess, np.array([E0, s_new * xdot, s_new * thetadot]), p, free)
        if res > 1e-10:
            ds /= 2
            continue
        if bar is not None:
            bar.update(int(100 * s_new) - int(100 * s))
        s = s_new
        path.append((s, wn))
        ds = min(1.5 * ds, 0.2)
    if bar is not None:
        bar.close()
    return path[-1][1] if s >= 1.0 else None


@functools.lru_cache(maxsize=64)
def symmetric_start(kt, E0, xdot, thetadot, params: Parameters = PAPER, model="flexible", progress=False):
    """The cold start of the paper's gaits, from the model's reversing symmetry R: the hop whose body
    joint oscillates once per cycle (the shortest-period hop with vertical legs, Sec. IV-C's assumption);
    for bounding, the member of its family (gamma1 = -sigma, gamma2 = sigma) from which gaits of direction
    (xdot_c, thetadot1) branch, continued to the requested speed. Returns (segments, w) of a full
    cycle; NoStart where a step finds nothing. Cached: each cold start is computed once per process."""
    found = _hops(kt, E0, params, model, progress)
    if not found:
        raise NoStart(f"no hop found at k_t = {kt:g}, E0 = {E0:g} J from a scan of theta1(0)")
    hop = found[0]
    if xdot == 0 and thetadot == 0:
        return full_cycle("together", hop)
    w = _branch_point(kt, E0, xdot, thetadot, params, model, hop)
    if w is None:
        raise NoStart(f"no bounding branch of direction (xdot, thetadot) = ({xdot:g}, {thetadot:g}) leaves the "
                      f"hopping family within |sigma| <= {MAX_SPLAY} at k_t = {kt:g}, E0 = {E0:g} J")
    for key in ("fore_first", "hind_first"):
        half = _continue_in_speed(kt, E0, xdot, thetadot, params, model, w, key, progress)
        if half is not None:
            return full_cycle(key, half)
    raise NoStart(f"the bounding branch from the hopping family (sigma = {w[2]:.3f}) could not be followed to "
                  f"(xdot, thetadot) = ({xdot:g}, {thetadot:g}) at k_t = {kt:g}")


def clear_cache():
    """Forget the cached cold starts (for timing them)."""
    _HOPS.clear()
    symmetric_start.cache_clear()
