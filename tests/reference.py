"""A plain SciPy model of the paper's Num. Sim., written from the paper's equations (tests/paper.py).

Independent of generated/: flight (1a), (1b) with solve_ivp (DOP853) and a touchdown event on (2),
the impact map (3). Used to cross-check the toolkit's orbits, return-map Jacobians and margins.
"""
import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

from tests import paper as P

_args = (P.y, P.theta, P.ydot, P.thetadot, P.k_t, P.m, P.J, P.L, P.l, P.g)
_thddot = sp.lambdify(_args, sp.solve(P.eq1b, P.thetaddot)[0])
_r = sp.lambdify(_args, P.r2)
_impact = sp.lambdify(_args, [P.ydot_plus3a, P.thetadot_plus3b])
PAPER_P = dict(m=18.4, J=0.18, L=0.19, l=0.57, g=9.81)


def _pp(kt, prm):
    prm = prm or PAPER_P
    return (kt, prm["m"], prm["J"], prm["L"], prm["l"], prm["g"])


def rhs(t, q, kt, prm=None):
    pp = _pp(kt, prm)
    return [q[2], q[3], -pp[-1], _thddot(*q, *pp)]


def contact(q, kt, prm=None):
    return _r(*q, *_pp(kt, prm))


def impact(q, kt, prm=None):
    yd, thd = _impact(*q, *_pp(kt, prm))
    return np.array([q[0], q[1], yd, thd])


def flight(q0, kt, t_max, prm=None, rtol=1e-12, atol=1e-12, t_min=1e-6):
    """Integrate from q0 to the first touchdown (r = 0 crossing upwards) after t_min."""
    def event(t, q, *_):
        return contact(q, kt, prm) if t > t_min else -1.0
    event.terminal, event.direction = True, 1
    return solve_ivp(rhs, (0, t_max), q0, method="DOP853", rtol=rtol, atol=atol, events=event, args=(kt, prm),
                     dense_output=True)


def return_map(q0, kt, t_max, prm=None, t_min=1e-6):
    """The touchdown after t_min (past any earlier, inadmissible crossings), then the impact (3)."""
    sol = flight(q0, kt, t_max, prm, t_min=t_min)
    assert sol.status == 1, "no touchdown"
    return impact(sol.y_events[0][0], kt, prm), sol.t_events[0][0], sol
