"""The paper's printed equations, transcribed by hand from ../shared/paper/ (Kamimura et al. 2018).

Typed from the paper, not from derive/: each name is the equation number. Where the printed text is
plainly a text-conversion slip ('q' for g in (1a), (10b); 'c' for omega in (20)), the transcription
reads the intended symbol; the slips are listed in the README's errata. Printed forms that disagree
with the mathematics are kept as printed, with the suffix _printed, so that the tests can show the
disagreement; their corrected forms carry the suffix _corrected.
"""
import sympy as sp

k_t, m, J, L, l, g = sp.symbols("k_t m J L l g", positive=True)
y, theta, ydot, thetadot = sp.symbols("y theta ydot thetadot", real=True)
yddot, thetaddot = sp.symbols("yddot thetaddot", real=True)
n = sp.Symbol("n", integer=True, positive=True)
phi, t = sp.symbols("phi t", real=True)
alpha = sp.Symbol("alpha", positive=True)
omega = sp.sqrt(2 * k_t / J)  # below (4)

# (1a), (1b) as equations lhs = rhs, solved for the accelerations.
eq1a = sp.Eq(2 * m * yddot, -2 * m * g)
eq1b = sp.Eq((2 * m * L**2 * sp.sin(theta) ** 2 + 2 * J) * thetaddot,
             -4 * k_t * theta - m * L**2 * thetadot**2 * sp.sin(2 * theta))
lagrangian = m * (L**2 * thetadot**2 * sp.sin(theta) ** 2 + ydot**2) + J * thetadot**2 - 2 * m * g * y - 2 * k_t * theta**2

r2 = l - y - L * sp.sin(theta)  # (2)

_c = sp.cos(theta)
_den = J + m * L**2 * _c**2
ydot_plus3a = -(J - m * L**2 * _c**2) / _den * ydot - 2 * J * L * _c / _den * thetadot  # (3a)
thetadot_plus3b = -2 * m * L * _c / _den * ydot + (J - m * L**2 * _c**2) / _den * thetadot  # (3b)

yddot4a = -g  # (4a)
thetaddot4b = -omega**2 * theta  # (4b)
r5 = l - y - L * theta  # (5)
H7 = sp.Matrix([
    [1, 0, 0, 0],
    [0, 1, 0, 0],
    [0, 0, -(J - m * L**2) / (J + m * L**2), -2 * J * L / (J + m * L**2)],
    [0, 0, -2 * m * L / (J + m * L**2), (J - m * L**2) / (J + m * L**2)],
])  # (7)

# Sec. III-A on the periodic solution: (10)-(17) in terms of n and phi.
T13 = (2 * n * sp.pi - 2 * phi) / omega  # (13), (17c)
a14 = g * (n * sp.pi - phi) / omega  # (14)
A15 = -m * g * L * (n * sp.pi - phi) / (J * omega**2 * sp.sin(phi))  # (15)
b16 = m * g * L**2 * (n * sp.pi - phi) / (J * omega**2 * sp.tan(phi)) + l  # (16)
y17a = -g / 2 * t**2 + g * (n * sp.pi - phi) / omega * t + m * g * L**2 * (n * sp.pi - phi) / (J * omega**2 * sp.tan(phi)) + l
theta17b = -m * g * L * (n * sp.pi - phi) / (J * omega**2 * sp.sin(phi)) * sp.cos(omega * t + phi)
T17c = 2 * (n * sp.pi - phi) / omega


def ydot_of(expr_t):
    return sp.diff(expr_t, t)


# (10a): ydot*(T) = -ydot*(0);  (10b): T = 2 ydot*(0) / g;  (11): ydot*(T) = J/(mL) thetadot(T);
# (12): thetadot*(T) = -thetadot*(0).  Written as residuals that must vanish on (17).
def residuals_10_to_12(q0, qT, T):
    return {
        "10a": qT[2] + q0[2],
        "10b": T - 2 * q0[2] / g,
        "11": qT[2] - J / (m * L) * qT[3],
        "12": qT[3] + q0[3],
    }


E18 = m * g**2 / omega**2 * (
    (1 + m * L**2 / J + m * L**2 / (J * sp.tan(phi) ** 2)) * (n * sp.pi - phi) ** 2
    + 2 * m * L**2 / (J * sp.tan(phi)) * (n * sp.pi - phi)
) + 2 * m * g * l  # (18)
E18_first_line = lambda yd, thd, y0, th0: m * yd**2 + J * thd**2 + 2 * m * g * y0 + 2 * k_t * th0**2  # noqa: E731
h19 = g * (n * sp.pi - phi) ** 2 / (2 * omega**2) + m * g * L**2 * (n * sp.pi - phi) / (J * omega**2 * sp.tan(phi)) + l
dp20 = 4 * m * g * (n * sp.pi - phi) / omega  # (20), read with omega for the printed 'c'
dp20_2mgT = 2 * m * g * T13
dp21_printed = lambda h, y0: 4 * m * sp.sqrt(g * (h - y0))  # noqa: E731  (21) as printed
dp21_corrected = lambda h, y0: 4 * m * sp.sqrt(2 * g * (h - y0))  # noqa: E731
h_minus_y0 = g * (n * sp.pi - phi) ** 2 / (2 * omega**2)  # below (21)

# (22) as printed has tan(phi_E) in its first bracket; (18) gives tan(phi_E)**2 there.
phiE22_printed = (1 + m * L**2 / J + m * L**2 / (J * sp.tan(phi))) * (sp.pi - phi) + 2 * m * L**2 / (J * sp.tan(phi))
phiE22_corrected = (1 + m * L**2 / J + m * L**2 / (J * sp.tan(phi) ** 2)) * (sp.pi - phi) + 2 * m * L**2 / (J * sp.tan(phi))

Gamma24_closed = m**2 * g**2 * L**2 / (J * omega**2) * (
    (1 + 1 / sp.tan(phi) ** 2) * (n * sp.pi - phi) ** 2 + 2 / sp.tan(phi) * (n * sp.pi - phi)
)  # (24), second line
Gamma24_first_line_printed = lambda thd0, th0, y0: J * thd0**2 + 2 * k_t * th0**2 - 2 * m * g * (y0 - l)  # noqa: E731
Gamma24_first_line_corrected = lambda thd0, th0, y0: J * thd0**2 + 2 * k_t * th0**2 + 2 * m * g * (y0 - l)  # noqa: E731

# (27): the limit n, omega -> oo with n / omega -> alpha.
y27a = -g / 2 * t**2 + g * sp.pi * alpha * t + l
ydot27b = -g * t + g * sp.pi * alpha
theta27c = sp.S.Zero
thetadot27d_printed = m * g * L * sp.pi * alpha / (J * sp.sin(phi)) * sp.sin(omega * t)
thetadot27d_corrected = m * g * L * sp.pi * alpha / (J * sp.sin(phi)) * sp.sin(omega * t + phi)
T27 = 2 * sp.pi * alpha  # "T -> 2 pi alpha"
E28_printed = (J + m * L**2) / J * m * g**2 * sp.pi**2 * alpha**2 + 2 * m * g * l  # (28), left side
ydot_ratio29_printed = sp.sqrt(J / (J + m * L**2))  # (29): ydot_inf(0) / ydot_r(0)

# Rigid body model (Sec. IV-B).
E_rigid = lambda ydr, yr: m * ydr**2 + 2 * m * g * yr  # noqa: E731
dp_rigid = lambda ydr: 4 * m * ydr  # noqa: E731

PAPER = {"m": 18.4, "J": 0.18, "L": 0.19, "l": 0.57, "k_leg": 8000.0, "g": 9.81}
