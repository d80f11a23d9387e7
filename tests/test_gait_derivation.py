"""The bounding gait model's derivation (derive/gait.py) against the paper and generated/: on the worker that
derives everything once for tests/test_generated.py (the gait model's derivation takes ~12 s)."""
import numpy as np
import pytest
import sympy as sp

import generated.bounding_gait as GG
from bounding.parameters import PAPER
from tests.lazy import LazyModule
from tests import paper as P

RNG = np.random.default_rng(37)
DG = LazyModule("derive.gait")
pytestmark = pytest.mark.xdist_group("derive")  # with tests/test_generated.py: one worker imports derive/


def test_kinetic_energy_reduces_to_the_flexible_models():
    th, thd, yd = sp.symbols("theta thetadot ydot", real=True)
    subs = {DG.FLEX["qs"][2]: -th, DG.FLEX["qs"][3]: th, DG.FLEX["qds"][0]: 0, DG.FLEX["qds"][1]: yd,
            DG.FLEX["qds"][2]: -thd, DG.FLEX["qds"][3]: thd}
    T = DG.FLEX["kinetic"].subs(subs)
    paper = P.m * (P.L**2 * P.thetadot**2 * sp.sin(P.theta) ** 2 + P.ydot**2) + P.J * P.thetadot**2
    assert sp.simplify(T - paper.subs({P.thetadot: thd, P.theta: th, P.ydot: yd})) == 0


def test_eq32_energy_at_the_apex():
    E0, xd, th1, thd1 = DG.E0, DG.xdot_a, DG.th1a, DG.thd1_a
    printed = E0 + P.m * xd**2 + (P.J + P.m * P.L**2 * sp.cos(th1) ** 2) * thd1**2  # (32)
    assert sp.simplify(DG.ENERGY_AT_APEX - printed) == 0


def test_rigid_counterpart_inertia():
    assert sp.simplify(DG.RIGID["M"][2, 2] - (2 * P.J + 2 * P.m * P.L**2)) == 0


def test_generated_gait_functions_match_the_sympy_derivation():
    mdl = DG.FLEX
    syms = list(mdl["x"]) + list(DG.P) + [DG.f1, DG.f2, DG.s1, DG.s2]
    E = sp.lambdify(syms, mdl["energy"], "mpmath")
    f = sp.lambdify(syms, mdl["f"], "mpmath")
    for _ in range(30):
        x = np.concatenate([RNG.uniform(-1, 1, 2), RNG.uniform(-0.7, 0.7, 2), RNG.uniform(-3, 3, 4)])
        p = PAPER.vector(RNG.uniform(50, 1000))
        feet, st = RNG.uniform(-0.5, 0.5, 2), RNG.integers(0, 2, 2).astype(float)
        args = list(x) + list(p) + list(feet) + list(st)
        assert float(GG.energy(x, p, feet, st)) == pytest.approx(float(E(*args)), rel=1e-12)
        got = np.array(GG.dynamics(x, p, feet, st)[1]).ravel()
        want = np.array([float(v) for v in f(*args)]).ravel()
        assert np.allclose(got, want, rtol=1e-12, atol=1e-9)
