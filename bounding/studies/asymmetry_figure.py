"""Fig. 8 (beyond the paper): foot loading against fore/hind asymmetry, from the asymmetric gait model.

Each task is one homotopy from the paper's symmetric gait (Fig. 6's cases, E0 = 300 J) to a split of one
pair of parameters with its sum fixed: the mass split r = m2 / (m1 + m2) (m1 = 2 m (1 - r), m2 = 2 m r),
likewise the inertia split J2 / (J1 + J2) and the leg-stiffness split k_leg2 / (k_leg1 + k_leg2); r from
0.5 (the paper's model) to R_MAX. The figure draws the mass split at k_t = 100, 250, 500 N m/rad and the
rigid body; the CSV holds every split (the inertia and leg-stiffness splits at k_t = 250 only).
"""
from __future__ import annotations

import math

import numpy as np

from bounding.studies import figure_io
from bounding.parameters import Parameters

R_MAX = 0.65
KTS = (100.0, 250.0, 500.0)
SPLIT_KT = 250.0  # the k_t of the inertia and leg-stiffness splits
SPLITS = {"mass": "m", "inertia": "J", "leg_stiffness": "k_leg"}
E0 = 300.0


def split_parameters(params: Parameters, pair: str, r: float) -> Parameters:
    """params with the pair (m, J or k_leg) split as (1 - r, r) of twice its symmetric value."""
    total = 2 * getattr(params, pair)
    return params.replace(**{pair + "1": total * (1 - r), pair + "2": total * r})


def quick_cases(cases):
    """The cases of the quick Fig. 8 (the test suite's): the first bounding case only, at k_t = SPLIT_KT, the
    flexible body only (the rigid body's branch of that case folds at a mass split of 0.54)."""
    return cases[1:2]


def tasks(params: Parameters, cases, quick=False):
    """[(key, (kind, kwargs))] for bounding.studies.sweep: one homotopy per case, model, k_t and split."""
    ratios = tuple(np.linspace(0.5, R_MAX, 3 if quick else 7))
    out = []
    for xd, thd, *_ in (quick_cases(cases) if quick else cases):
        for split in (("mass",) if quick else tuple(SPLITS)):
            kts = (KTS if not quick else (SPLIT_KT,)) if split == "mass" else (SPLIT_KT,)
            for model, kt in [("flexible", kt) for kt in kts] + ([] if quick else [("rigid", SPLIT_KT)]):
                out.append(((split, xd, thd, model, kt), ("asymmetry", dict(
                    kt=kt, E0=E0, xdot=xd, thetadot=thd, model=model, params=params, split=split, ratios=ratios))))
    return out


def members_along_split(kt, E0, xdot, thetadot, model, params, split, ratios) -> dict:
    """The gaits at each ratio of one split (bounding.gait.asymmetry.trace_homotopy from the paper's gait),
    as {"rows": flat rows (ratio, found, status, message, per-leg vertical impulse and peak GRF, duty
    factors, the largest Floquet modulus, the period), "special_points": the folds, event swaps and branch
    ends met}."""
    from bounding.gait import solve_gait
    from bounding.gait.asymmetry import Homotopy, trace_homotopy
    from bounding.gait.result import Gait
    from bounding.gait.solve import on_paper_branch

    pair = SPLITS[split]
    start = solve_gait(kt, E0, xdot, thetadot, params=params, model=model, raise_on_failure=False)
    if start.found and not on_paper_branch(start):  # e.g. case 3 beyond its branch's end at k_t = 410
        start = Gait.not_found(kt, E0, xdot, thetadot, model, params, "the paper's branch has no gait here "
                               f"({start.message})")
    line = Homotopy(params.gait_vector(kt), split_parameters(params, pair, R_MAX).gait_vector(kt))
    s = [(r - 0.5) / (R_MAX - 0.5) for r in ratios]
    branch = trace_homotopy(start, line, s)
    rows = []
    for r, g in zip(ratios, branch.members):
        row = {"ratio": float(r), "found": g.found, "success": g.success, "status": g.status.label,
               "message": g.message, "period": g.period}
        if g.found:
            row |= {"impulse_hind": g.impulse["hind_vertical"], "impulse_fore": g.impulse["fore_vertical"],
                    "momentum_balance": g.impulse["total_vertical"] - (g.params.m1 + g.params.m2) * g.params.g * g.period,
                    "peak_hind": g.peak_grf[0], "peak_fore": g.peak_grf[1], "duty_hind": g.duty_factors[0],
                    "duty_fore": g.duty_factors[1], "floquet": g.largest_floquet_modulus, "stability": g.stability}
        rows.append(row)
    specials = [sp | {"ratio": 0.5 + sp["s"] * (R_MAX - 0.5)} for sp in branch.special_points]
    return {"rows": rows, "special_points": specials}


COLUMNS = ["split", "xdot", "thetadot", "model", "kt", "ratio", "status", "impulse_hind_vertical",
           "impulse_fore_vertical", "peak_grf_hind", "peak_grf_fore", "duty_factor_hind", "duty_factor_fore",
           "largest_floquet_modulus", "stability", "period", "momentum_balance_residual", "note"]
KEYS = ["impulse_hind", "impulse_fore", "peak_hind", "peak_fore", "duty_hind", "duty_fore", "floquet"]


def fig8(out, params: Parameters, cases, found, kts=KTS):
    """Per-leg vertical impulse, per-leg peak GRF, duty factors and the largest Floquet modulus against the
    mass split, one row per case; k_t in colour, the rigid body black; hind solid, fore dashed."""
    plt = figure_io.plt()
    fig, axes = plt.subplots(len(cases), 4, figsize=(16, 3.4 * len(cases)), squeeze=False)
    colors = dict(zip(KTS, ("tab:orange", "tab:blue", "tab:purple")))
    csv = []
    for (split, xd, thd, model, kt), res in sorted(found.items(), key=lambda kv: str(kv[0])):
        for row in res["rows"]:
            csv.append([split, xd, thd, model, kt, row["ratio"], row["status"]] +
                       [row.get(k, math.nan) for k in KEYS[:6]] +
                       [figure_io.nan_if_none(row.get("floquet")), row.get("stability", ""),
                        figure_io.nan_if_none(row["period"]),
                        row.get("momentum_balance", math.nan), "" if row["success"] else row["message"]])
        for sp in res["special_points"]:
            csv.append([split, xd, thd, model, kt, sp["ratio"], sp["kind"]] + [math.nan] * 6 +
                       [math.nan, "", math.nan, math.nan, sp["reason"]])
    for c, (xd, thd, _, label) in enumerate(cases):
        ax, missing = axes[c], []
        for model, kt in [("flexible", k) for k in kts] + [("rigid", SPLIT_KT)]:
            res = found.get(("mass", xd, thd, model, kt))
            if res is None:
                continue
            ok = [row for row in res["rows"] if row["found"]]
            r = [row["ratio"] for row in ok]
            color = colors.get(kt, "k") if model == "flexible" else "k"
            name = f"k_t = {kt:g}" if model == "flexible" else "rigid"
            if not ok:
                missing.append(name)
                continue
            style = dict(color=color, marker="o", ms=3)
            if model == "rigid":
                style |= dict(marker="s", mfc="none")
            for k, (hind, fore) in enumerate((("impulse_hind", "impulse_fore"), ("peak_hind", "peak_fore"),
                                              ("duty_hind", "duty_fore"))):
                ax[k].plot(r, [row[hind] for row in ok], ls="-", label=f"{name}, hind", **style)
                ax[k].plot(r, [row[fore] for row in ok], ls="--", label=f"{name}, fore", **style)
            ax[3].plot(r, [figure_io.nan_if_none(row["floquet"]) for row in ok], ls="-", label=name, **style)
            for sp in res["special_points"]:
                if sp["kind"] in ("fold", "branch_end"):
                    for a in ax:
                        a.axvline(sp["ratio"], color=color, lw=0.8, ls=":")
        for k, ylabel in enumerate(("vertical impulse per cycle [N s]", "peak |GRF| [N]", "duty factor",
                                    "largest Floquet modulus")):
            ax[k].set_ylabel(ylabel)
            ax[k].set_xlabel("mass split m2 / (m1 + m2)")
            ax[k].grid(alpha=0.3)
        ax[0].set_title(label, fontsize=9)
        if missing:
            ax[1].set_title(f"no gait of the paper's branch at {', '.join(missing)}", fontsize=8)
        ax[3].set_yscale("log")
        ax[0].legend(fontsize=6)
        ax[3].legend(fontsize=6)
    fig.suptitle(f"Fore/hind mass split at E0 = {E0:g} J, total mass 2m fixed (0.5: the paper's model); hind "
                 "solid, fore dashed; rigid body black squares; dotted verticals: a branch ends (fold)", fontsize=9)
    fig.tight_layout()
    return figure_io.save(plt, fig, out, "fig8", COLUMNS, csv)
