"""A design problem of bounding.studies.optimize: the gait at each trial design x (solved, warm-started from the
nearest gait met so far), its objective's pieces and their gradients in y = log x by the implicit function
theorem (bounding.gait.sensitivity), and the check of those gradients against central differences.

The variables: k_t, k_leg and E0 in the paper's (symmetric) model; the fore/hind values (m2, k_leg1, ..., the hip
offsets D1, D2) in the asymmetric model, whose p holds them: each a direction of p, the gait at a trial design
continued to it along the homotopy in p from the nearest gait (bounding.gait.asymmetry), the paper's gaits
lifted there first.
"""
from __future__ import annotations

import math

import numpy as np

from bounding.gait import gait_sensitivities, solve_gait
from bounding.gait.asymmetry import lift
from bounding.gait.branch import crossing_rates
from bounding.gait.segments import durations
from bounding.gait.sensitivity import floquet_sensitivities
from bounding.gait.shooting import shoot
from bounding.parameters import GAIT_INDEX, SIDES, Parameters

OBJECTIVES = ("peak_grf", "peak_grf_vertical", "impulse", "max_floquet")
PEAKS = ("peak_grf", "peak_grf_vertical")  # the objectives that are the larger of the two legs' peaks
EPIGRAPHS = PEAKS + ("max_floquet",)  # the objectives that are the largest of several smooth pieces
FLOQUET_PIECES = 2  # the largest moduli max_floquet is the epigraph of: where the two largest meet, it has a kink
VARIABLES = {"kt": "k_t", "k_leg": "k_leg", "E0": "E0"}  # flag name -> gait_sensitivities' name
FORE_HIND = SIDES + ("D1", "D2")  # the fore/hind asymmetric model's own values (m2, k_leg1, ..., the hip offsets):
# design variables solved in that model, each a direction of its p (gait_sensitivities' `directions`)
WARM_STEP = 0.02  # log x: the largest step of the warm starts along the branch (2 % in k_t)
WARM_GIVE_UP = (6, 1e-5)  # a warm step's shooting still above 1e-5 after 6 iterations stops (newton's give_up): of
# 129 warm steps of three k_leg-free searches those that converged took 0-1 iterations, those that did not 31-39


def inside_ends(gait) -> bool:
    """Converged unknowns (shoot's, not confirmed) inside the branch's ends: every phase of positive duration and
    every touchdown and liftoff crossing its guard (the rates the branch's tests watch, bounding.gait.branch)."""
    return gait.converged and bool(np.all(durations(gait.w, gait.segments) > 0) and np.all(crossing_rates(gait) > 0))


class OffBranch(Exception):
    """A trial design at which the gait of the branch was not found (y: that design, log x; trial: the design
    asked for, whose warm start failed at y on its way there)."""

    def __init__(self, message, y=None, trial=None):
        super().__init__(message)
        self.y, self.trial = y, trial


class DesignProblem:
    """The gait, its objective pieces and their gradients at designs y = log x, each solve warm-started from
    the nearest gait met so far."""

    def __init__(self, E0, xdot, thetadot, vary, objective, params, model, known, max_floquet=None):
        self.E0, self.xdot, self.thetadot, self.vary = E0, xdot, thetadot, vary
        self.objective, self.params, self.model = objective, params, model
        self.max_floquet = max_floquet  # the constraint's bound X, or None
        self.known = list(known)  # (y, gait)
        self.evaluations = 0
        self._last = None
        self._pieces, self._values = {}, {}

    def design(self, y) -> dict:
        return {name: float(math.exp(v)) for name, v in zip(self.vary, y)}

    @property
    def sides(self) -> tuple:
        """The fore/hind variables among vary: the gaits are then the asymmetric model's."""
        return tuple(v for v in self.vary if v in FORE_HIND)

    def params_at(self, x) -> Parameters:
        return self.params.replace(k_leg=x.get("k_leg", self.params.k_leg), **{v: x[v] for v in self.sides})

    def directions(self, gait) -> dict:
        """{name: its unit vector in the asymmetric gait's p} of the fore/hind variables."""
        return {v: np.eye(gait.dynamics.np)[GAIT_INDEX[v]] for v in self.sides}

    def gait(self, y, cold=True):
        """The confirmed gait of the branch at y (OffBranch where there is none); cold=False: from the warm
        starts only, without the cold solve that a failed last step otherwise falls back on (a bisection next to
        a branch's end, whose trials past it would each cost a cold solve and a continuation in k_t)."""
        y = np.array(y, float)  # a copy: SLSQP changes its iterate in place, and the last design is kept
        if self._last is not None and np.array_equal(self._last[0], y):
            return self._last[1]
        y0, gait = min(self.known, key=lambda k: float(np.linalg.norm(k[0] - y)))
        # along the branch from the nearest gait met, in steps of at most WARM_STEP in log x: a solve from far
        # can land on the other sheet next to a fold (the branch's end), which is no gait of the branch
        # (the fore/hind variables: one homotopy in p from the nearest gait, which traces the branch itself)
        steps = 1 if self.sides else max(1, math.ceil(float(np.linalg.norm(y - y0)) / WARM_STEP))
        for s in range(1, steps + 1):
            x = self.design(y0 + (y - y0) * s / steps)
            params = self.params_at(x)
            guess = gait
            kt, E0 = x.get("kt", guess.kt), x.get("E0", self.E0)
            if s < steps and not self.sides:  # a step on the way: the shooting alone, kept inside the branch's ends
                step = shoot(kt, E0, self.xdot, self.thetadot, params=params, model=self.model, guess=guess,
                             give_up=WARM_GIVE_UP, confirm=False)
                self.evaluations += 1
                if inside_ends(step):
                    gait = step
                    continue
            gait = solve_gait(kt, E0, self.xdot, self.thetadot, params=params, model=self.model, guess=guess,
                              raise_on_failure=False, give_up=WARM_GIVE_UP)
            self.evaluations += 1
            if (not gait.success or not gait.peaks) and s == steps and cold:  # next to a branch's end a warm start can
                # converge to unknowns the simulation rejects: the gait continued from the cold start instead
                gait = solve_gait(kt, E0, self.xdot, self.thetadot, params=params, model=self.model,
                                  raise_on_failure=False)
                self.evaluations += 1
                if self.sides and gait.found and not gait.asymmetric:  # equal fore and hind values: the paper's
                    gait = lift(gait)  # gait, solved again in the asymmetric model, whose p has the variables
            if not gait.success or not gait.peaks:
                raise OffBranch(f"no confirmed gait of the branch at {x}: {gait.message}", y0 + (y - y0) * s / steps, y)
        self.known.append((y, gait))
        self._last = (y, gait)
        return gait

    def pieces(self, y):
        """(values, gradients in y): the two legs' peaks (peak_grf, peak_grf_vertical), the total vertical
        impulse, or the nontrivial Floquet multipliers' moduli (max_floquet)."""
        return self._cached(y)[0]

    def values(self, y):
        """(the pieces' values, the Floquet pieces' moduli or None) at y, without their gradients (a line
        search's trial, a central difference's side): the same numbers as pieces' and floquet_pieces'."""
        key = np.asarray(y, float).tobytes()
        if key in self._pieces:
            both = self._pieces[key]
            return both[0][0], None if both[1] is None else both[1][0]
        if key not in self._values:
            gait = self.gait(y)
            wanted = self.objective == "max_floquet" or self.max_floquet is not None
            floquet = self._kept(gait, floquet_sensitivities(gait, ())[0]) if wanted else None
            self._values[key] = (floquet if self.objective == "max_floquet" else self._measured(gait, None)[0],
                                 floquet)
        return self._values[key]

    def floquet_pieces(self, y):
        """(|lambda_i|, their gradients in y): the FLOQUET_PIECES largest of the nontrivial multipliers' moduli
        (one of each conjugate pair), the largest first."""
        return self._cached(y)[1]

    def _cached(self, y):
        key = np.asarray(y, float).tobytes()
        if key not in self._pieces:
            gait = self.gait(y)
            x = self.design(y)
            scale = np.array([x[name] for name in self.vary])  # d/dlog x = x d/dx
            wanted = self.objective == "max_floquet" or self.max_floquet is not None
            floquet = self._floquet(gait, scale) if wanted else None
            self._pieces[key] = (floquet if self.objective == "max_floquet" else self._measured(gait, scale), floquet)
        return self._pieces[key]

    def _floquet(self, gait, scale):
        moduli, d = floquet_sensitivities(gait, tuple(VARIABLES.get(v, v) for v in self.vary),
                                          self.directions(gait))
        keep = self._kept(gait, moduli, indices=True)
        return moduli[keep], np.array([[d[VARIABLES.get(v, v)][i] for v in self.vary] for i in keep]) * scale

    @staticmethod
    def _kept(gait, moduli, indices=False):
        """The FLOQUET_PIECES largest moduli (one of each conjugate pair), the largest first: a fixed number, so
        that the pieces keep their places from design to design (a complex pair that turns into two reals adds
        one); their indices with indices=True."""
        keep = [i for i, lam in enumerate(gait.floquet_nontrivial) if lam.imag >= 0]
        keep = sorted(keep, key=lambda i: -moduli[i])[:FLOQUET_PIECES]
        return keep if indices else moduli[keep]

    def _measured(self, gait, scale):
        """(values, gradients in y; None where scale is None) of the peaks' or the impulse's pieces."""
        values = np.array(getattr(gait, self.objective) if self.objective in PEAKS else
                          [gait.impulse["total_vertical"]], float)
        if scale is None:
            return values, None
        sens = gait_sensitivities(gait, self.directions(gait))
        names = [VARIABLES.get(v, v) for v in self.vary]
        if self.objective in PEAKS:
            grads = np.array([[sens[f"{self.objective}_{leg}"][n] for n in names] for leg in ("hind", "fore")])
        else:
            grads = np.array([[sens["impulse_hind_vertical"][n] + sens["impulse_fore_vertical"][n] for n in names]])
        return values, grads * scale


def gradient_check(problem: DesignProblem, y, h=1e-4, extrapolated=False) -> float:
    """The largest relative difference between the IFT gradients and central differences at y (each side a
    converged gait), of the objective's pieces and, with a max_floquet constraint, of the Floquet pieces too;
    extrapolated: Richardson's (4 D(h/2) - D(h)) / 3 of the central differences D, whose error is O(h^4) (where
    the objective's curvature makes D(h)'s O(h^2) the larger, and a smaller h the noise of the solves)."""
    exact = [problem.pieces(y)[1]] + ([problem.floquet_pieces(y)[1]] if problem.max_floquet is not None else [])
    worst = 0.0

    def central(j, step):
        e = np.eye(len(y))[j] * step
        up, down = problem.values(y + e), problem.values(y - e)
        return [(up[k] - down[k]) / (2 * step) for k in range(len(exact))]

    for j in range(len(y)):
        coarse, fine = central(j, h), central(j, h / 2) if extrapolated else None
        for k, grads in enumerate(exact):
            fd = (4 * fine[k] - coarse[k]) / 3 if extrapolated else coarse[k]
            worst = max(worst, float(np.max(np.abs(fd - grads[:, j]) / np.maximum(np.abs(fd), 1e-9))))
        problem.pieces(y)  # back at y: the cache holds its gait
    return worst
