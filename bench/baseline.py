"""The plain SciPy baseline a researcher would write today: the paper's equations typed in NumPy,
solve_ivp (DOP853, rtol 1e-12) with a touchdown event, and scipy.optimize.fsolve on the shooting
residual. It is what `make bench` measures the toolkit against; nothing in bounding/ uses it."""
import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

M, J, L, LL, G = 18.4, 0.18, 0.19, 0.57, 9.81


def rhs(t, q, kt):
    y, th, yd, thd = q
    thdd = (-4 * kt * th - M * L**2 * thd**2 * math.sin(2 * th)) / (2 * M * L**2 * math.sin(th) ** 2 + 2 * J)  # (1b)
    return [yd, thd, -G, thdd]


def impact(q):  # (3)
    y, th, yd, thd = q
    c = math.cos(th)
    den = J + M * L**2 * c**2
    return np.array([y, th, (-(J - M * L**2 * c**2) * yd - 2 * J * L * c * thd) / den,
                     (-2 * M * L * c * yd + (J - M * L**2 * c**2) * thd) / den])


def touchdown(t, q, kt):
    return LL - q[0] - L * math.sin(q[1]) if t > 1e-6 else -1.0  # (2)


touchdown.terminal, touchdown.direction = True, 1


def return_map(q0, kt, t_max):
    sol = solve_ivp(rhs, (0, t_max), q0, method="DOP853", rtol=1e-12, atol=1e-12, events=touchdown, args=(kt,))
    if sol.status != 1:
        raise RuntimeError("no touchdown")
    return impact(sol.y_events[0][0]), sol.t_events[0][0]


def orbit_at_phi(kt, phi, guess, t_max):
    """Unknowns (theta0, ydot0, thetadot0), y0 on the contact surface; equations theta-, ydot+ and the phase."""
    omega = math.sqrt(2 * kt / J)

    def state(x):
        return np.array([LL - L * math.sin(x[0]), x[0], x[1], x[2]])

    def residual(x):
        q0 = state(x)
        q1, _ = return_map(q0, kt, t_max)
        return [q1[1] - q0[1], q1[2] - q0[2], q0[3] * math.cos(phi) / omega + q0[1] * math.sin(phi)]

    x = fsolve(residual, guess[1:4], xtol=1e-13)
    q0 = state(x)
    q1, T = return_map(q0, kt, t_max)
    return q0, T, float(np.max(np.abs(q1 - q0)))


def orbit_at_energy(kt, E, guess, t_max):
    def state(x):
        return np.array([LL - L * math.sin(x[0]), x[0], x[1], x[2]])

    def energy(q):
        return M * (L**2 * q[3] ** 2 * math.sin(q[1]) ** 2 + q[2] ** 2) + J * q[3] ** 2 + 2 * M * G * q[0] + 2 * kt * q[1] ** 2

    def residual(x):
        q0 = state(x)
        q1, _ = return_map(q0, kt, t_max)
        return [q1[1] - q0[1], q1[2] - q0[2], (energy(q0) - E) / E]

    x = fsolve(residual, guess[1:4], xtol=1e-13)
    q0 = state(x)
    q1, T = return_map(q0, kt, t_max)
    return q0, T, float(np.max(np.abs(q1 - q0)))
