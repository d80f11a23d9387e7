"""Periodic orbits of the nonlinear flexible body model (eqs. 1-3): the paper's "Num. Sim.".

One segment per cycle (bounding.numerics.hybrid): the flight, ended by the touchdown guard r = 0 and reset by an
impact map. Unknowns z = [q0, tau]: the post-impact state
q0 = [y, theta, ydot, thetadot] and the flight duration. Residuals G(z) (6 of them):

    impact(q(tau)) - q0 = 0     periodicity (4)
    r(q(tau)) = 0               touchdown guard (2)
    anchor(z) = value           which member of the one-parameter family

The family is one-dimensional (reversibility; with the Lagrangian impact also energy), so the
periodicity rows are rank-deficient by one and the anchor restores full column rank; Gauss-Newton
on the consistent 6 x 5 system converges quadratically (compiled whole, shooting.newton_solve, with
bounding.numerics.newton's line search where that does not meet the tolerance). Residuals and Jacobians come
from bounding.flexible.shooting (CasADi AD through the fixed-step flow of bounding.numerics.integrate, compiled); Floquet
multipliers and sensitivities from bounding.numerics.sensitivity. Results follow bounding.results: each orbit is run
through the event-located simulation of bounding.numerics.hybrid with its own guard; an orbit with the feet below
the ground mid-flight is found but not admissible (violations `foot_below_ground_in_flight`, and
`period_not_reproduced` where the simulation touches down early).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from bounding.flexible.anchors import ANCHORS, initial_guess, phase_of, validate_anchor
from bounding.numerics.budget import capped
from bounding.flexible.flight import recorded_flight
from bounding.numerics.hybrid import reproduces, simulate
from bounding.numerics.locate import bracketed_root, stationary_point
from bounding.numerics.newton import STALL_BELOW, Solution, solve, stalled
from bounding.parameters import INDEX, PAPER, Parameters, require_n, require_parameter
from bounding.results import Status, Verdict, discipline, status_of
from bounding.numerics.sensitivity import floquet, implicit_derivatives, return_map_jacobian as _rmj
from bounding.flexible.shooting import (CONTACT, CYCLE, IMPACTS, MEASURES, OUTPUT_NAMES, event_functions, event_steps, functions,
                               steps_for)

TOLERANCE = 1e-10
SENSITIVITY_PARAMETERS = ("k_t", "m", "J", "L", "l", "g")


class ConvergenceError(RuntimeError):
    """A solve that found nothing (not converged, or off the requested family); carries its last residual
    and iterations, and the result itself."""

    def __init__(self, message, residual, iterations, result=None):
        super().__init__(message)
        self.residual, self.iterations, self.result = residual, iterations, result


MAX_LEVEL = 3
INTEGRATION_TOLERANCE = 1e-11  # a flight whose flow changes by more when its steps double is refined


class FlightEvents:
    """The flight's events for bounding.numerics.hybrid.simulate: touchdown where r rises through 0 (terminal)."""

    def __init__(self, p):
        self.p, self.local, self.steps = p, event_functions(), event_steps()

    def advance(self, mode, q, h):
        qn, r, _ = self.local(q, h, self.p)  # the guard at the new state comes with the step
        return qn, np.array([r])

    def advance_many(self, mode, q, h):
        Q, R = self.steps(q, h, self.p)
        return Q.reshape(4, -1).T, R.reshape(1, -1).T

    def guards(self, q):
        return np.array([CONTACT(q, self.p)[0]])

    def crossed(self, mode, g_old, g_new, events):
        return [0] if g_old[0] < 0 <= g_new[0] else []

    def terminal(self, together):
        return True

    def stop(self, mode, q, g):
        return None


def return_map_jacobian_from(G_z: np.ndarray) -> np.ndarray:
    """Jacobian of P(q0) = impact(flow(q0, tau(q0))), tau from the guard, out of the shooting Jacobian:
    S_s = G_z[:4, :4] + I, S_t = G_z[:4, 4], and the guard row C = G_z[4] (bounding.numerics.sensitivity)."""
    return _rmj(G_z[:4, :4] + np.eye(4), G_z[:4, 4:5], G_z[4:5, :4], G_z[4:5, 4:5])


@functools.lru_cache(maxsize=None)
def _sampler(n: int, level: int):
    x, s, p = ca.MX.sym("x", 4), ca.MX.sym("s"), ca.MX.sym("p", 7)
    return ca.Function("sample", [x, s, p], [recorded_flight(x, s, p, steps_for(n, level))[0][:, -1]])


@dataclass
class Orbit(Verdict):
    """A periodic orbit of the nonlinear flexible body model, with the evidence that it is one."""

    kt: float
    n: int
    impact: str
    anchor: str
    anchor_value: float
    params: Parameters
    z: np.ndarray  # [q0, tau]
    residual: float  # max |G| over periodicity, guard and anchor
    iterations: int
    converged: bool  # the solver met TOLERANCE (nothing more)
    status: Status = Status.NOT_CONVERGED
    message: str = ""
    violations: list = field(default_factory=list)
    flags: list = field(default_factory=list)
    period: float = math.nan
    impulse: float = math.nan
    apex_height: float = math.nan
    energy: float = math.nan
    phi: float = math.nan
    q_minus: np.ndarray = field(default_factory=lambda: np.full(4, math.nan))
    margin: float | None = None  # highest interior local maximum of r; < 0: the feet stay clear
    touchdown_speed: float = math.nan  # dr/dt at touchdown; > 0 is a real descent
    admissible: bool = False  # found, and no violation
    floquet: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    family_multiplier: int | None = None  # index of the trivial multiplier 1 (the family direction)
    section_multiplier: int | None = None  # index of the trivial multiplier 0 (the guard surface)
    stability: str = "unknown"
    n_observed: int | None = None  # body oscillations seen in the flight: (sign changes of thetadot + 1) / 2
    level: int = 0  # step level of the flow: steps_for(n, level) macro steps
    integration_error: float = math.nan  # change of q(tau-) when the steps are doubled, relative
    branch: int = 0  # in a family: which branch of the traced curve (folds start new ones)

    @property
    def q0(self) -> np.ndarray:
        return self.z[:4]

    @property
    def p(self) -> np.ndarray:
        return self.params.vector(self.kt)

    @property
    def largest_floquet_modulus(self) -> float | None:
        others = [v for i, v in enumerate(self.floquet) if i not in (self.family_multiplier, self.section_multiplier)]
        return float(np.max(np.abs(others))) if self.found and others else None

    def sample(self, t) -> np.ndarray:
        """States at the times t in [0, period], shape (len(t), 4), by the flow the solver used."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        fn = _sampler(self.n, self.level).map(t.size)
        return np.array(fn(np.tile(self.q0[:, None], (1, t.size)), t[None, :], self.p)).T

    def trajectory(self, samples: int = 200):
        """One period from the touchdown (the state after the impact map) as a pandas DataFrame: t, y, theta,
        ydot, thetadot and the feet's height above the ground -r(q) (2), from the orbit's flow at `samples`
        equal steps (t = 0 and t = T, the next touchdown, included); units in df.attrs["units"]."""
        import pandas as pd

        if not self.found:
            raise ValueError(f"no trajectory of an orbit that was not found ({self.message})")
        t = np.linspace(0.0, self.period, samples + 1)
        q = self.sample(t)
        df = pd.DataFrame(q, columns=["y", "theta", "ydot", "thetadot"])
        df.insert(0, "t", t)
        df["feet_height"] = q[:, 0] + self.params.L * np.sin(q[:, 1]) - self.params.l
        df.attrs["units"] = {"t": "s", "y": "m", "theta": "rad", "ydot": "m/s", "thetadot": "rad/s", "feet_height": "m"}
        return df

    def plot(self, path, samples: int = 400):
        """This orbit's own picture over one period as a PNG at path, its trajectory as CSV beside it
        (bd.plot_orbit, `bounding plot orbit`). The path written."""
        import bounding  # the drawing lives in the figures' layer; the package names it (bounding.api)

        return bounding.plot_orbit(self, path, samples)

    def animate(self, path, periods: int = 3, fps: int = 30, speed: float = 0.25) -> dict:
        """This orbit as an animation at path: a GIF by Pillow, or MP4 where ffmpeg is present (bd.animate_orbit,
        `bounding animate orbit`): {path, frames, size, writer, data}."""
        import bounding

        return bounding.animate_orbit(self, path, periods=periods, fps=fps, speed=speed)

    def as_dict(self) -> dict:
        """The JSON form of the CLI (`bounding orbit --json`); measured fields null unless found."""
        m = (lambda v: v) if self.found else (lambda v: None)  # noqa: E731
        return {
            "period": m(self.period), "impulse": m(self.impulse), "energy": m(self.energy),
            "apex_height": m(self.apex_height), "q0": m(self.q0.tolist()), "phi": m(self.phi), "n": self.n,
            "kt": self.kt, "converged": self.converged, "admissible": self.admissible, "margin": m(self.margin),
            "floquet": m([[float(v.real), float(v.imag)] for v in self.floquet]),
            "largest_floquet_modulus": self.largest_floquet_modulus,
            "impact": self.impact, "anchor": {"kind": self.anchor, "value": self.anchor_value},
            "stability": m(self.stability), "touchdown_speed": m(self.touchdown_speed), "n_observed": self.n_observed,
            "integration_error": m(self.integration_error), "parameters": self.params.as_dict(self.kt),
            **discipline(self),
        }


def gauss_newton(newton, z, p, c, tol=TOLERANCE, max_iter=40):
    """Solve G(z) = 0 by bounding.numerics.newton (Gauss-Newton, the flight duration kept positive)."""
    return solve(lambda v: newton(v, p, c), z, tol=tol, max_iter=max_iter,
                 feasible=lambda v: v[4] > 0)


def solve_shooting(fns, z, p, c) -> Solution:
    """G(z) = 0 from z: the compiled Gauss-Newton iteration (shooting.newton_solve, one call) where it took
    the path bounding.numerics.newton would have (every full step feasible and lowering max |G|, the step its line
    search takes first); from there: converged, stalled just above TOLERANCE (bounding.numerics.newton's rule: less
    than a halving over three steps below STALL_BELOW; the flow too coarse at this level, for the caller to
    refine), or bounding.numerics.newton on from its last iterate. Where the full steps left that path, and under an
    iteration cap (bounding.numerics.budget), bounding.numerics.newton from z alone."""
    if fns.solve is None or capped():
        return gauss_newton(fns.newton, z, p, c)
    zk, G, G_z, qminus, res, taus, k = fns.solve(z, p, c, TOLERANCE)
    k = int(k)
    if not (np.all(np.isfinite(res)) and np.all(np.isfinite(G_z)) and np.all(taus[:k + 1] > 0)
            and np.all(np.diff(res[:k + 1]) < 0)):
        return gauss_newton(fns.newton, z, p, c)
    if res[k] <= TOLERANCE:
        return Solution(zk, float(res[k]), k, True, G_z, qminus,
                        f"converged: residual {res[k]:.2e} <= {TOLERANCE:g} after {k} iterations (compiled)")
    if stalled(res[:k + 1]):
        return Solution(zk, float(res[k]), k, False, G_z, qminus,
                        f"not converged: residual {res[k]:.3e} after {k} iterations (the residual stalled)",
                        stalled=True)
    sol = gauss_newton(fns.newton, zk, p, c, max_iter=40 - k)
    sol.iterations += k
    return sol


def refine(kt, n, impact, anchor, value, params, z0, level=0) -> Orbit:
    """Gauss-Newton from z0, doubling the flow's steps until doubling them changes q(tau-) by at most
    INTEGRATION_TOLERANCE (relative to max(1, |q|)); then the checks of _complete. Never raises."""
    p = params.vector(kt)
    z, its = np.asarray(z0, dtype=float), 0
    while True:
        fns = functions(impact, anchor, n, level)
        sol = solve_shooting(fns, z, p, value)
        its += sol.iterations
        z, res, Gz, qm = sol.x, sol.residual, sol.jacobian, np.asarray(sol.extra).ravel()
        if not sol.converged:
            if res < STALL_BELOW and level < MAX_LEVEL:  # stalled close to a solution: refine the flow
                level += 1
                continue
            break
        fine, path, r = fns.check(z, p)
        err = float(np.max(np.abs(fine.ravel() - qm)) / max(1.0, np.max(np.abs(qm))))
        if err <= INTEGRATION_TOLERANCE or level == MAX_LEVEL:
            break
        level += 1
    orbit = Orbit(kt, n, impact, anchor, value, params, z, res, its, converged=res <= TOLERANCE, level=level)
    where = f"orbit at k_t = {kt}, n = {n}, {anchor} = {value}"
    if not orbit.converged:
        orbit.message = (f"{where} did not converge: residual {res:.3e} > {TOLERANCE:g} after {its} iterations"
                         if math.isfinite(res) else
                         f"{where} did not converge: the shooting residual is not finite at its start (a flight "
                         f"of {float(z0[4]):.6g} s from q0 = {np.round(np.asarray(z0[:4], float), 6).tolist()}), "
                         "whose flow the model cannot follow")
        return orbit
    orbit.integration_error = err
    if z[4] <= 1e-6 * float(z0[4]):
        orbit.status = Status.OFF_BRANCH
        orbit.message = f"{where} collapsed onto a flight of zero duration (tau = {z[4]:.3e} s)"
        return orbit
    _complete(orbit, Gz, qm, path, r)
    if orbit.n_observed != n:
        orbit.status = Status.OFF_BRANCH
        orbit.message = f"{where} converged to an orbit with {orbit.n_observed} body oscillations per flight, not n = {n}"
        return orbit
    orbit.status = status_of(True, orbit.violations)
    orbit.admissible = not orbit.violations
    orbit.message = "converged; admissible" if orbit.admissible else \
        "converged, but not admissible: " + ", ".join(orbit.violations)
    if err > INTEGRATION_TOLERANCE:
        orbit.message += f"; the flow's error estimate {err:.1e} stays above {INTEGRATION_TOLERANCE:g}"
    return orbit


def solve_orbit(kt: float, n: int = 1, *, phi=None, energy=None, apex_height=None, period=None,
                impact: str = "paper", params: Parameters = PAPER, guess=None, phi_guess=None,
                raise_on_failure: bool = True) -> Orbit:
    """The periodic orbit of (1)-(3) at (k_t, n) picked by exactly one anchor (phi, energy, apex height, period).

    guess: an initial [q0, tau] (for instance a neighbouring orbit's z); by default from (17).
    """
    kt, n = require_parameter("k_t", kt), require_n(n)
    if impact not in IMPACTS:
        raise ValueError(f"impact must be one of {tuple(IMPACTS)}, got {impact!r}")
    given = {k: v for k, v in dict(phi=phi, energy=energy, apex_height=apex_height, period=period).items()
             if v is not None}
    if len(given) != 1:
        raise ValueError(f"give exactly one anchor of {ANCHORS}, got {sorted(given) or 'none'}")
    (anchor, value), = given.items()
    value = validate_anchor(anchor, value, params, kt, n)
    try:
        z0 = np.asarray(guess, dtype=float) if guess is not None else \
            initial_guess(kt, n, anchor, value, params, phi_guess)
        orbit = refine(kt, n, impact, anchor, value, params, z0)
    except ValueError:  # (17) has no member with this energy, though the model may have one
        if anchor != "energy":
            raise
        orbit = None
    if anchor == "energy" and guess is None and not (orbit is not None and orbit.found):
        member, seen = _energy_along_periods(kt, n, impact, value, params)
        if member is not None:
            orbit = member
        else:
            orbit = orbit or Orbit(kt, n, impact, anchor, value, params, np.full(5, np.nan), math.inf, 0, False)
            orbit.status = Status.NO_START
            span = f"[{min(seen):.6g}, {max(seen):.6g}] J" if seen else "nothing (no period converged)"
            orbit.message = (f"no orbit of n = {n} with energy = {value!r} J at k_t = {kt}: neither (17) nor a march "
                             f"along the family's periods reaches it (its energies there span {span})")
    if not orbit.found and raise_on_failure:
        raise ConvergenceError(orbit.message, orbit.residual, orbit.iterations, orbit)
    return orbit


def _energy_along_periods(kt, n, impact, energy, params, points=24):
    """The energy anchor where (17) is a poor guess (low k_t, near the energy floor): march the period anchor
    from the short end of the family's period range (T in (2(n-1) pi, 2 n pi) / omega, by (17c)) until E(T)
    brackets the energy, locate it on T (bounding.numerics.locate) and solve with the energy anchor from there.
    Returns (orbit or None, the energies the march saw)."""
    omega = math.sqrt(2 * kt / params.J)
    lo, hi = 2 * (n - 1) * math.pi / omega, 2 * n * math.pi / omega
    prev, seen = None, []
    for T in lo + (hi - lo) * np.linspace(0.002, 0.998, points) ** 2:  # denser at the short end, near the floor
        o = refine(kt, n, impact, "period", float(T), params,
                   prev.z if prev is not None else initial_guess(kt, n, "period", float(T), params))
        if not o.found:
            prev = None
            continue
        seen.append(o.energy)
        if prev is not None and energy < prev.energy < o.energy:
            break  # above the energy and rising with T (from the family's least energy): no bracket lies ahead
        if prev is not None and (prev.energy - energy) * (o.energy - energy) <= 0:
            at = {}

            def excess(t, a=prev, at=at):
                at[t] = refine(kt, n, impact, "period", t, params, a.z)
                return at[t].energy - energy if at[t].found else math.nan

            t = bracketed_root(excess, prev.period, o.period, prev.energy - energy, o.energy - energy,
                         xtol=1e-9 * o.period, ftol=1e-7 * energy, max_iter=30)  # a start the energy anchor polishes
            start = at.get(t, prev) if at.get(t, prev).found else prev
            member = refine(kt, n, impact, "energy", energy, params, start.z)
            return (member if member.found else None), seen
        prev = o
    return None, seen


def _complete(orbit: Orbit, G_z, qminus, path, r):
    """Derived quantities, admissibility (from the recorded flight), Floquet multipliers."""
    p, z, prm = orbit.p, orbit.z, orbit.params
    orbit.q_minus = qminus
    Y, orbit.touchdown_speed = MEASURES(z, p, qminus)
    orbit.period, orbit.impulse, orbit.apex_height, orbit.energy = (float(v) for v in Y[:4])
    orbit.phi = phase_of(z[:4], orbit.kt, prm)
    orbit.margin, orbit.n_observed = flight_margin(orbit.period, p, path, r.ravel())
    # one event-located step is two order-12 substeps: 8 n steps resolve the flight as the shooting does; the
    # extra half step keeps the touchdown off a step's end, where round-off in r (1e-16) would decide whether
    # the guard has crossed
    h = z[4] / (8 * orbit.n * 2**orbit.level + 0.5)
    sim = simulate(FlightEvents(p), z[:4], "flight", t_max=1.5 * z[4], h=h)
    orbit.violations = [name for name, bad in (
        ("foot_below_ground_in_flight", orbit.margin is not None and orbit.margin >= 0),
        ("no_descent_at_touchdown", not orbit.touchdown_speed > 0)) if bad] + reproduces(sim, CYCLE, [z[4]])
    classify_multipliers(orbit, return_map_jacobian_from(G_z))


def flight_margin(period, p, path, r):
    """(margin, oscillations) of a flight, from its record at every macro step.

    margin: max of r over its interior local maxima in (0, tau), each located as the root of dr/dt next
    to its macro step; None if r has none. oscillations: the n that the flight shows, (sign changes of
    thetadot + 1) / 2, as for (17) where thetadot has 2n - 1 zeros.
    """
    thd = path[3, 1:-1]
    oscillations = (int(np.count_nonzero(np.sign(thd[1:]) * np.sign(thd[:-1]) < 0)) + 1) // 2
    loc = event_functions()
    h = period / (r.size - 1)
    best = None
    for i in range(1, r.size - 1):
        if not (r[i] >= r[i - 1] and r[i] >= r[i + 1]):
            continue
        x = path[:, i - 1]
        s = stationary_point(lambda s, x=x: loc(x, s, p)[2], 0.0, 2 * h)
        value = loc(x, h if s is None else s, p)[1]
        best = value if best is None else max(best, value)
    return best, oscillations


def classify_multipliers(orbit: Orbit, DP: np.ndarray):
    """Eigenvalues of the return map's Jacobian; the trivial 0 (guard surface) and 1 (family) named."""
    fl = floquet(DP, section_zero=True, family_one=True)
    orbit.floquet, orbit.section_multiplier, orbit.family_multiplier = fl.multipliers, fl.section, fl.family
    orbit.stability = fl.stability


def return_map_jacobian(orbit: Orbit) -> np.ndarray:
    """Jacobian of the impact-to-impact map at the orbit's post-impact state (its Floquet matrix)."""
    fns = functions(orbit.impact, orbit.anchor, orbit.n, orbit.level)
    return return_map_jacobian_from(fns.newton(orbit.z, orbit.p, orbit.anchor_value)[1])


def sensitivities(orbit: Orbit) -> dict:
    """d(output)/d(parameter) at a fixed anchor value, by the implicit function theorem.

    dz/dtheta = -G_z^+ G_theta (the system is consistent, so the least-squares solve is exact), then
    dY/dtheta = Y_z dz/dtheta + Y_theta. Parameters: k_t, m, J, L, l, g and the anchor value itself.
    Returns {output: {parameter: derivative}} for the outputs of OUTPUT_NAMES.
    """
    if not orbit.found:
        raise ValueError(f"no sensitivities of an orbit that was not found ({orbit.message})")
    sens = functions(orbit.impact, orbit.anchor, orbit.n, orbit.level).sens
    Gz, Gp, Gc, Y, Yz, Yp = sens(orbit.z, orbit.p, orbit.anchor_value)
    cols = [INDEX[name] for name in SENSITIVITY_PARAMETERS]
    dY = implicit_derivatives(Gz, np.column_stack([Gp[:, cols], Gc]), Yz,
                              np.hstack([Yp[:, cols], np.zeros((Y.size, 1))]))
    names = list(SENSITIVITY_PARAMETERS) + [orbit.anchor]
    return {out: {name: float(dY[i, j]) for j, name in enumerate(names)} for i, out in enumerate(OUTPUT_NAMES)}
