"""Time budgets: `with time_limit(seconds): ...` gives the computation inside a deadline, and the solvers
call `check()` at every iteration (Newton, continuation step, simulation step, sweep), which raises
BudgetExceeded once it has passed: a BaseException, so that it unwinds past the solvers' own error
handling and the sweeps terminate their workers, as for an interrupt. The command line wraps every
command in one (--max-seconds). Iteration budgets are each solver's own (newton.solve's max_iter, the
continuation's step count) and end in a result that says so."""
from __future__ import annotations

import contextlib
import math
import time

_deadline = math.inf
_seconds = math.inf


class BudgetExceeded(BaseException):
    """The time budget of a computation ran out."""

    def __init__(self, seconds: float):
        super().__init__(f"the time budget of {seconds:g} s ran out")
        self.seconds = seconds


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
