"""The bounding gait model of Fig. 1(a) as a hybrid system, from generated/ (flexible and locked-joint).

State X = [x, foot1, foot2, I]: the model's state x = [q, qdot] (q = [x_c, y_c, theta1, theta2], or
[x_c, y_c, theta] for the rigid counterpart), the feet's x while in stance, and six quadratures of the
ground reaction forces (I = integral of [F1x, F1y, F2x, F2y, |F1|, |F2|] dt). A mode is a pair of
stance flags (hind, fore). Guards (EVENTS): the touchdown of a swinging leg (hip height falls to
l cos(gamma_i)), the liftoff of a loaded leg (its length returns to l) and the apex of the COM in
flight (ydot_c falls through 0), the Poincare section of Sec. IV-C. Resets: a touchdown pins its foot
at hip_x + l sin(gamma_i); a liftoff swings the leg to gamma_i (nothing to store).
"""
from __future__ import annotations

import functools
import math

import casadi as ca

import generated.bounding_gait as GF
import generated.bounding_gait_asymmetric as GFA
import generated.bounding_gait_rigid as GR
import generated.bounding_gait_rigid_asymmetric as GRA
from bounding.numerics import compiled as CC
from bounding.numerics.budget import check
from bounding.numerics.integrate import gbs_step
from bounding.parameters import GAIT_INDEX, INDEX

MODELS = {"flexible": GF, "rigid": GR}
ASYMMETRIC = {"flexible": GFA, "rigid": GRA}  # fore/hind asymmetric: p over generated.parameters.GAIT_NAMES
EVENTS = ("hind_touchdown", "fore_touchdown", "hind_liftoff", "fore_liftoff", "apex")
RATES = (7, 8, 9, 10)  # in event_values: d/dt of the guards 0-3 (the hips' vertical velocities, the legs' length rates)
NQUAD = 6
APEX_KEYS = {"flexible": ("y_c", "theta1", "theta2", "xdot_c", "thetadot1", "thetadot2"),
             "rigid": ("y_c", "theta", "xdot_c", "thetadot")}
STATE_KEYS = {"flexible": ("x_c", "y_c", "theta1", "theta2", "xdot_c", "ydot_c", "thetadot1", "thetadot2"),
              "rigid": ("x_c", "y_c", "theta", "xdot_c", "ydot_c", "thetadot")}


class GaitModel:
    """SX functions of one model (phase right-hand side, one order-12 step, guards, GRF, energy) and the
    flow / guards / reset interface of bounding.numerics.hybrid. asymmetric: the fore/hind asymmetric derivation,
    whose apex has no posture (31): its flexible body's w ends with the free [theta2(0), thetadot2(0)]."""

    def __init__(self, kind: str, asymmetric: bool = False):
        mod = (ASYMMETRIC if asymmetric else MODELS)[kind]
        self.kind, self.asymmetric = kind, asymmetric
        self.nx = nx = mod.dynamics.size1_in(0)
        self.nq = nq = nx // 2
        self.np = npar = mod.dynamics.size1_in(1)
        self.n_rest = 2 if asymmetric and nq == 4 else 0  # apex unknowns after the durations
        X, p, stance, gam, h = (ca.SX.sym("X", nx + 2 + NQUAD), ca.SX.sym("p", npar), ca.SX.sym("stance", 2),
                                ca.SX.sym("gamma", 2), ca.SX.sym("h"))
        x, feet = X[:nx], X[nx:nx + 2]
        M, f = mod.dynamics(x, p, feet, stance)
        F = mod.grf(x, p, feet, stance)
        hips, hip_vel, lengths, length_rates = mod.legs(x, p, feet)
        if asymmetric:
            k_leg = [p[GAIT_INDEX["k_leg1"]], p[GAIT_INDEX["k_leg2"]]]
            l_leg = [p[GAIT_INDEX["l1"]], p[GAIT_INDEX["l2"]]]
        else:
            k_leg, l_leg = [p[INDEX["k_leg"]]] * 2, [p[INDEX["l"]]] * 2
        l = ca.vertcat(*l_leg)  # noqa: E741 (the legs' natural lengths: the liftoff guards are lengths - l)
        mags = ca.vertcat(*(stance[i] * k_leg[i] * (l_leg[i] - lengths[i]) for i in range(2)))
        rhs = ca.vertcat(x[nq:], ca.solve(M, f), ca.SX.zeros(2), F, mags)
        self.rhs = ca.Function("rhs", [X, p, stance], [rhs], ["X", "p", "stance"], ["Xdot"])
        self.step = ca.Function("step", [X, h, p, stance], [gbs_step(lambda z: self.rhs(z, p, stance), X, h)],
                                ["X", "h", "p", "stance"], ["X_next"])
        td, td_feet = mod.touchdown(x, p, gam)
        self.guard = ca.Function("guards", [X, p, gam], [ca.vertcat(td, lengths - l, x[nq + 1]), td_feet, hips,
                                                         hip_vel, length_rates],
                                 ["X", "p", "gamma"], ["g", "feet", "hips", "hip_velocities", "length_rates"],
                                 {"max_num_dir": 1})
        # For the event-located simulation: the guards, the hip heights (its stop rule) and the guards' rates
        # (RATES: a guard whose rate turns inside a step may cross and cross back within it) after one step, in
        # one call (each call from Python costs a few us through its buffer, bounding.numerics.buffered).
        events = ca.vertcat(td, lengths - l, x[nq + 1], hips[1], hips[3], hip_vel[1], hip_vel[3], length_rates)
        tag = f"{kind}{'_asymmetric' if asymmetric else ''}"
        self._event_values = ca.Function(f"gait_event_values_{tag}", [X, p, gam], [events], ["X", "p", "gamma"], ["g"])
        Xn = gbs_step(lambda z: self.rhs(z, p, stance), X, h)
        self._advance = ca.Function(f"gait_advance_{tag}", [X, h, p, stance, gam],
                                    [Xn, self._event_values(Xn, p, gam)], ["X", "h", "p", "stance", "gamma"],
                                    ["X_next", "g"])
        self.grf = ca.Function("grf", [X, p, stance], [F], ["X", "p", "stance"], ["F"])
        Fdot = ca.jacobian(F, X) @ rhs  # dF/dt along the phase: peaks of |F| are its roots
        self.grf_rate = ca.Function("grf_rate", [X, p, stance], [F, Fdot], ["X", "p", "stance"], ["F", "Fdot"])
        self.energy = ca.Function("energy", [X, p, stance], [mod.energy(x, p, feet, stance)])
        self.apex = mod.apex_state
        self.coms = mod.coms
        self._tag = tag
        self._loops = {}

    @functools.cached_property
    def _simulation(self):
        """(advance, event_values) compiled to C in one library (bounding.numerics.compiled; built on first use):
        on CasADi's virtual machine a step took 140 us, most of an event-located simulation's time."""
        return CC.cached_many(f"gait_simulation_{self._advance.name()[len('gait_advance_'):]}",
                              lambda: (self._advance, self._event_values))

    @property
    def advance(self):
        """(X, h, p, stance, gamma) -> (X after one extrapolated step of h, the event values there)."""
        return self._simulation[0]

    @property
    def event_values(self):
        """(X, p, gamma) -> the guards, the hip heights and the guards' rates (the simulation's events)."""
        return self._simulation[1]

    def vector(self, params, kt, *, domain=True):
        """The model's parameter vector p of these Parameters at k_t (domain: Parameters.vector)."""
        return params.gait_vector(kt, domain=domain) if self.asymmetric else params.vector(kt, domain=domain)

    def leg_lengths(self, params):
        """The natural lengths (l1, l2) of the hind and fore legs."""
        return (params.l1, params.l2) if self.asymmetric else (params.l, params.l)

    def apex_of(self, w, n_segments, cond, p):
        """The apex state x(0) of the unknowns w = [theta1(0), gamma1, gamma2, tau_1..tau_K, (theta2(0),
        thetadot2(0))] and cond = [E0, xdot_c(0), thetadot1(0)]."""
        if self.n_rest:
            return self.apex(w[0], cond[0], cond[1], cond[2], p, w[3 + n_segments:3 + n_segments + 2])
        return self.apex(w[0], cond[0], cond[1], cond[2], p)

    # ---- bounding.numerics.hybrid interface ----
    def flow(self, mode, X, tau, p, steps):
        st, h = ca.DM(mode), tau / steps
        for _ in range(steps):
            check()  # an unrolled build takes up to a second: it keeps the time budget (bounding.numerics.budget)
            X = self.step(X, h, p, st)
        return X

    def step_kernel(self) -> ca.Function:
        """The step the shooting systems loop over (their graphs: bounding.numerics.compiled.graphs). For the
        paper's two models, `step` and its forward derivative (one AD direction at a time) compiled into a library
        of their own (bounding.numerics.compiled.kernel): straight-line C for the step, built once per model (10-12
        s of gcc for the flexible body, 2 s for the rigid one), instead of a step in CasADi's MX in each system
        (the case-2 gait's Newton function 100M -> 54M instructions a call, 14 -> 9 ms; its Poincare map 68M ->
        32M; the same numbers to the bit). The fore/hind asymmetric models' kernel is their MX step (_step_mx,
        calling the right-hand side) compiled as it is: expanded into straight-line C it took 48 s (flexible) and
        13 s (rigid) of gcc; as MX, 0.6 s, as fast to call and the same numbers to the bit."""
        if self.asymmetric:
            return CC.kernel(f"gait_step_{self._tag}", self._step_mx, expand=False)
        return CC.kernel(f"gait_step_{self._tag}", self.step)

    @functools.cached_property
    def numeric_step(self) -> ca.Function:
        """One order-12 step for numbers (a simulation's offsets from its samples): the compiled step kernel
        where the model has one (bounding.numerics.compiled; 75 -> 10 us a call), else `step` on CasADi's
        virtual machine; the same numbers to the bit either way. Kept: a loaded kernel stays valid."""
        return self.step if self.asymmetric else self.step_kernel()

    @functools.cached_property
    def _step_mx(self) -> ca.Function:
        """`step` as an MX function calling the right-hand side (one AD direction at a time): looped over a
        phase with `fold`, it generates compact C instead of an expanded graph."""
        X, p, stance = self.rhs.mx_in()
        rhs1 = ca.Function("rhs1", self.rhs.sx_in(), self.rhs.call(self.rhs.sx_in()), {"max_num_dir": 1})
        h = ca.MX.sym("h")
        return ca.Function("step_mx", [X, h, p, stance], [gbs_step(lambda z: rhs1(z, p, stance), X, h)],
                           {"max_num_dir": 1})

    def flow_looped(self, mode, X, tau, p, steps):
        """flow as one CasADi loop (fold) over step_kernel: the form compiled to C."""
        step = self.step_kernel()
        if (steps, step.name()) not in self._loops:
            self._loops[(steps, step.name())] = step.fold(steps)
        return self._loops[(steps, step.name())](X, ca.repmat(tau / steps, 1, steps), ca.repmat(p, 1, steps),
                                                 ca.repmat(ca.DM(mode), 1, steps))

    def guards(self, X, p, gamma):
        g = self.guard(X, p, gamma)[0]
        return [g[i] for i in range(g.shape[0])]

    def reset(self, segment, X, g, p, gamma):
        feet = self.guard(X, p, gamma)[1]
        for e in segment.guards:
            if e < 2:  # touchdown: pin the foot
                X = ca.vertcat(X[:self.nx + e], feet[e], X[self.nx + e + 1:])
        return X

    def section(self, x):
        """The apex state without x_c and ydot_c (zero on the section)."""
        return x[section_indices(self.nq)]


class Looped:
    """A GaitModel whose phase flows are loops (`flow_looped`), for the shooting systems that are compiled."""

    def __init__(self, mdl: GaitModel):
        self.mdl = mdl

    def flow(self, mode, X, tau, p, steps):
        return self.mdl.flow_looped(mode, X, tau, p, steps)

    def guards(self, X, p, gamma):
        return self.mdl.guards(X, p, gamma)

    def reset(self, segment, X, g, p, gamma):
        return self.mdl.reset(segment, X, g, p, gamma)


def section_indices(nq: int) -> list[int]:
    return [1] + list(range(2, nq)) + [nq] + list(range(nq + 2, 2 * nq))


@functools.lru_cache(maxsize=None)
def model(kind: str, asymmetric: bool = False) -> GaitModel:
    """The model of that kind ("flexible" or "rigid"), symmetric (the paper's) or fore/hind asymmetric,
    built once."""
    if kind not in MODELS:
        raise ValueError(f"model must be one of {tuple(MODELS)}, got {kind!r}")
    return GaitModel(kind, bool(asymmetric))


def energy_floor(kt, params, model_kind="flexible") -> tuple[float, str]:
    """(floor, its name) of E_0: below it no apex has its hips above l, where the vertical-leg hops that
    start every gait branch leave the ground. Flexible body: the minimum over theta1 of the derived
    vertical_leg_floor, 2 m g (l + L sin theta1) + 2 k_t theta1^2 under (31) (below 2 m g l by about
    (m g L)^2 / (2 k_t); it equals the flexible body model's energy floor, tested); rigid body: 2 m g l
    (theta = 0 under (31)); fore/hind asymmetry: g (m1 l1 + m2 l2)."""
    from bounding.numerics.locate import stationary_point

    if not params.symmetric:
        return params.ground_energy, "g (m1 l1 + m2 l2)"
    if model_kind == "rigid":
        return params.ground_energy, "2 m g l"
    p = params.vector(kt)
    theta = stationary_point(lambda th: float(GF.vertical_leg_floor(th, p)[1]), -math.pi / 2, 0.0)
    floor = float(GF.vertical_leg_floor(0.0 if theta is None else theta, p)[0])
    return floor, f"E0_floor(k_t = {kt:g})"


def validate(kt, E0, xdot, thetadot, params, model_kind):
    """The request (k_t, E0, xdot_c(0), thetadot1(0)) checked against the model's domain (energy_floor)."""
    from bounding.parameters import require_finite, require_parameter

    kt = require_parameter("k_t", kt)
    E0 = require_finite("E0", E0, "(E0_floor(k_t), inf)")
    xdot = require_finite("xdot", xdot)
    thetadot = require_finite("thetadot", thetadot)
    if model_kind not in MODELS:
        raise ValueError(f"model must be one of {tuple(MODELS)}, got {model_kind!r}")
    floor, what = energy_floor(kt, params, model_kind)
    if E0 <= floor:
        raise ValueError(f"E0 must be in ({what}, inf) = ({floor:.6g}, inf) J: below it no apex has its hips above l, "
                         "where the vertical-leg hops that start every gait branch leave the ground, got "
                         f"{E0!r}")
    return kt, E0, xdot, thetadot
