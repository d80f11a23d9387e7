"""The flexible body model of Fig. 1(b) (Sec. II-B to III), derived from its kinematics.

Two rigid bodies (hind 1, fore 2), mass m and inertia J each, joined at one end by a torsional
spring k_t; the hips are at distance L from each COM. Under the constraint of Sec. II-B
(x1 = -x2 = -x, y1 = y2 = y, theta1 = -theta2 = -theta) the joint closure fixes x = L cos(theta),
and the generalized coordinates are (y, theta). State q = [y, theta, ydot, thetadot].
"""
from __future__ import annotations

import sympy as sp
from sympy.physics.mechanics import LagrangesMethod, dynamicsymbols

from derive.common import J, L, PARAMETER_SYMBOLS, Fn, g, k_t, l, m

t = dynamicsymbols._t
y_, th_ = dynamicsymbols("y theta")
y, theta, ydot, thetadot = sp.symbols("y theta ydot thetadot", real=True)
STATE = [y, theta, ydot, thetadot]
x_ = sp.Symbol("x", real=True)


def to_state(expr):
    """Replace the time functions y(t), theta(t) and their derivatives by the state symbols."""
    return sp.sympify(expr).subs(
        {y_.diff(t, 2): sp.Symbol("yddot"), th_.diff(t, 2): sp.Symbol("thetaddot")}
    ).subs({y_.diff(t): ydot, th_.diff(t): thetadot}).subs({y_: y, th_: theta})


# --- Kinematics (Sec. II-A, II-B) ------------------------------------------------------------
def body_points(xc, yc, pitch, side):
    """COM, joint end and hip of a body of length 2L; side = -1 hind (hip at the rear), +1 fore."""
    axis = sp.Matrix([sp.cos(pitch), sp.sin(pitch)])
    com = sp.Matrix([xc, yc])
    return com, com - side * L * axis, com + side * L * axis


theta1, theta2 = -th_, th_
_, joint1_x, _ = body_points(-x_, y_, theta1, -1)
_, joint2_x, _ = body_points(x_, y_, theta2, +1)
# Joint closure: the hind body's front end meets the fore body's rear end.
X_OF_THETA = sp.solve(sp.Eq(joint1_x[0], joint2_x[0]), x_)[0]  # = L cos(theta)
assert sp.simplify(joint1_x[1] - joint2_x[1]) == 0
x_t = X_OF_THETA
com1, joint1, hip1 = body_points(-x_t, y_, theta1, -1)
com2, joint2, hip2 = body_points(x_t, y_, theta2, +1)
assert sp.simplify(hip1[1] - hip2[1]) == 0, "both hips are at one height"
HIP_HEIGHT = to_state(hip2[1])

# --- Energies and Lagrangian ---------------------------------------------------------------------
v1, v2 = com1.diff(t), com2.diff(t)
KINETIC_T = sum(
    (m / 2 * v.dot(v) + J / 2 * w.diff(t) ** 2 for v, w in ((v1, theta1), (v2, theta2))), sp.S.Zero
)
POTENTIAL_T = m * g * (com1[1] + com2[1]) + k_t / 2 * (theta2 - theta1) ** 2
LAGRANGIAN_T = sp.simplify(KINETIC_T - POTENTIAL_T)
LAGRANGIAN = to_state(LAGRANGIAN_T)
KINETIC = sp.simplify(to_state(KINETIC_T))
ENERGY = sp.simplify(KINETIC + to_state(POTENTIAL_T))

_lm = LagrangesMethod(LAGRANGIAN_T, [y_, th_])
_lm.form_lagranges_equations()
MASS_MATRIX = sp.simplify(to_state(_lm.mass_matrix))
FORCING = sp.simplify(to_state(_lm.forcing))
QDDOT = sp.simplify(MASS_MATRIX.LUsolve(FORCING))
FLIGHT_RHS = sp.Matrix([ydot, thetadot, QDDOT[0], QDDOT[1]])  # (1a), (1b)
# In flight the two equations decouple: (1a) involves neither theta nor thetadot, (1b) neither y nor ydot.
assert not FLIGHT_RHS[2].free_symbols & {theta, thetadot} and not FLIGHT_RHS[3].free_symbols & {y, ydot}
PITCH_RHS = sp.Matrix([thetadot, QDDOT[1]])  # (1b) alone
# (1a) solved in closed form: the COM is ballistic.
_tf, _y = sp.Symbol("t", real=True), sp.Function("y_c")
_ball = sp.dsolve(sp.Eq(_y(_tf).diff(_tf, 2), FLIGHT_RHS[2]), _y(_tf), ics={_y(0): y, _y(_tf).diff(_tf).subs(_tf, 0): ydot})
BALLISTIC = sp.Matrix([_ball.rhs, _ball.rhs.diff(_tf)])  # y(t), ydot(t) from y(0) = y, ydot(0) = ydot
BALLISTIC_T = _tf

# --- Contact condition (2) -----------------------------------------------------------------------
CONTACT = l - HIP_HEIGHT

# --- The energy floor: the model at rest on its feet ----------------------------------------------
# With both feet on the ground (r = 0 solved for y) and no motion, E is the potential of the standing
# model; its minimum over theta is the least energy any state with the feet at or above the ground has,
# so no periodic orbit exists at or below it (it is below 2 m g l: the body sags on the spring).
_y_standing = sp.solve(sp.Eq(CONTACT, 0), y)
assert len(_y_standing) == 1, _y_standing
STANDING_ENERGY = sp.simplify(ENERGY.subs({y: _y_standing[0], ydot: 0, thetadot: 0}))

# --- Impact map (3), from the momentum balances (34) and energy conservation (35) ------------------
yd_p, thd_p, dP = sp.symbols("ydot_plus thetadot_plus DeltaP", real=True)
# Per body (the fore one; the hind one mirrors it): vertical impulse dP at the hip; its moment about
# the COM is the hip's horizontal lever arm times dP. x is treated as fixed, as in (34a).
_lever = to_state(hip2[0] - com2[0])
_eqs = [
    sp.Eq(m * (yd_p - ydot), dP),  # (34b)
    sp.Eq(J * (thd_p - thetadot), dP * _lever),  # (34c)
    sp.Eq(m / 2 * yd_p**2 + J / 2 * thd_p**2, m / 2 * ydot**2 + J / 2 * thetadot**2),  # (35)
]
_roots = sp.solve(_eqs, [yd_p, thd_p, dP], dict=True)
_nontrivial = [r for r in _roots if sp.simplify(r[dP]) != 0]
assert len(_nontrivial) == 1, _roots
IMPACT_PAPER = sp.Matrix(
    [y, theta, sp.simplify(_nontrivial[0][yd_p]), sp.simplify(_nontrivial[0][thd_p])]
)

# --- Impact map from the constrained Lagrangian: M (qdot+ - qdot-) = Jc^T Lam, Jc qdot+ = -Jc qdot-
_q = sp.Matrix([y, theta])
_qd = sp.Matrix([ydot, thetadot])
CONTACT_JACOBIAN = sp.Matrix([HIP_HEIGHT]).jacobian(_q)
_qd_p = sp.Matrix([yd_p, thd_p])
_lam = sp.Symbol("Lambda", real=True)
_sol = sp.solve(
    list(MASS_MATRIX * (_qd_p - _qd) - CONTACT_JACOBIAN.T * _lam)
    + list(CONTACT_JACOBIAN * (_qd_p + _qd)),
    [yd_p, thd_p, _lam],
    dict=True,
)[0]
IMPACT_LAGRANGIAN = sp.Matrix([y, theta, sp.simplify(_sol[yd_p]), sp.simplify(_sol[thd_p])])


def whole_body_impulse(qplus):
    """Total vertical impulse from the ground, 2m (ydot+ - ydot-) (both bodies, as in (20))."""
    return sp.simplify(2 * m * (qplus[2] - ydot))


# --- Linearization about theta = thetadot = 0 (Sec. II-C) ---------------------------------------
_zero = {theta: 0, thetadot: 0}
_Q = sp.Matrix(STATE)
FLIGHT_RHS_LINEAR = sp.simplify(
    FLIGHT_RHS.subs(_zero) + FLIGHT_RHS.jacobian([theta, thetadot]).subs(_zero) * sp.Matrix([theta, thetadot])
)  # (4)
CONTACT_LINEAR = sp.simplify(CONTACT.subs(_zero) + sp.diff(CONTACT, theta).subs(_zero) * theta)  # (5)
H = sp.simplify(IMPACT_PAPER.jacobian(_Q).subs(_zero))  # (7)
H_LAGRANGIAN = sp.simplify(IMPACT_LAGRANGIAN.jacobian(_Q).subs(_zero))
OMEGA = sp.sqrt(-FLIGHT_RHS_LINEAR[3].diff(theta))  # omega^2 = 2 k_t / J
_eps = sp.Symbol("epsilon")
ENERGY_LINEAR = sp.expand(
    sp.series(ENERGY.subs({theta: _eps * theta, thetadot: _eps * thetadot}), _eps, 0, 3).removeO().subs(_eps, 1)
)  # first line of (18)

# --- Approximate periodic solution (Sec. III-A): solve (8) with (9) -------------------------------
n = sp.Symbol("n", integer=True, positive=True)
phi, tt = sp.symbols("phi t", real=True)
a, b, A, T = sp.symbols("a b A T", real=True)
w = sp.Symbol("omega", positive=True)
y_lin = -g / 2 * tt**2 + a * tt + b  # (9a)
th_lin = A * sp.cos(w * tt + phi)  # (9b)
q_lin = sp.Matrix([y_lin, th_lin, y_lin.diff(tt), th_lin.diff(tt)])
_q0, _qT = q_lin.subs(tt, 0), q_lin.subs(tt, T)
periodicity = _q0 - H.subs(OMEGA, w) * _qT  # (8)
# Row 1: y(0) = y(T), non-trivial root T > 0 -> (10b).
T_OF_A = [s for s in sp.solve(periodicity[0], T) if s != 0][0]
# Row 2: cos(phi) = cos(omega T + phi); its non-trivial branch omega T + phi = 2 n pi - phi -> (13).
T_PERIOD = (2 * n * sp.pi - 2 * phi) / w
assert sp.simplify(periodicity[1].subs(T, T_PERIOD)) == 0
A_SOL = sp.solve(sp.Eq(T_OF_A, T_PERIOD), a)[0]  # (14)
AMP = sp.solve(periodicity[2].subs(T, T_PERIOD).subs(a, A_SOL), A)[0]  # (15)
# Row 4 then holds identically: (8) has rank 3 on the family.
assert sp.simplify(periodicity[3].subs(T, T_PERIOD).subs({a: A_SOL, A: AMP})) == 0
# b from the linearized contact condition (5) at t = 0 (r(q(T)) = 0 and q(0) = q(T) in position).
B_SOL = sp.solve(CONTACT_LINEAR.subs({y: _q0[0], theta: _q0[1]}).subs({a: A_SOL, A: AMP}), b)[0]  # (16)
_family = {a: A_SOL, A: AMP, b: B_SOL, T: T_PERIOD}
Y_APPROX = y_lin.subs(_family)  # (17a)
THETA_APPROX = th_lin.subs(_family)  # (17b)
Q_APPROX = sp.Matrix([Y_APPROX, THETA_APPROX, Y_APPROX.diff(tt), THETA_APPROX.diff(tt)])
Q0_APPROX = Q_APPROX.subs(tt, 0)
QT_APPROX = Q_APPROX.subs(tt, T_PERIOD)
ENERGY_APPROX = sp.simplify(ENERGY_LINEAR.subs(dict(zip(STATE, Q0_APPROX)))).subs(k_t, J * w**2 / 2)
ENERGY_APPROX = sp.simplify(ENERGY_APPROX)  # (18)
APEX_APPROX = sp.simplify(Y_APPROX.subs(tt, T_PERIOD / 2))  # (19)
IMPULSE_APPROX = sp.simplify(2 * m * (Q0_APPROX[2] - QT_APPROX[2]))  # (20)
# phi_E: E - 2 m g l = (m g^2 / omega^2) F(n, phi); E falls with k_t where F > 0 (22: F / (n pi - phi)).
F_ENERGY = sp.simplify((ENERGY_APPROX - 2 * m * g * l) * w**2 / (m * g**2))
PHI_E_CONDITION = sp.simplify(F_ENERGY / (n * sp.pi - phi))
# Rigid body at equal energy with y_r(0) = l:  m ydot_r(0)^2 = E - 2 m g l  (Sec. IV-B), so
# m ydot_r^2 - m ydot^2 = Gamma (23, 24).
GAMMA_APPROX = sp.simplify(ENERGY_APPROX - 2 * m * g * l - m * Q0_APPROX[2] ** 2)
GAMMA_SIGN = sp.simplify(GAMMA_APPROX * J * w**2 / (m**2 * g**2 * L**2 * (n * sp.pi - phi)))

# --- Stiff limit k_t -> oo with n / omega -> alpha (27)-(29) ----------------------------------------
alpha = sp.Symbol("alpha", positive=True)


def stiff_limit(expr):
    """lim expr as omega -> oo with n = alpha omega (n treated as continuous)."""
    nc = sp.Symbol("n_c", positive=True)
    return sp.simplify(sp.limit(expr.subs(n, nc).subs(nc, alpha * w), w, sp.oo))


Y_INF = stiff_limit(Y_APPROX)  # (27a)
YDOT_INF = stiff_limit(Y_APPROX.diff(tt))  # (27b)
# |theta| <= |A| and A -> 0: the limit of the amplitude times the (bounded) fast oscillation.
THETA_INF = stiff_limit(AMP) * sp.cos(w * tt + phi)  # (27c)
# thetadot = -A omega sin(omega t + phi): the amplitude -A omega has a limit, the fast phase has none.
THETADOT_INF_AMPLITUDE = stiff_limit(-AMP.subs(a, A_SOL) * w)
THETADOT_INF = THETADOT_INF_AMPLITUDE * sp.sin(w * tt + phi)  # (27d)
ENERGY_INF = stiff_limit(ENERGY_APPROX)  # E of (18) in the limit; cf. (28)
PERIOD_INF = stiff_limit(T_PERIOD)
# Equal energy with the rigid body (E = m ydot_r(0)^2 + 2 m g l): ydot_inf(0) / ydot_r(0)  (29)
YDOT_RATIO_INF = sp.simplify(YDOT_INF.subs(tt, 0) / sp.sqrt((ENERGY_INF - 2 * m * g * l) / m))

P = list(PARAMETER_SYMBOLS)
_state_in = ("q", STATE)


def functions():
    imp_paper = whole_body_impulse(IMPACT_PAPER)
    imp_lag = whole_body_impulse(IMPACT_LAGRANGIAN)
    fam = [("n", [n]), ("phi", [phi]), ("p", P)]
    sub_w = lambda e: e.subs(w, OMEGA)  # noqa: E731
    return [
        Fn("flight_rhs", "Flight dynamics (1a), (1b): qdot = f(q).", [_state_in, ("p", P)],
           [("qdot", FLIGHT_RHS)]),
        Fn("pitch_rhs", "Pitch dynamics (1b) alone, x = [theta, thetadot]: in flight it decouples from y.",
           [("x", [theta, thetadot]), ("p", P)], [("xdot", PITCH_RHS)]),
        Fn("ballistic", "y(t), ydot(t) in flight: (1a) solved in closed form from q(0) = q.",
           [_state_in, ("t", [BALLISTIC_T]), ("p", P)], [("y_ydot", BALLISTIC)]),
        Fn("mass_matrix", "M(q) and forcing f(q, qdot) of M qddot = f in flight.", [_state_in, ("p", P)],
           [("M", MASS_MATRIX), ("f", FORCING)]),
        Fn("contact", "Contact function r(q) = l - hip height (2); touchdown at r = 0.", [_state_in, ("p", P)],
           [("r", sp.Matrix([CONTACT]))]),
        Fn("contact_gradient", "dr/dq of the contact function (2).", [_state_in, ("p", P)],
           [("dr_dq", sp.Matrix([CONTACT]).jacobian(STATE))]),
        Fn("impact_paper", "Impact map (3) from (34), (35); impulse = 2m(ydot+ - ydot-).", [_state_in, ("p", P)],
           [("q_plus", IMPACT_PAPER), ("impulse", sp.Matrix([imp_paper]))]),
        Fn("impact_lagrangian", "Impact map M(q)(qdot+ - qdot-) = Jc^T Lam, Jc qdot+ = -Jc qdot-.",
           [_state_in, ("p", P)], [("q_plus", IMPACT_LAGRANGIAN), ("impulse", sp.Matrix([imp_lag]))]),
        Fn("energy", "Flight energy of the Lagrangian, T + V.", [_state_in, ("p", P)],
           [("E", sp.Matrix([ENERGY]))]),
        Fn("standing_energy", "E of the model at rest with both feet on the ground, and dE/dtheta: its minimum over "
           "theta is the energy floor of every orbit.", [("theta", [theta]), ("p", P)],
           [("E", sp.Matrix([STANDING_ENERGY])), ("dE_dtheta", sp.Matrix([STANDING_ENERGY.diff(theta)]))]),
        Fn("energy_linear", "Energy of the linearized model, first line of (18).", [_state_in, ("p", P)],
           [("E", sp.Matrix([ENERGY_LINEAR]))]),
        Fn("flight_rhs_linear", "Linearized flight dynamics (4).", [_state_in, ("p", P)],
           [("qdot", FLIGHT_RHS_LINEAR)]),
        Fn("contact_linear", "Linearized contact function (5).", [_state_in, ("p", P)],
           [("r", sp.Matrix([CONTACT_LINEAR]))]),
        Fn("impact_matrix", "Linearized impact maps: H of (7) and its constrained-Lagrangian twin.",
           [("p", P)], [("H", H), ("H_lagrangian", H_LAGRANGIAN)]),
        Fn("approx", "Approximate periodic solution (14)-(20), (22), (24) for (n, phi).", fam, [
            ("omega", sp.Matrix([OMEGA])),
            ("a", sp.Matrix([sub_w(A_SOL)])), ("b", sp.Matrix([sub_w(B_SOL)])),
            ("A", sp.Matrix([sub_w(AMP)])), ("T", sp.Matrix([sub_w(T_PERIOD)])),
            ("q0", Q0_APPROX.applyfunc(sub_w)), ("qT", QT_APPROX.applyfunc(sub_w)),
            ("E", sp.Matrix([sub_w(ENERGY_APPROX)])), ("h", sp.Matrix([sub_w(APEX_APPROX)])),
            ("impulse", sp.Matrix([sub_w(IMPULSE_APPROX)])), ("Gamma", sp.Matrix([sub_w(GAMMA_APPROX)])),
            ("phi_E_condition", sp.Matrix([PHI_E_CONDITION])), ("Gamma_sign", sp.Matrix([GAMMA_SIGN])),
        ]),
        Fn("approx_state", "State of the approximate periodic solution (17) at time t.",
           [("t", [tt])] + fam, [("q", Q_APPROX.applyfunc(sub_w))]),
        Fn("stiff_limit", "Limit k_t, n -> oo with n/omega -> alpha: (27), E of (18) and (29).",
           [("t", [tt]), ("alpha", [alpha]), ("phi", [phi]), ("p", P)],
           [("q", sp.Matrix([Y_INF, THETA_INF, YDOT_INF, THETADOT_INF]).applyfunc(sub_w)),
            ("T", sp.Matrix([PERIOD_INF])), ("E", sp.Matrix([ENERGY_INF])),
            ("ydot_ratio", sp.Matrix([YDOT_RATIO_INF]))]),
    ]


MODULE_DOC = (
    "Flexible body model (Fig. 1(b)): state q = [y, theta, ydot, thetadot], parameters p in the order "
    "of generated.parameters.NAMES."
)
