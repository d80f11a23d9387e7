"""Time budgets: `with time_limit(seconds): ...` gives the computation inside a deadline, and the solvers
call `check()` at every iteration (Newton, continuation step, simulation step, sweep), which raises
BudgetExceeded once it has passed: a BaseException, so that it unwinds past the solvers' own error
handling and the sweeps terminate their workers, as for an interrupt. The command line wraps every
command in one (--max-seconds). Iteration budgets: each solver's own (newton.solve's max_iter, the
continuation's step count), capped for every Newton solve by `with iteration_limit(n):` (the command
line's --max-iterations); they end in a result that says it did not converge, with its residual."""
from __future__ import annotations

import contextlib
import math
import time

_deadline = math.inf
_seconds = math.inf


_iterations = None  # a cap on every Newton solve's iterations (None: each solver's own max_iter)


@contextlib.contextmanager
def iteration_limit(iterations: int | None):
    """Cap the iterations of every Newton solve inside (the solvers' own limits still apply below it); a
    solve that reaches the cap ends not converged, with its residual."""
    global _iterations
    saved = _iterations
    _iterations = iterations if saved is None or iterations is None else min(saved, iterations)
    try:
        yield
    finally:
        _iterations = saved


def capped() -> bool:
    """Whether an iteration cap holds (iteration_limit)."""
    return _iterations is not None


def iterations(own: int) -> int:
    """A solver's iteration limit under the current cap."""
    return own if _iterations is None else min(own, _iterations)


class BudgetExceeded(BaseException):
    """The time budget of a computation ran out."""

    def __init__(self, seconds: float):
        super().__init__(f"the time budget of {seconds:g} s ran out")
        self.seconds = seconds

    def __reduce__(self):  # from a pool's worker to its parent (bounding.numerics.pool) as it was raised
        return BudgetExceeded, (self.seconds,)


@contextlib.contextmanager
def time_limit(seconds: float):
    """A deadline `seconds` from now for what runs inside (nested limits keep the earlier deadline)."""
    global _deadline, _seconds
    saved = _deadline, _seconds
    if time.monotonic() + seconds < _deadline:
        _deadline, _seconds = time.monotonic() + seconds, seconds
    try:
        yield
    finally:
        _deadline, _seconds = saved


def remaining() -> float:
    """Seconds left before the deadline (inf without a limit)."""
    return _deadline - time.monotonic()


def check() -> None:
    """Raise BudgetExceeded if the deadline has passed."""
    if time.monotonic() > _deadline:
        raise BudgetExceeded(_seconds)
