"""The rigid body model of Sec. IV-B: the two bodies of Fig. 1(b) locked straight into one.

Derived from positions: one body of mass 2m and inertia 2J + 2mL^2 about its COM (the two COMs
at distance L from it), hips at 2L. Under the movement constraint of the flexible body model
(vertical motion, simultaneous symmetric contact) its pitch stays zero, leaving y_r alone.
State q_r = [y_r, ydot_r].
"""
from __future__ import annotations

import sympy as sp
from sympy.physics.mechanics import LagrangesMethod, dynamicsymbols

from derive.common import PARAMETER_SYMBOLS, Fn, J, L, g, l, m

t = dynamicsymbols._t
yr_, pr_ = dynamicsymbols("y_r theta_r")
y_r, ydot_r, E = sp.symbols("y_r ydot_r E", real=True)


def _point(offset):
    """A point at signed distance `offset` along the locked body from its centre."""
    return sp.Matrix([offset * sp.cos(pr_), yr_ + offset * sp.sin(pr_)])


_coms = [_point(-L), _point(L)]
_hips = [_point(-2 * L), _point(2 * L)]
_kin = sum((m / 2 * c.diff(t).dot(c.diff(t)) + J / 2 * pr_.diff(t) ** 2 for c in _coms), sp.S.Zero)
_pot = sum((m * g * c[1] for c in _coms), sp.S.Zero)
INERTIA = sp.simplify(sp.diff(_kin, pr_.diff(t), 2))  # 2J + 2mL^2 about the COM
_level = {pr_.diff(t): 0, pr_: 0}  # pitch held at zero by the symmetric contact
LAGRANGIAN_T = sp.simplify((_kin - _pot).subs(_level))
_lm = LagrangesMethod(LAGRANGIAN_T, [yr_])
_lm.form_lagranges_equations()


def to_state(expr):
    return sp.sympify(expr).subs({yr_.diff(t): ydot_r}).subs({yr_: y_r})


MASS = to_state(_lm.mass_matrix)[0, 0]  # 2m
ENERGY = sp.simplify(to_state((_kin + _pot).subs(_level)))  # E_r = m ydot_r^2 + 2 m g y_r
CONTACT = sp.simplify(l - to_state(_hips[0][1].subs(_level)))
_vp, _lam = sp.symbols("ydot_plus Lambda", real=True)
_Jc = sp.diff(-CONTACT, y_r)
_sol = sp.solve([MASS * (_vp - ydot_r) - _Jc * _lam, _Jc * (_vp + ydot_r)], [_vp, _lam], dict=True)[0]
IMPACT = sp.Matrix([y_r, _sol[_vp]])
IMPULSE = sp.simplify(MASS * (_sol[_vp] - ydot_r))
# Periodic solution at energy E: touchdown at y_r = l, ballistic flight, velocity reversed.
_roots = sp.solve(sp.Eq(ENERGY.subs(y_r, sp.solve(CONTACT, y_r)[0]), E), ydot_r)
_probe = {E: 10, m: 1, g: 1, l: 1}
YDOT0 = [s for s in _roots if s.subs(_probe) > 0][0]  # take-off upwards
PERIOD = 2 * YDOT0 / g
PERIODIC_IMPULSE = sp.simplify(IMPULSE.subs(ydot_r, -YDOT0))  # Delta p_r = 4 m ydot_r(0)
APEX = sp.simplify(sp.solve(CONTACT, y_r)[0] + YDOT0**2 / (2 * g))

P = list(PARAMETER_SYMBOLS)


def functions():
    state = ("q", [y_r, ydot_r])
    return [
        Fn("energy", "Energy E_r = m ydot_r^2 + 2 m g y_r (Sec. IV-B).", [state, ("p", P)],
           [("E", sp.Matrix([ENERGY]))]),
        Fn("impact", "Impact of the locked body: ydot_r+ = -ydot_r-, with its impulse.", [state, ("p", P)],
           [("q_plus", IMPACT), ("impulse", sp.Matrix([IMPULSE]))]),
        Fn("periodic", "Periodic hop at energy E: ydot_r(0), period, impulse 4 m ydot_r(0), apex.",
           [("E", [E]), ("p", P)],
           [("ydot0", sp.Matrix([YDOT0])), ("T", sp.Matrix([PERIOD])),
            ("impulse", sp.Matrix([PERIODIC_IMPULSE])), ("h", sp.Matrix([APEX]))]),
    ]


MODULE_DOC = "Rigid body model (Sec. IV-B): state q = [y_r, ydot_r], parameters p as in generated.parameters."
