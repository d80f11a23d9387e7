"""Nonlinear periodic orbits: convergence, cross-checks with a SciPy model, stability, sensitivities."""
import math

import numpy as np
import pytest

from bounding.flexible import approx as AP
from bounding.flexible.orbit import (ConvergenceError, return_map_jacobian, sensitivities, solve_orbit)
from bounding.parameters import PAPER, Parameters
from tests import reference as REF

FIG2 = [(500.0, 1, math.pi / 2), (500.0, 1, 3 * math.pi / 4), (1000.0, 2, math.pi / 2), (1000.0, 2, 3 * math.pi / 4)]


@pytest.mark.parametrize("kt,n,phi", FIG2)
def test_fig2_orbits_converge_and_are_periodic_in_an_independent_scipy_model(kt, n, phi):
    o = solve_orbit(kt, n, phi=phi)
    assert o.converged and o.residual <= 1e-10
    assert o.phi == pytest.approx(phi, abs=1e-10)
    q_next, t_td, _ = REF.return_map(o.q0, kt, 2 * o.period, t_min=0.8 * o.period)
    assert t_td == pytest.approx(o.period, rel=1e-9)
    assert np.allclose(q_next, o.q0, rtol=0, atol=1e-8)
    a = AP.approx(kt, n, phi)
    assert o.period == pytest.approx(a.period, rel=0.02)  # Fig. 2: approximation and simulation agree
    assert o.impulse == pytest.approx(2 * PAPER.m * PAPER.g * o.period, rel=1e-10)  # (20) holds exactly


@pytest.mark.parametrize("kt,n,phi", FIG2)
def test_admissibility_and_margin_match_a_dense_scipy_flight(kt, n, phi):
    o = solve_orbit(kt, n, phi=phi)
    _, _, sol = REF.return_map(o.q0, kt, 2 * o.period, t_min=0.8 * o.period)
    t = np.linspace(0, o.period, 20001)[1:-1]
    r = np.array([REF.contact(q, kt) for q in sol.sol(t).T])
    interior_max = [r[i] for i in range(1, r.size - 1) if r[i] >= r[i - 1] and r[i] >= r[i + 1]]
    if o.margin is None:
        assert not interior_max and np.all(r < 0)
    else:
        assert max(interior_max) == pytest.approx(o.margin, abs=1e-9)
    assert o.admissible == bool(np.all(r < 0))
    assert o.touchdown_speed > 0
    # the one event-located simulation (bounding.numerics.hybrid) with the orbit's own guard: it reproduces the
    # orbit exactly when the feet stay clear, and touches down early (at the mid-flight crossing) otherwise
    assert ("period_not_reproduced" in o.violations) == (not o.admissible)
    assert o.admissible == (n == 1)  # the paper's n = 2 orbits put the feet through the ground mid-flight


@pytest.mark.parametrize("kt", [849.5903740312706, 1000.0])
def test_an_orbit_that_touches_down_exactly_at_a_grid_time_is_confirmed(kt):
    """At E = 380 J, n = 1 (the atlas grid's k_t) the touchdown of these orbits fell exactly on the end of an
    event-located step (h = tau / 8), where r came out as -4e-16: the simulation missed the crossing and
    stepped over the foot's short rise, and an orbit whose feet stay clear (a dense SciPy flight says so) was
    called not admissible. The steps now end half a step away from the touchdown."""
    o = solve_orbit(kt, 1, energy=380.0)
    _, _, sol = REF.return_map(o.q0, kt, 2 * o.period, t_min=0.8 * o.period)
    r = np.array([REF.contact(q, kt) for q in sol.sol(np.linspace(0, o.period, 4001)[1:-1]).T])
    assert np.all(r < 0) and o.admissible and not o.violations, o.message


def test_anchors_pick_the_member_they_name():
    for kw, check in ((dict(energy=250.0), lambda o: o.energy), (dict(apex_height=0.6), lambda o: o.apex_height),
                      (dict(period=0.03), lambda o: o.period)):
        o = solve_orbit(500.0, 1, **kw)
        assert check(o) == pytest.approx(next(iter(kw.values())), rel=1e-11)
        assert o.n_observed == 1


def test_lagrangian_impact_orbits_conserve_the_flight_energy_and_differ_from_the_papers():
    import generated.flexible_body as F

    for kt, n, phi in FIG2[:2]:
        a = solve_orbit(kt, n, phi=phi, impact="paper")
        b = solve_orbit(kt, n, phi=phi, impact="lagrangian")
        Eb = [float(F.energy(q, b.p)) for q in (b.q0, b.q_minus)]
        assert Eb[0] == pytest.approx(Eb[1], rel=1e-11)
        Ea = [float(F.energy(q, a.p)) for q in (a.q0, a.q_minus)]
        assert Ea[0] == pytest.approx(Ea[1], rel=1e-11)  # flight conserves E; (3) returns to the same level
        if phi == math.pi / 2:  # theta = 0 at impact: cos(theta) = 1, sin(theta) = 0, the two maps coincide
            assert abs(a.period - b.period) / a.period < 1e-12
        else:  # theta- = 0.027 rad: they differ by m L^2 sin^2(theta) against J, ~1e-5 on the orbit
            assert 1e-6 < abs(a.period - b.period) / a.period < 1e-4


@pytest.mark.parametrize("kt,n,phi", [(500.0, 1, 1.2), (1000.0, 2, 2.0), (200.0, 1, 2.5)])
def test_return_map_jacobian_matches_finite_differences_of_the_scipy_model(kt, n, phi):
    o = solve_orbit(kt, n, phi=phi)
    DP = return_map_jacobian(o)
    h = 1e-6
    FD = np.zeros((4, 4))
    for j in range(4):
        e = np.zeros(4)
        e[j] = h * max(1.0, abs(o.q0[j]))
        plus = REF.return_map(o.q0 + e, kt, 2 * o.period, t_min=0.8 * o.period)[0]
        minus = REF.return_map(o.q0 - e, kt, 2 * o.period, t_min=0.8 * o.period)[0]
        FD[:, j] = (plus - minus) / (2 * e[j])
    assert np.allclose(DP, FD, rtol=1e-5, atol=1e-5 * np.abs(DP).max())
    lam = np.sort_complex(o.floquet)
    assert abs(o.floquet[o.family_multiplier] - 1) < 1e-7
    assert abs(o.floquet[o.section_multiplier]) < 1e-7
    assert np.allclose(lam, np.sort_complex(np.linalg.eigvals(FD)), atol=1e-4)


def test_stability_verdicts():
    neutral = solve_orbit(500.0, 1, phi=math.pi / 2)
    assert neutral.stability == "neutrally stable"  # a complex pair on the unit circle
    others = [v for i, v in enumerate(neutral.floquet) if i not in (neutral.family_multiplier, neutral.section_multiplier)]
    assert np.allclose(np.abs(others), 1, atol=1e-8)
    unstable = solve_orbit(1000.0, 2, phi=3 * math.pi / 4)
    assert unstable.stability == "unstable" and np.max(np.abs(unstable.floquet)) > 1.5


def _fd(fun, x, rel=1e-5):
    h = rel * abs(x)
    return (fun(x + h) - fun(x - h)) / (2 * h)


@pytest.mark.parametrize("anchor,value", [("energy", 260.0), ("phi", 1.3), ("apex_height", 0.6)])
def test_sensitivities_match_central_finite_differences(anchor, value):
    kt, params = 300.0, PAPER
    o = solve_orbit(kt, 1, **{anchor: value})
    S = sensitivities(o)
    outputs = {"period": lambda x: x.period, "impulse": lambda x: x.impulse, "apex_height": lambda x: x.apex_height,
               "energy": lambda x: x.energy, "thetadot0": lambda x: x.q0[3]}
    base = dict(kt=kt, **{anchor: value})

    def solve(**change):
        kw = dict(base, **{k: v for k, v in change.items() if k in ("kt", anchor)})
        prm = params.replace(**{k: v for k, v in change.items() if k in ("m", "J", "L", "l", "g")})
        return solve_orbit(kw.pop("kt"), 1, params=prm, guess=o.z, **kw)

    cases = {"k_t": ("kt", kt), "m": ("m", params.m), "J": ("J", params.J), "L": ("L", params.L),
             "l": ("l", params.l), "g": ("g", params.g), anchor: (anchor, value)}
    for out, get in outputs.items():
        for name, (key, x0) in cases.items():
            fd = _fd(lambda x: get(solve(**{key: x})), x0)
            assert S[out][name] == pytest.approx(fd, rel=2e-5, abs=1e-7 * (abs(fd) + 1)), (out, name)


def test_central_question_impulse_falls_with_kt_at_fixed_energy():
    o = solve_orbit(300.0, 1, energy=300.0)
    assert sensitivities(o)["impulse"]["k_t"] < 0


# --- bad input and failures ---------------------------------------------------------------------
BAD = [
    (dict(kt=0.0, n=1, phi=1.0), "k_t"), (dict(kt=-1.0, n=1, phi=1.0), "k_t"), (dict(kt=math.nan, n=1, phi=1.0), "k_t"),
    (dict(kt=math.inf, n=1, phi=1.0), "k_t"), (dict(kt=100.0, n=0, phi=1.0), "n"), (dict(kt=100.0, n=1.5, phi=1.0), "n"),
    (dict(kt=100.0, n=1, phi=0.0), "phi"), (dict(kt=100.0, n=1, phi=math.pi), "phi"), (dict(kt=100.0, n=1, phi=math.nan), "phi"),
    (dict(kt=100.0, n=1, energy=199.0), "energy"), (dict(kt=100.0, n=1, energy=math.inf), "energy"),
    (dict(kt=100.0, n=1, apex_height=0.5), "apex_height"), (dict(kt=100.0, n=1, period=-0.1), "period"),
    (dict(kt=100.0, n=1, period=10.0), "period"), (dict(kt=100.0, n=1), "anchor"),
    (dict(kt=100.0, n=1, phi=1.0, energy=300.0), "anchor"), (dict(kt=100.0, n=1, phi=1.0, impact="foo"), "impact"),
]


@pytest.mark.parametrize("kwargs,name", BAD, ids=[f"{b[1]}-{i}" for i, b in enumerate(BAD)])
def test_bad_input_names_the_parameter_and_its_range(kwargs, name):
    kw = dict(kwargs)
    with pytest.raises(ValueError, match=name) as err:
        solve_orbit(kw.pop("kt"), kw.pop("n"), **kw)
    assert "(" in str(err.value) or "[" in str(err.value) or "one of" in str(err.value) or "exactly one" in str(err.value)


@pytest.mark.parametrize("field,value", [("m", 0.0), ("J", -1.0), ("L", math.nan), ("l", math.inf), ("g", 0.0)])
def test_bad_physical_parameters(field, value):
    with pytest.raises(ValueError, match=f"^{field} must be in"):
        Parameters(**{field: value})


def test_energy_without_an_orbit_says_so():
    # within the domain (above the energy floor) but below every n = 2 member at this k_t: not found, with why
    with pytest.raises(ConvergenceError, match="no orbit of n = 2 with energy = 206.0 J at k_t = 1000.0") as err:
        solve_orbit(1000.0, 2, energy=206.0)
    assert not err.value.result.found and err.value.result.status.label == "no_start"


def test_a_failed_solve_reports_its_residual():
    with pytest.raises(ConvergenceError) as err:
        solve_orbit(500.0, 1, phi=1.5, guess=[0.9, 1.0, -3.0, 40.0, 0.5])
    assert err.value.residual > 1e-10 and err.value.result.status.label == "not_converged"  # its flow overflows
    assert "residual" in str(err.value) or "oscillations" in str(err.value) or "zero duration" in str(err.value)


def test_collapsed_or_foreign_orbits_are_not_reported_as_converged():
    with pytest.raises(ConvergenceError, match="zero duration|oscillations"):
        solve_orbit(200.0, 1, phi=0.3)


@pytest.mark.parametrize("kt", [50.0, 500.0, 5000.0])
def test_every_anchor_shares_one_energy_domain_the_model_at_rest_on_its_feet(kt):
    # Independent of derive/: the standing model (feet on the ground, y = l - L sin(theta) by (2), no
    # motion) has E = 2 m g (l - L sin(theta)) + 2 k_t theta^2; its least value is the floor of every orbit.
    from scipy.optimize import minimize_scalar

    m, g, L, l = PAPER.m, PAPER.g, PAPER.L, PAPER.l
    least = minimize_scalar(lambda th: 2 * m * g * (l - L * math.sin(th)) + 2 * kt * th**2, bounds=(0, 1.5),
                            method="bounded", options={"xatol": 1e-12}).fun
    assert AP.energy_floor(kt) == pytest.approx(least, rel=1e-12)
    assert AP.energy_floor(kt) < PAPER.ground_energy
    # The period anchor's shortest orbits lie between the floor and 2 m g l, and the energy anchor reaches them.
    period = 0.05 * AP.approx(kt, 1, math.pi / 2).period
    short = solve_orbit(kt, period=period)
    assert short.success and AP.energy_floor(kt) < short.energy < PAPER.ground_energy
    same = solve_orbit(kt, energy=short.energy, phi_guess=short.phi)  # E alone may name several members
    assert same.success and same.period == pytest.approx(short.period, rel=1e-8)
    with pytest.raises(ValueError, match=r"energy must be in \(E_floor"):
        solve_orbit(kt, energy=AP.energy_floor(kt) * (1 - 1e-9))


def test_the_flight_simulation_gives_the_same_steps_one_at_a_time_and_sixteen_a_call():
    """hybrid.simulate takes the flexible body's steps from advance_many (one compiled call for 16): each is
    the step advance gives, bit for bit, and the simulated touchdown is the same."""
    from bounding.numerics.hybrid import simulate
    from bounding.flexible.orbit import FlightEvents

    o = solve_orbit(300.0, 1, energy=300.0)
    events = FlightEvents(o.p)
    h = o.period / 8.5
    Q, R = events.advance_many("flight", o.q0, h)
    x = o.q0
    for k in range(len(Q)):
        x, r = events.advance("flight", x, h)
        assert np.array_equal(Q[k], x) and np.array_equal(R[k], r)

    class OneAtATime(FlightEvents):
        advance_many = property(lambda self: (_ for _ in ()).throw(AttributeError))

    a = simulate(events, o.q0, "flight", t_max=1.5 * o.period, h=h)
    b = simulate(OneAtATime(o.p), o.q0, "flight", t_max=1.5 * o.period, h=h)
    assert a.t == b.t and np.array_equal(np.array(a.X), np.array(b.X)) and a.status == b.status == "terminal"
    assert a.t[-1] == pytest.approx(o.period, abs=1e-10)


def test_the_compiled_newton_iteration_finds_the_orbit_bounding_newton_finds_and_stops_when_it_meets_the_tolerance():
    """shooting.newton_solve: the Gauss-Newton iteration in one compiled call (normal equations, each stage
    after the first iterate within the tolerance skipped) against bounding.numerics.newton's from the same start."""
    from bounding.numerics import compiled as CC
    from bounding.flexible.anchors import initial_guess
    from bounding.flexible.orbit import TOLERANCE, gauss_newton
    from bounding.flexible.shooting import functions

    fns = functions("paper", "phi", 1, 0)
    assert (fns.solve is not None) == CC.active()  # the virtual machine keeps bounding.numerics.newton alone
    if fns.solve is None:
        return
    for kt, phi in ((500.0, math.pi / 2), (200.0, 2.0), (1000.0, 1.0)):
        p = PAPER.vector(kt)
        z0 = initial_guess(kt, 1, "phi", phi, PAPER, None)
        z, G, G_z, q_minus, res, taus, k = fns.solve(z0, p, phi, TOLERANCE)
        ref = gauss_newton(fns.newton, z0, p, phi)
        assert ref.converged and res[int(k)] <= TOLERANCE and np.all(res[:int(k)] > TOLERANCE)
        assert int(k) == ref.iterations and np.max(np.abs(z - ref.x)) < 1e-12
        assert np.array_equal(res[int(k):], np.full(len(res) - int(k), res[int(k)]))  # later stages skipped
        assert np.allclose(G_z, ref.jacobian, rtol=1e-9, atol=1e-12)


def test_the_compiled_newton_iteration_is_used_only_on_the_path_bounding_newton_would_take():
    """orbit.solve_shooting from 300 random starts about (17): wherever the compiled iteration's full steps
    would leave bounding.numerics.newton's path (a step that raises the residual or the flight's duration through 0),
    bounding.numerics.newton answers; so both give the same orbit, or both fail (two starts fall onto the degenerate
    zero-duration flights, which refine rejects)."""
    from bounding.flexible.anchors import initial_guess
    from bounding.flexible.orbit import gauss_newton, solve_shooting
    from bounding.flexible.shooting import functions

    fns = functions("paper", "phi", 1, 0)
    # a start whose full steps raise the residual (found by a search): the iteration's last iterate leads
    # bounding.numerics.newton to another orbit than its own from the start
    kt, phi = 939.2453466323642, 1.1872493564064002
    z0 = np.array([0.5333436069581214, -0.039235685911940765, 0.17983045157752975, 2.6980560316262396,
                   0.022350539134781747])
    a, b = solve_shooting(fns, z0, PAPER.vector(kt), phi), gauss_newton(fns.newton, z0, PAPER.vector(kt), phi)
    assert b.converged and a.converged and np.max(np.abs(a.x - b.x)) < 1e-9
    rng = np.random.default_rng(0)
    same = 0
    for _ in range(300):
        kt, phi, scale = float(rng.uniform(30, 1000)), float(rng.uniform(0.3, 2.8)), 10 ** rng.uniform(-4, -0.5)
        z0 = initial_guess(kt, 1, "phi", phi, PAPER, None) * (1 + scale * rng.standard_normal(5))
        a, b = solve_shooting(fns, z0, PAPER.vector(kt), phi), gauss_newton(fns.newton, z0, PAPER.vector(kt), phi)
        assert a.converged == b.converged and a.stalled == b.stalled
        if a.converged and min(a.x[4], b.x[4]) > 1e-6:
            assert np.max(np.abs(a.x - b.x)) < 1e-9
            same += 1
    assert same > 250
