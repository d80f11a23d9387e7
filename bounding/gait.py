"""The bounding gait model of Fig. 1(a) (Sec. IV-C): hybrid simulation and periodic gaits.

State X = [x, foot1, foot2, I]: the model's state x = [q, qdot] (q = [x_c, y_c, theta1, theta2], or
[x_c, y_c, theta] for the rigid counterpart), the feet's x while in stance, and six quadratures of
the ground reaction forces (I = integral of [F1x, F1y, F2x, F2y, |F1|, |F2|] dt). A phase is a pair of
stance flags (hind, fore); its events are the touchdown of a swinging leg (hip height falls to
l cos(gamma_i)), the liftoff of a loaded leg (its length returns to l) and the apex of the COM in
flight (ydot_c falls through 0), the Poincare section of the paper.

Periodic gaits (Sec. IV-C). At the apex the posture is (31): theta2 = -theta1, thetadot2 = thetadot1,
with E_0, xdot_c and thetadot1 fixed, so the apex state has one free number (theta1; y_c follows from
E_0) and the touchdown angles u = [gamma1, gamma2] two more. Conditions: the apex state after one
cycle equals the initial one (6 numbers: y_c, theta1, theta2, xdot_c, thetadot1, thetadot2), with the
phase durations as further unknowns and the guards as further conditions. These are not independent:
energy is conserved, and (31) is the fixed set Fix(R) of the model's reversing symmetry R (fore-aft
mirror with time reversal), so an orbit that leaves Fix(R) and meets it again half a cycle later (in
double stance, the feet mirror images) is periodic. Measured with `rank_report`: bounding gaits are
isolated (full column rank), while hopping, which also has the plain fore-aft mirror symmetry, is a
one-parameter family (rank one short: gamma1 = -sigma, gamma2 = sigma). The paper's one equation
y* = P(y*, u) leaves that member open; here hopping gets the extra condition gamma1 = gamma2, which
picks the member with vertical legs, as in the paper.

Finding them (`symmetric_start`): the half cycle apex -> Fix(R) is a square system. Hops with vertical
legs come from a scan of theta1(0) (`hops`; several exist, and the paper's is the one whose body joint
oscillates once a cycle, the shortest); bounding gaits branch off the hopping family where the
Lyapunov-Schmidt condition psi^T dG/d(xdot, thetadot) = 0 holds (psi: the left null vector of the half
cycle's Jacobian), and are continued from there to the requested speed. The full cycle is then solved
by the multi-segment shooting above and confirmed by the event-located simulation.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

import generated.bounding_gait as GF
import generated.bounding_gait_rigid as GR
from bounding.family import _progress
from bounding.integrate import gbs_step
from bounding.orbit import ConvergenceError
from bounding.parameters import PAPER, Parameters, require_finite, require_kt_grid, require_positive
from bounding.roots import illinois

MODELS = {"flexible": GF, "rigid": GR}
EVENTS = ("hind_touchdown", "fore_touchdown", "hind_liftoff", "fore_liftoff", "apex")
TOLERANCE = 1e-9
NQUAD = 6
REFERENCE_KT = 250.0  # N m/rad: where a cold solve that misses the paper's branch is continued from
MAX_REFINEMENTS = 2  # doublings of the steps per phase when a nearly converged shooting stalls


class FallError(RuntimeError):
    """The simulated model fell: its COM or a hip reached the ground."""


@functools.lru_cache(maxsize=None)
def _model(kind: str):
    """SX functions of one model: the phase right-hand side, one GBS step, guards, GRF, energy."""
    mod = MODELS[kind]
    nx = mod.dynamics.size1_in(0)
    nq = nx // 2
    X, p, stance, gam, h = ca.SX.sym("X", nx + 2 + NQUAD), ca.SX.sym("p", 7), ca.SX.sym("stance", 2), \
        ca.SX.sym("gamma", 2), ca.SX.sym("h")
    x, feet = X[:nx], X[nx:nx + 2]
    M, f = mod.dynamics(x, p, feet, stance)
    F = mod.grf(x, p, feet, stance)
    _, _, lengths, length_rates = mod.legs(x, p, feet)
    mags = ca.vertcat(stance[0] * p[5] * (p[4] - lengths[0]), stance[1] * p[5] * (p[4] - lengths[1]))
    rhs = ca.vertcat(x[nq:], ca.solve(M, f), ca.SX.zeros(2), F, mags)
    rhs_fn = ca.Function("rhs", [X, p, stance], [rhs])
    step = ca.Function("step", [X, h, p, stance], [gbs_step(lambda z: rhs_fn(z, p, stance), X, h)],
                       ["X", "h", "p", "stance"], ["X_next"])
    td, td_feet = mod.touchdown(x, p, gam)
    hips, hip_vel, _, _ = mod.legs(x, p, feet)
    guards = ca.vertcat(td, lengths - p[4], x[nq + 1])
    guard_fn = ca.Function("guards", [X, p, gam], [guards, td_feet, hips, hip_vel, length_rates],
                           ["X", "p", "gamma"], ["g", "feet", "hips", "hip_velocities", "length_rates"])
    grf_fn = ca.Function("grf", [X, p, stance], [F])
    energy_fn = ca.Function("energy", [X, p, stance], [mod.energy(x, p, feet, stance)])
    return dict(nx=nx, nq=nq, rhs=rhs_fn, step=step, guards=guard_fn, grf=grf_fn, energy=energy_fn,
                apex=mod.apex_state, coms=mod.coms)


# ---- event-located hybrid simulation ---------------------------------------------------------
@dataclass
class Simulation:
    """A hybrid trajectory: samples, the phases passed and the events that ended them."""

    t: np.ndarray
    X: np.ndarray  # rows: augmented states
    stance: np.ndarray  # rows: the stance flags in force at each sample
    events: list  # (time, event name)
    phases: list  # stance flags of each phase, in order
    durations: list
    status: str  # "apex", "t_max", "fell"
    grf: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))


def _crossings(g_old, g_new, stance, flight_apex):
    """Events whose guard changed sign in the right direction over a step."""
    hits = []
    for i in range(2):
        if stance[i] == 0 and g_old[i] > 0 >= g_new[i]:
            hits.append(i)  # touchdown i: hip height falls to l cos(gamma_i)
        if stance[i] == 1 and g_old[2 + i] < 0 <= g_new[2 + i]:
            hits.append(2 + i)  # liftoff i: length returns to l
    if flight_apex and stance[0] == 0 and stance[1] == 0 and g_old[4] > 0 >= g_new[4]:
        hits.append(4)
    return hits


def simulate(x0, gamma, kt, params: Parameters = PAPER, model="flexible", stance=(0, 0), feet=(0.0, 0.0),
             t_max=2.0, h=2e-3, stop_at_apex=True, min_time=1e-6):
    """Event-located simulation from x0 with touchdown angles gamma, until the next apex (or t_max).

    Each step is one order-12 extrapolated midpoint step; where a guard changes sign the event time is
    found by the Illinois method on the step length to 1e-13 s, and the reset applied (touchdown: the
    foot is pinned at hip_x + l sin(gamma_i); liftoff: the leg swings back to gamma_i).
    """
    mdl = _model(model)
    p = params.vector(kt)
    gamma = np.asarray(gamma, float)
    for i, gi in enumerate(gamma):
        if not -math.pi / 2 < gi < math.pi / 2:
            raise ValueError(f"touchdown angle gamma{i + 1} must be in (-pi/2, pi/2), got {gi!r}")
    nx = mdl["nx"]
    X = np.concatenate([np.asarray(x0, float), feet, np.zeros(NQUAD)])
    st = np.array(stance, float)
    g, _, hips0 = (np.array(v).ravel() for v in mdl["guards"](X, p, gamma)[:3])
    for i in range(2):
        hip_y = float(hips0[2 * i + 1])
        if st[i] == 0 and hip_y - params.l * math.cos(gamma[i]) < -1e-12:
            raise ValueError(f"the {'hind' if i == 0 else 'fore'} swing foot starts below the ground "
                             f"(hip height {hip_y:.4g} m < l cos(gamma) = {params.l * math.cos(gamma[i]):.4g} m)")
    ts, Xs, sts, events, phases, durations = [0.0], [X.copy()], [st.copy()], [], [tuple(st)], []
    touched = {i for i in range(2) if st[i] == 1}
    t, t_phase = 0.0, 0.0
    status = "t_max"
    while t < t_max:
        Xn = np.array(mdl["step"](X, h, p, st)).ravel()
        gn = np.array(mdl["guards"](Xn, p, gamma)[0]).ravel()
        # the section counts only once both legs have had their stance (Sec. IV-C)
        hits = _crossings(g, gn, st, stop_at_apex and touched == {0, 1}) if t + h - t_phase > min_time else []
        if hits:
            # earliest event in (0, h]; others at the same instant (within 1e-12 s) go with it
            located = sorted((_locate(mdl, X, p, st, gamma, e, h, g[e], gn[e]), e) for e in hits)
            s = located[0][0]
            together = [e for se, e in located if se - s <= 1e-9]
            X = np.array(mdl["step"](X, s, p, st)).ravel()
            t += s
            ts.append(t)
            Xs.append(X.copy())
            sts.append(st.copy())
            durations.append(t - t_phase)
            t_phase = t
            if 4 in together:
                events.append((t, EVENTS[4]))
                status = "apex"
                break
            for e in together:
                events.append((t, EVENTS[e]))
                if e < 2:  # touchdown: pin the foot
                    X[nx + e] = float(np.array(mdl["guards"](X, p, gamma)[1]).ravel()[e])
                    st[e] = 1.0
                    touched.add(e)
                else:
                    st[e - 2] = 0.0
            phases.append(tuple(st))
            g = np.array(mdl["guards"](X, p, gamma)[0]).ravel()
            ts.append(t)
            Xs.append(X.copy())
            sts.append(st.copy())
            continue
        X, g, t = Xn, gn, t + h
        ts.append(t)
        Xs.append(X.copy())
        sts.append(st.copy())
        hips = np.array(mdl["guards"](X, p, gamma)[2]).ravel()
        if X[1] <= 0 or hips[1] <= 0 or hips[3] <= 0:
            status = "fell"
            break
    if status != "apex":
        durations.append(t - t_phase)
    Xs, sts = np.array(Xs), np.array(sts)
    grf = np.array([np.array(mdl["grf"](Xi, p, si)).ravel() for Xi, si in zip(Xs, sts)])
    return Simulation(np.array(ts), Xs, sts, events, phases, durations, status, grf)


def _locate(mdl, X, p, st, gamma, e, h, g0, g1):
    """Illinois regula falsi for the step length s in (0, h] at which guard e vanishes."""
    def guard(s):
        return float(np.array(mdl["guards"](np.array(mdl["step"](X, s, p, st)).ravel(), p, gamma)[0]).ravel()[e])

    return illinois(guard, 0.0, h, g0, g1, xtol=1e-14, ftol=1e-15, max_iter=100)


# ---- periodic gaits: multi-segment shooting over the phase sequence -----------------------------
@dataclass
class Gait:
    """A periodic gait of the bounding model with the evidence that it is one."""

    kt: float
    E0: float
    xdot: float
    thetadot: float
    model: str
    params: Parameters
    w: np.ndarray  # unknowns [theta1(0), gamma1, gamma2, tau_1..tau_K]
    phases: list
    ends: list  # event that ends each segment
    residual: float
    iterations: int
    converged: bool
    message: str = "converged"
    steps: int = 32  # integration steps per phase
    period: float = math.nan
    jump_height: float = math.nan
    apex: dict = field(default_factory=dict)
    duty_factors: list = field(default_factory=list)
    peak_grf: list = field(default_factory=list)
    impulse: dict = field(default_factory=dict)
    energy_b: float = math.nan
    admissible: bool = False  # confirmed by the event-located simulation
    swing_foot_below_ground: bool = False  # flag: a swing foot in the ground right after a liftoff
    checks: dict = field(default_factory=dict)
    floquet: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    simulation: Simulation | None = None

    @classmethod
    def not_found(cls, kt, E0, xdot, thetadot, model, params, message, residual=math.inf) -> "Gait":
        """A grid point or request without a periodic gait: converged False, and the reason."""
        return cls(kt, E0, xdot, thetadot, model, params, np.zeros(3), [], [], residual, 0, False, message)

    def apex_state(self) -> np.ndarray:
        """The apex state (31) of the gait, x = [q, qdot]."""
        p = self.params.vector(self.kt)
        return np.array(_model(self.model)["apex"](self.w[0], self.E0, self.xdot, self.thetadot, p)).ravel()

    def trajectory(self, h=None) -> Simulation:
        """One cycle from the apex by the event-located simulation, sampled every h (default T/400)."""
        return simulate(self.apex_state(), self.w[1:3], self.kt, self.params, self.model, t_max=3 * self.period,
                        h=h or self.period / 400)

    @property
    def touchdown_angles(self):
        return [float(self.w[1]), float(self.w[2])]

    def as_dict(self) -> dict:
        """The JSON form of `bounding gait --json`."""
        return {
            "period": self.period, "jump_height": self.jump_height, "touchdown_angles": self.touchdown_angles,
            "apex": self.apex, "phase_sequence": [EVENTS[e] for group in self.ends for e in group],
            "duty_factors": self.duty_factors, "peak_grf": self.peak_grf,
            "impulse": self.impulse, "energy_b": self.energy_b, "residual": self.residual,
            "converged": self.converged, "admissible": self.admissible,
            "swing_foot_below_ground": self.swing_foot_below_ground,
            "floquet": [[float(v.real), float(v.imag)] for v in self.floquet], "kt": self.kt, "E0": self.E0,
            "xdot": self.xdot, "thetadot": self.thetadot, "model": self.model, "checks": self.checks,
            "iterations": self.iterations, "message": self.message,
            "joint_oscillations": self.checks.get("joint_oscillations"),
        }


APEX_KEYS = {"flexible": ("y_c", "theta1", "theta2", "xdot_c", "thetadot1", "thetadot2"),
             "rigid": ("y_c", "theta", "xdot_c", "thetadot")}


def _section(x, nq):
    """The apex state without x_c and ydot_c (zero on the section)."""
    keep = [1] + list(range(2, nq)) + [nq] + list(range(nq + 2, 2 * nq))
    return x[keep]


def _end_segment(X, g, feet, events, residuals, nx):
    """Guards of the events that end a segment become residuals; touchdowns pin their feet."""
    for e in events:
        residuals.append(g[e])
    for e in events:
        if e < 2:
            X = ca.vertcat(X[:nx + e], feet[e], X[nx + e + 1:])
    return X


def _grouped(events):
    """Event indices grouped by instant: the events that end each phase."""
    groups = []
    for t_e, name in events:
        if groups and groups[-1][0] == t_e:
            groups[-1][1].append(EVENTS.index(name))
        else:
            groups.append((t_e, [EVENTS.index(name)]))
    return tuple(tuple(sorted(g)) for _, g in groups)


def _through_phases(mdl, x0, tau, gam, p, sequence, ends, steps, residuals):
    """The augmented state after every phase of the sequence from x0 (durations tau, `steps` steps
    each); the guards ending each phase are appended to residuals, touchdowns pin their feet."""
    nx = mdl["nx"]
    X = ca.vertcat(x0, ca.MX.zeros(2 + NQUAD))
    for k in range(len(sequence)):
        st, h = ca.DM(sequence[k]), tau[k] / steps
        for _ in range(steps):
            X = mdl["step"](X, h, p, st)
        g, feet = mdl["guards"](X, p, gam)[:2]
        X = _end_segment(X, g, feet, ends[k], residuals, nx)
    return X


@functools.lru_cache(maxsize=None)
def _shooting(model: str, sequence: tuple, ends: tuple, steps: int):
    """MX residual G(w; E0, xdot, thetadot1, p) of the multi-segment shooting problem and its Jacobian."""
    mdl = _model(model)
    nx, nq = mdl["nx"], mdl["nq"]
    K = len(sequence)
    w = ca.MX.sym("w", 3 + K)
    cond = ca.MX.sym("cond", 3)  # E0, xdot_c, thetadot1
    p = ca.MX.sym("p", 7)
    x0 = mdl["apex"](w[0], cond[0], cond[1], cond[2], p)
    res = []
    X = _through_phases(mdl, x0, w[3:], w[1:3], p, sequence, ends, steps, res)
    res.append(_section(X[:nx], nq) - _section(x0, nq))
    G = ca.vertcat(*res)
    fn = ca.Function("gait_shooting", [w, cond, p], [G, ca.jacobian(G, w), X], ["w", "cond", "p"],
                     ["G", "G_w", "X_end"])
    quad = X[nx + 2:]
    sens = ca.Function("gait_sensitivity", [w, cond, p], [ca.jacobian(G, w), ca.jacobian(G, p), quad,
                                                          ca.jacobian(quad, w), ca.jacobian(quad, p)],
                       ["w", "cond", "p"], ["G_w", "G_p", "I", "I_w", "I_p"])
    # The apex-to-apex map on the section with the angles fixed: its Jacobian by the implicit function theorem.
    s0, tau, gm = ca.MX.sym("s0", nx), ca.MX.sym("tau", K), ca.MX.sym("gamma", 2)
    guards = []
    Xs = _through_phases(mdl, s0, tau, gm, p, sequence, ends, steps, guards)
    Gd = ca.vertcat(*guards)
    S = _section(Xs[:nx], nq)
    poincare = ca.Function("poincare", [s0, gm, tau, p], [ca.jacobian(S, s0), ca.jacobian(S, tau),
                                                          ca.jacobian(Gd, s0), ca.jacobian(Gd, tau)])
    return fn, poincare, sens


# ---- the reversor R: half cycles, the hopping family and its bounding branches -------------------
# Phases from the apex to the mid-stance point in Fix(R) (both legs down), and the events that end all
# but the last. R maps touchdown of one leg to liftoff of the other, so the full cycle follows.
HALF = {
    "together": (((0, 0), (1, 1)), ((0, 1),)),
    "fore_first": (((0, 0), (0, 1), (1, 1)), ((1,), (0,))),
    "hind_first": (((0, 0), (1, 0), (1, 1)), ((0,), (1,))),
}
FULL = {  # the full cycle's phases and events, and which half durations make each phase (doubled: the middle)
    "together": (((0, 0), (1, 1), (0, 0)), ((0, 1), (2, 3), (4,)), (0, 1, 0)),
    "fore_first": (((0, 0), (0, 1), (1, 1), (1, 0), (0, 0)), ((1,), (0,), (3,), (2,), (4,)), (0, 1, 2, 1, 0)),
    "hind_first": (((0, 0), (1, 0), (1, 1), (0, 1), (0, 0)), ((0,), (1,), (2,), (3,), (4,)), (0, 1, 2, 1, 0)),
}
MAX_SPLAY = 0.8  # rad: how far along the hopping family (gamma1 = -sigma, gamma2 = sigma) a branch is sought


@functools.lru_cache(maxsize=None)
def _half_shooting(model: str, key: str, steps: int):
    """G(w; cond, p) of a gait symmetric under R, w = [theta1(0), gamma1, gamma2, tau_1..tau_K]: from the
    apex (31) through the phases HALF[key] to a double-stance point in Fix(R): ydot_c = 0, the posture
    mirror-symmetric (theta1 + theta2 = 0; theta = 0 for the rigid body), thetadot1 = thetadot2, and
    the feet mirror images about x_c. R maps this half cycle onto the other half: a root is periodic."""
    mdl = _model(model)
    nx, nq = mdl["nx"], mdl["nq"]
    seq, ends = HALF[key]
    w, cond, p = ca.MX.sym("w", 3 + len(seq)), ca.MX.sym("cond", 3), ca.MX.sym("p", 7)
    x0 = mdl["apex"](w[0], cond[0], cond[1], cond[2], p)
    res = []
    X = _through_phases(mdl, x0, w[3:], w[1:3], p, seq, ends + ((),), steps, res)
    if nq == 4:
        res += [X[nq + 1], X[2] + X[3], X[nq + 2] - X[nq + 3]]
    else:
        res += [X[nq + 1], X[2]]
    res.append(X[nx] + X[nx + 1] - 2 * X[0])
    G = ca.vertcat(*res)
    return (ca.Function("half_cycle", [w, cond, p], [G], ["w", "cond", "p"], ["G"]),
            ca.Function("half_cycle_jacobian", [w, cond, p], [G, ca.jacobian(G, w)], ["w", "cond", "p"],
                        ["G", "G_w"]),
            ca.Function("half_cycle_directions", [w, cond, p], [ca.jacobian(G, w), ca.jacobian(G, cond)],
                        ["w", "cond", "p"], ["G_w", "G_cond"]))


def _newton(fns, w, cond, p, free, tol=1e-11, max_iter=30):
    """Gauss-Newton with backtracking on the unknowns `free` (durations kept positive, angles in
    (-pi/2, pi/2)); fns = (G, [G, G_w], ...). Gives up early when six steps leave |G| > 1e-3.
    Returns (w, max |G|)."""
    residual, jacobian = fns[:2]
    w, free = np.array(w, float), list(free)
    res = math.inf
    for it in range(max_iter):
        G, Gw = (np.array(v) for v in jacobian(w, cond, p)[:2])
        G = G.ravel()
        res = float(np.max(np.abs(G)))
        if res <= tol or (it >= 6 and res > 1e-3):
            break
        dw = np.linalg.lstsq(Gw[:, free], -G, rcond=None)[0]
        lam = 1.0
        while lam > 1e-4:
            wn = w.copy()
            wn[free] += lam * dw
            if np.all(wn[3:] > 0) and np.all(np.abs(wn[1:3]) < math.pi / 2):
                rn = float(np.max(np.abs(np.array(residual(wn, cond, p)))))
                if np.isfinite(rn) and rn < res:
                    break
            lam /= 2
        else:
            break
        w = wn
    return w, res


def _free(model, *, angles):
    """Unknowns of the half cycle: theta1(0) (not for the rigid body, whose apex pitch is 0), the angles
    if they are free, the durations."""
    return ([] if model == "rigid" else [0]) + ([1, 2] if angles else [])


def hops(kt, E0, params: Parameters = PAPER, model="flexible", progress=False) -> list:
    """Every hop with vertical legs found from a scan of theta1(0), as half cycles [theta1(0), 0, 0,
    tau_flight, tau_half_stance], shortest period first. Such a hop is also mirror-symmetric, so theta1(0)
    is its one unknown and thetadot1 = 0 at the bottom of the stance its one condition: the scan brackets
    sign changes of that rate along event-located simulations (so each touchdown is the first one), and
    Newton on the half cycle refines each."""
    kt, E0, _, _ = _validate(kt, E0, 0.0, 0.0, params, model)
    mdl = _model(model)
    nq = mdl["nq"]
    p, cond = params.vector(kt), np.array([E0, 0.0, 0.0])
    fn = _half_shooting(model, "together", 32)
    free = _free(model, angles=False) + [3, 4]
    starts, previous = [], None
    thetas = [0.0] if model == "rigid" else np.linspace(-0.9, 0.9, 91)
    bar = _progress(len(thetas), "scanning hops") if progress else None
    for theta1 in thetas:
        if bar is not None:
            bar.update(1)
        x0 = np.array(mdl["apex"](theta1, E0, 0.0, 0.0, p)).ravel()
        bottom = None
        try:
            sim = simulate(x0, [0.0, 0.0], kt, params, model, t_max=0.5, h=5e-3, stop_at_apex=False)
            td = [t for t, name in sim.events if name.endswith("touchdown")]
            for i in range(1, len(sim.t)):
                if td and sim.t[i] > td[0] and sim.X[i - 1, nq + 1] < 0 <= sim.X[i, nq + 1]:
                    a = sim.X[i - 1, nq + 1] / (sim.X[i - 1, nq + 1] - sim.X[i, nq + 1])
                    rate = (1 - a) * sim.X[i - 1, nq] + a * sim.X[i, nq]
                    bottom = (rate, [theta1, 0.0, 0.0, td[0], sim.t[i - 1] + a * (sim.t[i] - sim.t[i - 1]) - td[0]])
                    break
        except ValueError:
            pass
        if model == "rigid" and bottom is not None:
            starts.append(bottom[1])
        elif bottom is not None and previous is not None and bottom[0] * previous[0] <= 0:
            start = bottom[1] if abs(bottom[0]) < abs(previous[0]) else previous[1]
            if not starts or starts[-1] is not start:
                starts.append(start)
        previous = bottom
    if bar is not None:
        bar.close()
    found = []
    for start in starts:
        w, res = _newton(fn, start, cond, p, free, max_iter=12)
        if res <= 1e-10 and not any(np.allclose(w, v, atol=1e-6) for v in found):
            found.append(w)
    return sorted(found, key=lambda v: v[3] + v[4])


def _orientation(fn, w, cond, p, free, target, psi_prev):
    """b = psi^T dG/dcond . target on the hopping family, psi the left null vector of G_w (oriented like
    psi_prev): bounding branches leave the family where b = 0 (Lyapunov-Schmidt)."""
    Gw, Gc = (np.array(v) for v in fn[2](w, cond, p))
    U = np.linalg.svd(Gw[:, free])[0]
    psi = U[:, -1]
    if psi_prev is not None and psi @ psi_prev < 0:
        psi = -psi
    return float(psi @ (Gc @ target)), psi


def _branch_point(kt, E0, xdot, thetadot, params, model, hop):
    """The member of the hopping family (gamma1 = -sigma, gamma2 = sigma) from which the bounding gaits of
    direction (xdot_c, thetadot1) branch: the zero of b(sigma) nearest the hop with vertical legs."""
    p, cond = params.vector(kt), np.array([E0, 0.0, 0.0])
    together = _half_shooting(model, "together", 32)
    fore = _half_shooting(model, "fore_first", 32)
    target = np.array([0.0, xdot, thetadot])
    on_family = _free(model, angles=False) + [3, 4]
    free = _free(model, angles=True) + [3, 4, 5]
    best = None
    for sign in (1.0, -1.0):
        w, b_prev, psi, s_prev = np.array(hop, float), None, None, 0.0
        for sigma in sign * np.arange(0.0, MAX_SPLAY + 1e-9, 0.04):
            w[1], w[2] = -sigma, sigma
            w, res = _newton(together, w, cond, p, on_family)
            if res > 1e-10:
                break
            wf = np.r_[w[:4], 0.0, w[4]]
            b, psi = _orientation(fore, wf, cond, p, free, target, psi)
            if b_prev is not None and b * b_prev <= 0:
                root = s_prev - b_prev * (sigma - s_prev) / (b - b_prev)
                if best is None or abs(root) < abs(best[0]):
                    best = (root, w.copy())
                break
            b_prev, s_prev = b, sigma
    if best is None:
        return None
    sigma, w = best
    w[1], w[2] = -sigma, sigma
    w, res = _newton(together, w, cond, p, on_family)
    return w if res <= 1e-10 else None


def _continue_in_speed(kt, E0, xdot, thetadot, params, model, w_branch, key, progress=False):
    """Natural continuation of the half cycle HALF[key] along (xdot_c, thetadot1) = s (xdot, thetadot),
    s from 0 (the branch point on the hopping family) to 1, with a secant predictor."""
    p = params.vector(kt)
    fn = _half_shooting(model, key, 32)
    free = _free(model, angles=True) + [3, 4, 5]
    w = np.r_[w_branch[:4], 1e-6, w_branch[4]]
    path = [(0.0, w)]
    s, ds = 0.0, 0.05
    bar = _progress(100, "bounding from hopping") if progress else None
    while s < 1.0 and ds >= 1e-3:
        s_new = min(s + ds, 1.0)
        guess = path[-1][1] if len(path) < 2 else \
            path[-1][1] + (path[-1][1] - path[-2][1]) * (s_new - s) / (s - path[-2][0])
        guess[4] = max(guess[4], 1e-6)
        wn, res = _newton(fn, guess, np.array([E0, s_new * xdot, s_new * thetadot]), p, free)
        if res > 1e-10:
            ds /= 2
            continue
        if bar is not None:
            bar.update(int(100 * s_new) - int(100 * s))
        s = s_new
        path.append((s, wn))
        ds = min(1.5 * ds, 0.2)
    if bar is not None:
        bar.close()
    return path[-1][1] if s >= 1.0 else None


def _full_cycle(key, w_half):
    """The full cycle's phases, events and w = [theta1, gamma1, gamma2, durations] from a half cycle."""
    phases, ends, parts = FULL[key]
    tau = w_half[3:]
    durations = [tau[k] * (2 if k == len(tau) - 1 else 1) for k in parts]
    return list(phases), list(ends), np.r_[w_half[:3], durations]


def _half_cycle(phases, w):
    """(key, half-cycle unknowns) of a full cycle whose phases are those of FULL[key]; None otherwise."""
    for key, (full, _, parts) in FULL.items():
        if [tuple(ph) for ph in phases] == [tuple(ph) for ph in full]:
            tau = [w[3 + parts.index(k)] / (2 if k == max(parts) else 1) for k in range(max(parts) + 1)]
            return key, np.r_[w[:3], tau]
    return None


def symmetric_start(kt, E0, xdot, thetadot, params: Parameters = PAPER, model="flexible", progress=False):
    """The cold start of the paper's gaits, from the model's reversing symmetry R: the hop whose body
    joint oscillates once per cycle (the shortest-period hop with vertical legs, Sec. IV-C's assumption);
    for bounding, the member of its family (gamma1 = -sigma, gamma2 = sigma) from which gaits of direction
    (xdot_c, thetadot1) branch, continued to the requested speed. Returns (phases, ends, w) of a full
    cycle; ConvergenceError where a step finds nothing."""
    found = hops(kt, E0, params, model, progress)
    if not found:
        raise ConvergenceError(f"no hop found at k_t = {kt:g}, E0 = {E0:g} J from a scan of theta1(0)", math.inf, 0)
    hop = found[0]
    if xdot == 0 and thetadot == 0:
        return _full_cycle("together", hop)
    w = _branch_point(kt, E0, xdot, thetadot, params, model, hop)
    if w is None:
        raise ConvergenceError(f"no bounding branch of direction (xdot, thetadot) = ({xdot:g}, {thetadot:g}) leaves the "
                               f"hopping family within |sigma| <= {MAX_SPLAY} at k_t = {kt:g}, E0 = {E0:g} J",
                               math.inf, 0)
    for key in ("fore_first", "hind_first"):
        half = _continue_in_speed(kt, E0, xdot, thetadot, params, model, w, key, progress)
        if half is not None:
            return _full_cycle(key, half)
    raise ConvergenceError(f"the bounding branch from the hopping family (sigma = {w[2]:.3f}) could not be followed to "
                           f"(xdot, thetadot) = ({xdot:g}, {thetadot:g}) at k_t = {kt:g}", math.inf, 0)


def _least_squares(fn, w, cond, p, tol, max_iter=60, verbose=False):
    """Levenberg-Marquardt on the consistent system G(w) = 0 (feasible durations and angles kept),
    switching to plain Gauss-Newton steps once they are accepted. Returns (w, max |G|, iterations, G_w)."""
    def evaluate(v):
        G, Gw, _ = fn(v, cond, p)
        return np.array(G).ravel(), np.array(Gw)

    G, Gw = evaluate(w)
    res, cost, mu, it = float(np.max(np.abs(G))), float(G @ G), 1e-6, 0
    while res > tol and it < max_iter:
        it += 1
        A, b = Gw.T @ Gw, Gw.T @ G
        accepted = False
        for _ in range(30):
            dw = np.linalg.solve(A + mu * np.diag(np.diag(A) + 1e-12), -b)
            wn = w + dw
            if np.all(wn[3:] > 0) and np.all(np.abs(wn[1:3]) < math.pi / 2):
                Gn, Gwn = evaluate(wn)
                cn = float(Gn @ Gn)
                if np.isfinite(cn) and cn < cost:
                    accepted = True
                    break
            mu *= 4
        if not accepted:
            break
        w, G, Gw, cost, res = wn, Gn, Gwn, cn, float(np.max(np.abs(Gn)))
        mu = max(mu / 5, 1e-15)
        if verbose:
            print(f"  levenberg-marquardt {it}: residual {res:.3e} (mu {mu:.1e})")
    return w, res, it, Gw


def _validate(kt, E0, xdot, thetadot, params, model):
    kt = require_positive("k_t", kt)
    E0 = require_finite("E0", E0, "(2 m g l, inf)")
    xdot = require_finite("xdot", xdot)
    thetadot = require_finite("thetadot", thetadot)
    if model not in MODELS:
        raise ValueError(f"model must be one of {tuple(MODELS)}, got {model!r}")
    if E0 <= params.ground_energy:
        raise ValueError(f"E0 must be in (2 m g l, inf) = ({params.ground_energy:.6g}, inf) J: below it the legs "
                         f"cannot leave the ground, got {E0!r}")
    return kt, E0, xdot, thetadot


def _on_paper_branch(gait: Gait) -> bool:
    """Converged, confirmed, and (flexible body) the joint oscillating once a cycle, as Sec. IV-C assumes."""
    return gait.converged and gait.admissible and (gait.model == "rigid" or gait.checks.get("joint_oscillations") == 1)


def solve_gait(kt, E0, xdot, thetadot, *, params: Parameters = PAPER, model="flexible", guess=None,
               steps=32, raise_on_failure=True, verbose=False, progress=False) -> Gait:
    """The periodic gait at (k_t, E0, xdot_c(0), thetadot1(0)): see `_solve_gait`. A cold solve whose
    start does not give a gait of the paper's branch (`_on_paper_branch`) is continued in k_t instead,
    from the cold gait at REFERENCE_KT (Fig. 6's k_t), halving the steps where needed."""
    gait = _solve_gait(kt, E0, xdot, thetadot, params=params, model=model, guess=guess, steps=steps,
                       raise_on_failure=raise_on_failure and guess is not None, verbose=verbose, progress=progress)
    if guess is None and not _on_paper_branch(gait) and kt != REFERENCE_KT:
        ref = _solve_gait(REFERENCE_KT, E0, xdot, thetadot, params=params, model=model, raise_on_failure=False,
                          progress=progress)
        if _on_paper_branch(ref):
            cont = _continue_to(float(kt), ref, E0, xdot, thetadot, params, model, depth=8)
            if cont.converged:
                cont.message += f" (continued in k_t from the cold gait at k_t = {REFERENCE_KT:g})"
                return cont
            gait.message += f"; continuation from k_t = {REFERENCE_KT:g} failed too: {cont.message}"
    if raise_on_failure and not gait.converged:
        raise ConvergenceError(gait.message, gait.residual, gait.iterations)
    return gait


def _solve_gait(kt, E0, xdot, thetadot, *, params: Parameters = PAPER, model="flexible", guess=None,
                steps=32, raise_on_failure=True, verbose=False, progress=False) -> Gait:
    """The periodic gait at (k_t, E0, xdot_c(0), thetadot1(0)), by multi-segment shooting over the full
    cycle (module doc), converged to a periodicity residual <= TOLERANCE and confirmed by simulation.

    Bounding (xdot or thetadot non-zero) is an isolated solution; hopping is a one-parameter family and
    gets the extra condition gamma1 = gamma2, which picks the member with vertical legs.
    guess: a neighbouring Gait, or (theta1(0), gamma1, gamma2) whose simulation gives the phase
    sequence; by default `symmetric_start` (the paper's branch: the body joint oscillates once a cycle).
    """
    kt, E0, xdot, thetadot = _validate(kt, E0, xdot, thetadot, params, model)
    hopping = xdot == 0 and thetadot == 0
    p = params.vector(kt)
    cond = np.array([E0, xdot, thetadot])
    mdl = _model(model)
    if isinstance(guess, Gait) and guess.phases:  # a neighbour: its own phase sequence
        start = (tuple(guess.phases), tuple(guess.ends), np.array(guess.w, float))
        half = _half_cycle(guess.phases, guess.w)
        if half is not None:  # its half cycle first: square, three phases instead of five
            key, wh = half
            free = _free(model, angles=not hopping) + list(range(3, len(wh)))
            wh, res = _newton(_half_shooting(model, key, max(steps, guess.steps)), wh, cond, p, free)
            if res <= 1e-10:
                start = start[:2] + (_full_cycle(key, wh)[2],)
    elif guess is not None:
        theta1, g1, g2 = guess
        x0 = np.array(mdl["apex"](theta1, E0, xdot, thetadot, p)).ravel()
        sim = _start_simulation(x0, g1, g2, kt, params, model)
        if sim is None or sim.status != "apex":
            msg = f"the initial guess does not return to an apex ({sim.status if sim else 'no simulation'}) at k_t = {kt}"
            if raise_on_failure:
                raise ConvergenceError(msg, math.inf, 0)
            return Gait.not_found(kt, E0, xdot, thetadot, model, params, msg)
        start = (tuple(sim.phases), _grouped(sim.events), np.r_[theta1, g1, g2, sim.durations])
    else:
        try:
            phases, ends, w = symmetric_start(kt, E0, xdot, thetadot, params, model, progress)
        except ConvergenceError as exc:
            if raise_on_failure:
                raise
            return Gait.not_found(kt, E0, xdot, thetadot, model, params, str(exc), exc.residual)
        start = (tuple(phases), tuple(map(tuple, ends)), w)
    seq, ends, w = start
    if isinstance(guess, Gait):
        steps = max(steps, guess.steps)
    for level in range(MAX_REFINEMENTS + 1):  # the steps per phase double while the flow's error stalls Newton
        fn, poincare, _ = _shooting(model, seq, ends, steps)
        system = _with_rows(fn, hopping, model == "rigid")
        w, res, it, _ = _least_squares(system, w, cond, p, TOLERANCE, verbose=verbose)
        if res <= TOLERANCE or res > 1e-5 or level == MAX_REFINEMENTS:
            break
        steps *= 2
    gait = Gait(kt, E0, xdot, thetadot, model, params, w, list(seq), list(ends), res, it, res <= TOLERANCE)
    gait.steps = steps
    if not gait.converged:
        gait.message = f"gait at k_t = {kt} did not converge: residual {res:.3e} > {TOLERANCE:g} after {it} iterations"
        if raise_on_failure:
            raise ConvergenceError(gait.message, res, it)
        return gait
    _complete_gait(gait, poincare)
    return gait


def _start_simulation(x0, g1, g2, kt, params, model):
    """The simulation of a guess whose phase sequence the shooting takes; a guess that starts with a
    swing foot below the ground gives none."""
    try:
        return simulate(x0, [g1, g2], kt, params, model, t_max=3.0)
    except ValueError:
        return None


def _with_rows(fn, equal_angles: bool, level_pitch: bool):
    """The shooting system plus the rows that make it well posed: gamma1 = gamma2 (hopping) and, for
    the rigid body, theta1(0) = 0 (its apex pitch under (31); the unknown has no other effect)."""
    def wrapped(w, cond, p):
        G, Gw, X = fn(w, cond, p)
        G, Gw = [np.array(G).ravel()], [np.array(Gw)]
        if equal_angles:
            row = np.zeros((1, len(w)))
            row[0, 1], row[0, 2] = 1.0, -1.0
            G.append([w[1] - w[2]])
            Gw.append(row)
        if level_pitch:
            row = np.zeros((1, len(w)))
            row[0, 0] = 1.0
            G.append([w[0]])
            Gw.append(row)
        return np.concatenate(G), np.vstack(Gw), X
    return wrapped


@functools.lru_cache(maxsize=None)
def _grf_at(model: str, sequence: tuple, ends: tuple, steps: int, k: int, leg: int):
    """|F_leg| at the fraction `frac` of phase k of the cycle from the apex, and its Jacobians in w and p."""
    mdl = _model(model)
    w, frac, cond, p = ca.MX.sym("w", 3 + len(sequence)), ca.MX.sym("frac"), ca.MX.sym("cond", 3), ca.MX.sym("p", 7)
    x0 = mdl["apex"](w[0], cond[0], cond[1], cond[2], p)
    X = _through_phases(mdl, x0, w[3:3 + k], w[1:3], p, sequence[:k], ends[:k], steps, [])
    st, h = ca.DM(sequence[k]), frac * w[3 + k] / steps
    for _ in range(steps):
        X = mdl["step"](X, h, p, st)
    F = mdl["grf"](X, p, st)
    mag = ca.norm_2(F[2 * leg:2 * leg + 2])
    return ca.Function("grf_at", [w, frac, cond, p], [mag, ca.jacobian(mag, w), ca.jacobian(mag, p)],
                       ["w", "frac", "cond", "p"], ["F", "F_w", "F_p"])


def _peaks(gait: Gait):
    """Peak |GRF| of each leg: golden-section search over one order-12 step either side of the
    simulation's largest sample (same phase only). Returns [(peak, phase k, fraction of phase k)] for
    hind and fore; the phase and fraction are what `gait_sensitivities` differentiates at."""
    mdl = _model(gait.model)
    sim, p = gait.simulation, gait.params.vector(gait.kt)
    starts = np.cumsum([0.0] + list(gait.w[3:]))
    out = []
    for leg in range(2):
        mags = np.hypot(sim.grf[:, 2 * leg], sim.grf[:, 2 * leg + 1])
        i = int(np.argmax(mags))
        st = sim.stance[i]
        same = [j for j in (i - 1, i + 1) if 0 <= j < len(sim.t) and np.array_equal(sim.stance[j], st)
                and sim.t[j] != sim.t[i]]
        lo = min([sim.t[j] - sim.t[i] for j in same if sim.t[j] < sim.t[i]], default=0.0)
        hi = max([sim.t[j] - sim.t[i] for j in same if sim.t[j] > sim.t[i]], default=0.0)

        def neg(s):
            X = np.array(mdl["step"](sim.X[i], s, p, st)).ravel() if s else sim.X[i]
            F = np.array(mdl["grf"](X, p, st)).ravel()
            return -math.hypot(F[2 * leg], F[2 * leg + 1])
        a, b = lo, hi
        r = (math.sqrt(5) - 1) / 2
        c, d = b - r * (b - a), a + r * (b - a)
        fc, fd = neg(c), neg(d)
        for _ in range(40):  # the bracket shrinks to 0.618^40 ~ 4e-9 of two steps
            if fc < fd:
                b, d, fd = d, c, fc
                c = b - r * (b - a)
                fc = neg(c)
            else:
                a, c, fc = c, d, fd
                d = a + r * (b - a)
                fd = neg(d)
        s = (a + b) / 2
        t = sim.t[i] + s
        k = int(np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(gait.phases) - 1))
        while gait.phases[k][leg] != 1 and k + 1 < len(gait.phases):  # a peak at a phase's end
            k += 1
        out.append((max(-neg(s), float(mags[i])), k, float(np.clip((t - starts[k]) / gait.w[3 + k], 0, 1))))
    return out


GAIT_SENSITIVITY_PARAMETERS = ("k_t", "k_leg", "m", "J", "L")
_P_INDEX = {"k_t": 0, "m": 1, "J": 2, "L": 3, "l": 4, "k_leg": 5, "g": 6}


def gait_sensitivities(gait: Gait) -> dict:
    """d(period, impulses, peak GRF)/d(k_t, k_leg, m, J, L) at fixed E0, xdot_c(0), thetadot1(0), by the
    implicit function theorem on the shooting system (with its well-posedness rows, which do not depend on p):
    dw/dp = -G_w^+ G_p; the impulses are quadratures carried by the flow, I(w, p)."""
    sens = _shooting(gait.model, tuple(gait.phases), tuple(gait.ends), gait.steps)[2]
    cond = np.array([gait.E0, gait.xdot, gait.thetadot])
    Gw, Gp, I, Iw, Ip = (np.array(v) for v in sens(gait.w, cond, gait.params.vector(gait.kt)))
    hopping = gait.xdot == 0 and gait.thetadot == 0
    extra = []
    if hopping:
        row = np.zeros(len(gait.w))
        row[1], row[2] = 1.0, -1.0
        extra.append(row)
    if gait.model == "rigid":
        row = np.zeros(len(gait.w))
        row[0] = 1.0
        extra.append(row)
    if extra:
        Gw = np.vstack([Gw] + [r[None, :] for r in extra])
        Gp = np.vstack([Gp, np.zeros((len(extra), Gp.shape[1]))])
    cols = [_P_INDEX[n] for n in GAIT_SENSITIVITY_PARAMETERS]
    dw = -np.linalg.lstsq(Gw, Gp[:, cols], rcond=None)[0]
    dI = Iw @ dw + Ip[:, cols]
    dT = dw[3:].sum(axis=0)
    names = ("hind_horizontal", "hind_vertical", "fore_horizontal", "fore_vertical", "hind_magnitude", "fore_magnitude")
    out = {"period": dict(zip(GAIT_SENSITIVITY_PARAMETERS, map(float, dT)))}
    for k, name in enumerate(names):
        out[f"impulse_{name}"] = dict(zip(GAIT_SENSITIVITY_PARAMETERS, map(float, dI[k])))
    # peak GRF: at the peak d|F|/dt = 0, so its time may stay put (envelope theorem)
    p = gait.params.vector(gait.kt)
    for leg, (_, k, frac) in zip(("hind", "fore"), _peaks(gait)):
        fn = _grf_at(gait.model, tuple(gait.phases), tuple(gait.ends), gait.steps, k, ("hind", "fore").index(leg))
        _, Fw, Fp = (np.array(v) for v in fn(gait.w, frac, cond, p))
        dF = Fw @ dw + Fp[:, cols]
        out[f"peak_grf_{leg}"] = dict(zip(GAIT_SENSITIVITY_PARAMETERS, map(float, dF[0])))
    return out


def rank_report(gait: Gait) -> dict:
    """Unknowns, conditions and the numerical rank of the shooting Jacobian without gamma1 = gamma2.

    family_dimension = unknowns - rank: 1 for hopping (the family the extra condition cuts), 0 for
    bounding (isolated gaits)."""
    fn = _shooting(gait.model, tuple(gait.phases), tuple(gait.ends), gait.steps)[0]
    fn = _with_rows(fn, False, gait.model == "rigid")
    cond = np.array([gait.E0, gait.xdot, gait.thetadot])
    _, Gw, _ = fn(gait.w, cond, gait.params.vector(gait.kt))
    sv = np.linalg.svd(np.array(Gw), compute_uv=False)
    rank = int(np.sum(sv > 1e-8 * sv[0]))
    return {"unknowns": len(gait.w), "conditions": int(np.array(Gw).shape[0]), "rank": rank,
            "singular_values": sv.tolist(), "family_dimension": len(gait.w) - rank}


def _complete_gait(gait: Gait, poincare):
    """Confirm with the event-located simulation and measure the gait."""
    mdl = _model(gait.model)
    nx, nq = mdl["nx"], mdl["nq"]
    p = gait.params.vector(gait.kt)
    x0 = gait.apex_state()
    T = float(np.sum(gait.w[3:]))
    gait.period = T
    try:
        sim = simulate(x0, gait.w[1:3], gait.kt, gait.params, gait.model, t_max=3.0, h=5e-3)
    except ValueError as exc:  # the shooting solution starts with a swing foot in the ground
        gait.admissible = False
        gait.message = f"converged, but not physical: {exc}"
        gait.checks = {"start": str(exc)}
        return
    gait.simulation = sim
    checks = {}
    checks["same_phase_sequence"] = list(_grouped(sim.events)) == list(gait.ends)
    checks["period_match"] = abs(sim.t[-1] - T) if sim.status == "apex" else math.inf
    Xend = sim.X[-1]
    checks["apex_return"] = float(np.max(np.abs(_section(Xend[:nx], nq) - _section(x0, nq))))
    # stance legs never longer than l inside a stance; swing foot clearance right after each liftoff
    lengths = []
    clearance = []
    for i in range(1, len(sim.t)):
        st = sim.stance[i]
        hips = np.array(mdl["guards"](sim.X[i], p, gait.w[1:3])[2]).ravel()
        for leg in range(2):
            if st[leg] == 1 and sim.stance[i - 1][leg] == 1:
                dx, dy = hips[2 * leg] - sim.X[i][nx + leg], hips[2 * leg + 1]
                lengths.append(math.hypot(dx, dy) - gait.params.l)
    for (t_e, name) in sim.events:
        if name.endswith("liftoff"):
            leg = 0 if name.startswith("hind") else 1
            i = int(np.searchsorted(sim.t, t_e))
            hips = np.array(mdl["guards"](sim.X[i], p, gait.w[1:3])[2]).ravel()
            clearance.append(float(hips[2 * leg + 1] - gait.params.l * math.cos(gait.w[1 + leg])))
    checks["max_stance_overextension"] = max(lengths) if lengths else None
    checks["swing_clearance_after_liftoff"] = clearance
    checks["energy_drift"] = _energy_drift(mdl, sim, p)
    gait.checks = checks
    if nq == 4:  # body-joint oscillations per cycle: its extrema (the apex is one, by (31b)), halved
        rate = (sim.X[:, 7] - sim.X[:, 6])[1:-1]
        checks["joint_oscillations"] = (int(np.count_nonzero(np.sign(rate[1:]) * np.sign(rate[:-1]) < 0)) + 1) // 2
    failed = [name for name, bad in (
        ("phase sequence differs from the shooting's (an extra or missing guard crossing)",
         not checks["same_phase_sequence"]),
        ("period differs from the simulation's", not checks["period_match"] < 1e-8),
        ("a stance leg longer than l", (checks["max_stance_overextension"] or 0) > 1e-9)) if bad]
    gait.admissible = not failed
    # the paper's swing leg takes its touchdown angle at liftoff: flagged where that puts the foot in the ground
    gait.swing_foot_below_ground = any(c < -1e-9 for c in clearance)
    if failed:
        gait.message = "converged, but the event-located simulation rejects it: " + "; ".join(failed)
    elif gait.swing_foot_below_ground:
        gait.message = (f"converged and confirmed; flagged: a swing foot is {-min(clearance) * 100:.2g} cm below the "
                        "ground right after its liftoff (the swing leg takes its touchdown angle at once)")
    yc = sim.X[:, 1]
    gait.jump_height = float(x0[1] - yc.min())
    keys = APEX_KEYS[gait.model]
    gait.apex = dict(zip(keys, map(float, _section(x0, nq))))
    stance_time = [0.0, 0.0]
    for ph, d in zip(sim.phases, sim.durations):
        stance_time[0] += ph[0] * d
        stance_time[1] += ph[1] * d
    gait.duty_factors = [s / T for s in stance_time]
    gait.peak_grf = [peak for peak, _, _ in _peaks(gait)]
    I = sim.X[-1, nx + 2:]
    gait.impulse = {"hind_vertical": float(I[1]), "fore_vertical": float(I[3]), "hind_horizontal": float(I[0]),
                    "fore_horizontal": float(I[2]), "total_vertical": float(I[1] + I[3]),
                    "total_magnitude": float(I[4] + I[5]),
                    "definition": "integrals over one cycle of each leg's GRF; total_vertical = 2 m g T by momentum balance"}
    gait.energy_b = float(mdl["energy"](sim.X[0], p, sim.stance[0]))
    # Floquet multipliers of the apex-to-apex map (angles fixed, event times implicit)
    S_s, S_t, G_s, G_t = (np.array(v) for v in poincare(x0, gait.w[1:3], gait.w[3:], p))
    DP_full = S_s - S_t @ np.linalg.lstsq(G_t, G_s, rcond=None)[0]
    keep = [1] + list(range(2, nq)) + [nq] + list(range(nq + 2, 2 * nq))
    gait.floquet = np.linalg.eigvals(DP_full[:, keep])


def _energy_drift(mdl, sim, p):
    E = np.array([float(mdl["energy"](X, p, s)) for X, s in zip(sim.X, sim.stance)])
    return float(np.max(np.abs(E - E[0])) / abs(E[0]))


MAX_PITCH_JUMP = 0.08  # rad of theta1(0) between neighbours before a continuation step is halved


def _continue_to(kt, last, E0, xdot, thetadot, params, model, depth=4):
    """From a converged gait to k_t, halving the step in log k_t (up to `depth` times) where a warm start fails."""
    gait = _solve_gait(kt, E0, xdot, thetadot, params=params, model=model, guess=last, raise_on_failure=False)
    if gait.converged and abs(gait.w[0] - last.w[0]) > MAX_PITCH_JUMP:  # landed on another branch
        gait.converged = False
        gait.message = f"the warm start jumped to another branch (theta1(0) {last.w[0]:.3f} -> {gait.w[0]:.3f})"
    if gait.converged or depth == 0:
        return gait
    mid = math.sqrt(kt * last.kt)
    half = _continue_to(mid, last, E0, xdot, thetadot, params, model, depth - 1)
    if not half.converged:
        return gait
    return _continue_to(kt, half, E0, xdot, thetadot, params, model, depth - 1)


def gait_family(E0, xdot, thetadot, *, kt_min, kt_max, points, params: Parameters = PAPER, model="flexible",
                progress=False) -> list:
    """Gaits along a geometric k_t grid, one branch: a cold start (`symmetric_start`) at the grid point
    nearest the grid's geometric middle, then natural continuation outwards in both directions (each solve
    starts from the last converged neighbour, halving the step where needed). Grid points where the branch
    has no periodic gait are kept, with converged False and the reason, and the continuation goes on."""
    kt_min, kt_max, points = require_kt_grid(kt_min, kt_max, points, least=1)
    _validate(kt_min, E0, xdot, thetadot, params, model)
    grid = np.geomspace(kt_min, kt_max, points)
    mid = int(np.argmin(np.abs(np.log(grid) - 0.5 * np.log(kt_min * kt_max))))
    bar = _progress(points, f"gaits E0={E0:g} xdot={xdot:g}") if progress else None
    out = [None] * points

    def record(i, gait):
        out[i] = gait
        if bar is not None:
            bar.update(1)

    centre = solve_gait(float(grid[mid]), E0, xdot, thetadot, params=params, model=model, raise_on_failure=False)
    record(mid, centre)
    for direction in (range(mid + 1, points), range(mid - 1, -1, -1)):
        last = centre if centre.converged else None
        for i in direction:
            kt = float(grid[i])
            if last is None:
                record(i, Gait.not_found(kt, E0, xdot, thetadot, model, params,
                                         "no gait on this branch: no converged neighbour to continue from"))
                continue
            gait = _continue_to(kt, last, E0, xdot, thetadot, params, model)
            if not gait.converged:
                gait.message = f"no periodic gait on the branch continued from k_t = {last.kt:.4g}: {gait.message}"
            else:
                last = gait
            record(i, gait)
    if bar is not None:
        bar.close()
    return out
