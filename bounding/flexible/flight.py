"""The flexible body model's flight (1a), (1b): y in closed form, the pitch by the fixed-step order-12 flow
(bounding.numerics.integrate). `flight_flow` is the shooting's hot path; `recorded_flight` gives every macro step,
as a CasADi mapaccum of one step (built in no time)."""
from __future__ import annotations

import functools

import casadi as ca
import numpy as np

import generated.flexible_body as F
from bounding.numerics.integrate import flow, gbs_step


def flight_flow(q0, tau, p, steps, looped=False):
    """q(tau) from q(0) = q0: y in closed form (1a), the pitch (1b) by the fixed-step flow: unrolled SX, or
    (looped, MX) a `fold` of _pitch_step, which generates compact C (bounding.numerics.compiled)."""
    x0 = ca.vertcat(q0[1], q0[3])
    if looped:
        x = _pitch_step().fold(steps)(x0, ca.repmat(tau, 1, steps), ca.repmat(1.0 / steps, 1, steps),
                                      ca.repmat(p, 1, steps))
    else:
        x = flow(lambda v: F.pitch_rhs(v, p), x0, tau, steps)
    yy = F.ballistic(q0, tau, p)
    return ca.vertcat(yy[0], x[0], yy[1], x[1])


@functools.lru_cache(maxsize=None)
def _pitch_step() -> ca.Function:
    """One order-12 step of the pitch flow (1b), scaled by the flight time tau (bounding.numerics.integrate)."""
    x, tau, h, p = ca.SX.sym("x", 2), ca.SX.sym("tau"), ca.SX.sym("h"), ca.SX.sym("p", 7)
    return ca.Function("pitch_step", [x, tau, h, p], [gbs_step(lambda v: tau * F.pitch_rhs(v, p), x, h)])


def recorded_flight(q0, tau, p, steps):
    """The states q at every macro step of the flight from q0 (y in closed form (1a), the pitch by
    _pitch_step looped with mapaccum: built in no time, unlike `steps` unrolled steps) and r there."""
    X = _pitch_step().mapaccum("pitch_flow", steps)(ca.vertcat(q0[1], q0[3]), ca.repmat(tau, 1, steps),
                                                    ca.repmat(1.0 / steps, 1, steps), ca.repmat(p, 1, steps))
    x = ca.horzcat(ca.vertcat(q0[1], q0[3]), X)
    ts = tau * ca.DM(np.arange(steps + 1) / steps).T
    yy = F.ballistic.map(steps + 1)(ca.repmat(q0, 1, steps + 1), ts, ca.repmat(p, 1, steps + 1))
    q = ca.vertcat(yy[0, :], x[0, :], yy[1, :], x[1, :])
    return q, F.contact.map(steps + 1)(q, ca.repmat(p, 1, steps + 1))
