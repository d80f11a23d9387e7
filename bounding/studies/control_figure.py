"""Fig. C1: the stride-to-stride controller (bounding.gait.control) on the paper's three cases at k_t 250,
E0 300 J: a perturbation of 1e-3 on the energy level, open loop (the passive gait's angles: it diverges or
falls) and closed loop (the LQR's angles: it converges), over strides of the event-located simulation; and
each case's basin estimate, the largest perturbation that converged along each direction of the level."""
from __future__ import annotations

import pathlib
import textwrap

import numpy as np

from bounding.studies import figure_io

KT, E0 = 250.0, 300.0


def tasks(params, cases) -> list:
    return [(("control", xd, thd), ("control", dict(kt=KT, E0=E0, xdot=xd, thetadot=thd, params=params)))
            for xd, thd, _, _ in cases]


def fig_c1(out: pathlib.Path, found: dict, cases) -> pathlib.Path:
    plt = figure_io.plt()
    fig, axes = plt.subplots(1, len(cases) + 1, figsize=(5 * (len(cases) + 1), 4.2))
    rows = []
    for ax, (xd, thd, color, label) in zip(axes, cases):
        r = found[("control", xd, thd)]
        name = label.split(":")[0]
        ax.set_title(f"{name}, k_t {KT:g}, E0 {E0:g} J", fontsize=10)
        ax.set_xlabel("stride")
        ax.set_ylabel("max |apex - apex*| on the section")
        if "controller" not in r:
            ax.text(0.5, 0.5, "no controller:\n" + textwrap.fill(r["message"], 45), transform=ax.transAxes,
                    ha="center", va="center", fontsize=8)
            ax.set_xticks([])
            ax.set_yticks([])
            rows.append([xd, thd, "none", "", "", r["message"]])
            continue
        for loop, style in (("open", dict(color="black", marker="x")), ("closed", dict(color=color, marker="o"))):
            dev = r[loop]
            ax.semilogy(range(len(dev)), dev, ms=3, label=f"{loop} loop", **style)
            rows += [[xd, thd, loop, k, v, ""] for k, v in enumerate(dev)]
        c = r["controller"]
        ax.legend(fontsize=8, title=f"closed-loop |multiplier| <= {c['largest_closed_loop_modulus']:.4f}",
                  title_fontsize=8)
        basin = [b["largest_converging"] for b in c["basin"]]
        k = [i for i, cs in enumerate(cases) if cs[0] == xd and cs[1] == thd][0]
        axes[-1].bar(np.arange(len(basin)) + 0.25 * k, basin, width=0.25, color=color, label=name)
        rows += [[xd, thd, "basin", d, v, ""] for d, v in enumerate(basin)]
    axes[-1].set_yscale("log")
    axes[-1].set_xlabel("direction on the energy level")
    axes[-1].set_ylabel("largest converging perturbation (of 1e-3 ... 0.1)")
    axes[-1].set_title("basin estimate (50 strides; no bar: none of the sizes converged)", fontsize=9)
    axes[-1].legend(fontsize=8)
    fig.suptitle("Fig. C1: the touchdown-angle LQR on the energy level: a perturbed gait open loop and closed loop")
    fig.tight_layout()
    png = figure_io.save(plt, fig, out, "figC1", None, None, dpi=110)
    with figure_io.atomic(out / "figC1.csv") as tmp:
        figure_io.write_csv(tmp, ["xdot", "thetadot", "loop", "stride_or_direction", "value", "message"], rows)
    return png
