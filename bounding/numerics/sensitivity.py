"""One implicit-function sensitivity and one Floquet routine, for every model.

Sensitivities: on a solution of G(z, theta) = 0 (consistent, full column rank in z),
dz/dtheta = -G_z^+ G_theta, and an output Y(z, theta) moves by dY/dtheta = Y_z dz/dtheta + Y_theta.

Floquet: a return map P(s) = S(s, t(s)) whose event times t solve guards C(s, t) = 0 has the Jacobian
DP = S_s - S_t C_t^+ C_s (implicit function theorem on the guards); its eigenvalues are the Floquet
multipliers. Multipliers that the geometry fixes (0 for the guard surface when P is taken on the full
state, 1 for the direction along a family) are named trivial and set apart.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

UNIT_TOLERANCE = 1e-6  # |lambda| within this of 1 counts as on the unit circle


def implicit_derivatives(G_z, G_theta, Y_z, Y_theta) -> np.ndarray:
    """dY/dtheta at fixed G = 0, by the implicit function theorem (least squares: exact when consistent)."""
    dz = -np.linalg.lstsq(np.asarray(G_z, float), np.asarray(G_theta, float), rcond=None)[0]
    return np.asarray(Y_z, float) @ dz + np.asarray(Y_theta, float)


def return_map_jacobian(S_s, S_t, C_s, C_t) -> np.ndarray:
    """DP = S_s - S_t C_t^+ C_s: the Jacobian of s -> S(s, t(s)) with C(s, t(s)) = 0; NaN throughout where a
    block is not finite (a trial state off the model's domain: LAPACK's least squares would complain on stderr)."""
    S_s, C_s = np.asarray(S_s, float), np.atleast_2d(np.asarray(C_s, float))
    S_t, C_t = np.atleast_2d(np.asarray(S_t, float)), np.atleast_2d(np.asarray(C_t, float))
    if S_t.shape[0] != np.shape(S_s)[0]:
        S_t = S_t.T
    if not all(np.all(np.isfinite(b)) for b in (S_s, S_t, C_s, C_t)):
        return np.full(S_s.shape, np.nan)
    return S_s - S_t @ np.linalg.lstsq(C_t, C_s, rcond=None)[0]


@dataclass
class Floquet:
    """Floquet multipliers with the trivial ones named, and the stability they imply."""

    multipliers: np.ndarray
    section: int | None = None  # index of the trivial 0 (guard surface), if P acts on the full state
    family: int | None = None  # index of the trivial 1 (the family direction), if there is a family
    nontrivial: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))

    @property
    def stability(self) -> str:
        mags = np.abs(self.nontrivial)
        if mags.size == 0:
            return "unknown"
        if np.all(mags < 1 - UNIT_TOLERANCE):
            return "asymptotically stable"
        if np.any(mags > 1 + UNIT_TOLERANCE):
            return "unstable"
        return "neutrally stable"

    @property
    def largest_modulus(self) -> float | None:
        return float(np.max(np.abs(self.nontrivial))) if self.nontrivial.size else None


def floquet(DP, *, section_zero: bool, family_one: bool) -> Floquet:
    """Eigenvalues of DP; with section_zero the one nearest 0 and with family_one the one nearest 1 set apart."""
    lam = np.linalg.eigvals(np.asarray(DP))
    rest = list(range(lam.size))
    section = family = None
    if section_zero:
        section = min(rest, key=lambda i: abs(lam[i]))
        rest.remove(section)
    if family_one:
        family = min(rest, key=lambda i: abs(lam[i] - 1))
        rest.remove(family)
    return Floquet(lam, section, family, lam[rest])


def crossing_tests(nontrivial) -> dict:
    """Test functions whose zeros are Floquet crossings along a family: det(DP - I) and det(DP + I) on the
    nontrivial multipliers (a real multiplier through +1 or -1; smooth, since conjugate pairs multiply to
    real numbers), and max |lambda| - 1 - UNIT_TOLERANCE (a multiplier leaving or entering the unit circle)."""
    lam = np.asarray(nontrivial, complex)
    if lam.size == 0:
        return {}
    return {"+1": float(np.prod(lam - 1).real), "-1": float(np.prod(lam + 1).real),
            "unit_circle": float(np.max(np.abs(lam)) - 1 - UNIT_TOLERANCE)}
