"""Closed-form analysis against the transcription of the paper (tests/paper.py)."""
import math

import numpy as np
import pytest
import sympy as sp

from bounding.flexible import approx as AP
from bounding.parameters import PAPER, Parameters
from tests import paper as P

NUM = {P.m: 18.4, P.J: 0.18, P.L: 0.19, P.l: 0.57, P.g: 9.81}


def paper_value(expr, kt, n, phi):
    return float(expr.subs(NUM).subs({P.k_t: kt, P.n: n, P.phi: phi}))


@pytest.mark.parametrize("kt,n,phi", [(500, 1, math.pi / 2), (1000, 2, 3 * math.pi / 4), (37.5, 1, 0.4), (200, 3, 2.9)])
def test_approx_matches_the_printed_closed_forms(kt, n, phi):
    a = AP.approx(kt, n, phi)
    assert a.period == pytest.approx(paper_value(P.T17c, kt, n, phi), rel=1e-13)
    assert a.energy == pytest.approx(paper_value(P.E18, kt, n, phi), rel=1e-13)
    assert a.apex_height == pytest.approx(paper_value(P.h19, kt, n, phi), rel=1e-13)
    assert a.impulse == pytest.approx(paper_value(P.dp20, kt, n, phi), rel=1e-13)
    assert a.gamma == pytest.approx(paper_value(P.Gamma24_closed, kt, n, phi), rel=1e-12)
    assert a.A == pytest.approx(paper_value(P.A15, kt, n, phi), rel=1e-13)
    q = a.sample([0.0, a.period / 2, a.period])
    assert np.allclose(q[0], a.q0, rtol=1e-13)
    assert q[1, 2] == pytest.approx(0, abs=1e-12) and q[1, 0] == pytest.approx(a.apex_height, rel=1e-13)
    assert q[2, :2] == pytest.approx(q[0, :2], abs=1e-12)  # positions repeat at T


def test_thresholds_solve_the_printed_conditions_and_match_the_papers_numbers():
    th = AP.thresholds()
    assert paper_value(P.phiE22_corrected, 1, 1, th["phi_E"]) == pytest.approx(0, abs=1e-10)
    assert paper_value(P.Gamma24_closed, 1, 1, th["phi_Gamma"]) == pytest.approx(0, abs=1e-10)
    assert th["phi_E"] == pytest.approx(2.3, abs=0.05)  # "phi_E (~ 2.3)"
    assert th["phi_Gamma"] == pytest.approx(2.2, abs=0.05)  # "phi_Gamma (~ 2.2)"


def test_thresholds_move_with_the_parameters():
    assert AP.thresholds(Parameters(J=0.5))["phi_E"] != pytest.approx(AP.thresholds()["phi_E"], abs=1e-3)


def test_energy_inversion_unique_for_n1_and_two_roots_for_n2():
    one = AP.at_energy(300.0, 200.0, 1)
    two = AP.at_energy(300.0, 200.0, 2)
    assert len(one) == 1 and len(two) == 2
    for s in one + two:
        assert s.energy == pytest.approx(300.0, rel=1e-12)
    assert two[0].impulse != pytest.approx(two[1].impulse, rel=1e-3)


def test_rigid_body_impulse_and_the_flexible_one_below_it_where_gamma_is_positive():
    E = 300.0
    dpr = AP.rigid_impulse(E)
    assert dpr == pytest.approx(4 * math.sqrt(PAPER.m * (E - PAPER.ground_energy)), rel=1e-13)
    for kt in (50.0, 200.0, 800.0):
        for s in AP.at_energy(E, kt, 1) + AP.at_energy(E, kt, 2):
            assert (s.impulse < dpr) == (s.gamma > 0)


def test_paper_claims_impulse_falls_as_kt_grows_at_fixed_energy():
    kts = np.geomspace(20, 1000, 40)
    dp = [AP.at_energy(300.0, kt, 1)[0].impulse for kt in kts]
    assert np.all(np.diff(dp) < 0)


@pytest.mark.parametrize("call,name", [
    (lambda: AP.approx(0, 1, 1.0), "k_t"), (lambda: AP.approx(100, 2.5, 1.0), "n"),
    (lambda: AP.approx(100, 1, 3.2), "phi"), (lambda: AP.approx(100, True, 1.0), "n"),
    (lambda: AP.at_energy(199.0, 100, 1), "energy"), (lambda: AP.approx(100, 1, 1e-7), "phi"), (lambda: AP.rigid_impulse(float("nan")), "energy"),
])
def test_bad_input(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_transcription_is_not_trivially_the_derivation():
    # guard against a transcription that quietly imports derive/: its module must not reference it
    src = open(P.__file__).read()
    assert "derive" not in src.replace("derive/", "")
    assert isinstance(P.E18, sp.Expr)
