"""Every periodic gait found at one (k_t, E0, xdot_c(0), thetadot1(0)), and gaits from a user's own start.

`solve_gaits` is a documented multi-start search: the paper's branch member (`solve_gait`), then a grid of
starts (theta1(0), gamma1, gamma2) over the admissible box, each run by the event-located simulation to
its next apex (which gives its phase sequence); the starts that return closest to where they began, a few
per phase sequence, are shot (bounding.gait.shooting) and every confirmed gait is kept once (same events,
period within 1e-7 s, angles within 1e-6 rad), sorted by period. `refine_guess` solves from a user's own
(theta1(0), gamma1, gamma2) or full apex state and says how far the solution moved from it.
"""
from __future__ import annotations

import math

import numpy as np

from bounding.gait.model import STATE_KEYS
from bounding.gait.model import model as model_of
from bounding.gait.model import validate
from bounding.gait.result import Gait
from bounding.gait.segments import STEPS, full_shooting
from bounding.gait.shooting import shoot
from bounding.gait.simulate import simulate
from bounding.gait.solve import solve_gait
from bounding.numerics.hybrid import event_groups
from bounding.numerics.pool import parallel_map
from bounding.parameters import PAPER, Parameters
from bounding.numerics.progress import progress as _progress

ANGLES = 1.0  # rad: the touchdown angles' box of the multi-start grid, [-ANGLES, ANGLES]^2
PITCHES = 0.5  # rad: the apex pitch theta1(0)'s range of the grid (flexible body; the rigid body's is 0)
PER_SEQUENCE = 3  # starts shot per phase sequence, those returning closest to themselves first
MAX_SHOTS = 24  # starts shot at the most
SHOT_ITERATIONS = 12  # Levenberg-Marquardt iterations of a shot: a start that needs more is left (a converging
# one takes 4-9; a start far from any gait took 60 at 22 ms a Jacobian)
SHOT_GIVE_UP = (5, 0.5)  # a shot whose max |G| is still above 0.5 after 5 iterations is left: of 64 shots at
# k_t = 100, 250, 400 and E0 = 300, 400 J in the three cases, the 12 that converged were at most 0.082 there


class GaitList(list):
    """The gaits found at one point, sorted by period; `search` says how they were sought."""

    def __init__(self, gaits=(), search=None):
        super().__init__(gaits)
        self.search = search or {}

    def to_dataframe(self):
        """One row per gait (its JSON's scalar fields), by period, units in df.attrs["units"]."""
        from bounding.units import to_dataframe

        return to_dataframe([g.as_dict() for g in self])


def _same(a: Gait, b: Gait) -> bool:
    return (event_groups(a.segments, a.durations) == event_groups(b.segments, b.durations)
            and abs(a.period - b.period) <= 1e-7 and bool(np.allclose(a.w[:3], b.w[:3], atol=1e-6)))


def _grid(model: str, grid: int):
    thetas = [0.0] if model == "rigid" else list(np.linspace(-PITCHES, PITCHES, 3))
    angles = np.linspace(-ANGLES, ANGLES, grid)
    return [(th, g1, g2) for th in thetas for g1 in angles for g2 in angles]


def _candidate(task):
    """(apex mismatch, (theta1, gamma1, gamma2), events, segments) of one grid start whose simulation returns
    to an apex after a stance of both legs, else None."""
    (theta1, g1, g2), kt, E0, xdot, thetadot, params, model = task
    mdl = model_of(model)
    x0 = np.array(mdl.apex(theta1, E0, xdot, thetadot, mdl.vector(params, kt))).ravel()
    try:
        sim = simulate(x0, [g1, g2], kt, params, model, t_max=1.5, h=5e-3)
    except ValueError:  # a swing foot starts below the ground
        return None
    touched = [e for seg in sim.segments for e in seg.guards if e < 2]
    if sim.status != "apex" or sorted(touched) != [0, 1]:  # one stride: each leg's stance once
        return None
    miss = float(np.max(np.abs(mdl.section(sim.X[-1][:mdl.nx]) - mdl.section(x0))))
    return (miss, (float(theta1), float(g1), float(g2)), str(event_groups(sim.segments, sim.durations)),
            tuple(sim.segments))


def _candidates(kt, E0, xdot, thetadot, params, model, grid, bar=None, workers=1):
    """The _candidate of every grid start that returns to an apex, the closest returns first."""
    tasks = [(start, kt, E0, xdot, thetadot, params, model) for start in _grid(model, grid)]
    return sorted((c for c in parallel_map(_candidate, tasks, workers=workers, bar=bar) if c is not None),
                  key=lambda c: c[0])


def _shot(task) -> Gait:
    guess, kt, E0, xdot, thetadot, params, model = task
    return shoot(kt, E0, xdot, thetadot, params=params, model=model, guess=guess, max_iter=SHOT_ITERATIONS,
                 give_up=SHOT_GIVE_UP)


def chosen_starts(candidates, limit=MAX_SHOTS) -> list:
    """The (theta1, gamma1, gamma2) of the _candidates to shoot: the closest returns first, PER_SEQUENCE of
    each phase sequence, limit in all."""
    per, out = {}, []
    for _, guess, events, *_ in candidates:
        if per.get(events, 0) < PER_SEQUENCE and len(out) < limit:
            per[events] = per.get(events, 0) + 1
            out.append(guess)
    return out


def solve_gaits(kt, E0, xdot, thetadot, *, params: Parameters = PAPER, model="flexible", max_gaits=10, grid=None,
                progress=False, workers=None) -> GaitList:
    """Every periodic gait the multi-start search finds at (k_t, E0, xdot_c(0), thetadot1(0)) (module doc),
    each confirmed by the event-located simulation, at most max_gaits, sorted by period. The starts' simulations
    and shots run over `workers` processes (default: every core; 1: in this process)."""
    kt, E0, xdot, thetadot = validate(kt, E0, xdot, thetadot, params, model)
    if not params.symmetric:
        raise ValueError("the multi-start search (--all) takes the symmetric model's parameters")
    grid = grid or (11 if model == "rigid" else 5)
    found = []

    def keep(g):
        if g.success and not any(_same(g, f) for f in found):
            found.append(g)

    keep(solve_gait(kt, E0, xdot, thetadot, params=params, model=model, raise_on_failure=False))
    n_starts = len(_grid(model, grid))
    bar = _progress(n_starts, "multi-start search") if progress else None
    candidates = _candidates(kt, E0, xdot, thetadot, params, model, grid, bar, workers)
    if bar is not None:
        bar.close()
    starts = chosen_starts(candidates)
    for segments in {c[3] for c in candidates if c[1] in starts}:  # built once here, not in every worker
        full_shooting(model, segments, STEPS)
    for gait in parallel_map(_shot, [(s, kt, E0, xdot, thetadot, params, model) for s in starts], workers=workers):
        keep(gait)
    search = {"starts": n_starts, "returned_to_apex": len(candidates), "shot": len(starts), "found": len(found),
              "grid": {"theta1_0": [-PITCHES, PITCHES, 3] if model != "rigid" else [0.0, 0.0, 1],
                       "gamma": [-ANGLES, ANGLES, grid]},
              "method": "the paper's branch member, then a grid of (theta1(0), gamma1, gamma2) starts run by the "
                        "event-located simulation to their next apex; the closest returns, "
                        f"{PER_SEQUENCE} per phase sequence and {MAX_SHOTS} at the most, shot ({SHOT_ITERATIONS} "
                        f"iterations, left where max |G| > {SHOT_GIVE_UP[1]:g} after {SHOT_GIVE_UP[0]}) and confirmed; "
                        "duplicates (same events, period within 1e-7 s, angles within 1e-6 rad) kept once"}
    return GaitList(sorted(found, key=lambda g: g.period)[:max_gaits], search)


def apex_condition(state, params: Parameters, model: str, kt: float):
    """(E0, xdot_c(0), thetadot1(0), theta1(0)) of a full apex state in the order of STATE_KEYS[model]: on the
    apex section of Sec. IV-C (ydot_c = 0 and, for the flexible body, the posture (31): theta2 = -theta1,
    thetadot2 = thetadot1; the rigid body's theta = 0). ValueError, naming the entry, where it is not."""
    keys = STATE_KEYS[model]
    x = np.asarray(state, float)
    if x.shape != (len(keys),) or not np.all(np.isfinite(x)):
        raise ValueError(f"--apex-state takes {len(keys)} finite numbers ({','.join(keys)}) for --model {model}, "
                         f"got {len(np.atleast_1d(x))}")
    s = dict(zip(keys, x))
    tol = 1e-9
    if abs(s["ydot_c"]) > tol:
        raise ValueError(f"--apex-state: ydot_c must be 0 at the apex (Sec. IV-C), got {s['ydot_c']!r}")
    if model == "rigid":
        if abs(s["theta"]) > tol:
            raise ValueError(f"--apex-state: the rigid body's apex pitch theta is 0 under (31), got {s['theta']!r}")
        return 2 * params.m * params.g * s["y_c"], s["xdot_c"], s["thetadot"], 0.0
    if abs(s["theta1"] + s["theta2"]) > tol or abs(s["thetadot1"] - s["thetadot2"]) > tol:
        raise ValueError("--apex-state: the apex posture (31) needs theta2 = -theta1 and thetadot2 = thetadot1, got "
                         f"theta1 + theta2 = {s['theta1'] + s['theta2']:.3g}, thetadot2 - thetadot1 = "
                         f"{s['thetadot2'] - s['thetadot1']:.3g}")
    E0 = 2 * params.m * params.g * s["y_c"] + 2 * kt * s["theta1"] ** 2
    return E0, s["xdot_c"], s["thetadot1"], s["theta1"]


def refine_guess(kt, E0, xdot, thetadot, guess, *, params: Parameters = PAPER, model="flexible") -> Gait:
    """The gait from the user's own start guess = (theta1(0), gamma1, gamma2): its simulation gives the phase
    sequence, the shooting refines it (with fore/hind values: at their means, then continued to them); the
    message says how far the solution moved from the guess."""
    guess = tuple(float(v) for v in guess)
    if len(guess) != 3 or not all(math.isfinite(v) for v in guess):
        raise ValueError(f"--guess takes 3 finite numbers THETA1,GAMMA1,GAMMA2, got {guess!r}")
    for i, v in enumerate(guess[1:]):
        if not abs(v) < math.pi / 2:
            raise ValueError(f"--guess: the touchdown angle gamma{i + 1} must be in (-pi/2, pi/2), got {v!r}")
    gait = solve_gait(kt, E0, xdot, thetadot, params=params, model=model, guess=guess, raise_on_failure=False)
    if gait.found:
        moved = float(np.max(np.abs(np.asarray(gait.w[:3]) - guess)))
        gait.checks["guess_moved"] = moved
        gait.message += (f"; from the guess, the solution moved {moved:.3g} rad in (theta1(0), gamma1, gamma2)"
                         + (" (it converged to another gait than the one guessed)" if moved > 0.05 else ""))
    return gait
