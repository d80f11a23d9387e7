"""The fixed-angle systems at a Floquet crossing of a gait's apex return map, and the branch born there.

The multipliers are those of the map at fixed touchdown angles (a robot built with them), so the gaits born at a
crossing are sought at the crossing gait's angles gamma*, with the whole apex state on the energy level free
(the forward speed and pitch rate, and for the flexible body theta2(0), thetadot2(0) as in the asymmetric
model): X = [w, xdot_c(0), thetadot1(0), log k_t] of a shooting over one stride or two (the segment list
twice), rows gamma = gamma* and y_c's closure left out (energy's). Used by bounding.gait.switch (period
doubling, +1 crossings) and bounding.gait.parting (the branches that part simultaneous events)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bounding.gait.branch import angles_in_range, duration_tests
from bounding.gait.result import Gait
from bounding.gait.model import section_indices
from bounding.gait.segments import full_shooting, kt_direction, residual_once
from bounding.gait.shooting import TOLERANCE, residual_slope, shoot
from bounding.numerics.buffered import buffered
from bounding.numerics.continuation import arclength_scale, trace

RANK_DROP = 1e-5  # the two-stride Jacobian's second-smallest singular value, relative, at a period doubling
GIVE_UP = (8, 1e-6)  # a first point beside a crossing whose Newton iteration is still above 1e-6 after 8 steps is
# not there (bounding.numerics.newton: give_up): each step is a two-stride Jacobian, 0.1-0.2 s
CLOSES = 1e-7  # max |G| of the one-stride shooting at a two-stride gait's first stride: at most this, the
# period-1 gait run twice (solved to 1e-10); a period-2 gait 0.01 from its crossing leaves 1e-4 to 3e-4 (its
# durations may differ by less than 1e-6: the hop's mirrored strides at 400 J, k_t 88.09, by 8.7e-7)
FOLD_STEP = 2e-2  # v . (X - X*) of the two fixed-angle gaits either side of a +1 crossing along their curve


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
    neighbours: list = field(default_factory=list)  # at a +1 crossing: the gait's own curve either side of it

    @property
    def success(self) -> bool:
        return bool(self.curves)

    def as_dict(self) -> dict:
        return {"at": self.at, "kind": self.kind, "success": self.success, "message": self.message,
                "touchdown_angles": list(self.angles), "members": [g.as_dict() for g in self.members],
                "ends": self.ends, "neighbours": self.neighbours}


def end_of(curve, inside) -> dict:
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


def arclength_scale_at(X1, X0, n, one: Gait):
    """The continuation's scale of the unknowns at X1 (its default) but for the apex rates (xdot_c, thetadot1 and,
    lifted, thetadot2) that are zero at the crossing X0, as the hop's are: their unit (1 m/s, 1 rad/s), not
    the default's floor of 1e-2, which held the hop's period-2 branch at 400 J to steps of 0.01 rad/s in its apex
    rates while they grow to 4 rad/s over 8 N m/rad of k_t (1108 corrector solves, 200 s)."""
    scale = arclength_scale(X1)
    rates = [n, n + 1] + ([n - 1] if one.asymmetric and one.model == "flexible" else [])
    scale[[i for i in rates if abs(X0[i]) < 1e-2]] = 1.0
    return scale


def is_period_two(one: Gait, w, conditions, kt) -> bool:
    """Is the two-stride gait with unknowns w (doubled's layout), apex speed and pitch rate `conditions`, at kt
    of period 2: does its first stride leave the one-stride shooting of `one` a residual above CLOSES (its
    apex after one stride is not its start)? One evaluation on CasADi's virtual machine, nothing compiled."""
    K = len(one.segments)
    w1 = np.r_[w[:3 + K], w[3 + 2 * K:]]
    residual = residual_once(one.model, tuple(one.segments), one.steps, one.asymmetric)
    p = one.dynamics.vector(one.params, kt, domain=False)
    return float(np.max(np.abs(np.asarray(residual(w1, np.r_[one.E0, conditions], p)[0])))) > CLOSES


def fixed_angle_system(two: Gait, angles):
    """(X, level) -> ([G; w[1:3] - angles], J) of the two-stride shooting at X = [w, xdot, thetadot, log k_t]
    without y_c's closure (the apex conditions' columns by central differences of the shooting's residual); the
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


def member_at_point(two, angles, X, level, n):
    """The gait at a curve point, solved (its apex conditions fixed there) and confirmed."""
    w, xdot, thetadot, kt = X[:n], float(X[n]), float(X[n + 1]), math.exp(X[-1])
    guess = Gait(kt, two.E0, xdot, thetadot, two.model, two.params, w, two.segments, 0.0, 0, True,
                 steps=two.steps * 2**level, asymmetric=two.asymmetric)
    return shoot(kt, two.E0, xdot, thetadot, params=two.params, model=two.model, guess=guess)


def at_crossing(shot: Gait, gait: Gait, angles):
    """(system, X*, the unknowns' scale, singular values, V^T) of `shot`'s system (fixed_angle_system, at the angles) at
    the crossing gait: V^T that of its Jacobian in the continuation's scaled unknowns, the singular values
    those of the Jacobian with its columns of unit length (a rank that does not hang on the unknowns' scale,
    whose floor of 1e-2 makes an unknown that is zero at the crossing, the hop's speed and pitch rates, a
    column 100 times too short), with the zeros of a system with fewer rows than unknowns."""
    system = fixed_angle_system(shot, angles)
    X0 = np.r_[shot.w, gait.xdot, gait.thetadot, math.log(gait.kt)]
    scale = arclength_scale(X0)
    _, J = system(X0, 0)
    Vt = np.linalg.svd(J * scale)[2]
    s = np.linalg.svd(J / np.linalg.norm(J, axis=0), compute_uv=False)
    return system, X0, scale, np.r_[s, np.zeros(Vt.shape[0] - s.size)], Vt


def on_switched(test, n):
    """A duration test of the branch (on X = [w, log k_t]) on the switched X = [w, xdot, thetadot, log k_t]."""
    from dataclasses import replace

    return replace(test, fn=lambda X, level, t, f=test.fn: f(np.r_[X[:n], X[-1]], level, t))


def along(system, X0, v, scale):
    """(Y, step, level) -> the fixed-angle system bordered by v . (Y - X*) / scale = step: for a first point
    beside the crossing X* in the direction v (scaled unknowns), by bounding.numerics.newton.solve."""
    def bordered_along(Y, step, level):
        H, JY = system(Y, level)
        return np.r_[H, v @ ((Y - X0) / scale) - step], np.vstack([JY, v / scale]), None
    return bordered_along


def traced_half(system, shot: Gait, angles, X0, X1, toward, scale, base: Gait, kt_lo, kt_hi, keep, members, *,
                level, ds, ds_max, max_level, on_point=None):
    """(curve, its end: end_of, its members) of one half of the branch born at X*: from its first point X1
    (solved at `level`, on the side `toward` points to) traced in k_t away from the crossing over [kt_lo, kt_hi]
    with the duration tests of `shot` (its system's gait), X1 its first point; `members` gaits along it, evenly by
    its points, solved and confirmed, those that keep(g) holds for. on_point(X): at every traced point."""
    n = len(shot.w)
    t = np.linalg.svd(system(X1, level)[1] * scale)[2][-1]
    direction = 1 if (t if t @ toward >= 0 else -t)[-1] >= 0 else -1  # away from the crossing
    curve = trace(system, X1, lo=math.log(kt_lo) - 1e-9, hi=math.log(kt_hi) + 1e-9, direction=direction,
                  tol=TOLERANCE, ds=ds, ds_max=ds_max, tests=[on_switched(test, n) for test in duration_tests(shot)],
                  level=level, feasible=angles_in_range, max_level=max_level,
                  scale=arclength_scale_at(X1, X0, n, base), on_point=on_point)
    shift = 0
    if not np.allclose(curve.X[0], X1):
        curve.X, curve.levels, shift = np.vstack([X1, curve.X]), [level] + list(curve.levels), 1
    end = end_of(curve, lambda i: member_at_point(shot, angles, curve.X[i + shift], curve.levels[i + shift], n))
    found = []
    for i in np.unique(np.linspace(0, len(curve.X) - 1, min(members, len(curve.X))).round().astype(int)):
        g = member_at_point(shot, angles, curve.X[i], curve.levels[i], n)
        if g.found and keep(g):
            found.append(g)
    return curve, end, found
