"""A stride-to-stride controller: the touchdown angles of each stride set from the apex state before it.

The apex-to-apex return map P(s, gamma) (s the apex state on the section, gamma the touchdown angles) is
linearised at a gait (s*, gamma*) by AD through the stride's composed flow (its events' times implicit):
A = dP/ds, B = dP/dgamma. The model is conservative: P keeps the energy, whatever the angles, so its
multiplier 1 along the energy is not controllable. The controller acts on the energy level set: A and B
restricted to the tangent space T of E(s) = E0 at s* (an orthonormal basis N: A_T = N^T A N, B_T = N^T B),
where a discrete-time LQR (scipy.linalg.solve_discrete_are) gives K_T, and gamma = gamma* - K_T N^T (s - s*).
The closed loop is checked by the event-located simulation: strides from perturbed apex states, each with
the angles the controller commands."""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from bounding.gait.model import NQUAD, STATE_KEYS, section_indices
from bounding.gait.model import model as model_of
from bounding.numerics.hybrid import compose

STRIDES = 50  # strides of each closed-loop simulation
SHRINK = 0.9  # a perturbation converges where its deviation after STRIDES strides is below SHRINK times the
# first stride's and it never grew past twice that on the way (the slowest closed-loop mode of case 2 at
# k_t 250 is 0.997 a stride: a hundredfold decay takes 1500 strides)
R_DEFAULT = 1e-2  # rad^-2: angles cheap against the apex's deviation (with R = I the slowest mode kept 0.995)
SIZES = (1e-3, 3e-3, 1e-2, 3e-2, 1e-1)  # perturbation sizes tried in each free direction (in N's units)


@functools.lru_cache(maxsize=None)
def _map(kind: str, segments: tuple, steps: int, asymmetric: bool):
    """(s0, gamma, tau, p) -> (S, C, [S_s, S_t, S_g], [C_s, C_t, C_g]): one stride's end state on the section and
    its guards, with their Jacobians in the section coordinates, the durations and the angles."""
    mdl = model_of(kind, asymmetric)
    on = section_indices(mdl.nq)
    s0, gm = ca.MX.sym("s0", mdl.nx), ca.MX.sym("gamma", 2)
    tau, p = ca.MX.sym("tau", len(segments)), ca.MX.sym("p", mdl.np)
    guards = []
    X = compose(mdl, segments, ca.vertcat(s0, ca.MX.zeros(2 + NQUAD)), tau, p, gm, steps, guards)
    S, C = mdl.section(X[:mdl.nx]), ca.vertcat(*guards)
    sec = s0[on]
    out = [S, C] + [ca.jacobian(v, w) for v in (S, C) for w in (s0, tau, gm)]
    f = ca.Function("apex_map", [s0, gm, tau, p], out)
    return f, on


@dataclass
class Controller:
    """The gait, the gain and what it does: open- and closed-loop multipliers (on the level set) and the
    closed-loop simulations' basin estimate."""

    gait: object
    gain: np.ndarray  # 2 x len(apex_state): touchdown angles = gamma* + gain @ (apex - apex*)
    open_loop: np.ndarray
    closed_loop: np.ndarray
    basin: list = field(default_factory=list)  # per free direction: the largest size that converged
    commanded: list = field(default_factory=list)  # the angles commanded in the first simulation
    success: bool = False
    message: str = ""
    level: tuple = field(default=None, repr=False)  # (N, apex*, section indices) of the linearisation

    def as_dict(self) -> dict:
        g = self.gait
        return {"success": self.success, "message": self.message, "kt": g.kt, "E0": g.E0, "xdot": g.xdot,
                "thetadot": g.thetadot, "model": g.model, "apex_state": [float(v) for v in g.apex_state()],
                "apex_state_keys": list(STATE_KEYS[g.model]), "touchdown_angles": [float(v) for v in g.w[1:3]],
                "gain": self.gain.tolist(),
                "open_loop_multipliers": [[float(v.real), float(v.imag)] for v in self.open_loop],
                "closed_loop_multipliers": [[float(v.real), float(v.imag)] for v in self.closed_loop],
                "largest_closed_loop_modulus": float(np.max(np.abs(self.closed_loop))),
                "strides_simulated": STRIDES, "basin": self.basin,
                "commanded_touchdown_angles": self.commanded,
                "on_the_energy_level": "the conservative model keeps its energy whatever the angles: the "
                                       "controller stabilises the gait on its energy level set"}


def linearised(gait):
    """(A, B, N, x0): the return map's Jacobians in the full apex state (rows and columns of x_c and ydot_c
    zero), and the orthonormal basis N (columns) of the energy level's tangent space on the section."""
    mdl, p, x0 = gait.dynamics, gait.p, gait.apex_state()
    f, on = _map(gait.model, tuple(gait.segments), gait.steps, gait.asymmetric)
    S, C, S_s, S_t, S_g, C_s, C_t, C_g = (np.array(v) for v in f(x0, gait.w[1:3], gait.durations, p))
    if C_t.shape[0] != C_t.shape[1]:
        raise ValueError("the gait's events coincide (the hop's two touchdowns and two liftoffs): a change of "
                         "the touchdown angles splits them and changes its phase sequence, so its return map is "
                         "not differentiable there; the linearised controller does not handle it")
    solve = np.linalg.solve(C_t, np.hstack([C_s, C_g]))  # the events' times: C(s, tau(s, g), g) = 0
    nx = mdl.nx
    A_sec = (S_s - S_t @ solve[:, :nx])[:, on]  # on the section coordinates
    B_sec = S_g - S_t @ solve[:, nx:]
    X = ca.MX.sym("x", nx)
    stance = ca.DM.zeros(2)
    grad = np.array(ca.Function("dE", [X], [ca.jacobian(mdl.energy(ca.vertcat(X, ca.MX.zeros(2 + NQUAD)), p, stance),
                                                        X)])(x0)).ravel()[on]
    N = np.linalg.svd(grad[None, :])[2][1:].T  # the level's tangent space in the section coordinates
    return A_sec, B_sec, N, x0, on


def lqr(A, B, Q, R):
    from scipy.linalg import solve_discrete_are

    P = solve_discrete_are(A, B, Q, R)
    return np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)


def stride(gait, x, gamma):
    """The apex state after one stride from apex state x with touchdown angles gamma (the event-located
    simulation, 2 ms steps); None where it falls or does not reach the next apex."""
    from bounding.gait.simulate import simulate

    try:
        sim = simulate(x, gamma, gait.kt, gait.params, gait.model, t_max=3.0, h=2e-3, asymmetric=gait.asymmetric)
    except ValueError:
        return None
    if sim.status != "apex":
        return None
    out = np.array(sim.X[-1][:gait.dynamics.nx])
    out[0] = x[0]  # x_c plays no part: the apex states compared, stride after stride, at one x_c
    return out


def control(gait, Q=None, R=None, strides=STRIDES, zero_gain=False) -> Controller:
    """The controller of a found gait (module doc); Q (on the level set, 5 x 5 for the flexible body) defaults
    to the identity and R (2 x 2) to R_DEFAULT. zero_gain: the open loop, simulated the same way."""
    A, B, N, x0, on = linearised(gait)
    AT, BT = N.T @ A @ N, N.T @ B
    Q = np.eye(AT.shape[0]) if Q is None else np.asarray(Q, float)
    R = R_DEFAULT * np.eye(2) if R is None else np.asarray(R, float)
    KT = np.zeros((2, AT.shape[0])) if zero_gain else lqr(AT, BT, Q, R)
    gain = np.zeros((2, len(x0)))
    gain[:, on] = -KT @ N.T
    out = Controller(gait, gain, np.linalg.eigvals(AT), np.linalg.eigvals(AT - BT @ KT), level=(N, x0, on))
    for d in range(N.shape[1]):
        best = {"direction": d, "largest_converging": 0.0, "tried": list(SIZES), "deviation_per_stride": []}
        for size in SIZES:
            dev, commanded, completed = _run(gait, (N, x0, on), gain, size, d, strides)
            dev = dev[1:]  # after each stride
            if d == 0 and size == SIZES[0]:
                out.commanded = commanded
            if completed and dev[-1] < SHRINK * dev[0] and max(dev) <= 2 * dev[0]:
                best.update(largest_converging=size, deviation_per_stride=dev)
            else:
                if not best["deviation_per_stride"]:
                    best["first_failure"] = {"size": size, "strides": len(dev), "deviation_per_stride": dev}
                break
        out.basin.append(best)
    rho = float(np.max(np.abs(out.closed_loop)))
    out.success = rho < 1.0 and any(b["largest_converging"] > 0 for b in out.basin)
    out.message = (f"closed-loop multipliers inside the unit circle (largest {rho:.4g}); perturbations on the level set "
                   "rejected in the simulation" if out.success else
                   f"not stabilised: largest closed-loop multiplier {rho:.4g}" if rho >= 1.0 else
                   "stable by the linearisation, but no perturbation tried converged in the simulation")
    return out


def simulated_multipliers(gait, gain, h=1e-5) -> np.ndarray:
    """The closed loop's multipliers on the level set from the event-located simulation alone: the
    controlled stride map's Jacobian by central differences of simulated strides, h along each of N's
    directions (each start moved back onto the level)."""
    _, _, N, x0, on = linearised(gait)
    gamma0 = np.asarray(gait.w[1:3], float)

    def step(v):
        x = x0.copy()
        x[on] += N @ v
        x = _on_level(gait, x, on)
        return N.T @ (stride(gait, x, gamma0 + gain @ (x - x0))[on] - x0[on])

    cols = [(step(h * e) - step(-h * e)) / (2 * h) for e in np.eye(N.shape[1])]
    return np.linalg.eigvals(np.column_stack(cols))


def _on_level(gait, x, on):
    """x moved back onto the gait's energy level along y_c (Newton on E(x) = E0 in y_c)."""
    mdl, p = gait.dynamics, gait.p
    zeros = np.zeros(2 + NQUAD)

    def E(v):
        return float(mdl.energy(np.r_[v, zeros], p, np.zeros(2)))

    E0 = E(gait.apex_state())
    for _ in range(20):
        h = 1e-7
        e = E(x) - E0
        if abs(e) < 1e-12 * max(1.0, abs(E0)):
            break
        up = x.copy()
        up[1] += h
        x[1] -= e / ((E(up) - E(x)) / h)
    return x


def _run(gait, level, gain, size, direction, strides):
    """(the deviation max |apex - apex*| on the section at the start and after each stride, the angles
    commanded, whether all strides were taken) from the apex moved `size` along the level's direction (back
    onto the level), with the touchdown angles gamma* + gain (apex - apex*); it ends early where a stride
    falls or the angles leave (-pi/2, pi/2). level: (N, apex*, section indices) of `linearised`."""
    N, x0, on = level
    gamma0 = np.asarray(gait.w[1:3], float)
    x = x0.copy()
    x[on] += size * N[:, direction]
    x = _on_level(gait, x, on)
    dev, commanded = [float(np.max(np.abs((x - x0)[on])))], []
    for _ in range(strides):
        g = gamma0 + gain @ (x - x0)
        if np.any(np.abs(g) >= math.pi / 2):
            return dev, commanded, False
        commanded.append(g.tolist())
        x = stride(gait, x, g)
        if x is None:
            return dev, commanded, False
        dev.append(float(np.max(np.abs((x - x0)[on]))))
    return dev, commanded, True


def deviations(gait, gain, size=1e-3, direction=0, strides=STRIDES, level=None) -> list:
    """The deviation from the apex at the start and after each stride of one closed-loop (a zero gain: the
    passive gait) simulation (_run); level as there (default: the gait's `linearised`)."""
    level = level or linearised(gait)[2:]
    return _run(gait, level, gain, size, direction, strides)[0]


def figure_task(kt, E0, xdot, thetadot, params) -> dict:
    """Fig. C1's data of one case: the controller (or why there is none) and the open- and closed-loop
    deviations over strides from one perturbation of 1e-3."""
    from bounding.gait import solve_gait

    gait = solve_gait(kt, E0, xdot, thetadot, params=params, raise_on_failure=False)
    if not gait.found:
        return {"xdot": xdot, "thetadot": thetadot, "message": gait.message}
    try:
        c = control(gait)
    except ValueError as exc:
        return {"xdot": xdot, "thetadot": thetadot, "message": str(exc)}
    return {"xdot": xdot, "thetadot": thetadot, "controller": c.as_dict(),
            "open": deviations(gait, np.zeros_like(c.gain), strides=15, level=c.level),
            "closed": deviations(gait, c.gain, level=c.level)}
