"""Confirmation and measurement of a solved gait: the event-located simulation with the model's own
guards must reproduce it (violations otherwise), then period, jump height, duty factors, peak GRF,
impulses, E_b and Floquet multipliers. Extrema are located as roots of their derivatives."""
from __future__ import annotations

import math

import numpy as np

from bounding.numerics.buffered import buffered
from bounding.gait.model import APEX_KEYS
from bounding.gait.simulate import simulate
from bounding.numerics.hybrid import same_events
from bounding.numerics.locate import stationary_point
from bounding.results import status_of
from bounding.numerics.sensitivity import floquet, return_map_jacobian

PERIOD_TOLERANCE = 1e-8  # s: the simulation's return time against the shooting's period
OVEREXTENSION_TOLERANCE = 1e-9  # m


APEX_RETURN = 1e-6  # max |section(end) - section(start)| of a confirming simulation; above it, steps of a quarter
# (a hop at 750 J, k_t 403: 3.5e-6 with 5 ms steps, 2.6e-10 with 2 ms, found by the whole-domain fuzz)


def confirm_and_measure(gait, poincare):
    """Simulate the gait from its apex, list violations and flags, set its status and measure it."""
    mdl = gait.dynamics
    nx, nq = mdl.nx, mdl.nq
    p, legs = gait.p, mdl.leg_lengths(gait.params)
    x0 = gait.apex_state()
    T = float(np.sum(gait.durations))
    gait.period = T
    try:
        sim = simulate(x0, gait.w[1:3], gait.kt, gait.params, gait.model, t_max=3.0 * gait.strides, h=5e-3,
                       asymmetric=gait.asymmetric, strides=gait.strides)
    except ValueError as exc:  # the shooting solution starts with a swing foot in the ground
        gait.violations = ["starts_below_ground"]
        gait.checks = {"start": str(exc)}
        _set_status(gait, f"converged, but not physical: {exc}")
        return
    def closure(sim):
        return float(np.max(np.abs(mdl.section(sim.X[-1][:nx]) - mdl.section(x0))))

    if sim.status == "apex" and closure(sim) > APEX_RETURN:  # the 5 ms steps too coarse for this gait's stances
        sim = simulate(x0, gait.w[1:3], gait.kt, gait.params, gait.model, t_max=3.0 * gait.strides, h=1.25e-3,
                       asymmetric=gait.asymmetric, strides=gait.strides)
    gait.simulation = sim
    checks = {"same_phase_sequence": sim.status == "apex" and same_events(sim.segments, sim.durations,
                                                                         gait.segments, gait.durations),
              "period_match": abs(sim.t[-1] - T) if sim.status == "apex" else math.inf,
              "apex_return": closure(sim)}
    clearance = []
    hips = _along(mdl.guard, sim.X, p, gait.w[1:3], out=2)  # every sample's hips in one call
    both = (sim.stance[1:] == 1) & (sim.stance[:-1] == 1)  # stance legs never longer than l inside a stance
    lengths = [math.hypot(hips[k + 1, 2 * leg] - sim.X[k + 1, nx + leg], hips[k + 1, 2 * leg + 1]) - legs[leg]
               for k, leg in zip(*np.nonzero(both))]  # sample k + 1, whose leg was in stance at k too
    for t_e, name in sim.events:  # swing foot clearance right after each liftoff
        if name.endswith("liftoff"):
            leg = 0 if name.startswith("hind") else 1
            hips = np.array(mdl.guard(sim.X[int(np.searchsorted(sim.t, t_e))], p, gait.w[1:3])[2]).ravel()
            clearance.append(float(hips[2 * leg + 1] - legs[leg] * math.cos(gait.w[1 + leg])))
    checks["max_stance_overextension"] = max(lengths) if lengths else None
    checks["swing_clearance_after_liftoff"] = clearance
    checks["energy_drift"] = _energy_drift(mdl, sim, p)
    if nq == 4:  # body-joint oscillations per cycle: its extrema (the apex is one, by (31b)), halved
        rate = (sim.X[:, 7] - sim.X[:, 6])[1:-1]
        checks["joint_oscillations"] = (int(np.count_nonzero(np.sign(rate[1:]) * np.sign(rate[:-1]) < 0)) + 1) // 2
    gait.checks = checks
    gait.violations = [name for name, bad in (
        ("event_sequence_not_reproduced", not checks["same_phase_sequence"]),
        ("period_not_reproduced", not checks["period_match"] < PERIOD_TOLERANCE),
        ("stance_leg_longer_than_l", (checks["max_stance_overextension"] or 0) > OVEREXTENSION_TOLERANCE)) if bad]
    # the paper's swing leg takes its touchdown angle at liftoff: flagged where that puts the foot in the ground
    gait.flags = ["swing_foot_below_ground_after_liftoff"] if any(c < -1e-9 for c in clearance) else []
    if gait.violations:
        _set_status(gait, "converged, but the event-located simulation rejects it: " + ", ".join(gait.violations))
    elif gait.flags:
        _set_status(gait, f"converged and confirmed; flagged: a swing foot is {-min(clearance) * 100:.2g} cm below "
                          "the ground right after its liftoff (the swing leg takes its touchdown angle at once)")
    else:
        _set_status(gait, "converged and confirmed by the event-located simulation")
    gait.jump_height = float(x0[1] - lowest_com(mdl, sim, p))
    gait.apex = dict(zip(APEX_KEYS[gait.model], map(float, mdl.section(x0))))
    stance_time = np.zeros(2)
    for ph, d in zip(sim.phases, sim.durations):
        stance_time += np.array(ph, float) * d
    gait.duty_factors = [float(s / T) for s in stance_time]
    gait.peaks = peaks(gait)
    gait.peak_grf = [peak for peak, _, _ in gait.peaks]
    gait.vertical_peaks = vertical_peaks(gait)
    gait.peak_grf_vertical = [peak for peak, _, _ in gait.vertical_peaks]
    I = sim.X[-1, nx + 2:]
    gait.impulse = {"hind_vertical": float(I[1]), "fore_vertical": float(I[3]), "hind_horizontal": float(I[0]),
                    "fore_horizontal": float(I[2]), "total_vertical": float(I[1] + I[3]),
                    "total_magnitude": float(I[4] + I[5]),
                    "definition": "integrals over one cycle of each leg's GRF; total_vertical = (m1 + m2) g T by "
                                  "momentum balance"}
    gait.energy_b = float(mdl.energy(sim.X[0], p, sim.stance[0]))
    fl = apex_floquet(mdl, poincare, x0, gait.w, p, len(gait.segments))
    gait.floquet, gait.floquet_nontrivial, gait.stability = fl.multipliers, fl.nontrivial, fl.stability


def apex_floquet(mdl, poincare, x0, w, p, n_segments):
    """Floquet multipliers of the apex-to-apex map at the apex state x0 (angles fixed, event times implicit);
    energy conservation gives the trivial 1."""
    S_s, S_t, C_s, C_t = buffered(poincare)(x0, w[1:3], w[3:3 + n_segments], p)  # along the section only
    DP = return_map_jacobian(S_s, S_t, C_s, C_t)
    return floquet(DP, section_zero=False, family_one=True)


def _set_status(gait, message):
    gait.status = status_of(gait.converged, gait.violations)
    gait.admissible = not gait.violations
    gait.message = message


def _along(fn, X, p, third, out=0):
    """fn(X_i, p, third_i) for every sample row X_i in one mapped call; rows of output `out`."""
    n = X.shape[0]
    third = np.asarray(third, float)
    thirds = third.T if third.ndim == 2 else np.tile(third[:, None], (1, n))
    res = fn.map(n)(X.T, np.tile(np.asarray(p)[:, None], (1, n)), thirds)
    return np.array(res[out] if isinstance(res, (list, tuple)) else res).T


def _energy_drift(mdl, sim, p):
    E = _along(mdl.energy, sim.X, p, sim.stance).ravel()
    return float(np.max(np.abs(E - E[0])) / abs(E[0]))


def _bracket(sim, i):
    """(lo, hi) offsets from sample i to its neighbours in the same phase (0 where there is none)."""
    same = [j for j in (i - 1, i + 1) if 0 <= j < len(sim.t) and np.array_equal(sim.stance[j], sim.stance[i])
            and sim.t[j] != sim.t[i]]
    lo = min([sim.t[j] - sim.t[i] for j in same if sim.t[j] < sim.t[i]], default=0.0)
    hi = max([sim.t[j] - sim.t[i] for j in same if sim.t[j] > sim.t[i]], default=0.0)
    return lo, hi


def _from_sample(mdl, sim, i, p, s):
    """The state s seconds after (or before) sample i, by one order-12 step in its phase."""
    return buffered(mdl.numeric_step)(sim.X[i], s, p, sim.stance[i])[0] if s else sim.X[i]


def lowest_com(mdl, sim, p) -> float:
    """min y_c over the cycle: the root of ydot_c next to the lowest sample."""
    i = int(np.argmin(sim.X[:, 1]))
    lo, hi = _bracket(sim, i)
    s = stationary_point(lambda s: float(_from_sample(mdl, sim, i, p, s)[mdl.nq + 1]), lo, hi)
    return float(sim.X[i, 1]) if s is None else min(float(_from_sample(mdl, sim, i, p, s)[1]), float(sim.X[i, 1]))


def peaks(gait):
    """Peak |GRF| of each leg, as the root of d|F|/dt = F . Fdot / |F| next to the simulation's largest
    sample (same phase). Returns [(peak, segment k, fraction of segment k)] for hind and fore: where
    `gait_sensitivities` differentiates."""
    grf = gait.simulation.grf
    return [_located(gait, leg, *_located_maximum(
        gait, np.hypot(grf[:, 2 * leg], grf[:, 2 * leg + 1]), lambda F, x=2 * leg, y=2 * leg + 1: math.hypot(F[x], F[y]),
        lambda F, Fd, x=2 * leg, y=2 * leg + 1: F[x] * Fd[x] + F[y] * Fd[y])) for leg in range(2)]


def vertical_peaks(gait) -> list:
    """Peak vertical GRF F_iy of each leg (hind, fore), as the root of dF_iy/dt next to the simulation's largest
    sample (same phase): the located maximum that much of the literature reports beside the magnitude's.
    [(peak, segment k, fraction of segment k)], as `peaks`."""
    return [_located(gait, leg, *_located_maximum(gait, gait.simulation.grf[:, 2 * leg + 1],
                                                  lambda F, y=2 * leg + 1: F[y], lambda F, Fd, y=2 * leg + 1: Fd[y]))
            for leg in range(2)]


def _located(gait, leg, peak, i, s):
    """(peak, segment k, fraction of segment k) of a maximum at the simulation's sample i and offset s: the
    phase of the cycle (from the apex) it lies in, the next one where the leg is down if it is at an end."""
    starts = np.cumsum([0.0] + list(gait.durations))
    t = gait.simulation.t[i] + s
    k = int(np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(gait.segments) - 1))
    while gait.segments[k].mode[leg] != 1 and k + 1 < len(gait.segments):  # a peak at a phase's end
        k += 1
    return peak, k, float(np.clip((t - starts[k]) / gait.w[3 + k], 0, 1))


def _located_maximum(gait, samples, value, rate):
    """(maximum, sample i, offset s from it) of a GRF function over the cycle: value(F) at the root of its
    rate(F, Fdot) (a positive multiple of its time derivative) next to the largest of its samples, in that
    sample's phase; the sample itself where the rate does not change sign there (s = 0)."""
    mdl, sim, p = gait.dynamics, gait.simulation, gait.p
    i = int(np.argmax(samples))
    lo, hi = _bracket(sim, i)
    s = stationary_point(lambda s: float(rate(*buffered(mdl.grf_rate)(_from_sample(mdl, sim, i, p, s), p,
                                                                        sim.stance[i]))), lo, hi)
    if s is None:
        return float(samples[i]), i, 0.0
    F = buffered(mdl.grf)(_from_sample(mdl, sim, i, p, s), p, sim.stance[i])[0]
    return max(float(samples[i]), float(value(F))), i, s
