"""The paper's Figs. 2-7 (with the nonlinear solutions overlaid), Fig. 8 (fore/hind asymmetry,
bounding.studies.asymmetry_figure), the atlas Fig. A1, the period doublings Fig. B2 (bifurcation_figure) and
the controller Fig. C1 (control_figure), as PNG plus the CSV behind each.

Lines are the approximate solution (17); markers are periodic orbits of the nonlinear model (1)-(3)
with the paper's impact map (3), filled where admissible (the feet stay above the ground during the
flight) and hollow where not. Special points of the families (folds, Floquet crossings, grazing,
branch ends), located on the traced curves, are drawn as black symbols and listed in the CSVs.
`quick` draws the same figures from coarser k_t grids (the test suite's).
"""
from __future__ import annotations

import math
import pathlib
import sys
import time

import numpy as np

from bounding.flexible import approx as AP
from bounding.studies import bifurcation_figure, control_figure, existence_figure, figure_io
from bounding.studies.sweep import sweep
from bounding.flexible.orbit import solve_orbit
from bounding.parameters import PAPER, Parameters

BLUE, RED, GREEN, GREY, ORANGE = "tab:blue", "tab:red", "tab:green", "0.4", "tab:orange"


def _plt():
    return figure_io.plt()


def _save(plt, fig, out, name, header, rows):
    """name.png and name.csv, each written atomically (bounding.studies.figure_io.save); the PNG's path."""
    return figure_io.save(plt, fig, out, name, header, rows)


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
    return _save(plt, fig, out, "fig2", ["kt", "n", "phi", "source", "t", "y", "theta", "ydot", "thetadot"], rows)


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
    return _save(plt, fig, out, "fig3", ["n", "phi", "source", "kt", "E", "T", "h_minus_y0", "impulse", "admissible"],
                 rows)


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
                rows += [[E, n, "approx", kt, phi, dp, True, ""] for kt, phi, dp in pts]
            fam = families.get(("energy", n, E))
            if fam is not None and fam.orbits:
                _marker(ax, [o.kt for o in fam.orbits], [o.impulse for o in fam.orbits], color,
                        [o.admissible for o in fam.orbits], label=f"n = {n} (nonlinear)", alpha=0.7)
                rows += [[E, n, "nonlinear", o.kt, o.phi, o.impulse, o.admissible, ""] for o in fam.orbits]
            if fam is not None:
                for sp in fam.special_points:
                    o = sp["member"]
                    if not o.found:
                        continue
                    ax.plot(o.kt, o.impulse, SPECIAL_MARKERS[sp["kind"]], color="k", ms=6, mfc="none",
                            label=_once(ax, sp["kind"].replace("_", " ")))
                    rows.append([E, n, "special", o.kt, o.phi, o.impulse, o.admissible, sp["kind"]])
        dpr = AP.rigid_impulse(E, params)
        ax.axhline(dpr, color=GREEN, lw=1.5, label="rigid body Δp_r")
        rows.append([E, 0, "rigid", math.nan, math.nan, dpr, True, ""])
        ax.set_xscale("log")
        ax.set_xlabel("k_t [N m/rad]")
        ax.set_ylabel("Δp [N s]")
        ax.set_title(f"({'ab'[col]}) E = {E:g} J")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Hollow markers: nonlinear orbits whose feet pass below the ground during the flight", fontsize=9)
    fig.tight_layout()
    return _save(plt, fig, out, "fig4", ["E", "n", "source", "kt", "phi", "impulse", "admissible", "special_point"],
                 rows)


SPECIAL_MARKERS = {"fold": "D", "floquet_crossing": "x", "grazing": "v", "branch_end": "*", "sequence_change": "s"}


def _once(ax, label):
    """label the first time it is used on ax (one legend entry per kind), else None."""
    seen = ax.__dict__.setdefault("_labels_seen", set())
    if label in seen:
        return None
    seen.add(label)
    return label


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
            o = solve_orbit(kt, n, phi=phi, params=params, raise_on_failure=False)
            if not o.found:  # a member that is not there is left out of the plot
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
    return _save(plt, fig, out, "fig5", ["n", "source", "phi", "Gamma", "admissible"], rows)


def family_tasks(params: Parameters, quick=False):
    """The nonlinear families behind Figs. 3 and 4, as independent tasks for sweep()."""
    phi_E = AP.thresholds(params)["phi_E"]
    tasks = []
    for n in (1, 2):
        for E in (300.0, 400.0):
            tasks.append((("energy", n, E), dict(n=n, energy=E, kt_min=FIG4_KT[0], kt_max=FIG4_KT[1],
                                                 points=16 if quick else 60, params=params)))
        if quick and n == 2:
            continue  # quick: Fig. 3's n = 2 panel shows the approximation only (its orbits take 30 s)
        for phi in PHIS_FIG3[n] + ((phi_E,) if n == 1 else ()):
            tasks.append((("phi", n, round(phi, 12)), dict(n=n, phi=phi, kt_min=FIG3_KT[0], kt_max=FIG3_KT[1],
                                                           points=8 if quick else 30, params=params)))
    return tasks


def gait_tasks(params: Parameters, quick=False, b2=False):
    """The gaits behind Fig. 6 (k_t = 250, E0 = 300 J) and the k_t families of Fig. 7 (the rigid body's gait
    does not depend on k_t: one per case and energy); b2: the 300 J families with Fig. B2's branches, first."""
    first, tasks = [], [(("fig6", xd, thd), ("gait", dict(kt=250.0, E0=300.0, xdot=xd, thetadot=thd, params=params)))
                        for xd, thd, _, _ in GAIT_CASES]
    for E0 in (300.0, 400.0):
        for xd, thd, _, _ in GAIT_CASES:
            kind = "period_doublings" if b2 and E0 == 300.0 else "gait_family"
            (first if kind == "period_doublings" else tasks).append(((E0, xd, thd, "flexible"), (kind, dict(
                E0=E0, xdot=xd, thetadot=thd, kt_min=FIG7_KT[0], kt_max=FIG7_KT[1], points=FIG7_POINTS, params=params,
                floquet_crossings=not quick))))
            tasks.append(((E0, xd, thd, "rigid"), ("gait", dict(kt=FIG7_KT[0], E0=E0, xdot=xd, thetadot=thd,
                                                                params=params, model="rigid"))))
    return first + tasks


FIGURES = (2, 3, 4, 5, 6, 7, 8, "A1", "B1", "B2", "C1")


def make_all(out_dir, params: Parameters = PAPER, quick=False, which=FIGURES):
    """Figs. `which` (of 2-8, the atlas A1, the existence map B1, the period doublings B2 and the controller C1)
    into out_dir, PNG + CSV each. quick: coarse grids, no Floquet crossings located along the gait families,
    all computed in this process (it shares cold starts)."""
    out = pathlib.Path(out_dir)
    # the longest first (Fig. B1's curves, Fig. 8's homotopies, then the gaits), so no worker idles at the end
    tasks = existence_figure.tasks(params) if "B1" in which else []
    if 8 in which:
        from bounding.studies import asymmetry_figure

        tasks += asymmetry_figure.tasks(params, GAIT_CASES, quick)
    if "C1" in which:
        tasks += control_figure.tasks(params, GAIT_CASES)
    if {6, 7, "B2"} & set(which):
        tasks += gait_tasks(params, quick, "B2" in which)
    if {3, 4} & set(which):
        tasks += [(key, ("family", kw)) for key, kw in family_tasks(params, quick)]
    t0 = start = time.perf_counter()
    if tasks:
        named = ", ".join(str(k) for k in sorted(which, key=str) if k in (3, 4, 6, 7, 8, "B1", "B2", "C1"))
        _say(f"computing the families and gaits of Figs. {named} ({len(tasks)} sweeps)")
    results = sweep([task for _, task in tasks], workers=1 if quick else None, desc="families and gaits")
    found = {key: res for (key, _), res in zip(tasks, results)}
    for key in [key for key, (kind, _) in tasks if kind == "period_doublings"]:  # (the family, its B2 branches)
        found[key], found[("B2", *key[1:3])] = found[key]
    if tasks:
        _say(f"families and gaits done in {time.perf_counter() - t0:.1f} s")
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)  # only once there is something to write
    draw = {2: lambda: fig2(out, params), 3: lambda: fig3(out, params, found), 4: lambda: fig4(out, params, found),
            5: lambda: fig5(out, params),
            6: lambda: fig6(out, params, [found[("fig6", xd, thd)] for xd, thd, _, _ in GAIT_CASES]),
            7: lambda: fig7(out, params, found), 8: lambda: _fig8(out, params, found, quick),
            "A1": lambda: _fig_a1(out, params, quick),
            "B1": lambda: existence_figure.from_sweep(out, found),
            "B2": lambda: bifurcation_figure.fig_b2(out, [found[("B2", xd, thd)] for xd, thd, _, _ in GAIT_CASES],
                                                    GAIT_CASES),
            "C1": lambda: control_figure.fig_c1(out, found, GAIT_CASES)}
    written = []
    try:
        for k in sorted(which, key=str):
            t0 = time.perf_counter()
            written.append(draw[k]())
            _say(f"Fig. {k} computed and drawn in {time.perf_counter() - t0:.1f} s")
        _say(f"{len(written)} figures in {time.perf_counter() - start:.1f} s")
    except BaseException:
        if created and not any(out.iterdir()):
            out.rmdir()  # a failed run leaves no empty folder behind
        raise
    return written


def _say(line: str):
    """Progress of `bounding figures`, one line on stderr."""
    print(f"bounding: {line}", file=sys.stderr, flush=True)


# ---- the bounding gait model: Figs. 6 and 7 --------------------------------------------------------
GAIT_CASES = ((0.0, 0.0, GREEN, "Case 1: hopping"), (0.5, -0.2, BLUE, "Case 2: bounding (0.5 m/s, -0.2 rad/s)"),
              (1.0, -0.4, RED, "Case 3: bounding (1.0 m/s, -0.4 rad/s)"))
FIG7_KT = (50.0, 1000.0)
FIG7_POINTS = 11


def fig6(out: pathlib.Path, params: Parameters, gaits):
    """Periodic gaits at k_t = 250, E0 = 300 J over the normalized cycle (50 %: the apex): y_c, theta2 - theta1, GRF."""
    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(7, 9), sharex=True)
    rows, notes = [], []
    for (xd, thd, color, label), g in zip(GAIT_CASES, gaits):
        if not (g.success and g.simulation is not None):
            notes.append(f"{label}: no admissible periodic gait found ({g.message[:120]})")
            continue
        if g.swing_foot_below_ground:
            depth = -min(g.checks["swing_clearance_after_liftoff"]) * 100  # a flag, not a violation
            notes.append(f"{label}: flagged, a swing foot {depth:.1f} cm below the ground right after its liftoff "
                         "(swing leg set to its touchdown angle at once)")
        sim, T = g.simulated(), g.period
        phase = ((sim.t + T / 2) % T) / T * 100
        order = np.argsort(phase, kind="stable")
        y, bend = sim.X[:, 1], sim.X[:, 3] - sim.X[:, 2]
        axes[0].plot(phase[order], y[order], color=color, label=f"{label}, T = {T * 1000:.1f} ms")
        axes[1].plot(phase[order], bend[order], color=color)
        axes[2].plot(phase[order], sim.grf[order, 1], color=color, ls="-", label=f"{label}, hind")
        axes[2].plot(phase[order], sim.grf[order, 3], color=color, ls="--", label=f"{label}, fore")
        rows += [[xd, thd, ph, yy, bb, f[1], f[3], f[0], f[2]] for ph, yy, bb, f in
                 zip(phase[order], y[order], bend[order], sim.grf[order])]
    axes[0].set_ylabel("y_c [m]")
    axes[1].set_ylabel("θ2 - θ1 [rad]")
    axes[2].set_ylabel("vertical GRF [N]")
    axes[2].set_xlabel("gait cycle [%] (50 %: apex)")
    axes[0].set_title("(a), (b) k_t = 250 N m/rad, E0 = 300 J", fontsize=9)
    axes[0].legend(fontsize=7)
    axes[2].legend(fontsize=6)
    for ax in axes:
        ax.grid(alpha=0.3)
    if notes:
        fig.text(0.01, 0.005, "\n".join(notes), fontsize=6, va="bottom")
    fig.tight_layout(rect=(0, 0.05 if notes else 0, 1, 1))
    return _save(plt, fig, out, "fig6", ["xdot", "thetadot", "cycle_percent", "y_c", "theta2_minus_theta1", "grf_hind_y",
                                  "grf_fore_y", "grf_hind_x", "grf_fore_x"], rows)


def fig7(out: pathlib.Path, params: Parameters, found):
    """Impulse per cycle against k_t and against the jump height, and the per-leg peak GRF against k_t,
    E0 = 300 and 400 J, with the rigid body dotted; the families' special points (branch ends, folds,
    Floquet crossings) marked and listed."""
    plt = _plt()
    fig, axes = plt.subplots(2, 3, figsize=(15, 8))
    rows = []
    for r, E0 in enumerate((300.0, 400.0)):
        for c, (xd, thd, color, label) in enumerate(GAIT_CASES):
            name = label.split(":")[0]
            fam = found[(E0, xd, thd, "flexible")]
            rigid = found[(E0, xd, thd, "rigid")]
            for model, g in [("flexible", g) for g in fam.members] + [("rigid", rigid)]:
                imp = g.impulse or {}
                peaks = g.peak_grf or [math.nan, math.nan]
                rows.append([E0, xd, thd, model, g.kt if model == "flexible" else "any",
                             imp.get("total_vertical", math.nan), imp.get("total_magnitude", math.nan),
                             figure_io.nan_if_none(g.jump_height), figure_io.nan_if_none(g.period), peaks[0], peaks[1],
                             g.converged, g.admissible, g.swing_foot_below_ground, g.status.label, "",
                             "" if g.success else g.message, ""])
            ok = [g for g in fam.members if g.success]
            kt = [g.kt for g in ok]
            imp = [g.impulse["total_vertical"] for g in ok]
            style = dict(color=color, label=name, marker="os^"[c], ms=4, mfc="none", ls="-")
            axes[r, 0].plot(kt, imp, **style)
            axes[r, 1].plot([g.jump_height for g in ok], imp, **style)
            axes[r, 2].plot(kt, [max(g.peak_grf) for g in ok], **style)
            for sp in fam.special_points:
                m = sp["member"]
                T = m.get("period") if isinstance(m, dict) else m.period
                Ip = 2 * params.m * params.g * T  # momentum balance: the vertical impulse at that point
                axes[r, 0].plot(sp["kt"], Ip, SPECIAL_MARKERS[sp["kind"]], color="k", ms=7, mfc="none",
                                label=_once(axes[r, 0], sp["kind"].replace("_", " ")))
                inside = sp.get("inside")  # an end's evidence: the simulation from the last traced point before it
                rows.append([E0, xd, thd, "special", sp["kt"], Ip, math.nan, math.nan, T, math.nan, math.nan,
                             True, "", "", "", sp["kind"], sp["reason"],
                             "" if inside is None else bool(inside["same_events"] and inside["period_match"] < 1e-8)])
            if rigid.success:
                for k, value in ((0, rigid.impulse["total_vertical"]), (1, rigid.impulse["total_vertical"]),
                                 (2, max(rigid.peak_grf))):
                    axes[r, k].axhline(value, ls=":", color=color, label=f"{name} rigid")
        axes[r, 0].set_xscale("log")
        axes[r, 2].set_xscale("log")
        axes[r, 0].set_xlabel("k_t [N m/rad]")
        axes[r, 2].set_xlabel("k_t [N m/rad]")
        axes[r, 1].set_xlabel("jump height y_c(0) - min y_c [m]")
        for k in range(3):
            axes[r, k].set_ylabel("impulse per cycle ∫(F_hind,y + F_fore,y) dt [N s]" if k < 2 else
                                  "peak |GRF| of one leg [N]")
            axes[r, k].set_title(f"({'ab'[r]}) E0 = {E0:g} J", fontsize=9)
            axes[r, k].grid(alpha=0.3)
            axes[r, k].legend(fontsize=6)
    fig.suptitle("Periodic gaits of the paper's branch (the body joint oscillates once a cycle); dotted: rigid body "
                 "(any k_t); black: special points located on the branch", fontsize=9)
    fig.tight_layout()
    return _save(plt, fig, out, "fig7", ["E0", "xdot", "thetadot", "model", "kt", "impulse_total_vertical",
                                  "impulse_total_magnitude", "jump_height", "period", "peak_grf_hind", "peak_grf_fore",
                                  "converged", "admissible", "swing_foot_below_ground", "status", "special_point",
                                  "note", "reproduced_before_it"], rows)


def _fig8(out, params, found, quick):
    from bounding.studies import asymmetry_figure as AF

    splits = {key: res for key, res in found.items() if isinstance(key, tuple) and key[0] in AF.SPLITS}
    if quick:
        return AF.fig8(out, params, AF.quick_cases(GAIT_CASES), splits, kts=(AF.SPLIT_KT,))
    return AF.fig8(out, params, GAIT_CASES, splits)


def _fig_a1(out, params, quick):
    from bounding.studies.atlas_plot import fig_a1  # xarray and Zarr: imported only for Fig. A1
    return fig_a1(out, params, quick, say=_say)
