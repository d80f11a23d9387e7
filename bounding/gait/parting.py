"""The branch born at a Floquet crossing of a gait whose events are simultaneous (the hop: both touchdowns at
once, both liftoffs at once), where the critical eigenvector parts them (it pitches the body).

Such a gait also solves the shooting of every phase sequence with those events split (segments.split: the
inserted phases of duration 0). At a crossing the fixed-angle system of a split sequence (crossing.py) has a
null space of one more dimension than its own family needs: the gait's family, which keeps the inserted phases
at 0, and the branch whose inserted phases grow from 0. Its linearization is the same in every order of the
split events (the legs' forces are zero at their events, so the return map is smooth there: the hop's
multipliers were checked against the SciPy model's apex map, tests/test_gait.py), so the direction is taken in
one order, and each side of the branch is traced in the order that makes its inserted phases positive: there
the gaits are the branch's, on the other side they are its mirror image in the other order. A first point is
solved at d . (X - X*) = FOLD_STEP on each side, then the branch is traced in k_t by pseudo-arclength to where a
phase's duration vanishes or the range ends; its members are solved and confirmed by the event-located
simulation like every gait."""
from __future__ import annotations

import numpy as np

from bounding.gait.branch import angles_in_range
from bounding.gait.crossing import FOLD_STEP, GIVE_UP, RANK_DROP, SwitchedBranch, along, at_crossing, traced_half
from bounding.gait.model import EVENTS
from bounding.gait.result import Gait
from bounding.gait.segments import split
from bounding.gait.shooting import TOLERANCE
from bounding.numerics.newton import solve

PARTED = 1e-9  # s: a member whose inserted phases are all longer than this parts the events (SIMULTANEOUS's scale)


def simultaneous(gait: Gait) -> bool:
    """Does a segment of the gait end on two events at once?"""
    return any(len(seg.guards) == 2 for seg in gait.segments)


def _parted(base: Gait, flips=()):
    """(base with its simultaneous events split in the order `flips` gives (segments.split), the inserted phases'
    indices in X = [w, xdot, thetadot, log k_t], the split segments' indices in base.segments)."""
    segments, w, zero = split(base.segments, base.w, flips)
    shot = Gait(base.kt, base.E0, base.xdot, base.thetadot, base.model, base.params, w, segments, 0.0, 0, True,
                steps=base.steps, asymmetric=base.asymmetric)
    return shot, [3 + j for _, j in zero], [k for k, _ in zero]


def _direction(base: Gait, gait: Gait, angles, flips=()):
    """(shot, system, X*, scale, singular values, d) of the split sequence `flips` at the crossing gait: d the
    direction of the null space's last two (the family's tangent and the branch's) that moves the inserted
    phases most, its first inserted phase growing; None where the null space is one-dimensional."""
    shot, inserted, _ = _parted(base, flips)
    system, X0, scale, s, Vt = at_crossing(shot, gait, angles)
    if s[-2] > RANK_DROP * s[0]:
        return shot, system, X0, scale, s, None
    null = Vt[-2:].T
    d = null @ np.linalg.svd((null * scale[:, None])[inserted])[2][0]
    return shot, system, X0, scale, s, (d if (d * scale)[inserted[0]] > 0 else -d)


def parted_branches(out: SwitchedBranch, base: Gait, kt_lo: float, kt_hi: float, members: int, keep,
                    on_point=None) -> bool:
    """The branch parting `base`'s simultaneous events at out's crossing (module doc): base the crossing gait in
    the fixed-angle system's model, one stride (a +1 crossing) or two (doubled, a -1 crossing). keep(g, shot):
    whether a solved member g of the split sequence `shot` belongs (e.g. is of period 2). Sets out's members,
    curves and ends where a side is traced, and adds the evidence to out.message; True where one was. on_point(X):
    at every traced point."""
    gait, angles = out.gait, np.array(out.angles)
    shot, system, X0, scale, s, d = _direction(base, gait, angles)
    values = ", ".join(f"{v / s[0]:.1e}" for v in s[-3:]) + " of the largest"
    if d is None:
        out.message += (f"; with its simultaneous events parted the system keeps its rank too (its smallest singular "
                        f"values {values}): no branch parting them is born here")
        return False
    _, inserted, ks = _parted(base)
    sequences, ends, found = [], [], []
    for side in (+1, -1):
        flips = tuple(k for k, j in zip(ks, inserted) if side * (d * scale)[j] < 0)
        shot, system, X0, scale, _, v = _direction(base, gait, angles, flips)
        if v is None or np.any((v * scale)[inserted] <= 0):
            continue  # not all inserted phases grow on this side in one order

        on_branch = along(system, X0, v, scale)
        sol = solve(lambda Y: on_branch(Y, FOLD_STEP, 0), X0 + FOLD_STEP * v * scale, tol=TOLERANCE, max_iter=40,
                    feasible=angles_in_range, give_up=GIVE_UP)
        if not sol.converged or np.any(sol.x[inserted] <= 0):
            continue
        curve, end, kept = traced_half(system, shot, angles, X0, sol.x, v, scale, base, kt_lo, kt_hi,
                                       lambda g, sh=shot: bool(np.all(g.w[inserted] > PARTED)) and keep(g, sh),
                                       members, level=0, ds=0.05, ds_max=0.3, max_level=1, on_point=on_point)
        out.curves.append(curve)
        ends.append(end)
        found += kept
        sequences.append(" -> ".join(EVENTS[e] for seg in shot.segments for e in seg.guards))
    if not sequences:
        out.message += (f"; with its simultaneous events parted the system's null space is two-dimensional (its "
                        f"smallest singular values {values}), but no gait parting them was solved beside it")
        return False
    out.members, out.ends = sorted(found, key=lambda g: g.kt), ends
    out.message = (f"a branch parting the simultaneous events is born at k_t = {gait.kt:.6g} (with them split, the "
                   f"system's null space is two-dimensional, its smallest singular values {values}): traced in the "
                   f"phase sequence{'s' if len(sequences) > 1 else ''} " + "; ".join(sequences))
    return True
