"""The gait's segment lists and the shooting systems built over them (bounding.numerics.hybrid).

A gait is a list of Segments from the apex (31) back to the apex: each a stance mode, the events that
end it and the touchdowns they pin. Unknowns w = [theta1(0), gamma1, gamma2, tau_1..tau_K]; with E0,
xdot_c(0) and thetadot1(0) fixed (Sec. IV-C) the apex state follows from theta1(0). Residuals: the
guards that end each segment, and the apex state after the cycle equal to the initial one. The fore/hind
asymmetric model has no posture (31): its w ends with the free [theta2(0), thetadot2(0)] (the rigid body's
theta(0) is free instead of 0).

The reversor R (fore-aft mirror with time reversal) fixes the apex posture (31), so a gait that leaves
Fix(R) and meets it again half a cycle later (double stance, feet mirror images) is periodic: HALF
lists those half cycles, FULL the full cycles they unfold to.
"""
from __future__ import annotations

import functools

import hashlib

import casadi as ca
import numpy as np

from bounding.numerics import compiled as CC

from bounding.gait.model import NQUAD, Looped, section_indices
from bounding.gait.model import model as model_of
from bounding.numerics.budget import check
from bounding.numerics.hybrid import Segment, compose

STEPS = 16  # order-12 steps per phase: the period agrees with 64 steps to 1e-13 s on the paper's gaits
S = Segment
HALF = {  # apex -> Fix(R): the last segment ends in mid stance, on no guard
    "together": (S((0, 0), (0, 1)), S((1, 1), ())),
    "fore_first": (S((0, 0), (1,)), S((0, 1), (0,)), S((1, 1), ())),
    "hind_first": (S((0, 0), (0,)), S((1, 0), (1,)), S((1, 1), ())),
}
FULL = {  # the full cycle, and which half-cycle duration makes each segment (the last one twice: the middle)
    "together": ((S((0, 0), (0, 1)), S((1, 1), (2, 3)), S((0, 0), (4,))), (0, 1, 0)),
    "fore_first": ((S((0, 0), (1,)), S((0, 1), (0,)), S((1, 1), (3,)), S((1, 0), (2,)), S((0, 0), (4,))),
                   (0, 1, 2, 1, 0)),
    "hind_first": ((S((0, 0), (0,)), S((1, 0), (1,)), S((1, 1), (2,)), S((0, 1), (3,)), S((0, 0), (4,))),
                   (0, 1, 2, 1, 0)),
}


def full_cycle(key, w_half):
    """(segments, w) of the full cycle unfolded from a half cycle of HALF[key]."""
    segments, parts = FULL[key]
    tau = w_half[3:]
    durations = [tau[k] * (2 if k == len(tau) - 1 else 1) for k in parts]
    return segments, np.r_[w_half[:3], durations]


def half_cycle(segments, w):
    """(key, half-cycle unknowns) of a full cycle that is one of FULL; None otherwise."""
    for key, (full, parts) in FULL.items():
        if tuple(segments) == full:
            tau = [w[3 + parts.index(k)] / (2 if k == max(parts) else 1) for k in range(max(parts) + 1)]
            return key, np.r_[w[:3], tau]
    return None


def durations(w, segments) -> np.ndarray:
    """The segment durations tau_1..tau_K within the unknowns w."""
    return w[3:3 + len(segments)]


def _apex_and_cycle(mdl, segments, steps, w, cond, p, residuals, looped=False, before_reset=None):
    x0 = mdl.apex_of(w, len(segments), cond, p)
    X0 = ca.vertcat(x0, ca.MX.zeros(2 + NQUAD))
    return x0, compose(Looped(mdl) if looped else mdl, segments, X0, durations(w, segments), p, w[1:3], steps,
                       residuals, before_reset)


def transversal_events(segments) -> list:
    """(segment k, guard e) of every touchdown and liftoff that ends a segment, in order: the events whose
    crossing `transversality` measures (the apex's guard ydot_c always falls at -g)."""
    return [(k, e) for k, seg in enumerate(segments) for e in seg.guards if e < 4]


def _transversality(mdl, segments, states, w, p):
    """The rate at which each transversal_events guard crosses zero, signed positive where it crosses the way
    its event needs: -d(hip height)/dt at a touchdown (the hip falls to l cos gamma), d(length)/dt at a
    liftoff (the leg grows through l). Zero: the guard grazes its event (the sequence's edge)."""
    out = []
    for k, e in transversal_events(segments):
        _, _, _, hip_vel, length_rates = mdl.guard(states[k], p, w[1:3])
        out.append(-hip_vel[2 * e + 1] if e < 2 else length_rates[e - 2])
    return ca.vertcat(*out) if out else ca.MX.zeros(0, 1)


def _tag(kind, segments, steps, asymmetric=False) -> str:
    """A C identifier naming one shooting system."""
    return f"{kind}{'_asymmetric' if asymmetric else ''}_{hashlib.sha1(repr(segments).encode()).hexdigest()[:10]}_{steps}"


def _unknowns(mdl, segments):
    return ca.MX.sym("w", 3 + len(segments) + mdl.n_rest), ca.MX.sym("cond", 3), ca.MX.sym("p", mdl.np)


def _cycle(kind, segments, steps, looped, asymmetric=False):
    mdl = model_of(kind, asymmetric)
    w, cond, p = _unknowns(mdl, segments)
    res, before = [], []
    x0, X = _apex_and_cycle(mdl, segments, steps, w, cond, p, res, looped, before)
    res.append(mdl.section(X[:mdl.nx]) - mdl.section(x0))
    return w, cond, p, ca.vertcat(*res), X, _transversality(mdl, segments, before, w, p)


def _poincare(kind, segments, steps, looped, name, asymmetric=False):
    """(s0, gamma, tau, p) -> (S_s, S_t, C_s, C_t): the apex-to-apex map's Jacobian blocks at the apex state
    s0, differentiated along the apex section's coordinates only (section_indices: not x_c, to which nothing
    is sensitive, nor ydot_c, zero on the section; 11 AD directions instead of 13, a fifth faster).
    A segment that ends on two events at once (the hop's touchdowns, its liftoffs) is composed split in two, the
    second of duration 0 (split), so that each event has its own time: a perturbed state parts the events, as
    the flow does. With both events on one duration, their least-squares time (C_t has more rows than columns)
    gave the hop's pitching multipliers wrong (docs/validation.md, errata 12)."""
    mdl = model_of(kind, asymmetric)
    on = section_indices(mdl.nq)
    off = [i for i in range(mdl.nx) if i not in on]
    sec, rest = ca.MX.sym("section", len(on)), ca.MX.sym("rest", len(off))
    parts = dict(zip(on, ca.vertsplit(sec))) | dict(zip(off, ca.vertsplit(rest)))
    s0 = ca.vertcat(*(parts[i] for i in range(mdl.nx)))
    parted, _, zero = split(segments, np.zeros(3 + len(segments)))  # each event its own time
    tau, gm, p = ca.MX.sym("tau", len(parted)), ca.MX.sym("gamma", 2), ca.MX.sym("p", mdl.np)
    guards = []
    Xs = compose(Looped(mdl) if looped else mdl, parted, ca.vertcat(s0, ca.MX.zeros(2 + NQUAD)), tau, p, gm,
                 steps, guards)
    C, Sx = ca.vertcat(*guards), mdl.section(Xs[:mdl.nx])
    J = _jacobian(ca.vertcat(Sx, C), ca.vertcat(sec, tau), by_columns=not looped)  # the four blocks at once
    ns, n = Sx.shape[0], len(on)
    blocks = ca.Function("blocks", [sec, rest, gm, tau, p], [J[:ns, :n], J[:ns, n:], J[ns:, :n], J[ns:, n:]])
    full, given = ca.MX.sym("s0", mdl.nx), ca.MX.sym("tau", len(segments))
    inserted = {j for _, j in zero}
    rest_of = iter(ca.vertsplit(given))
    taus = ca.vertcat(*(ca.MX(0) if j in inserted else next(rest_of) for j in range(len(parted))))
    return ca.Function(name, [full, gm, given, p], blocks(full[on], full[off], gm, taus, p),
                       ["s0", "gamma", "tau", "p"], ["S_s", "S_t", "C_s", "C_t"])


@functools.lru_cache(maxsize=None)
def full_shooting(kind: str, segments: tuple, steps: int, asymmetric: bool = False):
    """The hot functions of the full-cycle shooting G(w; cond = [E0, xdot_c, thetadot1], p): the residual,
    its Jacobian and its derivative along a direction d of p (G, G_w, G_d, X_end; d = e_kt for k_t, the
    homotopy's direction for asymmetry), the apex-to-apex map's Jacobian pieces at fixed angles
    (S_s, S_t, C_s, C_t, at the shooting's own steps: _poincare), and the residual G with the events' crossing
    rates T (_transversality) without derivatives: loops over the model's compiled step kernel where a compiler
    exists, stored as graphs (bounding.numerics.compiled.graphs).

    The Poincare map has the shooting's steps because at half of them its multipliers were up to 1.3e-3 off at
    400 J and low k_t (the hop at k_t 50, 60, 70.22: 1.3e-3, 2.7e-4, 1.4e-4 against 32 steps; case 2 and 3 at
    k_t 60: 1.4e-4, 1.7e-4), periods of 0.31-0.39 s; at 16 steps they agree with 32 to 3.6e-7 there (at k_t 50;
    1e-7 at 60 and 70.22)."""
    looped = CC.active()
    tag = _tag(kind, segments, steps, asymmetric)

    def build():  # the newton and residual functions from one symbolic cycle; the Poincare map at its steps
        cycle = _cycle(kind, segments, steps, looped, asymmetric)
        newton = _newton(cycle, f"gait_shooting_{tag}", by_columns=not looped)
        check()  # each piece's Jacobian is an uninterruptible tenth of a second or more: the budget between them
        poincare = _poincare(kind, segments, steps, looped, f"gait_poincare_{tag}", asymmetric)
        check()
        return newton, poincare, _residual(cycle, f"gait_residual_{tag}")

    return CC.graphs(f"gait_{tag}", build)


def located_poincare(kind: str, segments: tuple, steps: int, asymmetric: bool = False) -> ca.Function:
    """The Poincare map of the shooting at `steps` (full_shooting's), for locating Floquet crossings along a
    family, whose k_t is wanted to continuation.SPECIAL_TOLERANCE."""
    return full_shooting(kind, segments, steps, asymmetric)[1]


COARSE_STEPS = 8  # steps per phase of coarse_poincare


@functools.lru_cache(maxsize=None)
def coarse_poincare(kind: str, segments: tuple, asymmetric: bool = False) -> ca.Function:
    """The Poincare map at COARSE_STEPS a phase (its multipliers 1e-8 to 1e-3 off, full_shooting), for a Floquet
    curve's differenced row, whose error slows the corrector only: at the shooting's 16 steps Fig. B1's three
    panels took 101 s against 65 s. Its own graph, stored on first use."""
    tag = _tag(kind, segments, COARSE_STEPS, asymmetric)
    build = functools.partial(_poincare, kind, segments, COARSE_STEPS, CC.active(), f"gait_poincare_{tag}", asymmetric)
    return CC.graphs(f"gait_poincare_coarse_{tag}", lambda: (build(),))[0]


def _residual(cycle, name):
    """(w, cond, p) -> (G, T) of the full-cycle shooting (a _cycle), without derivatives: a start checked at a
    ninth of the cost; T the events' crossing rates (_transversality), for the branch's grazing tests."""
    w, cond, p, G, _, T = cycle
    return ca.Function(name, [w, cond, p], [G, T], ["w", "cond", "p"], ["G", "T"])


def _newton(cycle, name, by_columns=False):
    """(w, cond, p, d) -> (G, G_w, G_d, X_end) of the full-cycle shooting (a _cycle; see full_shooting); by_columns:
    see _jacobian."""
    w, cond, p, G, X, _ = cycle
    d = ca.MX.sym("d", p.shape[0])
    return ca.Function(name, [w, cond, p, d], [G, _jacobian(G, w, by_columns), ca.jtimes(G, p, d), X],
                       ["w", "cond", "p", "d"], ["G", "G_w", "G_d", "X_end"])


COLUMNS = 4  # _jacobian(by_columns=True): forward directions a sweep


def _jacobian(f, x, by_columns=False):
    """df/dx in one AD call, or (by_columns) in forward sweeps of COLUMNS directions with the time budget checked
    between them: an unrolled graph's (the virtual machine's) whole Jacobian is one uninterruptible build of
    up to 1.75 s (an asymmetric family's _newton, measured), which let a 1.5 s command run 3.75 s under load."""
    if not by_columns:
        return ca.jacobian(f, x)
    eye, blocks = np.eye(x.shape[0]), []
    for k in range(0, x.shape[0], COLUMNS):
        check()
        blocks.append(ca.jtimes(f, x, ca.DM(eye[:, k:k + COLUMNS])))
    return ca.horzcat(*blocks)


def shooting_once(kind: str, segments: tuple, steps: int, asymmetric: bool = False) -> ca.Function:
    """full_shooting's first function on CasADi's virtual machine, built but never compiled: for a
    segment list evaluated once (cheaper than compiling it)."""
    return _newton(_cycle(kind, segments, steps, False, asymmetric), "gait_shooting_once", by_columns=True)


@functools.lru_cache(maxsize=None)
def residual_once(kind: str, segments: tuple, steps: int, asymmetric: bool = False) -> ca.Function:
    """full_shooting's residual (G, T) on CasADi's virtual machine, built but never compiled: for a segment list
    evaluated a few times (a period-2 gait's first stride, bounding.gait.switch)."""
    return _residual(_cycle(kind, segments, steps, False, asymmetric), "gait_residual_once")


def kt_direction(model) -> np.ndarray:
    """d = e_kt: the direction of p along which full_shooting's G_d is dG/dk_t (k_t is first in every p)."""
    return np.eye(model.np)[0]


@functools.lru_cache(maxsize=None)
def shooting_sensitivity(kind: str, segments: tuple, steps: int, asymmetric: bool = False) -> ca.Function:
    """(G_w, G_p, I, I_w, I_p, G_cond, I_cond) of the full-cycle shooting, I the GRF quadratures, cond =
    [E0, xdot_c(0), thetadot1(0)]: for `gait_sensitivities` (the design searches' gradients), its own graph
    stored on first use. One forward sweep for [G; I] in [w, p, cond] together: 32 ms a case-2 gait
    (377 ms unrolled on CasADi's virtual machine; 65 ms with a sweep for each Jacobian), the same numbers to the
    bit."""
    tag = _tag(kind, segments, steps, asymmetric)

    def build():
        w, cond, p, G, X, _ = _cycle(kind, segments, steps, CC.active(), asymmetric)
        quad = X[model_of(kind, asymmetric).nx + 2:]
        nG, nw, n_p = G.shape[0], w.shape[0], p.shape[0]
        J = ca.jacobian(ca.vertcat(G, quad), ca.vertcat(w, p, cond))
        return ca.Function(f"gait_sensitivity_{tag}", [w, cond, p],
                           [J[:nG, :nw], J[:nG, nw:nw + n_p], quad, J[nG:, :nw], J[nG:, nw:nw + n_p],
                            J[:nG, nw + n_p:], J[nG:, nw + n_p:]],
                           ["w", "cond", "p"], ["G_w", "G_p", "I", "I_w", "I_p", "G_cond", "I_cond"])
    return CC.graphs(f"gait_sensitivity_{tag}", lambda: (build(),))[0]


@functools.lru_cache(maxsize=None)
def half_shooting(kind: str, key: str, steps: int):
    """Functions of the R-symmetric half cycle HALF[key]: from the apex (31) to a double-stance point in
    Fix(R): ydot_c = 0, the posture mirror-symmetric (theta1 + theta2 = 0; theta = 0 for the rigid body),
    thetadot1 = thetadot2, and the feet mirror images about x_c. Returns (G, [G, G_w], [G_w, G_cond])."""
    tag = f"{kind}_{key}_{steps}"

    @functools.lru_cache(maxsize=None)
    def system():
        mdl = model_of(kind)
        nx, nq = mdl.nx, mdl.nq
        segments = HALF[key]
        w, cond, p = _unknowns(mdl, segments)
        res = []
        _, X = _apex_and_cycle(mdl, segments, steps, w, cond, p, res, looped=CC.active())
        res += [X[nq + 1], X[2] + X[3], X[nq + 2] - X[nq + 3]] if nq == 4 else [X[nq + 1], X[2]]
        res.append(X[nx] + X[nx + 1] - 2 * X[0])
        return w, cond, p, ca.vertcat(*res)

    def build():  # the symbolic system only when its graphs are not stored
        w, cond, p, G = system()
        return tuple(ca.Function(name, [w, cond, p], outputs, ["w", "cond", "p"], names) for name, outputs, names in (
            (f"half_cycle_{tag}", [G], ["G"]),
            (f"half_cycle_jacobian_{tag}", [G, ca.jacobian(G, w)], ["G", "G_w"]),
            (f"half_cycle_directions_{tag}", [ca.jacobian(G, w), ca.jacobian(G, cond)], ["G_w", "G_cond"])))

    return CC.graphs(f"half_cycle_{tag}", build)


def after_event(mode, event):
    """The stance flags after one event: a touchdown (0, 1) loads its leg, a liftoff (2, 3) unloads it."""
    st = list(mode)
    st[event % 2] = 1 if event < 2 else 0
    return tuple(st)


def swap(segments, w, k):
    """(segments, w) with the events ending segments k - 1 and k (of different legs) in the other order,
    segment k's duration set to 0: the phase sequence beyond a point where segment k shrinks to nothing;
    None where that is no such pair (a flight at either end of the cycle)."""
    if not 0 < k < len(segments) - 1 or len(segments[k].guards) != 1 or len(segments[k - 1].guards) != 1:
        return None
    a, b = segments[k - 1].guards[0], segments[k].guards[0]
    if a % 2 == b % 2:
        return None
    new = list(segments)
    new[k - 1] = Segment(segments[k - 1].mode, (b,))
    new[k] = Segment(after_event(segments[k - 1].mode, b), (a,))
    w = np.array(w, float)
    w[3 + k] = 0.0
    return tuple(new), w


def split(segments, w, flips=(), keep=()):
    """(segments, w) with every segment that ends on two events at once split in two (the second of
    duration 0); flips: the indices of those segments whose second event goes first; keep: those left
    whole."""
    new, taus, zero = [], [], []
    tau = durations(w, segments)
    for k, seg in enumerate(segments):
        if len(seg.guards) == 2 and k not in keep:
            a, b = seg.guards[::-1] if k in flips else seg.guards
            new += [Segment(seg.mode, (a,)), Segment(after_event(seg.mode, a), (b,))]
            taus += [tau[k], 0.0]
            zero.append((k, len(new) - 1))
        else:
            new.append(seg)
            taus.append(tau[k])
    return tuple(new), np.r_[w[:3], taus, w[3 + len(segments):]], zero
