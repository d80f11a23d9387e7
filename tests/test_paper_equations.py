"""derive/ reproduces the paper's printed equations (tests/paper.py), equation by equation.

Small expressions are compared symbolically; the rest numerically at 100 random points to 1e-12.
Printed equations that are wrong are asserted to disagree, and the correct form is shown to hold:
those tests are named test_erratum_* and listed in the README's errata.
"""
import numpy as np
import pytest
import sympy as sp

from tests import paper as P
from tests.lazy import LazyModule

D = LazyModule("derive.flexible")
R = LazyModule("derive.rigid")
pytestmark = pytest.mark.xdist_group("derive")  # with tests/test_generated.py: one worker imports derive/

RNG = np.random.default_rng(20181)
RANGES = {
    "k_t": (50, 2000), "m": (5, 40), "J": (0.05, 0.5), "L": (0.1, 0.3), "l": (0.3, 1.0), "g": (9.0, 10.5),
    "y": (0.3, 1.0), "theta": (-1.0, 1.0), "ydot": (-3, 3), "thetadot": (-20, 20),
    "phi": (0.1, 3.0), "t": (0.0, 0.3), "alpha": (0.001, 0.05),
}


def sample_points(count=100):
    pts = []
    for _ in range(count):
        pt = {name: RNG.uniform(*rng) for name, rng in RANGES.items()}
        pt["n"] = int(RNG.integers(1, 4))
        pts.append(pt)
    return pts


POINTS = sample_points()


def to_paper(expr):
    """Derived expressions use a symbol omega where the paper writes sqrt(2 k_t / J)."""
    return sp.sympify(expr).subs(D.w, P.omega)


def numeric_close(lhs, rhs, rtol=1e-12, points=POINTS):
    lhs, rhs = to_paper(lhs), to_paper(rhs)
    syms = sorted((lhs.free_symbols | rhs.free_symbols), key=str)
    f = sp.lambdify(syms, lhs - rhs, "mpmath")
    scale = sp.lambdify(syms, sp.Abs(lhs) + sp.Abs(rhs), "mpmath")
    worst = 0.0
    for pt in points:
        args = [pt[str(s)] for s in syms]
        worst = max(worst, float(abs(f(*args))) / max(1.0, float(scale(*args))))
    assert worst <= rtol, f"max relative difference {worst:.3e}"
    return worst


def symbolic_equal(lhs, rhs):
    assert sp.simplify(to_paper(lhs) - to_paper(rhs)) == 0


def test_eq1_lagrangian_and_flight_equations():
    symbolic_equal(D.LAGRANGIAN, P.lagrangian)
    acc_1a = sp.solve(P.eq1a, P.yddot)[0]
    acc_1b = sp.solve(P.eq1b, P.thetaddot)[0]
    symbolic_equal(D.FLIGHT_RHS[2], acc_1a)
    symbolic_equal(D.FLIGHT_RHS[3], acc_1b)


def test_eq2_contact_condition():
    symbolic_equal(D.CONTACT, P.r2)


def test_eq3_impact_map_from_momentum_and_energy():
    symbolic_equal(D.IMPACT_PAPER[2], P.ydot_plus3a)
    symbolic_equal(D.IMPACT_PAPER[3], P.thetadot_plus3b)


def test_eq4_eq5_eq7_linearization():
    symbolic_equal(D.FLIGHT_RHS_LINEAR[2], P.yddot4a)
    symbolic_equal(D.FLIGHT_RHS_LINEAR[3], P.thetaddot4b)
    symbolic_equal(D.OMEGA, P.omega)
    symbolic_equal(D.CONTACT_LINEAR, P.r5)
    assert sp.simplify(D.H - P.H7) == sp.zeros(4, 4)


def test_eq10_to_eq12_hold_on_the_derived_solution():
    for name, res in P.residuals_10_to_12(D.Q0_APPROX, D.QT_APPROX, D.T_PERIOD).items():
        assert sp.simplify(to_paper(res)) == 0, name


def test_eq13_to_eq17_periodic_solution():
    symbolic_equal(D.T_PERIOD, P.T13)
    symbolic_equal(D.A_SOL, P.a14)
    symbolic_equal(D.AMP, P.A15)
    symbolic_equal(D.B_SOL, P.b16)
    symbolic_equal(D.Y_APPROX, P.y17a)
    symbolic_equal(D.THETA_APPROX, P.theta17b)
    symbolic_equal(D.T_PERIOD, P.T17c)


def test_eq18_energy():
    numeric_close(D.ENERGY_APPROX, P.E18)
    q0 = [to_paper(e) for e in D.Q0_APPROX]
    numeric_close(D.ENERGY_APPROX, P.E18_first_line(q0[2], q0[3], q0[0], q0[1]))
    # second line of (18): the energy at T/2, where both velocities vanish
    qh = [to_paper(e) for e in D.Q_APPROX.subs(D.tt, D.T_PERIOD / 2)]
    assert sp.simplify(qh[2]) == 0 and sp.simplify(qh[3].subs(P.n, 1)) == 0
    numeric_close(D.ENERGY_APPROX, 2 * P.m * P.g * qh[0] + 2 * P.k_t * qh[1] ** 2)


def test_eq19_apex_height():
    numeric_close(D.APEX_APPROX, P.h19)
    numeric_close(D.APEX_APPROX - D.Q0_APPROX[0], P.h_minus_y0)


def test_eq20_impulse():
    symbolic_equal(D.IMPULSE_APPROX, P.dp20)
    symbolic_equal(D.IMPULSE_APPROX, P.dp20_2mgT)


def test_eq24_gamma_closed_form():
    numeric_close(D.GAMMA_APPROX, P.Gamma24_closed)


def test_eq22_phi_E_condition_is_the_zero_of_dE_dkt():
    # E falls with k_t exactly where the derived condition is positive (22 with n = 1).
    dE = sp.diff(to_paper(D.ENERGY_APPROX), P.k_t)
    ratio = sp.simplify(dE / to_paper(D.PHI_E_CONDITION))
    for pt in POINTS[:20]:
        assert float(ratio.subs({s: pt[str(s)] for s in ratio.free_symbols})) < 0
    numeric_close(D.PHI_E_CONDITION.subs(D.n, 1), P.phiE22_corrected)


def test_eq27_stiff_limit():
    symbolic_equal(D.Y_INF, P.y27a)
    symbolic_equal(D.YDOT_INF, P.ydot27b)
    symbolic_equal(D.THETA_INF, P.theta27c)
    symbolic_equal(D.PERIOD_INF, P.T27)
    symbolic_equal(D.THETADOT_INF, P.thetadot27d_corrected)


def test_eq28_eq29_hold_at_phi_half_pi():
    at = {P.phi: sp.pi / 2}
    symbolic_equal(D.ENERGY_INF.subs(at), P.E28_printed)
    symbolic_equal(D.YDOT_RATIO_INF.subs(at), P.ydot_ratio29_printed)
    # (30): the flexible model's impulse stays below the rigid body's, for every phi
    for pt in POINTS:
        assert float(D.YDOT_RATIO_INF.subs({s: pt[str(s)] for s in D.YDOT_RATIO_INF.free_symbols})) < 1


def test_rigid_body_energy_and_impulse():
    symbolic_equal(R.ENERGY, P.E_rigid(R.ydot_r, R.y_r))
    symbolic_equal(R.PERIODIC_IMPULSE, P.dp_rigid(R.YDOT0))
    symbolic_equal(R.INERTIA, 2 * P.J + 2 * P.m * P.L**2)


def test_eq23_gamma_is_the_rigid_minus_flexible_kinetic_term():
    # E = E_r with y_r(0) = l: m ydot_r^2 - m ydot^2 = Gamma, with ydot_r from the rigid body derivation.
    ydr0 = R.YDOT0.subs(R.E, to_paper(D.ENERGY_APPROX))
    numeric_close(P.m * ydr0**2 - P.m * to_paper(D.Q0_APPROX[2]) ** 2, P.Gamma24_closed)


# ---- errata: the printed form disagrees with the derivation; numbers show which is right ----------

def _pt_subs(expr, pt):
    return float(to_paper(expr).subs({s: pt[str(s)] for s in to_paper(expr).free_symbols}))


def test_erratum_eq21_impulse_from_apex_height_misses_a_factor_two():
    h, y0 = D.APEX_APPROX, D.Q0_APPROX[0]
    numeric_close(D.IMPULSE_APPROX, P.dp21_corrected(to_paper(h), to_paper(y0)))
    for pt in POINTS[:10]:
        printed = _pt_subs(P.dp21_printed(to_paper(h), to_paper(y0)), pt)
        derived = _pt_subs(D.IMPULSE_APPROX, pt)
        assert derived / printed == pytest.approx(np.sqrt(2), rel=1e-12)


def test_erratum_eq22_phi_E_needs_tan_squared():
    num = {P.m: 18.4, P.J: 0.18, P.L: 0.19}
    printed = sp.nsolve(P.phiE22_printed.subs(num), P.phi, 2.0)
    corrected = sp.nsolve(P.phiE22_corrected.subs(num), P.phi, 2.3)
    derived = sp.nsolve(D.PHI_E_CONDITION.subs(D.n, 1).subs(num), P.phi, 2.3)
    assert abs(corrected - derived) < 1e-12
    assert abs(corrected - 2.3) < 0.05  # the paper's stated phi_E ~ 2.3
    assert abs(printed - corrected) > 0.2  # the printed (22) puts it near 2.0
    # and the derived condition is the one where E stops depending on k_t at n = 1:
    E = to_paper(D.ENERGY_APPROX).subs({P.n: 1, P.l: 0.57, P.g: 9.81, **num})
    assert abs(float(sp.diff(E, P.k_t).subs({P.k_t: 300, P.phi: derived}))) < 1e-9
    assert abs(float(sp.diff(E, P.k_t).subs({P.k_t: 300, P.phi: printed}))) > 1e-3


def test_erratum_eq23_eq24_first_line_sign_of_the_height_term():
    q0 = [to_paper(e) for e in D.Q0_APPROX]
    printed = P.Gamma24_first_line_printed(q0[3], q0[1], q0[0])
    corrected = P.Gamma24_first_line_corrected(q0[3], q0[1], q0[0])
    numeric_close(corrected, P.Gamma24_closed)
    numeric_close(corrected, D.GAMMA_APPROX)
    diffs = [abs(_pt_subs(printed - P.Gamma24_closed, pt)) / abs(_pt_subs(P.Gamma24_closed, pt)) for pt in POINTS[:10]]
    assert min(diffs) > 1e-3


def test_erratum_eq27d_fast_phase_needs_phi():
    # thetadot of (17) at t = 0 is -A omega sin(phi) = m g L (n pi - phi)/(J omega): with n = alpha omega it
    # tends to m g L pi alpha / J, which the printed (27d) (sin(omega t)) sets to zero.
    thd0 = to_paper(D.Q_APPROX[3].subs(D.tt, 0))
    pt = dict(POINTS[0], k_t=1.0e11)
    om = float(P.omega.subs({P.k_t: pt["k_t"], P.J: pt["J"]}))
    pt["n"] = int(round(pt["alpha"] * om))
    pt["alpha"] = pt["n"] / om
    finite_n = _pt_subs(thd0, pt)
    assert _pt_subs(P.thetadot27d_corrected.subs(P.t, 0), pt) == pytest.approx(finite_n, rel=1e-3)
    assert _pt_subs(P.thetadot27d_printed.subs(P.t, 0), pt) == 0.0


def test_erratum_eq28_eq29_drop_the_spring_energy_term():
    pt = dict(POINTS[1], phi=3 * np.pi / 4)
    derived_E = _pt_subs(D.ENERGY_INF, pt)
    assert abs(derived_E - _pt_subs(P.E28_printed, pt)) / derived_E > 1e-3
    # (18) itself at large n, omega with n / omega = alpha converges to the derived limit, not to (28):
    om = float(P.omega.subs({P.k_t: 1e12, P.J: pt["J"]}))
    nn = int(round(pt["alpha"] * om))
    at = dict(pt, k_t=1e12, n=nn, alpha=nn / om)
    assert _pt_subs(D.ENERGY_APPROX, at) == pytest.approx(_pt_subs(D.ENERGY_INF, at), rel=1e-4)
    assert abs(_pt_subs(D.YDOT_RATIO_INF, pt) - _pt_subs(P.ydot_ratio29_printed, pt)) > 1e-3


def test_erratum_sec3a_amplitude_A_is_negative():
    # Sec. III-A says a, b, A >= 0, but (15) gives A < 0 on 0 < phi < pi (and so does the derivation).
    for pt in POINTS[:20]:
        assert _pt_subs(D.AMP, pt) < 0
