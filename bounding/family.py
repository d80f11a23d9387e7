"""Families of periodic orbits along k_t at a fixed anchor (Figs. 3 and 4), by continuation.

Nonlinear families are traced by pseudo-arclength continuation in X = [z, log k_t]: the tangent is
the null vector of [G_z, G_logkt], the corrector is Gauss-Newton on G = 0 plus the arclength
condition, so folds (the non-unique phi of n = 2 at fixed E) are followed, not jumped. The traced
curve is then cut at every requested k_t of the grid (each crossing corrected by Gauss-Newton at that
k_t), giving zero, one or several orbits per grid point, each tagged with its branch.

Sweeps of independent families run in a process pool over all cores, with a progress bar on a
terminal.
"""
from __future__ import annotations

import math
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from bounding import approx as AP
from bounding.orbit import (IMPACTS, MAX_LEVEL, TOLERANCE, _functions, _validate_anchor, initial_guess,
                            refine)
from bounding.parameters import PAPER, Parameters, require_kt_grid, require_n


@dataclass
class Family:
    """Orbits of one anchor (kind, value) and n, over a k_t grid; `curve` is the traced [z, k_t] path."""

    n: int
    anchor: str
    value: float
    impact: str
    kts: np.ndarray
    orbits: list = field(default_factory=list)  # Orbit objects, each with .branch set
    missing: list = field(default_factory=list)  # grid k_t with no orbit found
    curve: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))  # rows [z, log k_t, step level]


def _G_and_jac(impact, kind, n, X, params, value, level=0):
    """G and [G_z, dG/dlog k_t] at X = [z, log k_t]."""
    kt = math.exp(X[5])
    fn = _functions(impact, kind, n, level).continuation
    G, Gz, Gkt = (np.array(v) for v in fn(X[:5], params.vector(kt), value))
    return G.ravel(), np.hstack([Gz, Gkt * kt])


def _tangent(J, prev=None):
    t = np.linalg.svd(J)[2][-1]
    if prev is not None and t @ prev < 0:
        t = -t
    return t


def trace(n, anchor, value, start_z, kt_start, kt_lo, kt_hi, impact="paper", params=PAPER, ds=0.05,
          max_steps=2000, direction=+1, level=0):
    """Pseudo-arclength continuation from an orbit at kt_start until log k_t leaves [kt_lo, kt_hi].

    Where the corrector fails even with small steps, the flow's step level is raised (up to MAX_LEVEL)
    before giving up: strongly nonlinear members need a finer flow for the system to stay consistent.
    """
    scale = np.concatenate([np.maximum(np.abs(start_z), 1e-2), [1.0]])
    X = np.concatenate([start_z, [math.log(kt_start)]])
    lo, hi = math.log(kt_lo), math.log(kt_hi)
    curve, levels = [X.copy()], [level]
    G, J = _G_and_jac(impact, anchor, n, X, params, value, level)
    t = _tangent(J * scale)
    if t[5] * direction < 0:
        t = -t
    steps = 0
    while steps < max_steps and lo - 1e-12 <= X[5] <= hi + 1e-12:
        steps += 1
        Xp = X + ds * t * scale
        Y, ok = Xp.copy(), False
        for it in range(12):
            G, J = _G_and_jac(impact, anchor, n, Y, params, value, level)
            H = np.concatenate([G, [t @ ((Y - Xp) / scale)]])
            if np.max(np.abs(H)) <= TOLERANCE:
                ok = True
                break
            JH = np.vstack([J * scale, t])
            dY = np.linalg.lstsq(JH, -H, rcond=None)[0] * scale
            Y = Y + dY
            if not np.all(np.isfinite(Y)) or Y[4] <= 0:
                break
        if not ok:
            ds *= 0.5
            if ds < 1e-4 and level < MAX_LEVEL:
                level, ds = level + 1, 0.05
            elif ds < 1e-6:
                break
            continue
        t = _tangent(J * scale, t)
        X = Y
        curve.append(X.copy())
        levels.append(level)
        if it <= 3:
            ds = min(ds * 1.5, 0.2)
    return np.column_stack([np.array(curve), levels])


def _cut(curve, kts, n, anchor, value, impact, params, bar=None):
    """Orbits where the traced curve crosses each grid k_t, corrected at that k_t."""
    us = np.log(kts)
    out = []
    seg_dir = np.sign(np.diff(curve[:, 5]))
    # a branch changes where log k_t turns back (a fold)
    branch_of_seg = np.concatenate([[0], np.cumsum(seg_dir[1:] * seg_dir[:-1] < 0)])
    for i in range(len(curve) - 1):
        a, b = curve[i, 5], curve[i + 1, 5]
        for j, u in enumerate(us):
            if min(a, b) <= u <= max(a, b):
                w = (u - a) / (b - a) if b != a else 0.0
                z0 = (1 - w) * curve[i, :5] + w * curve[i + 1, :5]
                level = int(max(curve[i, 6], curve[i + 1, 6]))
                orbit = refine(float(kts[j]), n, impact, anchor, value, params, z0, level=level)
                if not orbit.converged:  # includes orbits that left the family of n oscillations
                    continue
                orbit.branch = int(branch_of_seg[i])
                out.append((j, orbit))
                if bar is not None:
                    bar.update(1)
    out.sort(key=lambda x: (x[0], x[1].branch))
    return [o for _, o in out]


def family(n: int, *, energy=None, phi=None, kt_min: float, kt_max: float, points: int, impact="paper",
           params: Parameters = PAPER, progress: bool = False) -> Family:
    """The nonlinear family at fixed energy (Fig. 4) or fixed phi (Fig. 3) on a geometric k_t grid.

    progress: show a bar of the orbits found (on a terminal only).
    """
    n = require_n(n)
    kt_min, kt_max, points = require_kt_grid(kt_min, kt_max, points, least=2)
    if impact not in IMPACTS:
        raise ValueError(f"impact must be one of {tuple(IMPACTS)}, got {impact!r}")
    if (energy is None) == (phi is None):
        raise ValueError("give exactly one of energy, phi")
    anchor, value = ("energy", energy) if energy is not None else ("phi", phi)
    value = _validate_anchor(anchor, value, params)
    kts = np.geomspace(kt_min, kt_max, points)
    fam = Family(n, anchor, value, impact, kts)
    # Start at the stiff end, where (17) is closest to the nonlinear model, and trace towards kt_min;
    # then restart from (17) at the first grid k_t that no curve reached, until every one was tried.
    curves, tried = [], set()
    for j in range(len(kts) - 1, -1, -1):
        if j in tried or any(_covers(c, kts[j]) for c in curves):
            continue
        tried.add(j)
        for o in _starts(n, anchor, value, kts[j], params, impact):
            if not any(_on_curve(o.z, kts[j], c) for c in curves):
                curves.append(trace(n, anchor, value, o.z, kts[j], kt_min, kt_max, impact, params, direction=-1,
                                    level=o.level))
    fam.curve = np.vstack(curves) if curves else fam.curve
    seen = []
    bar = _progress(len(kts), f"family n={n} {anchor}={value:g}") if progress else None
    for k, c in enumerate(curves):
        for o in _cut(c, kts, n, anchor, value, impact, params, bar):
            o.branch += 100 * k
            if not any(abs(o.kt - s.kt) <= 1e-12 * o.kt and np.allclose(o.z, s.z, rtol=1e-7, atol=1e-9) for s in seen):
                seen.append(o)
    if bar is not None:
        bar.close()
    fam.orbits = sorted(seen, key=lambda o: (o.kt, o.branch))
    got = {o.kt for o in fam.orbits}
    fam.missing = [float(k) for k in kts if float(k) not in got]
    return fam


def _covers(curve, kt):
    u = math.log(kt)
    return bool(curve[:, 5].min() - 1e-12 <= u <= curve[:, 5].max() + 1e-12)


def _starts(n, anchor, value, kt, params, impact):
    """Converged orbits of the family at kt, from every approximate solution (17) there."""
    if anchor == "phi":
        guesses = [initial_guess(kt, n, anchor, value, params)]
    else:
        guesses = [np.concatenate([a.q0, [a.period]]) for a in AP.at_energy(value, kt, n, params)]
    out = []
    for z0 in guesses:
        orbit = refine(kt, n, impact, anchor, value, params, z0)
        if orbit.converged:
            out.append(orbit)
    return out


def _on_curve(z, kt, curve):
    near = np.abs(curve[:, 5] - math.log(kt)) < 1e-9
    return bool(np.any(near) and np.any(np.all(np.isclose(curve[near, :5], z, rtol=1e-6, atol=1e-8), axis=1)))


def approx_family(n: int, *, energy=None, phi=None, kts, params: Parameters = PAPER) -> list:
    """The approximate solutions (17) over a k_t grid: at fixed phi one each, at fixed E every root."""
    out = []
    for kt in kts:
        if phi is not None:
            out.append(AP.approx(kt, n, phi, params))
        else:
            out.extend(AP.at_energy(energy, kt, n, params))
    return out


# ---- sweeps over many families: all cores, a progress bar --------------------------------------
def _run(task):
    """One task of a sweep: ("family", kwargs), ("gait", kwargs) or ("gait_family", kwargs)."""
    kind, kwargs = task
    if kind == "family":
        return family(**kwargs)
    from bounding import gait

    if kind == "gait":
        return gait.solve_gait(raise_on_failure=False, **kwargs)
    if kind == "gait_family":
        return gait.gait_family(**kwargs)
    raise ValueError(f"unknown sweep task {kind!r}")


def sweep(tasks, workers=None, desc="families"):
    """Run independent tasks [(kind, kwargs), ...] (see _run) in a process pool over all cores, showing
    progress on a terminal; results come back in the order of the tasks."""
    workers = workers or os.cpu_count() or 1
    bar = _progress(len(tasks), desc)
    results = [None] * len(tasks)
    if workers == 1 or len(tasks) == 1:
        for i, t in enumerate(tasks):
            results[i] = _run(t)
            bar.update(1)
    else:
        with ProcessPoolExecutor(max_workers=min(workers, len(tasks))) as pool:
            futures = {pool.submit(_run, t): i for i, t in enumerate(tasks)}
            from concurrent.futures import as_completed
            for fut in as_completed(futures):
                results[futures[fut]] = fut.result()
                bar.update(1)
    bar.close()
    return results


class _NoBar:
    def update(self, k):
        pass

    def close(self):
        pass


def _progress(total, desc):
    try:
        from tqdm import tqdm
    except ImportError:
        return _NoBar()
    return tqdm(total=total, desc=desc, disable=None, file=sys.stderr)


