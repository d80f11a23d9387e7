"""Closed-form analysis of the flexible body model (Sec. III, IV-A, IV-B), from generated/.

The approximate periodic solution (17) of the linearized model for (k_t, n, phi), with its energy
(18), apex height (19), impulse (20) and Gamma (24); the thresholds phi_E (22) and phi_Gamma (25)
found by root-finding on the derived conditions; and the inverse problem behind Fig. 4: every phi
with a given energy.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import generated.flexible_body as F
import generated.rigid_body as R
from bounding.numerics.buffered import Buffered, buffered
from bounding.parameters import (PHI_MARGIN, PAPER, Parameters, require_finite, require_n, require_parameter,
                                 require_phi, require_positive)
from bounding.numerics.locate import bracketed_root, stationary_point


@dataclass(frozen=True)
class ApproxSolution:
    """The approximate periodic solution (17) and its derived quantities."""

    kt: float
    n: int
    phi: float
    params: Parameters
    omega: float  # sqrt(2 k_t / J)
    a: float  # (14)
    b: float  # (16)
    A: float  # (15); negative on 0 < phi < pi
    period: float  # T (17c)
    q0: np.ndarray  # post-impact state [y, theta, ydot, thetadot] at t = 0
    energy: float  # E (18)
    apex_height: float  # h (19)
    impulse: float  # Delta p (20), whole body
    gamma: float  # Gamma (24): > 0 where the rigid body's impulse is the larger

    def sample(self, t) -> np.ndarray:
        """States of (17) at the times t (0 <= t <= T), shape (len(t), 4)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        fn = F.approx_state.map(t.size)
        p = self.params.vector(self.kt)
        out = fn(t[None, :], self.n, self.phi, p)
        return np.array(out).T

    def as_dict(self) -> dict:
        return {
            "kt": self.kt, "n": self.n, "phi": self.phi, "omega": self.omega, "period": self.period,
            "energy": self.energy, "apex_height": self.apex_height, "impulse": self.impulse,
            "gamma": self.gamma, "a": self.a, "b": self.b, "A": self.A, "q0": self.q0.tolist(),
        }


def approx(kt: float, n: int, phi: float, params: Parameters = PAPER) -> ApproxSolution:
    """The approximate periodic solution (17) for (k_t, n, phi)."""
    kt, n, phi = require_parameter("k_t", kt), require_n(n), require_phi(phi)
    f = dict(zip(F.approx.name_out(), _APPROX(n, phi, params.vector(kt))))
    return ApproxSolution(kt, n, phi, params, f["omega"], f["a"], f["b"], f["A"], f["T"], f["q0"], f["E"],
                          f["h"], f["impulse"], f["Gamma"])


def _roots_on_grid(fun, lo, hi, points=801, tol=1e-14):
    """Every root of a smooth scalar function on (lo, hi): sign changes on a grid, then Illinois (bounding.numerics.locate).

    fun takes an array of abscissae and returns the values there (one vectorized call for the grid).
    """
    xs = np.linspace(lo, hi, points)
    vs = fun(xs)
    scalar = lambda x: float(fun(np.array([x]))[0])  # noqa: E731
    return [bracketed_root(scalar, xs[i], xs[i + 1], vs[i], vs[i + 1], xtol=tol)
            for i in np.nonzero(np.sign(vs[:-1]) * np.sign(vs[1:]) < 0)[0]]


_APPROX = Buffered(F.approx)
_MAPPED = {}


def _phi_fn(key, kt, n, params):
    """phi -> the approximate solution's `key`, vectorized over an array of phi."""
    p = params.vector(kt)

    def f(phis):
        size = phis.size
        if size not in _MAPPED:  # over phi; n and p the same for all
            _MAPPED[size] = Buffered(F.approx.map(f"approx_{size}", "serial", size, [0, 2], []))
        return np.ravel(_MAPPED[size](n, phis, p)[F.approx.index_out(key)])

    return f


EPS = PHI_MARGIN  # distance kept from the ends of (0, pi), where (17) is singular


def thresholds(params: Parameters = PAPER) -> dict:
    """phi_E (22, n = 1: where dE/dk_t changes sign) and phi_Gamma (25: Gamma(1, phi) = 0)."""
    phi_E = _roots_on_grid(_phi_fn("phi_E_condition", 1.0, 1, params), EPS, math.pi - EPS)
    phi_G = _roots_on_grid(_phi_fn("Gamma_sign", 1.0, 1, params), EPS, math.pi - EPS)
    if len(phi_E) != 1 or len(phi_G) != 1:
        raise ValueError(f"these parameters give {len(phi_E)} phi_E and {len(phi_G)} phi_Gamma on (0, pi), not one "
                         f"each (the closed forms (22) and (25) break down far outside the paper's range)")
    return {"phi_E": phi_E[0], "phi_Gamma": phi_G[0]}


def phis_at(key: str, value: float, kt: float, n: int, params: Parameters = PAPER) -> list[float]:
    """Every phi in (0, pi) at which the approximate solution's `key` ("E", "h") equals value."""
    f = _phi_fn(key, require_parameter("k_t", kt), require_n(n), params)
    return _roots_on_grid(lambda phi: f(phi) - value, EPS, math.pi - EPS)


def energy_floor(kt: float, params: Parameters = PAPER) -> float:
    """The least energy of any state with both feet at or above the ground: the minimum over theta of the
    derived standing energy (the model at rest on its feet; convex in theta on [0, pi/2]). No orbit exists
    at or below it. It lies below 2 m g l, the rigid body's floor, by about (m g L)^2 / (2 k_t)."""
    p = params.vector(kt)
    standing = buffered(F.standing_energy)
    theta = stationary_point(lambda th: standing(th, p)[1], 0.0, math.pi / 2)
    return standing(theta, p)[0]


def require_energy(E: float, params: Parameters = PAPER, kt: float | None = None) -> float:
    """E must exceed the energy floor at k_t (energy_floor), or 2 m g l for the rigid body (kt None); the
    refusal states that floor, at 0 and below too."""
    if kt is None:
        floor, what = params.ground_energy, "2 m g l"
    else:
        floor, what = energy_floor(kt, params), f"E_floor(k_t = {kt:g})"
    E = require_finite("energy", E, f"({what}, inf) = ({floor:.6g}, inf) J")
    if E <= floor:
        raise ValueError(f"energy must be in ({what}, inf) = ({floor:.6g}, inf) J, the model at rest on its feet, "
                         f"got {E!r}")
    return E


def at_energy(E: float, kt: float, n: int, params: Parameters = PAPER) -> list[ApproxSolution]:
    """Fig. 4's inverse problem: every approximate solution with energy E at (k_t, n), by phi."""
    E = require_energy(E, params, kt)
    return [approx(kt, n, phi, params) for phi in phis_at("E", E, kt, n, params)]


def rigid_impulse(E: float, params: Parameters = PAPER) -> float:
    """Delta p_r = 4 m ydot_r(0) of the rigid body model's periodic hop at energy E (Sec. IV-B)."""
    E = require_energy(E, params)
    return float(R.periodic(E=E, p=params.vector(1.0))["impulse"])
