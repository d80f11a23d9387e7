"""The bounding gait model of Fig. 1(a) (Sec. II-A, IV-C), derived from its kinematics.

Two rigid bodies, hind (1) and fore (2), mass m and inertia J each, length 2L, joined at one end by
a torsional spring k_t on theta2 - theta1; a massless spring leg (k_leg, natural length l) at the
other end of each body, at distance L from its COM.

Generalized coordinates q = [x_c, y_c, theta1, theta2]: the whole-body COM (the midpoint of the two
COMs) and the paper's pitch angles, counter-clockwise positive. The paper's x_i, y_i are the COMs:
(x_1, y_1) = joint - L (cos theta1, sin theta1), (x_2, y_2) = joint + L (cos theta2, sin theta2),
with the joint at (x_c, y_c) - (L/2) (cos theta2 - cos theta1, sin theta2 - sin theta1).
State x = [q, qdot]. A leg i in stance has its foot pinned at (foot_i, 0) and pushes along itself
with k_leg (l - length_i); in swing it is massless and holds its touchdown angle gamma_i, measured
from the downward vertical, positive with the foot ahead of the hip. The stance flags s_i in {0, 1}
select the phase (flight, hind stance, fore stance, double stance).

The rigid body counterpart (Fig. 7's dotted lines) locks the joint straight (theta1 = theta2 =
theta): one body of mass 2m and inertia 2J + 2mL^2 about its COM, the same legs; q = [x_c, y_c, theta].

Fore/hind asymmetry (the paper's future work, Sec. VI): the same derivation with the hind (1) and fore (2)
bodies and legs each given their own m_i, J_i, L_i, l_i, k_leg_i (generated.parameters.GAIT_NAMES), and each
hip at its own distance D_i from its body's COM along the body, the joint at L_i (hip offset: a common robot
layout has D_i < L_i; D_i = L_i is the paper's model). Nothing else moves: E_0 and the apex section keep
their meaning (the COM's height and the spring at the apex; the hips enter only the legs). q is
still the whole-body COM and the pitch angles; the joint sits at
(x_c, y_c) + (m1 L1 e1 - m2 L2 e2) / (m1 + m2), e_i = (cos theta_i, sin theta_i).
"""
from __future__ import annotations

import sympy as sp
from sympy.physics.mechanics import LagrangesMethod, dynamicsymbols

from derive.common import GAIT_PARAMETER_SYMBOLS, PARAMETER_SYMBOLS, Fn, J, L, g, k_leg, k_t, l, m

t = dynamicsymbols._t
P = list(PARAMETER_SYMBOLS)
P_ASYM = list(GAIT_PARAMETER_SYMBOLS)
_, m1, m2, J1, J2, L1, L2, l1, l2, k_leg1, k_leg2, _g, D1, D2 = P_ASYM
s1, s2 = sp.symbols("s1 s2", nonnegative=True)  # stance flags
f1, f2 = sp.symbols("foot1 foot2", real=True)  # foot x positions in stance
gam1, gam2 = sp.symbols("gamma1 gamma2", real=True)  # touchdown angles


def model(rigid: bool, asymmetric: bool = False):
    """Everything the runtime needs for one model, as SymPy expressions in plain state symbols."""
    if asymmetric:
        ms, Js, Ls, ls, ks, grav, kt = (m1, m2), (J1, J2), (L1, L2), (l1, l2), (k_leg1, k_leg2), _g, P_ASYM[0]
        Ds = (D1, D2)
    else:
        ms, Js, Ls, ls, ks, grav, kt = (m, m), (J, J), (L, L), (l, l), (k_leg, k_leg), g, k_t
        Ds = Ls  # the paper's layout: each hip at the body's far end, L from its COM
    if rigid:
        xc_, yc_, th_ = dynamicsymbols("x_c y_c theta")
        th1_, th2_ = th_, th_
        coords = [xc_, yc_, th_]
        names = ["x_c", "y_c", "theta"]
    else:
        xc_, yc_, th1_, th2_ = dynamicsymbols("x_c y_c theta1 theta2")
        coords = [xc_, yc_, th1_, th2_]
        names = ["x_c", "y_c", "theta1", "theta2"]
    qs = sp.symbols(names, real=True)
    qds = sp.symbols([nm + "dot" for nm in names], real=True)

    def to_state(e):
        e = sp.sympify(e)
        e = e.subs({c.diff(t): v for c, v in zip(coords, qds)})
        return e.subs({c: v for c, v in zip(coords, qs)})

    e1 = sp.Matrix([sp.cos(th1_), sp.sin(th1_)])
    e2 = sp.Matrix([sp.cos(th2_), sp.sin(th2_)])
    total = ms[0] + ms[1]
    joint = sp.Matrix([xc_, yc_]) + (ms[0] * Ls[0] * e1 - ms[1] * Ls[1] * e2) / total
    com1, com2 = joint - Ls[0] * e1, joint + Ls[1] * e2
    assert (ms[0] * com1 + ms[1] * com2 - total * sp.Matrix([xc_, yc_])).applyfunc(sp.cancel) == sp.zeros(2, 1)
    hip1, hip2 = com1 - Ds[0] * e1, com2 + Ds[1] * e2
    kin = sum((mi / 2 * c.diff(t).dot(c.diff(t)) for mi, c in zip(ms, (com1, com2))), sp.S.Zero)
    kin += Js[0] / 2 * th1_.diff(t) ** 2 + Js[1] / 2 * th2_.diff(t) ** 2
    legs = []
    for hip, foot, s, k_i, l_i in ((hip1, f1, s1, ks[0], ls[0]), (hip2, f2, s2, ks[1], ls[1])):
        d = hip - sp.Matrix([foot, 0])
        legs.append((sp.sqrt(d.dot(d)), d, s, k_i, l_i))
    pot = grav * (ms[0] * com1[1] + ms[1] * com2[1]) + kt / 2 * (th2_ - th1_) ** 2
    pot += sum((s * k_i / 2 * (l_i - length) ** 2 for length, _, s, k_i, l_i in legs), sp.S.Zero)
    lm = LagrangesMethod(kin - pot, coords)
    lm.form_lagranges_equations()
    angles = sorted({a for a in qs if a.name.startswith("theta")}, key=str)

    def tidy(e):
        """sin^2 + cos^2 = 1 applied by substitution after expansion: deterministic and fast, where
        sp.simplify takes from seconds to minutes depending on the hash seed's term order."""
        e = sp.expand(e)
        return sp.expand(e.subs({sp.sin(a) ** 2: 1 - sp.cos(a) ** 2 for a in angles}))

    M = to_state(lm.mass_matrix).applyfunc(tidy)
    f = to_state(lm.forcing)
    x = list(qs) + list(qds)
    hips = sp.Matrix([to_state(hip1[0]), to_state(hip1[1]), to_state(hip2[0]), to_state(hip2[1])])
    hip_vel = sp.Matrix([to_state(h.diff(t)) for h in (hip1[0], hip1[1], hip2[0], hip2[1])])
    lengths = sp.Matrix([to_state(leg[0]) for leg in legs])
    length_rates = sp.Matrix([to_state(leg[0].diff(t)) for leg in legs])
    # Ground reaction force on the leg's hip (the force the ground exerts through the leg).
    grf = []
    for length, d, s, k_i, l_i in legs:
        force = s * k_i * (l_i - length) * d / length
        grf += [to_state(force[0]), to_state(force[1])]
    grf = sp.Matrix(grf)
    touchdown = sp.Matrix([hips[1] - ls[0] * sp.cos(gam1), hips[3] - ls[1] * sp.cos(gam2)])  # hip height = l cos(gamma)
    swing_feet = sp.Matrix([hips[0] + ls[0] * sp.sin(gam1), hips[2] + ls[1] * sp.sin(gam2)])  # foot x at touchdown
    kinetic = tidy(to_state(kin))
    energy = kinetic + to_state(pot)
    return dict(x=x, qs=qs, qds=qds, M=M, f=f, p=P_ASYM if asymmetric else P, hips=hips, hip_vel=hip_vel, lengths=lengths,
                length_rates=length_rates, grf=grf, touchdown=touchdown, swing_feet=swing_feet, energy=energy,
                kinetic=kinetic, coms=sp.Matrix([to_state(c) for c in (*com1, *com2)]))


FLEX = model(rigid=False)
RIGID = model(rigid=True)
FLEX_ASYM = model(rigid=False, asymmetric=True)
RIGID_ASYM = model(rigid=True, asymmetric=True)

# Apex section of Sec. IV-C: ydot_c = 0, posture (31) theta2 = -theta1, thetadot2 = thetadot1, and
# E_0 = 2 m g y_c + 2 k_t theta1^2 given; y_c from E_0.
E0, th1a, xdot_a, thd1_a = sp.symbols("E_0 theta1_apex xdot_c thetadot1", real=True)
_yc_of_E0 = sp.solve(sp.Eq(2 * m * g * sp.Symbol("Y") + 2 * k_t * th1a**2, E0), sp.Symbol("Y"))[0]
APEX_STATE = sp.Matrix([0, _yc_of_E0, th1a, -th1a, xdot_a, 0, thd1_a, thd1_a])
APEX_STATE_RIGID = sp.Matrix([0, (E0 / (2 * m * g)), 0, xdot_a, 0, thd1_a])  # theta1 = theta2 = 0 at (31)
_sym_flight = {s1: 0, s2: 0}
ENERGY_AT_APEX = sp.simplify(FLEX["energy"].subs(_sym_flight).subs(dict(zip(FLEX["x"], APEX_STATE))))  # (32)

# Without the reversor the apex has no posture (31): theta1, theta2 and thetadot2 are free and E_0, the
# potential energy there as in (32), gives y_c. The rigid body's pitch theta is free likewise.
th2a, thd2_a = sp.symbols("theta2_apex thetadot2", real=True)
_M = m1 + m2
APEX_STATE_ASYM = sp.Matrix([0, (E0 - P_ASYM[0] / 2 * (th2a - th1a) ** 2) / (_M * _g), th1a, th2a, xdot_a, 0, thd1_a,
                             thd2_a])
APEX_STATE_RIGID_ASYM = sp.Matrix([0, E0 / (_M * _g), th1a, xdot_a, 0, thd1_a])

# The floor of E_0: the apex (31) at which both hips stand at height l, so that vertical legs (the hops
# every branch starts from) just touch the ground; its minimum over theta1 is the domain's lower bound.
_apex_hips = FLEX["hips"].subs(dict(zip(FLEX["x"], APEX_STATE)))
assert sp.simplify(_apex_hips[1] - _apex_hips[3]) == 0  # (31): both hips at one height
VERTICAL_LEG_FLOOR = sp.solve(sp.Eq(_apex_hips[1], l), E0)[0]


def functions(mdl, tag):
    x, nx = mdl["x"], len(mdl["x"])
    state = ("x", x)
    feet = ("feet", [f1, f2])
    stance = ("stance", [s1, s2])
    gam = ("gamma", [gam1, gam2])
    pp = ("p", mdl["p"])
    out = [
        Fn("dynamics", f"M(q) qddot = f(q, qdot) of the {tag}, legs in stance where the flags say.",
           [state, pp, feet, stance], [("M", mdl["M"]), ("f", mdl["f"])]),
        Fn("legs", "Hips [x1, y1, x2, y2], their velocities, leg lengths and their rates (feet pinned).",
           [state, pp, feet], [("hips", mdl["hips"]), ("hip_velocities", mdl["hip_vel"]),
                               ("lengths", mdl["lengths"]), ("length_rates", mdl["length_rates"])]),
        Fn("touchdown", "Touchdown guards hip_y - l cos(gamma_i) and the feet's x at touchdown.",
           [state, pp, gam], [("guards", mdl["touchdown"]), ("feet", mdl["swing_feet"])]),
        Fn("grf", "Ground reaction forces [F1x, F1y, F2x, F2y] = s_i k_leg (l - length_i) along leg i.",
           [state, pp, feet, stance], [("F", mdl["grf"])]),
        Fn("energy", "Total energy E_b: kinetic + gravity + body spring + loaded leg springs.",
           [state, pp, feet, stance], [("E", sp.Matrix([mdl["energy"]]))]),
        Fn("coms", "COMs of the hind and fore bodies [x1, y1, x2, y2] (the paper's x_i, y_i).",
           [state, pp], [("coms", mdl["coms"])]),
    ]
    inputs = [("theta1", [th1a]), ("E0", [E0]), ("xdot", [xdot_a]), ("thetadot1", [thd1_a]), pp]
    if mdl["p"] is P:
        apex = APEX_STATE if nx == 8 else APEX_STATE_RIGID
        out.append(Fn("apex_state", "Apex state of Sec. IV-C from (theta1, E_0, xdot_c, thetadot1) under (31).",
                      inputs, [("x", apex)]))
        if nx == 8:
            out.append(Fn("vertical_leg_floor", "E_0 of the apex (31) with both hips at height l (vertical legs "
                          "touching the ground), and dE_0/dtheta1: its minimum over theta1 is the floor of E_0.",
                          [("theta1", [th1a]), pp], [("E0", sp.Matrix([VERTICAL_LEG_FLOOR])),
                                                     ("dE0", sp.Matrix([VERTICAL_LEG_FLOOR.diff(th1a)]))]))
    elif nx == 8:
        out.append(Fn("apex_state", "Apex state (ydot_c = 0) from theta1, E_0, xdot_c, thetadot1 and the free "
                      "[theta2, thetadot2] (no posture (31) without the reversor).",
                      inputs + [("rest", [th2a, thd2_a])], [("x", APEX_STATE_ASYM)]))
    else:
        out.append(Fn("apex_state", "Apex state (ydot_c = 0) from the pitch theta (free), E_0, xdot_c, thetadot.",
                      inputs, [("x", APEX_STATE_RIGID_ASYM)]))
    return out


MODULE_DOC = (
    "Bounding gait model (Fig. 1(a)): state x = [x_c, y_c, theta1, theta2, and their rates], "
    "parameters p as in generated.parameters."
)
RIGID_DOC = "Rigid body bounding model (joint locked): state x = [x_c, y_c, theta, and their rates]."
ASYM_DOC = (
    "Bounding gait model with fore/hind asymmetry: state x = [x_c, y_c, theta1, theta2, and their rates], "
    "parameters p as in generated.parameters.GAIT_NAMES."
)
RIGID_ASYM_DOC = ("Rigid body bounding model with fore/hind asymmetry (joint locked): state x = [x_c, y_c, theta, "
                  "and their rates], parameters p as in generated.parameters.GAIT_NAMES.")
