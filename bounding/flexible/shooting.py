"""The flexible body orbit's shooting functions (bounding.flexible.orbit): the residual G(z) of its one segment
(bounding.numerics.hybrid: the flight, the touchdown guard r = 0, the impact map), its Jacobians and the flow
checks, for every impact map and anchor in one library per step count.

The impact map and the anchor are chosen at run time by a one-hot selector over IMPACTS + ANCHORS (each
is a few operations next to the flow): an orbit of any n, step level, impact and anchor with the same
number of macro steps uses the same functions. Compiled, the flow is a CasADi `fold` of one order-12
step (compact C, bounding.numerics.compiled); on CasADi's virtual machine the flow is an unrolled SX graph (it
runs there fastest).
"""
from __future__ import annotations

import functools
from typing import NamedTuple

import casadi as ca
import numpy as np

import generated.flexible_body as F
from bounding.numerics import compiled as CC
from bounding.flexible.anchors import ANCHORS, anchor_expr
from bounding.numerics.buffered import Buffered
from bounding.flexible.flight import flight_flow, recorded_flight
from bounding.numerics.hybrid import Segment, compose
from bounding.numerics.integrate import flow
from bounding.parameters import INDEX

IMPACTS = {"paper": F.impact_paper, "lagrangian": F.impact_lagrangian}
CYCLE = (Segment("flight", (0,), "impact"),)  # the flexible body orbit: one segment


def steps_for(n: int, level: int = 0) -> int:
    """Macro steps of the flight flow: 16 n at level 0, doubled at each level."""
    return 16 * n * 2**level


def outputs(z, p, qminus):
    """Period, impulse 2m(ydot+ - ydot-), apex height, flight energy, q0."""
    q0, tau = z[:4], z[4]
    m, g = p[INDEX["m"]], p[INDEX["g"]]
    return ca.vertcat(tau, 2 * m * (q0[2] - qminus[2]), q0[0] + q0[2] ** 2 / (2 * g), F.energy(q0, p), q0)


OUTPUT_NAMES = ("period", "impulse", "apex_height", "energy", "y0", "theta0", "ydot0", "thetadot0")
_z, _p, _qm = ca.SX.sym("z", 5), ca.SX.sym("p", 7), ca.SX.sym("q_minus", 4)
# (z, p, q(tau-)) -> (the outputs Y of OUTPUT_NAMES, dr/dt at touchdown)
MEASURES = Buffered(ca.Function("measures", [_z, _p, _qm], [outputs(_z, _p, _qm), ca.mtimes(
    F.contact_gradient(_qm, _p), F.flight_rhs(_qm, _p))], ["z", "p", "q_minus"], ["Y", "touchdown_speed"]))
CONTACT = Buffered(F.contact)  # (q, p) -> r


class FlightModel:
    """The flexible body model as a hybrid system of one mode: the flight (y ballistic, the pitch (1b)),
    the guard r(q) = 0 (touchdown), the reset = the impact map the selector picks."""

    def __init__(self, selector, looped: bool):
        self.selector, self.looped = selector, looped

    def flow(self, mode, q, tau, p, steps):
        return flight_flow(q, tau, p, steps, self.looped)

    def guards(self, q, p, u):
        return [F.contact(q, p)]

    def reset(self, segment, q, g, p, u):
        return sum(self.selector[i] * impact(q, p)[0] for i, impact in enumerate(IMPACTS.values()))


class Shooting(NamedTuple):
    """The shooting functions of one orbit kind; numpy in, numpy out."""

    newton: object  # (z, p, c) -> G, G_z, q(tau-)
    continuation: object  # (z, p, c) -> G, G_z, dG/dk_t
    sens: object  # (z, p, c) -> G_z, G_p, G_c, Y, Y_z, Y_p
    check: object  # (z, p) -> q(tau-) with twice the steps; states and r at every macro step
    record: object  # (z, p) -> states and r at every macro step
    solve: object = None  # (z, p, c, tol) -> z_k, G, G_z, q(tau-) there, max |G| and tau at each stage, k steps
    # (compiled only: the whole Gauss-Newton iteration in C, newton_solve)


def selector(impact: str, kind: str) -> np.ndarray:
    """The one-hot vector over IMPACTS + ANCHORS that picks an impact map and an anchor."""
    return np.array([name == impact for name in IMPACTS] + [name == kind for name in ANCHORS], float)


@functools.lru_cache(maxsize=None)
def functions(impact: str, kind: str, n: int, level: int = 0) -> Shooting:
    """The shooting functions of one impact map, anchor kind, n and step level (z = [q0, tau], p, c the
    anchor's value)."""
    sel, steps = selector(impact, kind), steps_for(n, level)
    newton, continuation, check, record, *solve = library(steps)
    return Shooting(_with(newton, sel), _with(continuation, sel), _with(lambda *a: _sens(steps)(*a), sel),
                    check, record, (lambda z, p, c, tol: solve[0](z, p, c, sel, tol)) if solve else None)


def _with(fn, sel):
    """fn(z, p, c) with the selector as its last argument."""
    return lambda z, p, c: fn(z, p, c, sel)


@functools.lru_cache(maxsize=None)
def library(steps: int) -> tuple:
    """The (newton, continuation, check, record) functions of `steps` macro steps for every impact map and
    anchor (the first two take the selector last), compiled where that is possible (then with the whole
    Newton iteration, newton_solve, fifth), called through their buffers. The selector multiplies the maps
    and anchors it does not pick by 0: each stays finite (every anchor's value is positive,
    bounding.flexible.anchors.validate_anchor), so G does too."""
    if CC.active():
        fns = CC.cached_many(f"flexible_shooting_{steps}", lambda: _build(steps, looped=True))
    else:
        fns = _build(steps, looped=False)
    return tuple(Buffered(fn) for fn in fns)


@functools.lru_cache(maxsize=None)
def _sens(steps: int) -> Buffered:
    """sens on CasADi's virtual machine, built on first use: sensitivities are asked for rarely, and its
    Jacobian in p would double the compiled library's C (and its compile time, 1.6 -> 4.4 s)."""
    return Buffered(_build(steps, looped=False, sens=True))


def _build(steps: int, looped: bool, sens: bool = False):
    """(newton, continuation, check, record) with `steps` macro steps, the first two with the selector
    `sel` as their last input; sens: the sensitivity function (z, p, c, sel) alone instead."""
    S = ca.MX if looped else ca.SX
    z, p, c, sel = S.sym("z", 5), S.sym("p", 7), S.sym("c"), S.sym("sel", len(IMPACTS) + len(ANCHORS))
    G, qminus = _residual(z, p, c, sel, steps, looped)
    G_z = ca.jacobian(G, z)
    args, names = [z, p, c, sel], ["z", "p", "c", "sel"]
    if sens:
        Y = outputs(z, p, qminus)
        return ca.Function(f"sens_{steps}", args, [G_z, ca.jacobian(G, p), ca.jacobian(G, c), Y,
                                                   ca.jacobian(Y, z), ca.jacobian(Y, p)],
                           names, ["G_z", "G_p", "G_c", "Y", "Y_z", "Y_p"])
    zm, pm = ca.MX.sym("z", 5), ca.MX.sym("p", 7)
    path, r_path = recorded_flight(zm[:4], zm[4], pm, steps)
    finer = recorded_flight(zm[:4], zm[4], pm, 2 * steps)[0][:, -1]
    newton = ca.Function(f"newton_{steps}", args, [G, G_z, qminus], names, ["G", "G_z", "q_minus"])
    return (
        newton,
        ca.Function(f"continuation_{steps}", args, _with_kt_column(steps, looped)(z, p, c, sel), names,
                    ["G", "G_z", "G_kt"]),
        ca.Function(f"check_{steps}", [zm, pm], [finer, path, r_path], ["z", "p"], ["q_minus_fine", "q", "r"]),
        ca.Function(f"record_{steps}", [zm, pm], [path, r_path], ["z", "p"], ["q", "r"]),
        *([_newton_solve(newton, steps)] if looped else []))


def _residual(z, p, c, sel, steps, looped):
    """G(z) of the one segment (flight, touchdown guard, impact) with the anchor row, and q(tau-)."""
    guards, ends = [], []
    qplus = compose(FlightModel(sel, looped), CYCLE, z[:4], [z[4]], p, None, steps, guards, ends)
    anchor = sum(sel[len(IMPACTS) + k] * anchor_expr(kind, z, p, c) for k, kind in enumerate(ANCHORS))
    return ca.vertcat(qplus - z[:4], *guards, anchor), ends[0]


def _with_kt_column(steps, looped) -> ca.Function:
    """(z, p, c, sel) -> (G, G_z, dG/dk_t) from one forward sweep through the flow for [z, k_t] together (k_t
    a symbol of its own, bound to p[k_t] when called): 22 % less than G_z with a separate directional
    derivative in k_t, which ran the flow again (66 against 85 us at 16 steps, the same numbers)."""
    S = ca.MX if looped else ca.SX
    z, p, c, sel, kt = S.sym("z", 5), S.sym("p", 7), S.sym("c"), S.sym("sel", len(IMPACTS) + len(ANCHORS)), S.sym("kt")
    i = INDEX["k_t"]
    G, _ = _residual(z, ca.vertcat(p[:i], kt, p[i + 1:]), c, sel, steps, looped)
    J = ca.jacobian(G, ca.vertcat(z, kt))
    inner = ca.Function("shooting_with_kt", [z, kt, p, c, sel], [G, J[:, :5], J[:, 5]])
    return ca.Function("continuation", [z, p, c, sel], inner(z, p[i], p, c, sel))


NEWTON_STEPS = 4  # at most, in newton_solve: from (17) or a neighbour 1-3 meet the tolerance


def _newton_solve(newton: ca.Function, steps: int) -> ca.Function:
    """(z, p, c, sel, tol) -> (z_k, G, G_z, q(tau-) at z_k, max |G| and tau at z_0..z_K, k): at most
    NEWTON_STEPS full Gauss-Newton steps z <- z - (G_z^T G_z)^-1 G_z^T G in one compiled call, stopping
    (each later stage skipped by a conditional) at the first iterate z_k with max |G| <= tol. The system is
    consistent with full column rank, cond(G_z) about 1e3-1e4: the normal equations keep a step to 1e-9
    relative. The caller (orbit.solve_shooting) takes the answer only where it followed bounding.numerics.newton's
    path."""
    n_sel = len(IMPACTS) + len(ANCHORS)
    z, z_at, G0, G_z0, q0 = ca.MX.sym("z", 5), ca.MX.sym("z_at", 5), ca.MX.sym("G", 6), ca.MX.sym("G_z", 6, 5), \
        ca.MX.sym("q", 4)
    res0, p, c, sel, tol = (ca.MX.sym("res"), ca.MX.sym("p", 7), ca.MX.sym("c"), ca.MX.sym("sel", n_sel),
                            ca.MX.sym("tol"))
    state = [z, z_at, G0, G_z0, q0, res0]
    G, G_z, qminus = newton(z, p, c, sel)
    G_z = ca.densify(G_z)
    res = ca.mmax(ca.fabs(G))
    step = ca.solve(ca.mtimes(G_z.T, G_z), ca.mtimes(G_z.T, G))
    inputs = state + [p, c, sel, tol]
    stage = ca.Function("newton_stage", inputs, [z - step, z, G, G_z, qminus, res, res <= tol])
    keep = ca.Function("newton_done", inputs, state + [1])
    maybe = ca.Function.conditional("newton_maybe", [stage], keep)  # index 0: a stage; 1 (done): keep
    z0 = ca.MX.sym("z0", 5)  # the chain of stages below takes the same p, c, sel, tol
    out = [z0, z0, ca.MX.zeros(6), ca.MX.zeros(6, 5), ca.MX.zeros(4), ca.MX(ca.inf)]
    done, residuals, taus, evaluated = ca.MX(0), [], [], ca.MX(0)
    for _ in range(NEWTON_STEPS + 1):
        evaluated += 1 - done
        *out, done = maybe(done, *out, p, c, sel, tol)
        residuals.append(out[5])
        taus.append(out[1][4])
    return ca.Function(f"newton_solve_{steps}", [z0, p, c, sel, tol],
                       [out[1], out[2], out[3], out[4], ca.vertcat(*residuals), ca.vertcat(*taus), evaluated - 1],
                       ["z0", "p", "c", "sel", "tol"], ["z", "G", "G_z", "q_minus", "residuals", "taus", "steps"])


EVENT_BATCH = 16  # event-located steps per call of event_steps


def event_functions() -> Buffered:
    """(x, s, p) -> (q(s), r, dr/dt there): a short flow from a grid point (the event-located simulation's
    step), compiled where that is possible."""
    return _events()[0]


def event_steps() -> Buffered:
    """(x, h, p) -> (q, r) after each of EVENT_BATCH steps h of event_functions from x (columns): the
    simulation's steps in one call."""
    return _events()[1]


@functools.lru_cache(maxsize=None)
def _events() -> tuple:
    return tuple(Buffered(fn) for fn in CC.cached_many("flexible_events", _event_step))


def _event_step() -> tuple:
    x, s, p = ca.SX.sym("x", 4), ca.SX.sym("s"), ca.SX.sym("p", 7)
    rhs = lambda v: F.flight_rhs(v, p)  # noqa: E731
    xs = flow(rhs, x, s, 2)
    rdot = ca.mtimes(F.contact_gradient(xs, p), rhs(xs))
    local = ca.Function("local", [x, s, p], [xs, F.contact(xs, p), rdot], ["x", "s", "p"], ["q", "r", "rdot"])
    xm, hm, pm = ca.MX.sym("x", 4), ca.MX.sym("h"), ca.MX.sym("p", 7)
    Q, R, _ = local.mapaccum("event_steps", EVENT_BATCH)(xm, ca.repmat(hm, 1, EVENT_BATCH),
                                                        ca.repmat(pm, 1, EVENT_BATCH))
    return local, ca.Function("steps", [xm, hm, pm], [Q, R], ["x", "h", "p"], ["q", "r"])
