"""SciPy baseline of the paper's method for the bounding gait model (Sec. IV-C): solve_ivp (DOP853,
rtol 1e-12) phase by phase with event location, and fsolve on the apex map. For hopping with vertical
legs the unknown is theta1(0) (y_c(0) follows from E0): one equation, one unknown, as in the paper's
y* = P(y*, u); for bounding, fsolve on u = [theta1(0), gamma1, gamma2]. The equations of motion are the derived ones (generated/), evaluated through NumPy."""
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

import generated.bounding_gait as G


def _rhs(t, x, p, feet, stance):
    M, f = G.dynamics(x, p, feet, stance)
    return np.concatenate([x[4:], np.linalg.solve(np.array(M), np.array(f).ravel())])


def _events(p, feet, stance, gamma):
    evs = []
    for i in range(2):
        if stance[i] == 0:
            def td(t, x, *a, i=i):
                return float(np.array(G.touchdown(x, p, gamma)[0])[i, 0])
            td.terminal, td.direction = True, -1
            evs.append((td, ("td", i)))
        else:
            def lo(t, x, *a, i=i):
                return float(np.array(G.legs(x, p, feet)[2])[i, 0]) - p[4]
            lo.terminal, lo.direction = True, 1
            evs.append((lo, ("lo", i)))
    if stance[0] == 0 and stance[1] == 0:
        def apex(t, x, *a):
            return x[5] if t > 1e-3 else 1.0
        apex.terminal, apex.direction = True, -1
        evs.append((apex, ("apex", None)))
    return evs


def _march(x0, p, gamma, until, t_max=3.0):
    """Phase by phase from x0 until the next apex after a liftoff (until="apex") or the bottom of the first
    double stance (until="bottom"). Returns (x, feet, t)."""
    x, t, feet, stance, left = np.array(x0, float), 0.0, [0.0, 0.0], [0, 0], False
    while t < t_max:
        evs = _events(p, feet, stance, gamma)
        if until == "bottom":
            evs = [e for e in evs if e[1][0] != "apex"]
            if stance == [1, 1]:
                def bottom(t_, x_, *a):
                    return x_[5]
                bottom.terminal, bottom.direction = True, 1
                evs.append((bottom, ("bottom", None)))
        sol = solve_ivp(_rhs, (0, t_max - t), x, method="DOP853", rtol=1e-12, atol=1e-12,
                        events=[e for e, _ in evs], args=(p, list(feet), list(stance)))
        hit = [k for k, te in enumerate(sol.t_events) if len(te)]
        if not hit:
            raise RuntimeError("no event")
        k = min(hit, key=lambda j: sol.t_events[j][0])
        x, t = sol.y_events[k][0], t + sol.t_events[k][0]
        kind = evs[k][1][0]
        if kind == "bottom" or (kind == "apex" and left):
            return x, feet, t
        if kind == "apex":
            continue
        # events of the same instant (the symmetric hop lands both legs at once) are applied together
        for j, (ev, (kind, i)) in enumerate(evs):
            if j == k or (kind not in ("apex", "bottom") and abs(ev(0.0, x)) < 1e-9):
                if kind == "td":
                    feet[i] = float(np.array(G.touchdown(x, p, gamma)[1])[i, 0])
                    stance[i] = 1
                elif kind == "lo":
                    stance[i] = 0
                    left = True
    raise RuntimeError(f"no {until}")


def next_apex(x0, p, gamma, t_max=3.0):
    """The apex-to-apex map: (x at the next apex, its time)."""
    x, _, t = _march(x0, p, gamma, "apex", t_max)
    return x, t


def _apex_state(kt, E0, th1, xdot, thetadot, params):
    """The apex state (31), y_c from E_0 = 2 m g y_c + 2 k_t theta1^2."""
    y = (E0 - 2 * kt * th1**2) / (2 * params.m * params.g)
    return np.array([0, y, th1, -th1, xdot, 0, thetadot, thetadot], float)


def hop(kt, E0, theta1_guess, params):
    p = params.vector(kt)

    def apex_state(th1):
        return _apex_state(kt, E0, th1, 0.0, 0.0, params)

    def residual(v):  # thetadot1 periodic (0 at the apex); theta1 periodic has a spurious root near this hop
        x1, _ = next_apex(apex_state(v[0]), p, [0.0, 0.0])
        return [x1[6]]

    th1 = fsolve(residual, [theta1_guess], xtol=1e-12)[0]
    x1, T = next_apex(apex_state(th1), p, [0.0, 0.0])
    return th1, T, float(np.max(np.abs(x1[1:] - apex_state(th1)[1:])))


def bound(kt, E0, xdot, thetadot, guess, params):
    """Bounding by the paper's method: fsolve on u = [theta1(0), gamma1, gamma2] with three components of
    the apex-to-apex map as its square system: theta1, xdot_c and thetadot1 periodic (the rest follow
    near an isolated symmetric gait). Returns (u, T, max mismatch of the whole apex state)."""
    p = params.vector(kt)

    def residual(u):
        x0 = _apex_state(kt, E0, u[0], xdot, thetadot, params)
        x1, _ = next_apex(x0, p, [u[1], u[2]])
        return [x1[2] - x0[2], x1[4] - x0[4], x1[6] - x0[6]]

    u = fsolve(residual, guess, xtol=1e-12)
    x0 = _apex_state(kt, E0, u[0], xdot, thetadot, params)
    x1, T = next_apex(x0, p, [u[1], u[2]])
    keep = [1, 2, 3, 4, 6, 7]
    return u, T, float(np.max(np.abs(x1[keep] - x0[keep])))


def half_cycle_end(x0, p, gamma, t_max=3.0):
    """From the apex x0 to the middle of the first double stance (ydot_c rising through 0, the bottom):
    the end of an R-symmetric half cycle. Returns (x, feet, t)."""
    return _march(x0, p, gamma, "bottom", t_max)


def hop_half(kt, E0, theta1_guess, params):
    """The hop by the R-symmetric half cycle (the strongest plain-SciPy formulation): fsolve on theta1(0)
    with thetadot1 = 0 at the bottom of the stance. Returns (theta1(0), T = 2 t_half)."""
    p = params.vector(kt)
    end = lambda th1: half_cycle_end(_apex_state(kt, E0, th1, 0.0, 0.0, params), p, [0.0, 0.0])  # noqa: E731
    th1 = fsolve(lambda v: [end(v[0])[0][6]], [theta1_guess], xtol=1e-12)[0]
    return th1, 2 * end(th1)[2]


def bound_half(kt, E0, xdot, thetadot, guess, params, maxfev=0):
    """Bounding by the R-symmetric half cycle: fsolve on u = [theta1(0), gamma1, gamma2] with the end of
    the half cycle in Fix(R): theta1 + theta2 = 0, thetadot1 = thetadot2, the feet mirror images about
    x_c (at most maxfev evaluations; 0: fsolve's default). Returns (u, T = 2 t_half)."""
    p = params.vector(kt)

    def end(u):
        return half_cycle_end(_apex_state(kt, E0, u[0], xdot, thetadot, params), p, [u[1], u[2]])

    def residual(u):
        x, feet, _ = end(u)
        return [x[2] + x[3], x[6] - x[7], feet[0] + feet[1] - 2 * x[0]]

    u = fsolve(residual, guess, xtol=1e-12, maxfev=maxfev)
    return u, 2 * end(u)[2]
