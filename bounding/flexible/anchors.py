"""Anchors: which member of a flexible body family an orbit is (phi read as in (9b), the flight energy,
the apex height or the period), each as a residual, with its valid range and a starting guess from
the approximate solution (17)."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

import generated.flexible_body as F
from bounding.flexible import approx as AP
from bounding.parameters import INDEX, Parameters, require_finite, require_phi

ANCHORS = ("phi", "energy", "apex_height", "period")


def anchor_expr(kind, z, p, c):
    q0, tau = z[:4], z[4]
    J, g = p[INDEX["J"]], p[INDEX["g"]]
    if kind == "phi":  # theta(0) = A cos(phi), thetadot(0) = -A omega sin(phi)   (9b)
        omega = ca.sqrt(2 * p[INDEX["k_t"]] / J)
        return q0[3] * ca.cos(c) / omega + q0[1] * ca.sin(c)
    if kind == "energy":
        return (F.energy(q0, p) - c) / c
    if kind == "apex_height":  # y is ballistic in flight (1a)
        return q0[0] + q0[2] ** 2 / (2 * g) - c
    return tau - c


def phase_of(q0, kt: float, params: Parameters) -> float:
    """phi read from a post-impact state as in (9b): theta(0) = A cos(phi), thetadot(0) = -A omega sin(phi), A < 0."""
    omega = math.sqrt(2 * kt / params.J)
    return math.atan2(q0[3] / omega, -q0[1])


def initial_guess(kt, n, anchor, value, params, phi_guess=None):
    """[q0, T] from the approximate solution (17) of the same family member."""
    if anchor == "phi":
        phi = value
    elif anchor == "period":
        phi = n * math.pi - math.sqrt(2 * kt / params.J) * value / 2  # (17c)
        if not 0 < phi < math.pi:
            raise ValueError(f"period must be in ({2 * (n - 1) * math.pi / math.sqrt(2 * kt / params.J):.6g}, "
                             f"{2 * n * math.pi / math.sqrt(2 * kt / params.J):.6g}) s at k_t = {kt}, n = {n}, "
                             f"got {value!r}")
    else:
        key = "E" if anchor == "energy" else "h"
        phis = AP.phis_at(key, value, kt, n, params)
        if not phis:
            raise ValueError(f"no periodic solution with {anchor} = {value!r} at k_t = {kt}, n = {n}: "
                             "the approximate solution (17) never reaches it on 0 < phi < pi")
        phi = phis[0] if phi_guess is None else min(phis, key=lambda x: abs(x - phi_guess))
    a = AP.approx(kt, n, phi, params)
    return np.concatenate([a.q0, [a.period]])


def period_range(kt: float, n: int, params: Parameters) -> tuple:
    """The periods (17c) gives the n-th family at k_t, phi over (0, pi): (2 (n - 1) pi, 2 n pi) / omega."""
    omega = math.sqrt(2 * kt / params.J)
    return 2 * (n - 1) * math.pi / omega, 2 * n * math.pi / omega


def apex_range(kt: float, n: int, params: Parameters) -> tuple:
    """The apex heights the approximate solution (17) reaches at (k_t, n), phi over [PHI_MARGIN, pi -
    PHI_MARGIN]: (l, its greatest)."""
    phis = np.linspace(AP.EPS, math.pi - AP.EPS, 4001)
    return params.l, float(np.max(AP._phi_fn("h", kt, n, params)(phis)))


def validate_anchor(anchor, value, params, kt, n=1):
    """The anchor's value within its domain at (k_t, n) (for a family: the grid's least k_t, where the energy
    floor is lowest), or a ValueError naming it and its range there."""
    if anchor not in ANCHORS:
        raise ValueError(f"anchor must be one of {ANCHORS}, got {anchor!r}")
    if anchor == "phi":
        return require_phi(require_finite(anchor, value, "(0, pi)"))
    if anchor == "energy":
        return AP.require_energy(value, params, kt)
    low, high = (apex_range if anchor == "apex_height" else period_range)(kt, n, params)
    unit = "m" if anchor == "apex_height" else "s"
    what = (f"({low:.6g}, {high:.6g}) {unit} at k_t = {kt:g}, n = {n}, "
            + ("from l to the highest apex the approximate solution (17) reaches" if anchor == "apex_height"
               else "the periods (17c) gives"))
    v = require_finite(anchor, value, what)
    if not low < v < high:
        raise ValueError(f"{anchor} must be in {what}, got {value!r}")
    return v
