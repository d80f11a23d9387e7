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
"""
from __future__ import annotations

import sympy as sp
from sympy.physics.mechanics import LagrangesMethod, dynamicsymbols

from derive.common import PARAMETER_SYMBOLS, Fn, J, L, g, k_leg, k_t, l, m

t = dynamicsymbols._t
P = list(PARAMETER_SYMBOLS)
s1, s2 = sp.symbols("s1 s2", nonnegative=True)  # stance flags
f1, f2 = sp.symbols("foot1 foot2", real=True)  # foot x positions in stance
gam1, gam2 = sp.symbols("gamma1 gamma2", real=True)  # touchdown angles


def model(rigid: bool):
    """Everything the runtime needs for one model, as SymPy expressions in plain state symbols."""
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
    joint = sp.Matrix([xc_, yc_]) - L / 2 * (e2 - e1)
    com1, com2 = joint - L * e1, joint + L * e2
    assert sp.simplify((com1 + com2) / 2 - sp.Matrix([xc_, yc_])) == sp.zeros(2, 1)
    hip1, hip2 = com1 - L * e1, com2 + L * e2
    kin = sum((m / 2 * c.diff(t).dot(c.diff(t)) for c in (com1, com2)), sp.S.Zero)
    kin += J / 2 * (th1_.diff(t) ** 2 + th2_.diff(t) ** 2)
    legs = []
    for hip, foot, s in ((hip1, f1, s1), (hip2, f2, s2)):
        d = hip - sp.Matrix([foot, 0])
        legs.append((sp.sqrt(d.dot(d)), d, s))
    pot = m * g * (com1[1] + com2[1]) + k_t / 2 * (th2_ - th1_) ** 2
    pot += sum((s * k_leg / 2 * (l - length) ** 2 for length, _, s in legs), sp.S.Zero)
    lm = LagrangesMethod(kin - pot, coords)
    lm.form_lagranges_equations()
    M = to_state(lm.mass_matrix).applyfunc(sp.simplify)
    f = to_state(lm.forcing)
    x = list(qs) + list(qds)
    hips = sp.Matrix([to_state(hip1[0]), to_state(hip1[1]), to_state(hip2[0]), to_state(hip2[1])])
    hip_vel = sp.Matrix([to_state(h.diff(t)) for h in (hip1[0], hip1[1], hip2[0], hip2[1])])
    lengths = sp.Matrix([to_state(length) for length, _, _ in legs])
    length_rates = sp.Matrix([to_state(length.diff(t)) for length, _, _ in legs])
    # Ground reaction force on the leg's hip (the force the ground exerts through the leg).
    grf = []
    for length, d, s in legs:
        force = s * k_leg * (l - length) * d / length
        grf += [to_state(force[0]), to_state(force[1])]
    grf = sp.Matrix(grf)
    touchdown = sp.Matrix([hips[1] - l * sp.cos(gam1), hips[3] - l * sp.cos(gam2)])  # hip height = l cos(gamma)
    swing_feet = sp.Matrix([hips[0] + l * sp.sin(gam1), hips[2] + l * sp.sin(gam2)])  # foot x at touchdown
    energy = sp.simplify(to_state(kin)) + to_state(pot)
    return dict(x=x, qs=qs, qds=qds, M=M, f=f, hips=hips, hip_vel=hip_vel, lengths=lengths,
                length_rates=length_rates, grf=grf, touchdown=touchdown, swing_feet=swing_feet, energy=energy,
                kinetic=sp.simplify(to_state(kin)), coms=sp.Matrix([to_state(c) for c in (*com1, *com2)]))


FLEX = model(rigid=False)
RIGID = model(rigid=True)

# Apex section of Sec. IV-C: ydot_c = 0, posture (31) theta2 = -theta1, thetadot2 = thetadot1, and
# E_0 = 2 m g y_c + 2 k_t theta1^2 given; y_c from E_0.
E0, th1a, xdot_a, thd1_a = sp.symbols("E_0 theta1_apex xdot_c thetadot1", real=True)
_yc_of_E0 = sp.solve(sp.Eq(2 * m * g * sp.Symbol("Y") + 2 * k_t * th1a**2, E0), sp.Symbol("Y"))[0]
APEX_STATE = sp.Matrix([0, _yc_of_E0, th1a, -th1a, xdot_a, 0, thd1_a, thd1_a])
APEX_STATE_RIGID = sp.Matrix([0, (E0 / (2 * m * g)), 0, xdot_a, 0, thd1_a])  # theta1 = theta2 = 0 at (31)
_sym_flight = {s1: 0, s2: 0}
ENERGY_AT_APEX = sp.simplify(FLEX["energy"].subs(_sym_flight).subs(dict(zip(FLEX["x"], APEX_STATE))))  # (32)


def functions(mdl, tag):
    x, nx = mdl["x"], len(mdl["x"])
    state = ("x", x)
    feet = ("feet", [f1, f2])
    stance = ("stance", [s1, s2])
    gam = ("gamma", [gam1, gam2])
    pp = ("p", P)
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
    apex = APEX_STATE if nx == 8 else APEX_STATE_RIGID
    out.append(Fn("apex_state", "Apex state of Sec. IV-C from (theta1, E_0, xdot_c, thetadot1) under (31).",
                  [("theta1", [th1a]), ("E0", [E0]), ("xdot", [xdot_a]), ("thetadot1", [thd1_a]), pp],
                  [("x", apex)]))
    return out


MODULE_DOC = (
    "Bounding gait model (Fig. 1(a)): state x = [x_c, y_c, theta1, theta2, and their rates], "
    "parameters p as in generated.parameters."
)
RIGID_DOC = "Rigid body bounding model (joint locked): state x = [x_c, y_c, theta, and their rates]."
