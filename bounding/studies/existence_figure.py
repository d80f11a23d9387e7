"""Fig. B1: where the paper's gaits exist and where they are stable, over (k_t, E0) for each of the three cases
and over (k_t, xdot) at E0 = 300 J along thetadot1(0) / xdot = -0.4 rad/m (cases 2 and 3 both lie on it):
the curves of special points (bounding.gait.curves: branch ends, grazing, folds, Floquet multipliers at
+1 and -1) as lines, and the one-parameter k_t families they were seeded from as the rows of markers
(filled: stable, open: unstable, none: no gait at that grid point)."""
from __future__ import annotations

import pathlib
import time

from bounding.studies import figure_io

KT = (50.0, 1000.0)  # N m/rad
E0_SPAN = (250.0, 450.0)  # J; seeds at 300, 350 and 400 J (the paper's two energies among them)
XDOT_SPAN = (0.25, 1.25)  # m/s; seeds at 0.5, 0.75 and 1.0 m/s (cases 2 and 3 among them)
SEEDS = 3
RATIO = -0.4  # rad/m: thetadot1(0) / xdot_c(0) of cases 2 (0.5, -0.2) and 3 (1.0, -0.4)
PANELS = (("Case 1: hopping", "E0", dict(xdot=0.0, thetadot=0.0)),
          ("Case 2: bounding (0.5 m/s, -0.2 rad/s)", "E0", dict(xdot=0.5, thetadot=-0.2)),
          ("Case 3: bounding (1.0 m/s, -0.4 rad/s)", "E0", dict(xdot=1.0, thetadot=-0.4)),
          ("Cases 2 and 3 at E0 = 300 J (thetadot1 / xdot = -0.4 rad/m)", "xdot", dict(E0=300.0, thetadot_ratio=RATIO)))
STYLE = {"branch_end": dict(color="saddlebrown", ls="-"), "grazing": dict(color="purple", ls="-"),
         "fold": dict(color="black", ls="--"), "floquet_+1": dict(color="green", ls="-."),
         "floquet_-1": dict(color="red", ls="-")}


def tasks(params) -> list:
    """One sweep task a panel: ("existence", kwargs) for bounding.studies.sweep."""
    return [(("B1", k), ("existence", dict(over=over, params=params, **fixed))) for k, (_, over, fixed) in
            enumerate(PANELS)]


def curves_task(over, params, **fixed) -> dict:
    """A panel's curves and seed families as plain data (picklable: a sweep's workers return it)."""
    from bounding.gait.curves import gait_curves

    t0 = time.perf_counter()
    curves = gait_curves(kt=KT, over=over, span=E0_SPAN if over == "E0" else XDOT_SPAN, seeds=SEEDS, params=params,
                         **fixed)
    return plain(curves) | {"seconds": time.perf_counter() - t0}


def plain(curves) -> dict:
    """SpecialCurves (with its seed families) as lists of numbers and strings."""
    def member(g):
        return {"kt": g.kt, "found": bool(g.success), "stability": g.stability if g.success else None,
                "largest_floquet_modulus": g.largest_floquet_modulus if g.success else None}
    return {"curves": [{"kind": c.kind, "kt": [p["kt"] for p in c.points], "value": [p[c.axis] for p in c.points],
                        "ends": c.ends, "codim2": c.codim2} for c in curves],
            "families": [{"value": v, "members": [member(g) for g in fam.members]} for v, fam in curves.families],
            "unfollowed": curves.unfollowed}


def from_sweep(out: pathlib.Path, found: dict) -> pathlib.Path:
    """Fig. B1 from the results of `tasks` in a sweep (found: the sweep's results by task key)."""
    return fig_b1(out, [(title, over, found[("B1", k)]) for k, (title, over, _) in enumerate(PANELS)])


def fig_b1(out: pathlib.Path, panels: list) -> pathlib.Path:
    """panels: (title, over, plain data) each. PNG and CSV (every curve point, every family member); the PNG."""
    plt = figure_io.plt()
    cols = min(2, len(panels))
    fig, axes = plt.subplots(-(-len(panels) // cols), cols, figsize=(6.5 * cols, 4.75 * -(-len(panels) // cols)),
                             squeeze=False)
    rows = []
    for ax, (title, over, data) in zip(axes.ravel(), panels):
        unit = "J" if over == "E0" else "m/s"
        for fam in data["families"]:
            for m in fam["members"]:
                stable = m["stability"] == "stable"
                if m["found"]:
                    ax.plot(m["kt"], fam["value"], "o", color="tab:blue", ms=5, mfc="tab:blue" if stable else "none")
                else:
                    ax.plot(m["kt"], fam["value"], "x", color="grey", ms=4)
                rows.append([title, over, "family", m["kt"], fam["value"], m["found"], m["stability"] or "",
                             "" if m["largest_floquet_modulus"] is None else m["largest_floquet_modulus"], ""])
        drawn = set()
        for c in data["curves"]:
            ax.plot(c["kt"], c["value"], lw=1.8, **STYLE.get(c["kind"], dict(color="k")),
                    label=None if c["kind"] in drawn else c["kind"].replace("_", " "))
            drawn.add(c["kind"])
            for kt, v in zip(c["kt"], c["value"]):
                rows.append([title, over, c["kind"], kt, v, "", "", "", ""])
            for e in c["ends"] + c["codim2"]:
                rows.append([title, over, f"{c['kind']} end" if e in c["ends"] else e["kind"], e["kt"], e[over],
                             "", "", "", e["reason"]])
        if over == "E0":
            for E0 in (300.0, 400.0):
                ax.axhline(E0, color="grey", ls=":", lw=1)
            ax.set_ylim(*E0_SPAN)
        else:
            for xd in (0.5, 1.0):
                ax.axhline(xd, color="grey", ls=":", lw=1)
            ax.set_ylim(*XDOT_SPAN)
        ax.plot([], [], "o", color="tab:blue", label="gait, stable")
        ax.plot([], [], "o", color="tab:blue", mfc="none", label="gait, unstable")
        ax.plot([], [], "x", color="grey", label="no gait")
        ax.set_xscale("log")
        ax.set_xticks([50, 100, 200, 300, 500, 1000], ["50", "100", "200", "300", "500", "1000"])
        ax.set_xticks([], minor=True)
        ax.set_xlim(*KT)
        ax.set_xlabel("k_t [N m/rad]")
        ax.set_ylabel(f"{'E0' if over == 'E0' else 'xdot_c(0)'} [{unit}]")
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle("Fig. B1: where the gaits exist and are stable (curves of special points; dotted: the paper's "
                 "energies / cases 2 and 3)", fontsize=11)
    fig.tight_layout()
    png = figure_io.save(plt, fig, out, "figB1", None, None, dpi=110)
    with figure_io.atomic(out / "figB1.csv") as tmp:
        figure_io.write_csv(tmp, ["panel", "over", "what", "kt", "value", "found", "stability",
                                  "largest_floquet_modulus", "reason"], rows)
    return png
