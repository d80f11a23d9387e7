"""Fig. B2: the period doublings of Fig. 7's E0 = 300 J branches (the hop and cases 2 and 3) with the period-2
gaits born there (bounding.gait.switch; the hop's part its simultaneous events, bounding.gait.parting), against
k_t near each crossing: the hind leg's vertical impulse and the period and the largest Floquet modulus
(stability: above 1 unstable), each per stride."""
from __future__ import annotations

import math
import pathlib

import numpy as np

from bounding.gait.family import gait_family
from bounding.gait.shooting import shoot
from bounding.gait.switch import switched
from bounding.studies import figure_io

ZOOM = 0.015  # the panels' k_t range: the crossing's k_t times 1 -+ ZOOM
TRACED = 0.03  # each period-2 branch traced over the crossing's k_t times 1 -+ TRACED (the bounding cases' end
# within 2.4 %: case 3's upper one at 339.63 for its crossing at 331.94)
PERIOD_ONE = 9  # period-1 gaits solved across it, from the crossing's gait


def _branches(fam):
    """(the family's Floquet -1 crossing gaits, their switched branches, period-1 gaits near each)."""
    out = []
    for b in switched(fam, members=8, within=TRACED):
        gait = b.gait
        near = [shoot(float(kt), gait.E0, gait.xdot, gait.thetadot, params=gait.params, model=gait.model, guess=gait)
                for kt in gait.kt * np.linspace(1 - ZOOM, 1 + ZOOM, PERIOD_ONE)]
        out.append((gait, b, [g for g in near if g.success]))
    return out


def family_and_branches(**family):
    """A sweep task (bounding.studies.sweep): the E0 = 300 J gait family of one of Fig. 7's cases, its Floquet
    crossings located (gait_family's keywords), and what Fig. B2 draws from it (_branches), in one worker, so
    that the branches (14-20 s a case) run beside the other figures' tasks rather than after them."""
    fam = gait_family(**family)
    return fam, _branches(fam)


def _per_stride(g):
    """Hind vertical impulse, period and largest Floquet modulus per stride (a two-stride map's multipliers
    are a stride's squared, so its modulus is taken to the power 1/2)."""
    return (g.impulse["hind_vertical"] / g.strides, g.period / g.strides,
            g.largest_floquet_modulus ** (1.0 / g.strides))


def fig_b2(out: pathlib.Path, results: list, cases) -> pathlib.Path:
    """results: for each of cases, Fig. 7's (xdot, thetadot, color, label), one row each, the branches of its
    E0 = 300 J family (family_and_branches). PNG and CSV; the PNG's path."""
    plt = figure_io.plt()
    fig, axes = plt.subplots(len(cases), 3, figsize=(15, 4.2 * len(cases)), squeeze=False)
    rows = []
    labels = ("hind vertical impulse per stride [N s]", "period per stride [s]", "largest Floquet modulus per stride")
    for r, ((xd, thd, color, label), found) in enumerate(zip(cases, results)):
        if not found:
            axes[r, 0].text(0.5, 0.5, "no Floquet -1 crossing located on this branch", transform=axes[r, 0].transAxes,
                            ha="center")
        for gait, branch, near in found:
            for strides, gaits, style in ((1, near, dict(color=color, ls="-", marker="o", ms=4)),
                                          (2, branch.members, dict(color="k", ls="none", marker="s", ms=4, mfc="none"))):
                gaits = sorted(gaits, key=lambda g: g.kt)
                values = np.array([_per_stride(g) for g in gaits]).reshape(-1, 3)
                for k in range(3):
                    axes[r, k].plot([g.kt for g in gaits], values[:, k], **style,
                                    label=f"period {strides}" + (" (two strides)" if strides == 2 else ""))
                for g, v in zip(gaits, values):
                    rows.append([xd, thd, strides, g.kt, *v, g.stability, g.xdot, g.thetadot])
            for k, v in enumerate(_per_stride(gait)):
                axes[r, k].plot(gait.kt, v, "D", color="red", ms=7, mfc="none",
                                label="Floquet -1 crossing" if k == 0 else None)
            axes[r, 2].axhline(1.0, color="grey", ls=":", lw=1)
            rows.append([xd, thd, "crossing", gait.kt, *_per_stride(gait), gait.stability, gait.xdot, gait.thetadot])
            for end in branch.as_dict()["ends"]:
                rows.append([xd, thd, "period-2 end", end["kt"], math.nan, math.nan, math.nan, end["reason"], "", ""])
        for k in range(3):
            axes[r, k].set_xlabel("k_t [N m/rad]")
            axes[r, k].set_ylabel(labels[k])
            axes[r, k].set_title(f"{label.split(':')[0]}, E0 = 300 J", fontsize=10)
        axes[r, 0].legend(fontsize=8)
    fig.suptitle("Fig. B2: period doubling of Fig. 7's branches at 300 J and the period-2 gaits born there, at the "
                 "crossing's touchdown angles")
    fig.tight_layout()
    png = figure_io.save(plt, fig, out, "figB2", None, None, dpi=110)
    with figure_io.atomic(out / "figB2.csv") as tmp:
        figure_io.write_csv(tmp, ["xdot", "thetadot", "strides", "kt", "hind_vertical_impulse_per_stride",
                                  "period_per_stride", "largest_floquet_modulus_per_stride", "stability", "apex_xdot",
                                  "apex_thetadot"], rows)
    return png
