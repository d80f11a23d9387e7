"""A gait or a flexible body orbit as an animation. A gait: the two bodies and their joint (one body for the
rigid model), the spring legs (compressing in stance, at their touchdown angles in flight), the ground, each
stance leg's GRF as an arrow to scale, the phase and the time, over `strides` strides of the event-located
simulation (1 ms steps). An orbit (Fig. 1(b)): the two bodies, the joint and the rigid legs over `periods`
periods of its flow.
Written as a GIF by Matplotlib's Pillow writer (no system tool), or as MP4 where ffmpeg is present."""
from __future__ import annotations

import math
import os
import pathlib
import shutil

import numpy as np

from bounding.studies import figure_io

PHASE = {(0, 0): "flight", (1, 0): "hind stance", (0, 1): "fore stance", (1, 1): "double stance"}
ARROW = 0.25  # m: the arrow of the larger peak GRF; the others to the same scale
COILS = 6


def _spring(a, b, width=0.02):
    """A zigzag from a to b (COILS turns): the leg's spring, its pitch shortening as it compresses."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    n = np.array([-d[1], d[0]]) / (np.linalg.norm(d) or 1.0)
    s = np.linspace(0, 1, 2 * COILS + 3)
    side = np.r_[0, [(-1) ** k for k in range(2 * COILS + 1)], 0] * width
    return a[:, None] + np.outer(d, s) + np.outer(n, side)


def frames(gait, strides=3, fps=30, speed=0.25, h=1e-3) -> dict:
    """The animation's data at each frame: t, the body's points, hips, feet, stance flags, GRF, phase name
    (the event-located simulation sampled every h, the frame at the last sample not after its time)."""
    from bounding.gait.simulate import simulate

    sim = simulate(gait.apex_state(), gait.w[1:3], gait.kt, gait.params, gait.model, t_max=3.0 * strides + 1, h=h,
                   asymmetric=gait.asymmetric, strides=strides * gait.strides)
    T = float(sim.t[-1])
    times = np.arange(0.0, T, speed / fps)
    idx = np.clip(np.searchsorted(sim.t, times, side="right") - 1, 0, len(sim.t) - 1)
    out = {"t": times, "body": [], "hips": [], "feet": [], "stance": [], "grf": [], "phase": []}
    for i in idx:
        st = tuple(int(v) for v in sim.stance[i])
        body, hips, feet = pose(gait, sim.X[i], st)
        out["body"].append(body)
        out["hips"].append(hips)
        out["feet"].append(feet)
        out["stance"].append(st)
        out["grf"].append(sim.grf[i].reshape(2, 2) * np.array(st)[:, None])
        out["phase"].append(PHASE[st])
    out["period"], out["events"] = gait.period, [(float(t), name) for t, name in sim.events]
    out["x_range"] = (min(float(np.min(f[:, 0])) for f in out["feet"]) - 0.3,
                      max(float(np.max(b[:, 0])) for b in out["body"]) + 0.3)
    return out


def pose(gait, X, stance):
    """(body polyline hind hip - joint - fore hip (hip - COM - hip for the rigid body), hips, feet) of the gait's
    model at the state X (with the stance feet's contact points) and stance flags."""
    mdl, p, prm = gait.dynamics, gait.p, gait.params
    legs = mdl.leg_lengths(prm)
    hips = np.array(mdl.guard(X, p, gait.w[1:3])[2]).ravel().reshape(2, 2)
    feet = np.array([[X[mdl.nx + k], 0.0] if stance[k] else
                     hips[k] + legs[k] * np.array([math.sin(gait.w[1 + k]), -math.cos(gait.w[1 + k])])
                     for k in range(2)])
    c = X[:2]
    if gait.model != "flexible":
        return np.array([hips[0], c, hips[1]]), hips, feet
    m1, m2 = (prm.m1 or prm.m), (prm.m2 or prm.m)
    L1, L2 = (prm.L1 or prm.L), (prm.L2 or prm.L)
    e1, e2 = (np.array([math.cos(X[k]), math.sin(X[k])]) for k in (2, 3))
    joint = c + (m1 * L1 * e1 - m2 * L2 * e2) / (m1 + m2)
    return np.array([hips[0], joint, hips[1]]), hips, feet


def writable(path) -> pathlib.Path:
    """The output path, or a ValueError: a .gif (Pillow), or a .mp4 where ffmpeg is present."""
    path = pathlib.Path(path)
    if path.suffix.lower() not in (".gif", ".mp4"):
        raise ValueError(f"--out must end in .gif or .mp4, got {str(path)!r}")
    if path.suffix.lower() == ".mp4" and shutil.which("ffmpeg") is None:
        raise ValueError("--out: MP4 needs ffmpeg, which this machine does not have: give a .gif (Pillow) instead")
    return path


def animate_gait(gait, path, strides=3, fps=30, speed=0.25) -> dict:
    """The gait's animation (module doc) written atomically to path (.gif, or .mp4 with ffmpeg); returns
    {path, frames, size, writer} and the frame data (`frames`)."""
    if not gait.found:
        raise ValueError(f"no animation of a gait that was not found ({gait.message})")
    path = writable(path)
    data = frames(gait, strides, fps, speed)
    plt = figure_io.plt()
    top = max(float(np.max(b[:, 1])) for b in data["body"]) + 0.15
    peak = max(max(gait.peak_grf), 1e-9)
    fig, ax, body, joint, springs, label = _stage(plt, (8, 3.6), data["x_range"], max(top, ARROW + 0.1), 1.5)
    arrows = []
    ax.set_title(f"{gait.model} gait, k_t = {gait.kt:g} N m/rad, E0 = {gait.E0:g} J, xdot = {gait.xdot:g} m/s "
                 f"(x{speed:g} speed; arrows: GRF, {peak:.0f} N = {ARROW} m)", fontsize=9)

    def draw(k):
        for a in arrows:
            a.remove()
        arrows.clear()
        b, feet, hips = data["body"][k], data["feet"][k], data["hips"][k]
        body.set_data(b[:, 0], b[:, 1])
        joint.set_data([b[1, 0]], [b[1, 1]])
        for leg in range(2):
            zig = _spring(hips[leg], feet[leg])
            springs[leg].set_data(zig[0], zig[1])
            F = data["grf"][k][leg] * ARROW / peak
            if data["stance"][k][leg] and np.hypot(*F) > 1e-6:
                arrows.append(ax.arrow(feet[leg][0], 0.0, F[0], F[1], width=0.006, color="red",
                                       length_includes_head=True))
        label.set_text(f"t = {data['t'][k]:.3f} s  {data['phase'][k]}")
        return [body, joint, *springs, label, *arrows]

    return _written(plt, fig, draw, path, fps, data)


def _stage(plt, size, x_range, top, leg_width):
    """(fig, ax, body line, joint marker, the two legs' lines, the time label) of an animation: the ground at
    y = 0, x in x_range, y up to top, equal scales."""
    fig, ax = plt.subplots(figsize=size, dpi=80)
    ax.set_xlim(*x_range)
    ax.set_ylim(-0.05, top)
    ax.set_aspect("equal")
    ax.axhline(0.0, color="saddlebrown", lw=2)
    body, = ax.plot([], [], "-", color="k", lw=4, solid_capstyle="round")
    joint, = ax.plot([], [], "o", color="w", mec="k", ms=7)
    legs = [ax.plot([], [], "-", color=c, lw=leg_width)[0] for c in ("tab:orange", "tab:blue")]
    label = ax.text(0.01, 0.97, "", transform=ax.transAxes, va="top", fontsize=9, family="monospace")
    ax.set_xlabel("x [m]")
    return fig, ax, body, joint, legs, label


def _written(plt, fig, draw, path: pathlib.Path, fps: int, data: dict) -> dict:
    """The animation of draw(k) over data's frames written atomically to path; {path, frames, size, writer, data}."""
    from matplotlib import animation

    anim = animation.FuncAnimation(fig, draw, frames=len(data["t"]), blit=False)
    writer = animation.PillowWriter(fps=fps) if path.suffix.lower() == ".gif" else animation.FFMpegWriter(fps=fps)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.stem}.part{path.suffix}"  # the writers read the format from the suffix
    try:
        anim.save(str(tmp), writer=writer)
        os.replace(tmp, path)  # whole or not at all
    finally:
        tmp.unlink(missing_ok=True)
        size = fig.get_size_inches() * fig.dpi
        plt.close(fig)
    return {"path": str(path), "frames": len(data["t"]), "size": [int(size[0]), int(size[1])],
            "writer": type(writer).__name__, "data": data}


def orbit_frames(orbit, periods=3, fps=30, speed=0.25) -> dict:
    """The flexible body orbit's frames (Fig. 1(b)): each body's hip, COM and the joint, the legs (rigid, vertical,
    below the hips), about every speed / fps s over `periods` periods (a whole number of frames a period, the
    first at its touchdown t = k T, where the feet are on the ground), from the orbit's own flow (Orbit.sample)."""
    T = orbit.period
    per = max(1, round(T * fps / speed))  # frames a period, each period's first at its touchdown
    k = np.arange(periods * per)
    times, phase = T * k / per, T * (k % per) / per
    q = orbit.sample(phase)
    prm = orbit.params
    L, leg = prm.L, prm.l
    out = {"t": times, "body": [], "feet": [], "impact": []}
    for (y, theta, _, _), tau in zip(q, phase):
        c, s = math.cos(theta), math.sin(theta)
        hind_hip, fore_hip = np.array([-2 * L * c, y + L * s]), np.array([2 * L * c, y + L * s])
        joint = np.array([0.0, y - L * s])
        out["body"].append(np.array([hind_hip, [-L * c, y], joint, [L * c, y], fore_hip]))
        out["feet"].append(np.array([hind_hip - [0.0, leg], fore_hip - [0.0, leg]]))
        out["impact"].append(bool(tau == 0.0))  # the touchdown (the impact map's state after it)
    out["period"] = T
    return out


def animate_orbit(orbit, path, periods=3, fps=30, speed=0.25) -> dict:
    """The flexible body orbit's animation (orbit_frames) written atomically to path (.gif, or .mp4 with
    ffmpeg); {path, frames, size, writer, data}."""
    if not orbit.found:
        raise ValueError(f"no animation of an orbit that was not found ({orbit.message})")
    path = writable(path)
    data = orbit_frames(orbit, periods, fps, speed)
    plt = figure_io.plt()
    top = max(float(np.max(b[:, 1])) for b in data["body"]) + 0.1
    half = 2 * orbit.params.L + 0.25
    fig, ax, body, joint, legs, label = _stage(plt, (6, 4), (-half, half), top, 2)
    ax.set_title(f"flexible body orbit, k_t = {orbit.kt:g} N m/rad, n = {orbit.n}, E = {orbit.energy:.1f} J, "
                 f"T = {orbit.period:.3f} s (x{speed:g} speed)", fontsize=9)

    def draw(k):
        b, feet = data["body"][k], data["feet"][k]
        body.set_data(b[:, 0], b[:, 1])
        joint.set_data([b[2, 0]], [b[2, 1]])
        for i in range(2):
            legs[i].set_data([b[4 * i, 0], feet[i, 0]], [b[4 * i, 1], feet[i, 1]])
        label.set_text(f"t = {data['t'][k]:.3f} s  {'impact' if data['impact'][k] else 'flight'}")
        return [body, joint, *legs, label]
    return _written(plt, fig, draw, path, fps, data)

