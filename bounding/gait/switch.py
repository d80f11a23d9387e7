"""Branch switching at a period doubling: where a Floquet multiplier of a gait's apex return map crosses -1
along its k_t branch (Fig. 7: case 2 at k_t 316.9, case 3 at 331.9, 300 J), a branch of period-2 gaits is
born: two strides, twice the period.

The multipliers are those of the map at fixed touchdown angles (a robot built with them), so the period-2
gaits are sought at the crossing gait's angles gamma*, with the whole apex state on the energy level free
(the forward speed and pitch rate, and for the flexible body theta2(0), thetadot2(0) as in the asymmetric
model: a period-2 gait's apex need not be R-symmetric): X = [w, xdot_c(0), thetadot1(0), log k_t] of the
two-stride shooting (the segment list twice, bounding.gait.segments.full_shooting of it: the apex between
the strides is one of its events), with rows gamma = gamma* and y_c's closure left out (energy's). The
period-1 gait run twice solves it along k_t; at the crossing its Jacobian's null space is two-dimensional,
and the direction in it whose two strides differ is the period-2 branch's (the critical eigenvector,
opposite in the two strides). A first period-2 point is solved at v . (X - X*) = STEPS[0] on each side,
then continued away in k_t by pseudo-arclength (bounding.numerics.continuation) to where a phase's duration
vanishes (located, and the gait just before it simulated) or the range ends. Each member is solved and
confirmed like every gait (two strides simulated), its multipliers those of the two-stride map."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bounding.gait.asymmetry import lifted
from bounding.gait.branch import duration_tests
from bounding.gait.result import Gait
from bounding.gait.model import section_indices
from bounding.gait.segments import full_shooting, kt_direction, residual_once
from bounding.gait.shooting import TOLERANCE, residual_slope, shoot
from bounding.numerics.buffered import buffered
from bounding.numerics.continuation import arclength_scale, trace
from bounding.numerics.newton import solve
from bounding.numerics.progress import progress as progress_bar

STEPS = (1e-2, 2e-2, 5e-3)  # v . (X - X*) of the first period-2 point (X scaled as the continuation scales it)
RANK_DROP = 1e-5  # the two-stride Jacobian's second-smallest singular value, relative, at a period doubling
GIVE_UP = (8, 1e-6)  # a first point beside a crossing whose Newton iteration is still above 1e-6 after 8 steps is
# not there (bounding.numerics.newton: give_up): each step is a two-stride Jacobian, 0.1-0.2 s
CLOSES = 1e-7  # max |G| of the one-stride shooting at a two-stride gait's first stride: at most this, the
# period-1 gait run twice (solved to 1e-10); a period-2 gait 0.01 from its crossing leaves 1e-4 to 3e-4 (its
# durations may differ by less than 1e-6: the hop's mirrored strides at 400 J, k_t 88.09, by 8.7e-7)


@dataclass
class SwitchedBranch:
    """The branch born at a special point: its kind, the point, its members at the grid's k_t, and why it
    could not be started where it could not (success False, message)."""

    kind: str
    at: dict
    members: list = field(default_factory=list)
    message: str = ""
    curves: list = field(default_factory=list, repr=False)  # the traced halves (continuation Curves)
    angles: tuple = ()
    gait: object = field(default=None, repr=False)  # the period-1 gait at the special point
    ends: list = field(default_factory=list)  # where each traced half ends, with the simulation's evidence

    @property
    def success(self) -> bool:
        return bool(self.curves)

    def as_dict(self) -> dict:
        return {"at": self.at, "kind": self.kind, "success": self.success, "message": self.message,
                "touchdown_angles": list(self.angles), "members": [g.as_dict() for g in self.members],
                "ends": self.ends}


def _end(curve, inside) -> dict:
    """Where a traced half ends: its located branch end, else its last point (the range's end); at a branch
    end, `inside`: the gait at the last traced point before it, solved and confirmed (the event-located
    simulation of both strides passes the same events), as in bounding.gait.branch.special_point."""
    ends = [sp for sp in curve.specials if sp.kind == "branch_end"]
    X = ends[-1].X if ends else curve.X[-1]
    out = {"kt": math.exp(X[-1]), "reason": ends[-1].reason if ends else curve.end}
    if ends and ends[-1].after is not None:
        g = inside(ends[-1].after)
        out["inside"] = {"kt": g.kt, "same_events": bool(g.found and g.checks.get("same_phase_sequence")),
                         "apex_return": g.checks.get("apex_return"), "status": g.status.label}
    return out


def doubled(gait: Gait) -> Gait:
    """The period-1 gait as a two-stride one (not re-solved): its segments and durations twice."""
    K = len(gait.segments)
    w = np.r_[gait.w[:3], gait.w[3:3 + K], gait.w[3:3 + K], gait.w[3 + K:]]
    return Gait(gait.kt, gait.E0, gait.xdot, gait.thetadot, gait.model, gait.params, w, tuple(gait.segments) * 2,
                0.0, 0, True, steps=gait.steps, asymmetric=gait.asymmetric)


def _arclength_scale(X1, X0, n, one: Gait):
    """The continuation's scale of the unknowns at X1 (its default) but for the apex rates (xdot_c, thetadot1 and,
    lifted, thetadot2) that are zero at the crossing X0, as the hop's are: their unit (1 m/s, 1 rad/s), not
    the default's floor of 1e-2, which held the hop's period-2 branch at 400 J to steps of 0.01 rad/s in its apex
    rates while they grow to 4 rad/s over 8 N m/rad of k_t (1108 corrector solves, 200 s)."""
    scale = arclength_scale(X1)
    rates = [n, n + 1] + ([n - 1] if one.asymmetric and one.model == "flexible" else [])
    scale[[i for i in rates if abs(X0[i]) < 1e-2]] = 1.0
    return scale


def _period_two(one: Gait, w, conditions, kt) -> bool:
    """Is the two-stride gait with unknowns w (doubled's layout), apex speed and pitch rate `conditions`, at kt
    of period 2: does its first stride leave the one-stride shooting of `one` a residual above CLOSES (its
    apex after one stride is not its start)? One evaluation on CasADi's virtual machine, nothing compiled."""
    K = len(one.segments)
    w1 = np.r_[w[:3 + K], w[3 + 2 * K:]]
    residual = residual_once(one.model, tuple(one.segments), one.steps, one.asymmetric)
    p = one.dynamics.vector(one.params, kt, domain=False)
    return float(np.max(np.abs(np.asarray(residual(w1, np.r_[one.E0, conditions], p)[0])))) > CLOSES


def _system(two: Gait, angles):
    """(X, level) -> ([G; w[1:3] - angles], J) of the two-stride shooting at X = [w, xdot, thetadot, log k_t]
    without y_c's closure (the apex conditions' columns by central differences of the compiled residual); the
    event-located simulation of each member checks the whole closure."""
    e_kt, n = kt_direction(two.dynamics), len(two.w)
    height = len(section_indices(two.dynamics.nq))  # the closure rows, y_c's first
    rows = np.zeros((2, n + 3))
    rows[0, 1] = rows[1, 2] = 1.0

    def system(X, level):
        w, cond, kt = X[:n], np.r_[two.E0, X[n:n + 2]], math.exp(X[-1])
        newton, _, residual = full_shooting(two.model, tuple(two.segments), two.steps * 2**level, two.asymmetric)
        p = two.dynamics.vector(two.params, kt, domain=False)
        G, Gw, Gkt, _ = buffered(newton)(w, cond, p, e_kt)
        cols = [residual_slope(residual, w, lambda t, e=np.eye(3)[j]: cond + t * e, 0.0, p,
                               1e-5 * max(1.0, abs(cond[j])))  # central: error h^2, round-off 1e-16 / h
                for j in (1, 2)]
        J = np.column_stack([np.asarray(Gw), *cols, np.ravel(Gkt) * kt])
        G = np.ravel(G)
        keep = np.arange(G.size) != G.size - height  # not y_c's closure: energy's (E0 is kept), but for the
        # flow's energy drift, which the free apex would otherwise have to absorb (a residual floor of 3e-8)
        return np.r_[G[keep], w[1:3] - angles], np.vstack([J[keep], rows])
    return system


def _member(two, angles, X, level, n):
    """The gait at a curve point, solved (its apex conditions fixed there) and confirmed."""
    w, xdot, thetadot, kt = X[:n], float(X[n]), float(X[n + 1]), math.exp(X[-1])
    guess = Gait(kt, two.E0, xdot, thetadot, two.model, two.params, w, two.segments, 0.0, 0, True,
                 steps=two.steps * 2**level, asymmetric=two.asymmetric)
    return shoot(kt, two.E0, xdot, thetadot, params=two.params, model=two.model, guess=guess)


def _at_crossing(shot: Gait, gait: Gait, angles):
    """(system, X*, the unknowns' scale, singular values, V^T) of `shot`'s system (_system, at the angles) at
    the crossing gait: V^T that of its Jacobian in the continuation's scaled unknowns, the singular values
    those of the Jacobian with its columns of unit length (a rank that does not hang on the unknowns' scale,
    whose floor of 1e-2 makes an unknown that is zero at the crossing, the hop's speed and pitch rates, a
    column 100 times too short), with the zeros of a system with fewer rows than unknowns."""
    system = _system(shot, angles)
    X0 = np.r_[shot.w, gait.xdot, gait.thetadot, math.log(gait.kt)]
    scale = arclength_scale(X0)
    _, J = system(X0, 0)
    Vt = np.linalg.svd(J * scale)[2]
    s = np.linalg.svd(J / np.linalg.norm(J, axis=0), compute_uv=False)
    return system, X0, scale, np.r_[s, np.zeros(Vt.shape[0] - s.size)], Vt


def period_two_direction(gait: Gait):
    """(the gait in the two-stride system's model, its two-stride form, the system (_system), X*, the unknowns'
    scale, the singular values (unit columns), v) at `gait`'s -1 crossing: v the period-2 branch's direction in
    the scaled unknowns, None where the system keeps its rank (second-smallest singular value above
    RANK_DROP)."""
    # the flexible body's apex in the asymmetric model's unknowns: theta2(0), thetadot2(0) free of (31), whose
    # R-symmetric apex a period-2 gait need not have (with them, and xdot, thetadot1, the whole energy level)
    one, K = lifted(gait) if gait.model == "flexible" else gait, len(gait.segments)
    two = doubled(one)
    system, X0, scale, s, Vt = _at_crossing(two, gait, np.array(gait.w[1:3], float))
    if s[-2] > RANK_DROP * s[0]:
        return one, two, system, X0, scale, s, None
    null = Vt[-2:].T  # the period-1 family's tangent and the period-2 branch's direction, mixed
    # the period-1 family keeps its two strides' durations equal: the combination of the two that does is its
    # tangent, the one orthogonal to it (the basis is orthonormal in the scaled unknowns) the period-2 branch's
    split = (null * scale[:, None])[3:3 + K] - (null * scale[:, None])[3 + K:3 + 2 * K]
    c = np.linalg.svd(split)[2][-1]
    return one, two, system, X0, scale, s, null @ np.array([-c[1], c[0]])


def period_doubled(gait: Gait, kt_lo: float, kt_hi: float, members: int = 5, at: dict | None = None) -> SwitchedBranch:
    """The branch of period-2 gaits born where `gait` (found, with a Floquet multiplier at -1) period-doubles,
    at its touchdown angles, traced over [kt_lo, kt_hi] (module doc); `members` gaits along it, evenly by
    its points, each solved and confirmed (those that are period-1 gaits run twice left out)."""
    angles = np.array(gait.w[1:3], float)
    out = SwitchedBranch("period_doubled", at or {"kind": "floquet_crossing", "kt": gait.kt, "test": "floquet_-1"},
                         angles=tuple(float(a) for a in angles), gait=gait)
    one, two, system, X0, scale, s, v = period_two_direction(gait)
    K, n = len(gait.segments), len(two.w)
    if v is None:
        out.message = (f"the two-stride system keeps its rank at k_t = {gait.kt:.6g} (its second-smallest singular "
                       f"value is {s[-2] / s[0]:.2e} of the largest, its columns of unit length): no period-2 branch "
                       "is born here at its touchdown angles in its phase sequence")
        return out

    def on_branch(Y, step, level):
        H, JY = system(Y, level)
        return np.r_[H, v @ ((Y - X0) / scale) - step], np.vstack([JY, v / scale]), None

    feasible = lambda Y: bool(np.all(np.abs(Y[1:3]) < math.pi / 2))  # noqa: E731
    messages = []
    for side in (+1, -1):  # the branch on both sides of the crossing, each traced away from it
        # near the crossing the system is nearly singular: a step further off where Newton does not converge,
        # the flow's steps doubled where it leaves a residual floor above the tolerance
        for level, step in ((0, STEPS[0]), (1, STEPS[0]), (0, STEPS[1]), (1, STEPS[1]), (1, STEPS[2])):
            sol = solve(lambda Y: on_branch(Y, side * step, level), X0 + side * step * v * scale, tol=TOLERANCE,
                        max_iter=40, feasible=feasible, give_up=GIVE_UP)  # Gauss-Newton: two or three steps where
            # it converges (case 2's: two)
            if sol.converged:
                break
        if not sol.converged:
            messages.append(f"no period-2 gait found beside k_t = {gait.kt:.6g} on one side (residual "
                            f"{sol.residual:.2e})")
            continue
        X1 = sol.x
        if not _period_two(one, X1[:n], X1[n:n + 2], math.exp(X1[-1])):
            messages.append(f"the gait solved beside k_t = {gait.kt:.6g} is the period-1 gait run twice")
            continue
        t = np.linalg.svd(system(X1, level)[1] * scale)[2][-1]
        direction = 1 if (t if t @ (side * v) >= 0 else -t)[-1] >= 0 else -1  # away from the crossing
        curve = trace(system, X1, lo=math.log(kt_lo) - 1e-9, hi=math.log(kt_hi) + 1e-9, direction=direction,
                      tol=TOLERANCE, ds=0.2, ds_max=1.0, tests=[_on(test, n) for test in duration_tests(two)],
                      level=level, feasible=feasible, max_level=2, scale=_arclength_scale(X1, X0, n, one))
        shift = 0
        if not np.allclose(curve.X[0], X1):
            curve.X, curve.levels, shift = np.vstack([X1, curve.X]), [level] + list(curve.levels), 1
        out.curves.append(curve)
        out.ends.append(_end(curve, lambda i, c=curve, k=shift: _member(two, angles, c.X[i + k], c.levels[i + k], n)))
        for i in np.unique(np.linspace(0, len(curve.X) - 1, min(members, len(curve.X))).round().astype(int)):
            g = _member(two, angles, curve.X[i], curve.levels[i], n)
            if g.found and _period_two(one, g.w, (g.xdot, g.thetadot), g.kt):
                out.members.append(g)
    out.members.sort(key=lambda g: g.kt)
    out.message = "; ".join(messages)
    return out


FOLD_STEP = 2e-2  # v . (X - X*) of the two fixed-angle gaits either side of a +1 crossing along their curve


def branched(gait: Gait, at: dict | None = None) -> SwitchedBranch:
    """What is born where a Floquet multiplier of `gait` (found) crosses +1 along its k_t branch: the gaits at
    its touchdown angles gamma* (period_doubled's unknowns and rows, one stride) solve a system whose
    Jacobian at the crossing has a null space of dimension one or more. One: those gaits form one curve
    through the crossing, and no other branch passes there at those angles. Two gaits of the curve, solved at
    v . (X - X*) = +-FOLD_STEP and confirmed by the event-located simulation, say whether it folds in k_t
    there (both on one side of k_t*) or crosses that k_t; the answer gives them with the singular values and
    the tangent's k_t component. More than one: a branch point; its other branch is not started here (the
    message says so). The rank is that of the Jacobian with unit columns (_at_crossing)."""
    angles = np.array(gait.w[1:3], float)
    out = SwitchedBranch("branch", at or {"kind": "floquet_crossing", "kt": gait.kt, "test": "floquet_+1"},
                         angles=tuple(float(a) for a in angles), gait=gait)
    one = lifted(gait) if gait.model == "flexible" else gait
    n = len(one.w)
    system, X0, scale, s, Vt = _at_crossing(one, gait, angles)
    null = int(np.sum(s < RANK_DROP * s[0]))
    values = ", ".join(f"{v / s[0]:.1e}" for v in s[-3:]) + " of the largest, its columns of unit length"
    if null != 1:
        out.message = (f"the one-stride system at the crossing's touchdown angles has a {null}-dimensional null space "
                       f"at k_t = {gait.kt:.6g} (its smallest singular values {values}): a branch point; "
                       "its other branch is not started")
        return out
    v = Vt[-1]
    tangent_kt = float(v[-1] / np.linalg.norm(v))

    def on_curve(Y, step, level):
        H, JY = system(Y, level)
        return np.r_[H, v @ ((Y - X0) / scale) - step], np.vstack([JY, v / scale]), None

    feasible = lambda Y: bool(np.all(np.abs(Y[1:3]) < math.pi / 2))  # noqa: E731
    sides = []  # the gait solved and confirmed at each side's curve point, None where the point was not solved
    for side in (+1, -1):
        sol = solve(lambda Y: on_curve(Y, side * FOLD_STEP, 0), X0 + side * FOLD_STEP * v * scale, tol=TOLERANCE,
                    max_iter=40, feasible=feasible, give_up=GIVE_UP)
        sides.append(_member(one, angles, sol.x, 0, n) if sol.converged else None)
    kts = [g.kt for g in sides if g is not None and g.success]  # confirmed by the simulation
    same_side = len(kts) == 2 and (kts[0] - gait.kt) * (kts[1] - gait.kt) > 0
    out.ends = [{"kt": g.kt, "side": side, "success": bool(g.success), "status": g.status.label,
                 "member": g.as_dict()} for side, g in zip((+1, -1), sides) if g is not None]
    if same_side:
        out.message = (f"no branch is born at k_t = {gait.kt:.6g}: the gaits at its touchdown angles form one curve "
                       f"there (the one-stride system's null space is one-dimensional, its smallest singular values "
                       f"{values}), which folds in k_t (its tangent's k_t component {tangent_kt:.1e}; "
                       f"its gaits either side along it, confirmed by the simulation, are both at k_t "
                       f"{'above' if kts[0] > gait.kt else 'below'} it: {kts[0]:.8g} and {kts[1]:.8g})")
    elif len(kts) == 2:
        out.message = (f"no other branch passes through k_t = {gait.kt:.6g} at its touchdown angles: the gaits at "
                       f"those angles form one curve there (the one-stride system's null space is one-dimensional, "
                       f"its smallest singular values {values}), which crosses that k_t (its tangent's "
                       f"k_t component {tangent_kt:.1e}; its gaits either side along it, confirmed by the "
                       f"simulation, at k_t {min(kts):.8g} and {max(kts):.8g})")
    else:
        out.message = (f"the gaits at the touchdown angles of k_t = {gait.kt:.6g} form one curve there (the one-stride "
                       f"system's null space is one-dimensional, its smallest singular values {values}), but "
                       f"{2 - len(kts)} of its two neighbours along it was not solved and confirmed")
    return out


def _on(test, n):
    """A duration test of the branch (on X = [w, log k_t]) on the switched X = [w, xdot, thetadot, log k_t]."""
    from dataclasses import replace

    return replace(test, fn=lambda X, level, t, f=test.fn: f(np.r_[X[:n], X[-1]], level, t))

def switched(fam, members: int = 5, progress: bool = False) -> list:
    """The branches born at a family's period doublings (its Floquet -1 crossings), each traced over the
    family's k_t range, and what is born at its +1 crossings (branched: a fold of the gaits at fixed angles,
    said with its evidence, or a branch point whose other branch is not started). progress: a bar of the
    crossings on a terminal, naming the one being switched at."""
    lo, hi = float(fam.kts[0]), float(fam.kts[-1])
    crossings = [(test, gait) for test, _, _, gait in fam.located if test in ("floquet_-1", "floquet_+1")]
    bar = progress_bar(len(crossings), "branch switching") if progress and crossings else None
    out = []
    for test, gait in crossings:
        if bar is not None:
            bar.set_postfix_str(f"{test} at k_t {gait.kt:.6g}")
        at = next((sp for sp in fam.special_points if sp.get("test") == test and abs(sp["kt"] - gait.kt) <= 1e-9
                   * gait.kt), {"kind": "floquet_crossing", "kt": gait.kt, "test": test})
        out.append(period_doubled(gait, lo, hi, members, at=at) if test == "floquet_-1" else branched(gait, at))
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return out
