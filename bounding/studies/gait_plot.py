"""A gait's own picture: over one cycle from the apex, the COM height y_c, the pitches and the spine bend
theta2 - theta1 with the phases shaded, and both legs' GRF (vertical and magnitude) with their located peaks
(peak_grf, peak_grf_vertical) marked, and the stick figure at each event; beside the PNG, the trajectory
behind it as CSV. An orbit's: over one
period from the touchdown, the COM height y, the pitch theta and the feet's height, the impulse at the
impacts (the flexible body's contact is an impact, eq. (3))."""
from __future__ import annotations

import pathlib

import numpy as np

from bounding.studies import figure_io

SHADE = {"flight": None, "hind stance": "tab:orange", "fore stance": "tab:blue", "double stance": "tab:purple"}


def plot_gait(gait, path, samples: int = 400):
    """The gait's picture (module doc) written atomically to path; the path."""
    plt = figure_io.plt()
    df = gait.trajectory(samples)
    t = df["t"].to_numpy()
    fig = plt.figure(figsize=(9, 11.5))
    grid = fig.add_gridspec(4, 1, height_ratios=(1, 1, 1, 0.9))
    axes = [fig.add_subplot(grid[0])]
    axes += [fig.add_subplot(grid[k], sharex=axes[0]) for k in (1, 2)]
    axes[0].plot(t, df["y_c"], color="k", label="y_c")
    axes[0].set_ylabel("COM height y_c [m]")
    pitch = axes[1]
    if gait.model == "flexible":
        pitch.plot(t, df["theta1"], color="tab:orange", label="theta1 (hind body)")
        pitch.plot(t, df["theta2"], color="tab:blue", label="theta2 (fore body)")
        pitch.plot(t, df["theta2"] - df["theta1"], "k--", label="bend theta2 - theta1")
    else:
        pitch.plot(t, df["theta"], label="theta (rigid body)")
    pitch.set_ylabel("angle [rad]")
    pitch.legend(fontsize=8)
    grf = axes[2]
    for leg, color in (("hind", "tab:orange"), ("fore", "tab:blue")):
        fx, fy = df[f"grf_{leg}_x"], df[f"grf_{leg}_y"]
        grf.plot(t, np.hypot(fx, fy), color=color, label=f"{leg} |GRF|")
        grf.plot(t, fy, color=color, ls=":", label=f"{leg} vertical GRF")
    for k, (leg, color) in enumerate((("hind", "tab:orange"), ("fore", "tab:blue"))):
        grf.axhline(gait.peak_grf[k], color=color, lw=0.6, alpha=0.6)
        grf.axhline(gait.peak_grf_vertical[k], color=color, lw=0.6, ls=":", alpha=0.6)
    grf.plot([], [], color="gray", lw=0.6, label="located peaks (lines)")
    grf.set_ylabel("GRF [N]")
    grf.set_xlabel("time from the apex [s]")
    grf.legend(fontsize=8, ncol=2)
    phases = df["phase"].to_numpy()
    starts = [0] + [i for i in range(1, len(phases)) if phases[i] != phases[i - 1]] + [len(phases) - 1]
    for a, b in zip(starts, starts[1:]):
        color = SHADE[phases[a]]
        if color:
            for ax in axes:
                ax.axvspan(t[a], t[b], color=color, alpha=0.12, lw=0)
    for ax in axes:
        ax.grid(alpha=0.3)
    _events(fig.add_subplot(grid[3]), gait, samples)
    fig.suptitle(f"gait at k_t = {gait.kt:g} N m/rad, E0 = {gait.E0:g} J, xdot = {gait.xdot:g} m/s, thetadot = "
                 f"{gait.thetadot:g} rad/s ({gait.model}), period {gait.period:.4g} s\nshaded: hind (orange), fore "
                 "(blue), double (purple) stance; hind orange, fore blue", fontsize=9)
    fig.tight_layout()
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return figure_io.save(plt, fig, path.parent, path.stem, list(df.columns), df.itertuples(index=False))


def _events(ax, gait, samples):
    """The stick figure (bounding.studies.animation.pose) at each event of the cycle, side by side (each about
    its COM, 1 m apart), the stance legs drawn solid and the swing legs dashed."""
    from bounding.studies.animation import pose

    sim = gait.simulated(gait.period / samples)
    for k, (t, name) in enumerate(sim.events):
        i = min(int(np.searchsorted(sim.t, t, side="right")), len(sim.t) - 1)  # the first sample after it
        st = tuple(int(v) for v in sim.stance[i])
        body, hips, feet = pose(gait, sim.X[i], st)
        shift = np.array([k - sim.X[i][0], 0.0])
        body, hips, feet = body + shift, hips + shift, feet + shift
        ax.plot(body[:, 0], body[:, 1], "-", color="k", lw=2.5)
        for leg, color in enumerate(("tab:orange", "tab:blue")):
            ax.plot([hips[leg][0], feet[leg][0]], [hips[leg][1], feet[leg][1]], color=color,
                    ls="-" if st[leg] else "--", lw=1.5)
        ax.text(k, float(np.max(body[:, 1])) + 0.08, f"{name.replace('_', ' ')}\nt = {t:.3f} s", ha="center",
                fontsize=7)
    ax.axhline(0.0, color="saddlebrown", lw=1.5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_yticks([0.0, 0.25, 0.5])
    ax.set_xticks([])
    ax.set_xlabel("the stick figure at each event, 1 m apart (hind leg orange, fore blue; stance solid, swing dashed)")


def plot_orbit(orbit, path, samples: int = 400):
    """The flexible body orbit's picture (module doc) written atomically to path; the path."""
    plt = figure_io.plt()
    df = orbit.trajectory(samples)
    t = df["t"].to_numpy()
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    axes[0].plot(t, df["y"], color="k")
    axes[0].set_ylabel("COM height y [m]")
    axes[1].plot(t, df["theta"], color="tab:orange", label="theta (each body's pitch)")
    axes[1].plot(t, 2 * df["theta"], "k--", label="bend 2 theta")
    axes[1].set_ylabel("angle [rad]")
    axes[1].legend(fontsize=8)
    axes[2].plot(t, df["feet_height"], color="tab:blue")
    axes[2].axhline(0.0, color="saddlebrown", lw=1.5)
    axes[2].set_ylabel("feet above the ground -r(q) [m]")
    axes[2].set_xlabel("time from the touchdown [s]")
    for ax in axes:
        for edge in (0.0, orbit.period):
            ax.axvline(edge, color="red", lw=1, alpha=0.6)
        ax.grid(alpha=0.3)
    fig.suptitle(f"flexible body orbit at k_t = {orbit.kt:g} N m/rad, n = {orbit.n}, E = {orbit.energy:.4g} J, period "
                 f"{orbit.period:.4g} s\nred: the impacts, each with impulse {orbit.impulse:.4g} N s "
                 f"({orbit.stability})",
                 fontsize=9)
    fig.tight_layout()
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return figure_io.save(plt, fig, path.parent, path.stem, list(df.columns), df.itertuples(index=False))
