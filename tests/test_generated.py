"""generated/ is what `make derive` emits, byte for byte, and it computes what derive/ derived."""
import difflib
import pathlib

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

import generated.flexible_body as GF
import generated.rigid_body as GR
from tests.lazy import LazyModule

D = LazyModule("derive.flexible")
R = LazyModule("derive.rigid")
from derive.__main__ import equations, sources
from generated.parameters import DEFAULTS, NAMES

ROOT = pathlib.Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.xdist_group("derive")  # one derivation per process serves generated/ and the page


def test_generated_is_current():
    fresh = sources()
    committed = {p.name: p.read_text() for p in (ROOT / "generated").glob("*.py")}
    assert sorted(fresh) == sorted(committed), "generated/ holds other files than `make derive` writes"
    diffs = []
    for name, text in fresh.items():
        if committed[name] != text:
            diffs += difflib.unified_diff(committed[name].splitlines(True), text.splitlines(True),
                                          f"generated/{name} (committed)", f"generated/{name} (derived now)")
    assert not diffs, "generated/ is stale; run `make derive` and commit:\n" + "".join(diffs)


def test_the_equations_page_is_current():
    committed = (ROOT / "docs" / "equations.md").read_text()
    fresh = equations()
    diff = "".join(difflib.unified_diff(committed.splitlines(True), fresh.splitlines(True),
                                        "docs/equations.md (committed)", "docs/equations.md (derived now)"))
    assert not diff, "docs/equations.md is stale; run `make derive` and commit:\n" + diff[:3000]
    assert fresh.count("### `") == sum(1 for p in (ROOT / "generated").glob("*.py")
                                       for line in p.read_text().splitlines() if line.startswith("def _"))


# Determinism across hash seeds: test_generated_is_current derives in this process, whose PYTHONHASHSEED is
# random (pytest and pytest-xdist set none), so every run of the suite checks another seed.


def test_a_failing_derivation_leaves_files_untouched(tmp_path, monkeypatch):
    from derive import __main__ as M

    (tmp_path / "flexible_body.py").write_text("old")
    monkeypatch.setattr(M, "sources", lambda: (_ for _ in ()).throw(RuntimeError("boom")))
    with pytest.raises(RuntimeError):
        M.main(["--out", str(tmp_path), "--docs", str(tmp_path)])
    assert (tmp_path / "flexible_body.py").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["flexible_body.py"]


def test_parameter_vector_order_and_paper_values():
    assert NAMES == ("k_t", "m", "J", "L", "l", "k_leg", "g")
    assert DEFAULTS == {"m": 18.4, "J": 0.18, "L": 0.19, "l": 0.57, "k_leg": 8000.0, "g": 9.81}


def test_every_input_and_output_is_named():
    for mod in (GF, GR):
        for obj in vars(mod).values():
            if isinstance(obj, ca.Function):
                assert all(not s.startswith("i") or not s[1:].isdigit() for s in obj.name_in())
                assert all(not s.startswith("o") or not s[1:].isdigit() for s in obj.name_out())


# --- CasADi functions against the SymPy expressions they came from ---------------------------------
RNG = np.random.default_rng(7)


def random_p():
    return np.array([RNG.uniform(50, 2000), RNG.uniform(5, 40), RNG.uniform(0.05, 0.5), RNG.uniform(0.1, 0.3),
                     RNG.uniform(0.3, 1.0), RNG.uniform(1e3, 2e4), RNG.uniform(9, 10.5)])


def sym_eval(expr, values):
    expr = sp.sympify(expr).subs(D.w, D.OMEGA)
    return float(expr.subs(values).evalf(30))


CASES = [  # (generated function, its output, the derivation's expressions by name; a list: one scalar)
    (GF.flight_rhs, "qdot", "FLIGHT_RHS"), (GF.contact, "r", ["CONTACT"]),
    (GF.impact_paper, "q_plus", "IMPACT_PAPER"), (GF.impact_lagrangian, "q_plus", "IMPACT_LAGRANGIAN"),
    (GF.energy, "E", ["ENERGY"]), (GF.energy_linear, "E", ["ENERGY_LINEAR"]),
    (GF.flight_rhs_linear, "qdot", "FLIGHT_RHS_LINEAR"), (GF.contact_linear, "r", ["CONTACT_LINEAR"]),
]


@pytest.mark.parametrize("fn,out,name", CASES, ids=[c[0].name() for c in CASES])
def test_state_functions_match_sympy(fn, out, name):
    exprs = [getattr(D, name[0])] if isinstance(name, list) else getattr(D, name)
    for _ in range(30):  # 30 random points at 1e-12 (30-digit SymPy evaluation: the suite's slowest checks)
        p = random_p()
        q = np.array([RNG.uniform(0.3, 1), RNG.uniform(-1, 1), RNG.uniform(-3, 3), RNG.uniform(-20, 20)])
        got = np.array(fn(q=q, p=p)[out]).ravel()
        vals = dict(zip(D.STATE, q)) | dict(zip(D.P, p))
        want = np.array([sym_eval(e, vals) for e in exprs])
        assert np.allclose(got, want, rtol=1e-12, atol=1e-12)


def test_closed_form_functions_match_sympy():
    outs = {"T": D.T_PERIOD, "A": D.AMP, "b": D.B_SOL, "E": D.ENERGY_APPROX, "h": D.APEX_APPROX,
            "impulse": D.IMPULSE_APPROX, "Gamma": D.GAMMA_APPROX, "phi_E_condition": D.PHI_E_CONDITION}
    for _ in range(10):  # random points: an identity holds at all of them or fails at almost every one
        p, n, phi, t = random_p(), int(RNG.integers(1, 4)), RNG.uniform(0.1, 3.0), RNG.uniform(0, 0.2)
        vals = dict(zip(D.P, p)) | {D.n: n, D.phi: phi, D.tt: t}
        got = GF.approx(n=n, phi=phi, p=p)
        for key, expr in outs.items():
            assert float(got[key]) == pytest.approx(sym_eval(expr, vals), rel=1e-12, abs=1e-12), key
        q = np.array(GF.approx_state(t=t, n=n, phi=phi, p=p)["q"]).ravel()
        assert np.allclose(q, [sym_eval(e, vals) for e in D.Q_APPROX], rtol=1e-12, atol=1e-12)
        E_r = 2 * p[1] * p[6] * p[4] + RNG.uniform(1, 200)
        rig = GR.periodic(E=E_r, p=p)
        vals_r = dict(zip(R.P, p)) | {R.E: E_r}
        assert float(rig["impulse"]) == pytest.approx(sym_eval(R.PERIODIC_IMPULSE, vals_r), rel=1e-12)


def test_linearized_impact_matrix_matches_sympy():
    for _ in range(30):
        p = random_p()
        H = np.array(GF.impact_matrix(p=p)["H"])
        want = np.array(D.H.subs(dict(zip(D.P, p))).evalf(30), dtype=float)
        assert np.allclose(H, want, rtol=1e-12, atol=1e-14)


# --- impact map properties over physical parameter ranges ---------------------------------------
physical = st.fixed_dictionaries({
    "m": st.floats(1, 100), "J": st.floats(0.01, 2), "L": st.floats(0.05, 0.5), "l": st.floats(0.2, 1.5),
    "g": st.floats(1, 20), "k_t": st.floats(1, 1e4),
    "theta": st.floats(-1.2, 1.2), "ydot": st.floats(-5, 5), "thetadot": st.floats(-30, 30),
})


def _state_and_p(d):
    p = np.array([d["k_t"], d["m"], d["J"], d["L"], d["l"], 8000.0, d["g"]])
    q = np.array([d["l"] - d["L"] * np.sin(d["theta"]), d["theta"], d["ydot"], d["thetadot"]])  # on r = 0
    return q, p


def _hip_velocity(q, p):
    return q[2] + p[3] * np.cos(q[1]) * q[3]


@settings(max_examples=300, deadline=None)
@given(physical)
def test_paper_impact_conserves_its_energy_reverses_hip_velocity_and_is_an_involution(d):
    q, p = _state_and_p(d)
    qp = np.array(GF.impact_paper(q=q, p=p)["q_plus"]).ravel()
    m, J = p[1], p[2]
    ke = lambda s: m * s[2] ** 2 + J * s[3] ** 2  # noqa: E731  the energy of (35), per pair of bodies
    assert ke(qp) == pytest.approx(ke(q), rel=1e-12, abs=1e-12)
    assert _hip_velocity(qp, p) == pytest.approx(-_hip_velocity(q, p), rel=1e-12, abs=1e-12)
    assert np.allclose(np.array(GF.impact_paper(q=qp, p=p)["q_plus"]).ravel(), q, rtol=1e-12, atol=1e-12)
    assert np.array_equal(qp[:2], q[:2])


@settings(max_examples=300, deadline=None)
@given(physical)
def test_lagrangian_impact_conserves_flight_energy_reverses_hip_velocity_and_is_an_involution(d):
    q, p = _state_and_p(d)
    qp = np.array(GF.impact_lagrangian(q=q, p=p)["q_plus"]).ravel()
    E = lambda s: float(GF.energy(q=s, p=p)["E"])  # noqa: E731
    assert E(qp) == pytest.approx(E(q), rel=1e-12)
    assert _hip_velocity(qp, p) == pytest.approx(-_hip_velocity(q, p), rel=1e-12, abs=1e-12)
    assert np.allclose(np.array(GF.impact_lagrangian(q=qp, p=p)["q_plus"]).ravel(), q, rtol=1e-12, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(physical)
def test_paper_impact_does_not_conserve_the_lagrangian_energy_off_theta_zero(d):
    """(3) ignores the m L^2 sin^2(theta) thetadot^2 term of the kinetic energy (x moves with theta)."""
    q, p = _state_and_p(d)
    qp = np.array(GF.impact_paper(q=q, p=p)["q_plus"]).ravel()
    E = lambda s: float(GF.energy(q=s, p=p)["E"])  # noqa: E731
    m, L = p[1], p[3]
    expected = m * L**2 * np.sin(q[1]) ** 2 * (qp[3] ** 2 - q[3] ** 2)
    assert E(qp) - E(q) == pytest.approx(expected, rel=1e-9, abs=1e-9 * abs(E(q)) + 1e-12)  # E may be negative


def test_rigid_impact_reverses_velocity():
    p = random_p()
    out = GR.impact(q=[0.57, -1.3], p=p)
    assert np.allclose(np.array(out["q_plus"]).ravel(), [0.57, 1.3])
    assert float(out["impulse"]) == pytest.approx(4 * p[1] * 1.3)
