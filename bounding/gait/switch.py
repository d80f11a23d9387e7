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

import numpy as np

from bounding.gait.asymmetry import lifted
from bounding.gait.branch import angles_in_range
from bounding.gait.crossing import (FOLD_STEP, GIVE_UP, RANK_DROP, SwitchedBranch, along, at_crossing, doubled,
                                    is_period_two, member_at_point, traced_half)
from bounding.gait.parting import parted_branches, simultaneous
from bounding.gait.result import Gait
from bounding.gait.shooting import TOLERANCE
from bounding.numerics.newton import solve
from bounding.numerics.progress import progress as progress_bar

STEPS = (1e-2, 2e-2, 5e-3)  # v . (X - X*) of the first period-2 point (X scaled as the continuation scales it)


def period_two_direction(gait: Gait):
    """(the gait in the two-stride system's model, its two-stride form, the system (fixed_angle_system), X*, the
    unknowns' scale, the singular values (unit columns), v) at `gait`'s -1 crossing: v the period-2 branch's
    direction in the scaled unknowns, None where the system keeps its rank (second-smallest singular value
    above RANK_DROP)."""
    # the flexible body's apex in the asymmetric model's unknowns: theta2(0), thetadot2(0) free of (31), whose
    # R-symmetric apex a period-2 gait need not have (with them, and xdot, thetadot1, the whole energy level)
    one, K = lifted(gait) if gait.model == "flexible" else gait, len(gait.segments)
    two = doubled(one)
    system, X0, scale, s, Vt = at_crossing(two, gait, np.array(gait.w[1:3], float))
    if s[-2] > RANK_DROP * s[0]:
        return one, two, system, X0, scale, s, None
    null = Vt[-2:].T  # the period-1 family's tangent and the period-2 branch's direction, mixed
    # the period-1 family keeps its two strides' durations equal: the combination of the two that does is its
    # tangent, the one orthogonal to it (the basis is orthonormal in the scaled unknowns) the period-2 branch's
    split = (null * scale[:, None])[3:3 + K] - (null * scale[:, None])[3 + K:3 + 2 * K]
    c = np.linalg.svd(split)[2][-1]
    return one, two, system, X0, scale, s, null @ np.array([-c[1], c[0]])


def period_doubled(gait: Gait, kt_lo: float, kt_hi: float, members: int = 5, at: dict | None = None,
                   on_point=None) -> SwitchedBranch:
    """The branch of period-2 gaits born where `gait` (found, with a Floquet multiplier at -1) period-doubles,
    at its touchdown angles, traced over [kt_lo, kt_hi] (module doc); `members` gaits along it, evenly by
    its points, each solved and confirmed (those that are period-1 gaits run twice left out). on_point(X): at
    every traced point (traced_half)."""
    angles = np.array(gait.w[1:3], float)
    out = SwitchedBranch("period_doubled", at or {"kind": "floquet_crossing", "kt": gait.kt, "test": "floquet_-1"},
                         angles=tuple(float(a) for a in angles), gait=gait)
    one, two, system, X0, scale, s, v = period_two_direction(gait)
    n = len(two.w)
    if v is None:
        out.message = (f"the two-stride system keeps its rank at k_t = {gait.kt:.6g} (its second-smallest singular "
                       f"value is {s[-2] / s[0]:.2e} of the largest, its columns of unit length): no period-2 branch "
                       "is born here at its touchdown angles in its phase sequence")
        if simultaneous(one):  # the hop: a period-2 gait born here parts its events (bounding.gait.parting)
            parted_branches(out, two, kt_lo, kt_hi, members, lambda g, shot: is_period_two(
                _first_stride(shot), g.w, (g.xdot, g.thetadot), g.kt), on_point)
        return out

    on_branch = along(system, X0, v, scale)
    messages = []
    for side in (+1, -1):  # the branch on both sides of the crossing, each traced away from it
        # near the crossing the system is nearly singular: a step further off where Newton does not converge,
        # the flow's steps doubled where it leaves a residual floor above the tolerance
        for level, step in ((0, STEPS[0]), (1, STEPS[0]), (0, STEPS[1]), (1, STEPS[1]), (1, STEPS[2])):
            sol = solve(lambda Y: on_branch(Y, side * step, level), X0 + side * step * v * scale, tol=TOLERANCE,
                        max_iter=40, feasible=angles_in_range, give_up=GIVE_UP)  # Gauss-Newton: two or three
            # steps where it converges (case 2's: two)
            if sol.converged:
                break
        if not sol.converged:
            messages.append(f"no period-2 gait found beside k_t = {gait.kt:.6g} on one side (residual "
                            f"{sol.residual:.2e})")
            continue
        X1 = sol.x
        if not is_period_two(one, X1[:n], X1[n:n + 2], math.exp(X1[-1])):
            messages.append(f"the gait solved beside k_t = {gait.kt:.6g} is the period-1 gait run twice")
            continue
        curve, end, found = traced_half(system, two, angles, X0, X1, side * v, scale, one, kt_lo, kt_hi,
                                        lambda g: is_period_two(one, g.w, (g.xdot, g.thetadot), g.kt), members,
                                        level=level, ds=0.2, ds_max=1.0, max_level=2, on_point=on_point)
        out.curves.append(curve)
        out.ends.append(end)
        out.members += found
    out.members.sort(key=lambda g: g.kt)
    out.message = "; ".join(messages)
    return out


def branched(gait: Gait, at: dict | None = None, kt_lo: float | None = None, kt_hi: float | None = None,
             members: int = 5, on_point=None) -> SwitchedBranch:
    """What is born where a Floquet multiplier of `gait` (found) crosses +1 along its k_t branch: the gaits at
    its touchdown angles gamma* (period_doubled's unknowns and rows, one stride) solve a system whose
    Jacobian at the crossing has a null space of dimension one or more. One: those gaits form one curve
    through the crossing, and no other branch passes there at those angles. Two gaits of the curve, solved at
    v . (X - X*) = +-FOLD_STEP and confirmed by the event-located simulation, say whether it folds in k_t
    there (both on one side of k_t*) or crosses that k_t; the answer gives them with the singular values and
    the tangent's k_t component. More than one: a branch point; its other branch is not started here (the
    message says so). The rank is that of the Jacobian with unit columns (at_crossing). Where the gait's
    events are simultaneous (the hop's touchdowns, its liftoffs), the branch born there parts them: it is sought
    in the phase sequences with those events split (bounding.gait.parting), traced over [kt_lo, kt_hi] (default: the
    crossing's k_t -+ 20 %)."""
    angles = np.array(gait.w[1:3], float)
    out = SwitchedBranch("branch", at or {"kind": "floquet_crossing", "kt": gait.kt, "test": "floquet_+1"},
                         angles=tuple(float(a) for a in angles), gait=gait)
    one = lifted(gait) if gait.model == "flexible" else gait
    n = len(one.w)
    system, X0, scale, s, Vt = at_crossing(one, gait, angles)
    null = int(np.sum(s < RANK_DROP * s[0]))
    values = ", ".join(f"{v / s[0]:.1e}" for v in s[-3:]) + " of the largest, its columns of unit length"
    if null != 1:
        out.message = (f"the one-stride system at the crossing's touchdown angles has a {null}-dimensional null space "
                       f"at k_t = {gait.kt:.6g} (its smallest singular values {values}): a branch point; "
                       "its other branch is not started")
        return out
    v = Vt[-1]
    tangent_kt = float(v[-1] / np.linalg.norm(v))

    on_curve = along(system, X0, v, scale)
    sides = []  # the gait solved and confirmed at each side's curve point, None where the point was not solved
    for side in (+1, -1):
        sol = solve(lambda Y: on_curve(Y, side * FOLD_STEP, 0), X0 + side * FOLD_STEP * v * scale, tol=TOLERANCE,
                    max_iter=40, feasible=angles_in_range, give_up=GIVE_UP)
        sides.append(member_at_point(one, angles, sol.x, 0, n) if sol.converged else None)
    kts = [g.kt for g in sides if g is not None and g.success]  # confirmed by the simulation
    same_side = len(kts) == 2 and (kts[0] - gait.kt) * (kts[1] - gait.kt) > 0
    out.neighbours = [{"kt": g.kt, "side": side, "success": bool(g.success), "status": g.status.label,
                       "member": g.as_dict()} for side, g in zip((+1, -1), sides) if g is not None]
    out.ends = list(out.neighbours)  # where no branch is traced, the evidence of the one curve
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
    if simultaneous(one):  # the hop: the branch born here parts its events (bounding.gait.parting)
        parted_branches(out, one, kt_lo or 0.8 * gait.kt, kt_hi or 1.2 * gait.kt, members, lambda g, shot: True,
                        on_point)
    return out


def _first_stride(two: Gait) -> Gait:
    """A two-stride gait's first stride as a one-stride gait (its segments up to the apex between them)."""
    K = len(two.segments) // 2
    return Gait(two.kt, two.E0, two.xdot, two.thetadot, two.model, two.params, two.w, two.segments[:K], 0.0, 0, True,
                steps=two.steps, asymmetric=two.asymmetric)


def traced_to(bar, crossing: str):
    """on_point for a progress bar: its postfix names the crossing and the k_t its branch is traced to."""
    bar.set_postfix_str(crossing)
    return lambda X: bar.set_postfix_str(f"{crossing}: traced to k_t {math.exp(X[-1]):.6g}")


def switched(fam, members: int = 5, progress: bool = False, within: float | None = None) -> list:
    """The branches born at a family's period doublings (its Floquet -1 crossings), each traced over the
    family's k_t range (within: only over the crossing's k_t times 1 -+ within, inside it), and what is born at
    its +1 crossings (branched: a fold of the gaits at fixed angles, said with its evidence, a branch that parts
    simultaneous events, or a branch point whose other branch is not started). progress: a bar of the
    crossings on a terminal, naming the one being switched at and how far its branch is traced."""
    lo, hi = float(fam.kts[0]), float(fam.kts[-1])
    crossings = [(test, gait) for test, _, _, gait in fam.located if test in ("floquet_-1", "floquet_+1")]
    bar = progress_bar(len(crossings), "branch switching") if progress and crossings else None
    out = []
    for test, gait in crossings:
        tell = None if bar is None else traced_to(bar, f"{test} at k_t {gait.kt:.6g}")
        at = next((sp for sp in fam.special_points if sp.get("test") == test and abs(sp["kt"] - gait.kt) <= 1e-9
                   * gait.kt), {"kind": "floquet_crossing", "kt": gait.kt, "test": test})
        a, b = (lo, hi) if within is None else (max(lo, gait.kt * (1 - within)), min(hi, gait.kt * (1 + within)))
        out.append(period_doubled(gait, a, b, members, at=at, on_point=tell) if test == "floquet_-1" else
                   branched(gait, at, a, b, members, on_point=tell))
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return out
