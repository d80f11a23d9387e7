"""Fore/hind asymmetry (the paper's future work): gaits of the asymmetric model, reached by continuation
from the paper's symmetric ones.

Without the reversor R there is no half cycle and no posture (31): the full cycle is shot on the apex
section (ydot_c = 0 in flight) with E0, xdot_c(0) and thetadot1(0) fixed as in Sec. IV-C, and theta1(0),
theta2(0), thetadot2(0), gamma1, gamma2 and the durations unknown (bounding.gait.segments). Why that is
well posed: the apex-to-apex map acts on the section's 5-dimensional energy level (y_c follows from E0);
its fixed points with both touchdown angles free form a 2-parameter set, and fixing xdot_c(0) and
thetadot1(0) leaves isolated gaits (`rank_report`: family_dimension 0 for bounding). The hop keeps a
1-parameter family, time reversal being a reversor without the fore-aft mirror, and keeps its extra
condition gamma1 = gamma2 (bounding.gait.shooting.posedness_rows). The rigid body's pitch theta(0) is
free.

A homotopy p(s) = (1 - s) p_a + s p_b in the model's parameter vector (linear: dG/ds = G_p (p_b - p_a),
one AD direction) carries a gait from p_a (s = 0) to p_b (s = 1); it is traced by bounding.numerics.continuation
in X = [w, s], its folds and ends (a duration through zero) located on the way.

Events that the symmetry makes simultaneous (the hop's and the rigid body's touchdowns and liftoffs of
both legs together) separate with asymmetry: such a segment is split in two, the second of duration 0 at
s = 0, and the order of the two events is the one in which that duration grows along the tangent.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bounding.numerics.buffered import Buffered, buffered
from bounding.numerics.continuation import tangent, trace
from bounding.gait.branch import angles_in_range, as_guess, duration_tests, grazing_tests, on_curve
from bounding.gait.result import Gait
from bounding.gait.segments import full_shooting, shooting_once, split, swap
from bounding.gait.shooting import TOLERANCE, bordered, extra_rows, shoot
from bounding.parameters import GAIT_INDEX, PAIRED, Parameters
from bounding.results import Status


def parameters_of(vector) -> Parameters:
    """The Parameters of an asymmetric gait model's vector p (generated.parameters.GAIT_NAMES); the
    symmetric fields are the pairs' means."""
    v = {name: float(vector[i]) for name, i in GAIT_INDEX.items()}
    means = {n: (v[n + "1"] + v[n + "2"]) / 2 for n in PAIRED}
    return Parameters(**means, g=v["g"], **{k: x for k, x in v.items() if k[-1] in "12"})


def lifted(gait: Gait) -> Gait:
    """A found gait of the symmetric model as a start in the asymmetric model at equal parameters (w gains
    theta2(0) = -theta1(0), thetadot2(0) = thetadot1(0) from (31)), not solved again."""
    if gait.asymmetric or not gait.found:
        return gait
    w = np.r_[gait.w, [-gait.w[0], gait.thetadot]] if gait.model == "flexible" else np.array(gait.w, float)
    return _with(gait, gait.segments, w)


def lift(gait: Gait) -> Gait:
    """A gait of the symmetric model as the same gait of the asymmetric model at equal parameters,
    solved and confirmed there (`lifted`, then the shooting)."""
    start = lifted(gait)
    if start is gait:
        return gait
    return shoot(gait.kt, gait.E0, gait.xdot, gait.thetadot, params=gait.params, model=gait.model, guess=start)


NEAR_CHANGE = 0.04  # a homotopy's largest relative parameter change below which its steps lengthen (Homotopy.steps)
ONE_STEP = 1.25  # the longest step (arclength, of unit tangent): past s = 1 at once where the tangent is mostly along s


@dataclass
class Homotopy:
    """The straight line p(s) = (1 - s) p_a + s p_b between two parameter vectors of the asymmetric model."""

    p_a: np.ndarray
    p_b: np.ndarray

    def at(self, s: float) -> np.ndarray:
        return (1 - s) * self.p_a + s * self.p_b

    @property
    def direction(self) -> np.ndarray:
        return self.p_b - self.p_a

    def steps(self) -> tuple:
        """(first, longest) continuation step along s: 0.1 and 0.25, or longer where no parameter moves by more
        than NEAR_CHANGE relative (up to one step of ONE_STEP, past s = 1, where the largest moves NEAR_CHANGE / 4:
        the design searches' neighbours; a step of 1.0 stopped short of s = 1 and took a second corrector). From
        an asymmetric gait to m2 - 0.1 kg: 0.50 s against 1.11 s in steps of 0.25, the same gait to 4e-11."""
        size = np.maximum(np.maximum(np.abs(self.p_a), np.abs(self.p_b)), 1e-300)
        change = float(np.max(np.abs(self.direction) / size))
        longest = min(ONE_STEP, max(0.25, 0.25 * NEAR_CHANGE / max(change, 1e-300)))
        return (0.1, 0.25) if longest == 0.25 else (longest, longest)


def _system(gait, line: Homotopy, once=False):
    """(X = [w, s], level) -> (G, [G_w, G_s]) of the gait's full-cycle shooting along the homotopy, with its
    well-posedness rows (once: on the virtual machine, for a single evaluation)."""
    cond, rows, d = np.array([gait.E0, gait.xdot, gait.thetadot]), extra_rows(gait), line.direction

    def system(X, level):
        newton = (shooting_once if once else lambda *a: full_shooting(*a)[0])(
            gait.model, tuple(gait.segments), gait.steps * 2**level, True)
        G, Gw, Gs, _ = (Buffered if once else buffered)(newton)(X[:-1], cond, line.at(X[-1]), d)  # once: not kept
        return bordered(G, Gw, Gs, rows, X[:-1])
    return system


@dataclass
class AsymmetryBranch:
    """Gaits along a homotopy in the parameters: the members at the requested s, the special points
    (folds, branch ends) located on the traced curve, and the curve."""

    line: Homotopy
    s: np.ndarray
    members: list
    special_points: list = field(default_factory=list)  # dicts: kind, s, reason, test
    pieces: list = field(default_factory=list)  # (the gait whose segment list a curve has, the Curve)


MAX_SWITCHES = 4  # event-order swaps followed along one homotopy


def trace_homotopy(start: Gait, line: Homotopy, s_values, max_folds: int = 12) -> AsymmetryBranch:
    """The branch of the asymmetric model's gaits through `start` (a found gait at p_a, either model), traced
    from s = 0 to max(s_values), and its members at s_values (solved from the curve and confirmed; at s = 0,
    start itself: the asymmetric model there is the paper's, to 1e-12). Where a
    phase between two events of different legs shrinks to nothing, the two events swap order and the
    branch goes on in the new phase sequence (`swap`), up to MAX_SWITCHES times. max_folds: the folds a curve is
    followed through (continuation.trace's; 0: it stops at its first)."""
    s_values = np.asarray(s_values, float)
    if not start.found:
        return AsymmetryBranch(line, s_values, [_not_found(start, line, s, f"no start: {start.message}")
                                                for s in s_values])
    hi = float(max(s_values.max(), 0.0)) + 1e-9
    gait = _separated(lifted(start), line)
    X0, pieces, specials = np.r_[gait.w, 0.0], [], []
    while True:
        tests = duration_tests(gait) + grazing_tests(gait, line.at)  # a phase or a crossing rate through zero
        ds, ds_max = line.steps()
        curve = trace(_system(gait, line), X0, lo=-1e-9, hi=hi, tests=tests, tol=TOLERANCE, ds=ds, ds_max=ds_max,
                      feasible=angles_in_range, max_level=1, show=lambda u: f"s = {u:.6g}", max_folds=max_folds)
        pieces.append((gait, curve))
        terminal = [sp for sp in curve.specials if sp.kind in ("branch_end", "grazing")]
        if terminal:  # the located end belongs to the curve: members up to it are interpolated from it
            curve.X, curve.levels = np.vstack([curve.X, terminal[-1].X]), curve.levels + [terminal[-1].level]
        ends = [sp for sp in terminal if sp.test.startswith("duration_")]
        swapped = swap(gait.segments, ends[-1].X[:-1], int(ends[-1].test.split("_")[1]) - 1) if ends else None
        if swapped is not None and len(pieces) > MAX_SWITCHES:
            swapped = None
        for sp in curve.specials:
            reason = ("s turns back: two gaits of the branch meet, and beyond it the branch has none"
                      if sp.kind == "fold" else sp.reason)
            kind = sp.kind
            if swapped is not None and sp is ends[-1]:
                kind, reason = "event_swap", reason.split(":")[0] + ": the two events swap order and the branch goes on"
            specials.append({"kind": kind, "s": float(sp.X[-1]), "test": sp.test, "reason": reason})
        if swapped is None:
            break
        gait = _with(gait, *swapped)
        X0 = np.r_[swapped[1], ends[-1].X[-1]]
    members = [start if s == 0 else _member(pieces, line, float(s)) for s in s_values]
    return AsymmetryBranch(line, s_values, members, specials, pieces)


def _with(gait, segments, w) -> Gait:
    """The gait's fields with another segment list and unknowns (a start for the shooting)."""
    return Gait(gait.kt, gait.E0, gait.xdot, gait.thetadot, gait.model, gait.params, w, segments, gait.residual,
                gait.iterations, True, gait.status, gait.message, steps=gait.steps, asymmetric=True)


def _separated(start: Gait, line: Homotopy) -> Gait:
    """The start with its simultaneous events split (`split`), each pair ordered so that the new phase's
    duration grows with s along the tangent; the start itself where it has none."""
    if not start.found:
        return start
    segments, w, zero = split(start.segments, start.w)
    if not zero:
        return start
    G, J = _system(_with(start, segments, w), line, once=True)(np.r_[w, 0.0], 0)
    t = tangent(J)
    flips = tuple(k for k, j in zero if t[3 + j] * t[-1] < 0)
    # events the homotopy does not separate (the rigid body's inertia split changes nothing) stay together
    keep = tuple(k for k, j in zero if abs(t[3 + j]) <= 1e-9 * abs(t[-1]))
    return _with(start, *split(start.segments, start.w, flips, keep)[:2])


def _member(pieces, line, s) -> Gait:
    """The gait at s from the traced curves (interpolated, then solved and confirmed); not found beyond them."""
    params, kt = parameters_of(line.at(s)), float(line.at(s)[GAIT_INDEX["k_t"]])  # k_t moves with p where it differs
    for start, curve in pieces:
        found = on_curve(curve, s)
        if found is not None:
            return shoot(kt, start.E0, start.xdot, start.thetadot, params=params, model=start.model,
                         guess=as_guess(start, *found, params=params))
    start, curve = pieces[-1]
    reach = max(float(c.X[:, -1].max()) for _, c in pieces)
    folds = [float(sp.X[-1]) for _, c in pieces for sp in c.specials if sp.kind == "fold"]
    at = folds[0] if folds else reach
    why = (f"it folds back at s = {at:.6g} ({_values(line, at)})" if folds else
           f"it ends at s = {at:.6g} ({_values(line, at)}; {curve.end})")
    return _not_found(start, line, s, f"not on the branch continued from the symmetric gait: {why}, short of "
                                      f"s = {s:.6g} ({_values(line, s)})")


def _values(line: Homotopy, s: float) -> str:
    """The parameters the homotopy moves, at s, as text ('k_leg1 = 6800, k_leg2 = 8800')."""
    p = line.at(s)
    return ", ".join(f"{name} = {p[i]:.6g}" for name, i in GAIT_INDEX.items() if line.direction[i] != 0)


def _not_found(start, line, s, message):
    return Gait.not_found(start.kt, start.E0, start.xdot, start.thetadot, start.model, parameters_of(line.at(s)),
                          message, status=Status.NO_START)


def _asymmetric_p(gait: Gait) -> np.ndarray:
    """A gait's parameter vector in the asymmetric model's layout (a symmetric gait's: each pair equal)."""
    return np.asarray(gait.p, float) if gait.asymmetric else gait.params.gait_vector(gait.kt)


def branch_along(start: Gait, params: Parameters, points: int) -> tuple[list, float, dict | None]:
    """(members, reach, end) of the branch of the asymmetric model's gaits from START (a found gait of either
    model) along the homotopy in p to PARAMS at start's k_t: the confirmed members at `points` equal steps of
    s in (0, 1] up to the reach, the s up to which the branch goes (its first fold, where it turns back; or
    where it ends, a branch end or a grazing; or where its curve stops), and that special point (None where
    there is none, as where the curve reaches s = 1)."""
    line = Homotopy(_asymmetric_p(start), params.gait_vector(start.kt))
    branch = trace_homotopy(start, line, np.linspace(0, 1, points + 1)[1:], max_folds=0)  # no further than a fold
    s_along = np.concatenate([curve.X[:, -1] for _, curve in branch.pieces])  # in the curves' order
    back = np.flatnonzero(np.diff(s_along) < 0)
    folds = [sp for sp in branch.special_points if sp["kind"] == "fold"]
    if back.size or folds:  # it turns back at its first fold (where the trace stops: the step past it may still
        # end at a larger s than the point before it), located between the last points before and after it
        turn = float(s_along[back[0]]) if back.size else None
        folds = [sp for sp in folds if turn is None or turn <= sp["s"] <= turn + 0.05]
        end = min(folds, key=lambda sp: sp["s"]) if folds else None
        reach = end["s"] if end else turn
    else:  # a terminal end is the curve's last point (its last step may pass s = 1)
        reach = min(1.0, float(s_along[-1]))
        ends = [sp for sp in branch.special_points if sp["kind"] in ("branch_end", "grazing")
                and abs(sp["s"] - reach) <= 1e-9]
        end = ends[0] if ends else None
    found = [g for g, s in zip(branch.members, branch.s) if g.success and g.peaks and s <= reach]
    return found, reach, end


def continued_to_asymmetric(start: Gait, params: Parameters, kt: float | None = None) -> Gait:
    """The gait of the asymmetric model at PARAMS and k_t = kt (default start.kt): START, a found gait (the
    paper's at the pairs' means, or one of the asymmetric model at other parameters), continued along the
    straight homotopy in p (k_t included) to the requested values. A Newton solve from an asymmetric neighbour
    1 % away in k_t or 0.1 kg in m2 can stall at a residual of 1e-6 (its full-cycle system is overdetermined and
    ill-conditioned, smallest singular value 6e-4 of the largest 3e3); the homotopy's corrector steps are
    short. Never raises on a failed solve."""
    kt = start.kt if kt is None else float(kt)
    if not start.found:
        return Gait.not_found(kt, start.E0, start.xdot, start.thetadot, start.model, params, "no gait to continue "
                              f"from: {start.message}", residual=start.residual, status=start.status)
    line = Homotopy(_asymmetric_p(start), params.gait_vector(kt))
    gait = trace_homotopy(start, line, [1.0]).members[0]
    if gait.found:
        gait.message += (" (continued from the symmetric gait at the mean fore/hind parameters, hips at L)"
                         if not start.asymmetric else f" (continued from the gait at {_values(line, 0.0)})")
    return gait
