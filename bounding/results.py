"""One result discipline for orbits, gaits and families, after SciPy's `OptimizeResult`.

Every answer carries `success`, `status`, `message`, `residual`, `iterations`, `violations` (named
physical checks that failed) and `flags` (what the paper's own rules produce but a massless,
retractable leg would avoid). `converged` means only that the solver met its tolerance; `admissible`
means that the event-located simulation with the model's own guards reproduces the orbit and no
violation is listed; `success` means a periodic orbit of the requested kind was found and is
admissible. A result that was not found carries no measured numbers: they are None (null in JSON).
"""
from __future__ import annotations

import math
from enum import IntEnum


class Status(IntEnum):
    """Why a solve ended; `success` is `status == Status.SUCCESS`."""

    SUCCESS = 0  # converged, and the event-located simulation reproduces it with no violation
    INADMISSIBLE = 1  # converged, but a physical check failed (see violations)
    NOT_CONVERGED = 2  # the solver stopped above its tolerance (see residual)
    OFF_BRANCH = 3  # converged to a solution of another kind: other n, zero-length flight, another branch
    NO_START = 4  # no starting point was found

    @property
    def label(self) -> str:
        return self.name.lower()


class Verdict:
    """`success` and `found` from a result's `status` (orbits, gaits)."""

    @property
    def success(self) -> bool:
        return self.status == Status.SUCCESS

    @property
    def found(self) -> bool:
        """Converged on the requested family or branch (admissible or not): its numbers are measured."""
        return self.status in (Status.SUCCESS, Status.INADMISSIBLE)


VIOLATIONS = {
    "foot_below_ground_in_flight": "a foot passes below the ground during a flight",
    "no_descent_at_touchdown": "the touchdown guard is reached without a real descent",
    "stance_leg_longer_than_l": "a stance leg is longer than its rest length l",
    "event_sequence_not_reproduced": "the event-located simulation crosses the guards in another order",
    "period_not_reproduced": "the event-located simulation returns to the section at another time",
    "starts_below_ground": "a swing foot starts below the ground",
}
FLAGS = {
    "swing_foot_below_ground_after_liftoff": "the swing leg takes its touchdown angle at liftoff (the paper's rule) "
                                             "and its foot is then below the ground",
}


def status_of(converged: bool, violations) -> Status:
    """The status of a solved result from its solver flag and its violations."""
    if not converged:
        return Status.NOT_CONVERGED
    return Status.INADMISSIBLE if violations else Status.SUCCESS


def discipline(result) -> dict:
    """The result-discipline keys of an object with status, message, residual, iterations, violations, flags
    (only names of the shared vocabulary VIOLATIONS and FLAGS)."""
    unknown = set(result.violations) - set(VIOLATIONS) | set(result.flags) - set(FLAGS)
    if unknown:
        raise AssertionError(f"violation or flag names outside the shared vocabulary: {sorted(unknown)}")
    return {"success": result.status == Status.SUCCESS, "status": Status(result.status).label,
            "message": result.message, "residual": finite_or_none(result.residual),
            "iterations": int(result.iterations), "violations": list(result.violations), "flags": list(result.flags)}


def finite_or_none(value):
    """A finite float, or None: JSON has no NaN or infinity."""
    if value is None:
        return None
    v = float(value)
    return v if math.isfinite(v) else None
