"""The paper's Figs. 2-5, with the nonlinear solutions overlaid, as PNG plus the CSV behind each.

Lines are the approximate solution (17); markers are periodic orbits of the nonlinear model (1)-(3)
with the paper's impact map (3), filled where admissible (the feet stay above the ground during the
flight) and hollow where not.
"""
from __future__ import annotations

import csv
import math
import pathlib

import numpy as np

from bounding import approx as AP
from bounding.family import sweep
from bounding.orbit import ConvergenceError, solve_orbit
from bounding.parameters import PAPER, Parameters

BLUE, RED, GREEN, GREY, ORANGE = "tab:blue", "tab:red", "tab:green", "0.4", "tab:orange"


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _write_csv(path, header, rows):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)


def _marker(ax, x, y, color, admissible, label=None, **kw):
    x, y, adm = np.asarray(x), np.asarray(y), np.asarray(admissible, bool)
    ax.plot(x[adm], y[adm], "o", color=color, ms=3.5, label=label, **kw)
    if np.any(~adm):
        ax.plot(x[~adm], y[~adm], "o", mfc="none", color=color, ms=3.5, **kw)


def fig2(out: pathlib.Path, params: Parameters):
    """Periodic solutions for phi = pi/2 and 3 pi/4: (a) k_t = 500, n = 1; (b) k_t = 1000, n = 2."""
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(9, 6), sharex="col")
    rows = []
    for col, (kt, n) in enumerate(((500.0, 1), (1000.0, 2))):
        for phi, color, name in ((math.pi / 2, BLUE, "π/2"), (3 * math.pi / 4, RED, "3π/4")):
            a = AP.approx(kt, n, phi, params)
            o = solve_orbit(kt, n, phi=phi, params=params)
            ta, tn = np.linspace(0, a.period, 200), np.linspace(0, o.period, 200)
            qa, qn = a.sample(ta), o.sample(tn)
            tag = "" if o.admissible else " (feet below ground in flight)"
            for r, k, unit in ((0, 0, "y [m]"), (1, 1, "θ [rad]")):
                ax = axes[r, col]
                ax.plot(ta, qa[:, k], "--", color=color, lw=1.2, label=f"Approx. Analy., φ = {name}")
                ax.plot(tn, qn[:, k], "-", color=color, lw=1.8, alpha=0.6, label=f"Num. Sim., φ = {name}{tag}")
                ax.set_ylabel(unit)
            rows += [[kt, n, phi, "approx", t, q[0], q[1], q[2], q[3]] for t, q in zip(ta, qa)]
            rows += [[kt, n, phi, "nonlinear", t, q[0], q[1], q[2], q[3]] for t, q in zip(tn, qn)]
        axes[0, col].set_title(f"({'ab'[col]}) k_t = {kt:g} N m/rad, n = {n}")
        axes[1, col].set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=7)
    axes[0, 1].legend(fontsize=7)
    fig.tight_layout()
    png = out / "fig2.png"
    fig.savefig(png, dpi=120)
    plt.close(fig)
    _write_csv(out / "fig2.csv", ["kt", "n", "phi", "source", "t", "y", "theta", "ydot", "thetadot"], rows)
    return png


FIG3_KT = (50.0, 1000.0)


def fig3(out: pathlib.Path, params: Parameters, families):
    """E, T, h - y(0) and Delta p against k_t at fixed phi: (a) n = 1 (with phi_E), (b) n = 2."""
    plt = _plt()
    phi_E = AP.thresholds(params)["phi_E"]
    kts = np.geomspace(*FIG3_KT, 200)
    fig, axes = plt.subplots(4, 2, figsize=(10, 11), sharex=True)
    rows = []
    labels = ("E [J]", "T [s]", "h - y*(0) [m]", "Δp [N s]")
    for col, n in enumerate((1, 2)):
        phis = PHIS_FIG3[n] + ((phi_E,) if n == 1 else ())
        for k, phi in enumerate(phis):
            color = FIG3_COLORS[k]
            name = "φ_E" if (n == 1 and k == len(phis) - 1) else f"{phi / math.pi:.2g}π"
            sols = [AP.approx(kt, n, phi, params) for kt in kts]
            vals = np.array([[s.energy, s.period, s.apex_height - s.q0[0], s.impulse] for s in sols])
            fam = families.get(("phi", n, round(phi, 12)))
            for r in range(4):
                axes[r, col].plot(kts, vals[:, r], "-", color=color, label=f"φ = {name} (approx.)")
            rows += [[n, phi, "approx", kt, *v, True] for kt, v in zip(kts, vals)]
            if fam is not None and fam.orbits:
                ov = np.array([[o.kt, o.energy, o.period, o.apex_height - o.q0[0], o.impulse] for o in fam.orbits])
                adm = [o.admissible for o in fam.orbits]
                for r in range(4):
                    _marker(axes[r, col], ov[:, 0], ov[:, r + 1], color, adm)
                rows += [[n, phi, "nonlinear", *v, a] for v, a in zip(ov, adm)]
        axes[0, col].set_title(f"({'ab'[col]}) n = {n}")
        for r in range(4):
            axes[r, col].set_ylabel(labels[r])
            axes[r, col].set_xscale("log")
            axes[r, col].grid(alpha=0.3)
        axes[3, col].set_xlabel("k_t [N m/rad]")
        axes[0, col].legend(fontsize=7)
    axes[0, 0].set_ylim(200, 400)
    axes[0, 1].set_ylim(200, 400)
    fig.suptitle("Lines: approximate solution (17); dots: nonlinear orbits (hollow: feet below ground in flight)",
                 fontsize=9)
    fig.tight_layout()
    png = out / "fig3.png"
    fig.savefig(png, dpi=120)
    plt.close(fig)
    _write_csv(out / "fig3.csv", ["n", "phi", "source", "kt", "E", "T", "h_minus_y0", "impulse", "admissible"], rows)
    return png


PHIS_FIG3 = {1: (math.pi / 4, math.pi / 2, 3 * math.pi / 4), 2: (math.pi / 4, math.pi / 2, 3 * math.pi / 4)}
FIG3_COLORS = (BLUE, GREEN, RED, ORANGE)
FIG4_KT = (20.0, 1000.0)


def fig4(out: pathlib.Path, params: Parameters, families):
    """Delta p against k_t at fixed energy, (a) E = 300 J, (b) E = 400 J, with the rigid body's Delta p_r."""
    plt = _plt()
    kts = np.geomspace(*FIG4_KT, 300)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    rows = []
    for col, E in enumerate((300.0, 400.0)):
        ax = axes[col]
        for n, color in ((1, BLUE), (2, RED)):
            pts = [(kt, s.phi, s.impulse) for kt in kts for s in AP.at_energy(E, kt, n, params)]
            if pts:
                pts = np.array(pts)
                ax.plot(pts[:, 0], pts[:, 2], ".", ms=1.5, color=color, label=f"n = {n} (approx.)")
                rows += [[E, n, "approx", kt, phi, dp, True] for kt, phi, dp in pts]
            fam = families.get(("energy", n, E))
            if fam is not None and fam.orbits:
                _marker(ax, [o.kt for o in fam.orbits], [o.impulse for o in fam.orbits], color,
                        [o.admissible for o in fam.orbits], label=f"n = {n} (nonlinear)", alpha=0.7)
                rows += [[E, n, "nonlinear", o.kt, o.phi, o.impulse, o.admissible] for o in fam.orbits]
        dpr = AP.rigid_impulse(E, params)
        ax.axhline(dpr, color=GREEN, lw=1.5, label="rigid body Δp_r")
        rows.append([E, 0, "rigid", math.nan, math.nan, dpr, True])
        ax.set_xscale("log")
        ax.set_xlabel("k_t [N m/rad]")
        ax.set_ylabel("Δp [N s]")
        ax.set_title(f"({'ab'[col]}) E = {E:g} J")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Hollow markers: nonlinear orbits whose feet pass below the ground during the flight", fontsize=9)
    fig.tight_layout()
    png = out / "fig4.png"
    fig.savefig(png, dpi=120)
    plt.close(fig)
    _write_csv(out / "fig4.csv", ["E", "n", "source", "kt", "phi", "impulse", "admissible"], rows)
    return png


def fig5(out: pathlib.Path, params: Parameters):
    """Gamma(n, phi) of (24) at k_t = 200, n = 1 and 2, with phi_Gamma; nonlinear Gamma = E - 2mgl - m ydot(0)^2."""
    plt = _plt()
    kt = 200.0
    phis = np.linspace(0.05, math.pi - 0.05, 400)
    fig, ax = plt.subplots(figsize=(6, 4.2))
    rows = []
    for n, color in ((1, BLUE), (2, RED)):
        g = np.array([AP.approx(kt, n, phi, params).gamma for phi in phis])
        ax.plot(phis, g, color=color, label=f"n = {n} (approx., eq. 24)")
        rows += [[n, "approx", phi, v, True] for phi, v in zip(phis, g)]
        pts = []
        for phi in np.linspace(0.3, 2.8, 11):
            try:
                o = solve_orbit(kt, n, phi=phi, params=params)
            except ConvergenceError:  # a member that is not there is left out of the plot
                continue
            pts.append((phi, o.energy - params.ground_energy - params.m * o.q0[2] ** 2, o.admissible))
        if pts:
            x, y, a = zip(*pts)
            _marker(ax, x, y, color, a, label=f"n = {n} (nonlinear)")
            rows += [[n, "nonlinear", *p] for p in pts]
    phi_G = AP.thresholds(params)["phi_Gamma"]
    ax.axvline(phi_G, color=GREY, ls=":", label=f"φ_Γ = {phi_G:.3f}")
    ax.axhline(0, color="k", lw=0.6)
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlabel("φ [rad]")
    ax.set_ylabel("Γ(n, φ) [J]")
    ax.set_title(f"Γ(n, φ) at k_t = {kt:g} N m/rad (Γ > 0: rigid body impulse larger)", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    png = out / "fig5.png"
    fig.savefig(png, dpi=120)
    plt.close(fig)
    _write_csv(out / "fig5.csv", ["n", "source", "phi", "Gamma", "admissible"], rows)
    return png


def family_tasks(params: Parameters):
    """The nonlinear families behind Figs. 3 and 4, as independent tasks for sweep()."""
    phi_E = AP.thresholds(params)["phi_E"]
    tasks = []
    for n in (1, 2):
        for E in (300.0, 400.0):
            tasks.append((("energy", n, E), dict(n=n, energy=E, kt_min=FIG4_KT[0], kt_max=FIG4_KT[1], points=60,
                                                 params=params)))
        for phi in PHIS_FIG3[n] + ((phi_E,) if n == 1 else ()):
            tasks.append((("phi", n, round(phi, 12)), dict(n=n, phi=phi, kt_min=FIG3_KT[0], kt_max=FIG3_KT[1],
                                                           points=30, params=params)))
    return tasks


def make_all(out_dir, params: Parameters = PAPER):
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tasks = family_tasks(params)
    results = sweep([("family", kw) for _, kw in tasks], desc="nonlinear families")
    families = {key: fam for (key, _), fam in zip(tasks, results)}
    return [fig2(out, params), fig3(out, params, families), fig4(out, params, families), fig5(out, params)]
