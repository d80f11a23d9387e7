"""The keyword API at the top (`import bounding as bd`): each function named as its CLI command, its keyword
arguments as the CLI's flags (`--kt` -> kt, `--E0` -> E0, `--k-leg` -> k_leg, `--D1` -> D1), the model's
parameters among them; the arguments after the first few are keyword-only. Every answer carries its
evidence (`success`, `status`, `message`, residual) and is returned, not raised, as SciPy's are.

    bd.solve_orbit(kt=500, energy=250)                       # Fig. 1(b), (1)-(3)
    bd.orbit_family(n=1, energy=300, kt_min=20, kt_max=1000, points=50)
    bd.solve_gait(kt=250, E0=300, xdot=1.0, thetadot=-0.4)   # Fig. 1(a), Sec. IV-C
    bd.solve_gait(kt=98, E0=362.45, xdot=1.0, thetadot=0, m=18.8, J=0.53, L=0.29, l=0.67, g=9.8, D=0.06)
    bd.gait_family(E0=300, xdot=1.0, thetadot=-0.4, kt_min=50, kt_max=1000, points=11)
    bd.solve_gaits(kt=250, E0=300, xdot=1.0, thetadot=-0.4)  # every gait the multi-start search finds
    bd.atlas(model="flexible", n=1, energy="200:400:21", kt="20:1000:41", store="atlas.zarr")
"""
from __future__ import annotations

from bounding.parameters import PAPER, SIDES, Parameters

PARAMETER_KEYWORDS = ("m", "J", "L", "l", "k_leg", "g", *SIDES, "D", "D1", "D2")
"""The model parameters every function takes as keywords (the CLI's --m ... --D2)."""


def parameters(params: Parameters | None = None, **values) -> Parameters:
    """params (default the paper's, Sec. II-A) with the given model parameters replaced; a TypeError names a
    keyword that is none."""
    _only_parameters(values)
    return (params or PAPER).replace(**values)


def _only_parameters(values):
    unknown = sorted(set(values) - set(PARAMETER_KEYWORDS))
    if unknown:
        raise TypeError(f"unexpected keyword arguments {unknown}; the model parameters are {list(PARAMETER_KEYWORDS)}")


def solve_orbit(kt, n=1, *, phi=None, energy=None, apex_height=None, period=None, impact="paper", guess=None,
                params=None, **values):
    """The flexible body's periodic orbit at (k_t, n) picked by exactly one of phi, energy, apex_height, period
    (`bounding orbit`; bounding.flexible.orbit.solve_orbit)."""
    from bounding.flexible.orbit import solve_orbit as solve

    return solve(kt, n, phi=phi, energy=energy, apex_height=apex_height, period=period, impact=impact,
                 params=parameters(params, **values), guess=guess, raise_on_failure=False)


def orbit_family(n=1, *, energy=None, phi=None, kt_min, kt_max, points=50, impact="paper", params=None,
                 progress=False, **values):
    """The flexible body's orbits along a geometric k_t grid at fixed energy (Fig. 4) or phi (Fig. 3), with
    their special points (`bounding family`; bounding.flexible.family.family)."""
    from bounding.flexible.family import family

    return family(n, energy=energy, phi=phi, kt_min=kt_min, kt_max=kt_max, points=points, impact=impact,
                  params=parameters(params, **values), progress=progress)


def solve_gait(kt=None, E0=None, xdot=None, thetadot=None, *, model="flexible", guess=None, params=None,
               **values):
    """The bounding gait at (k_t, E0, xdot_c(0), thetadot1(0)) (`bounding gait`): the paper's branch member,
    or, with guess = (theta1(0), gamma1, gamma2), the user's own fixed point refined. kt may be left out for
    model="rigid" (no spine spring)."""
    from bounding.gait.multistart import refine_guess
    from bounding.gait.solve import REFERENCE_KT
    from bounding.gait.solve import solve_gait as solve

    if kt is None and model != "rigid":
        raise TypeError("solve_gait needs kt for model='flexible' (the rigid body has no spine spring)")
    kt = REFERENCE_KT if kt is None else kt
    p = parameters(params, **values)
    if guess is not None and not hasattr(guess, "segments"):
        return refine_guess(kt, E0, xdot, thetadot, guess, params=p, model=model)
    return solve(kt, E0, xdot, thetadot, params=p, model=model, guess=guess, raise_on_failure=False)


def solve_gaits(kt=None, E0=None, xdot=None, thetadot=None, *, model="flexible", max_gaits=10, params=None,
                progress=False, **values):
    """Every periodic gait the multi-start search finds at one point, sorted by period (`bounding gait
    --all`; bounding.gait.multistart)."""
    from bounding.gait.multistart import solve_gaits as solve
    from bounding.gait.solve import REFERENCE_KT

    if kt is None and model != "rigid":
        raise TypeError("solve_gaits needs kt for model='flexible' (the rigid body has no spine spring)")
    return solve(REFERENCE_KT if kt is None else kt, E0, xdot, thetadot, params=parameters(params, **values),
                 model=model, max_gaits=max_gaits, progress=progress)


def gait_family(E0, xdot, thetadot, *, kt_min, kt_max, points=10, model="flexible", params=None, progress=False,
                floquet_crossings=True, **values):
    """Gaits along a geometric k_t grid on one branch, with its special points (`bounding gait-family`, Fig. 7;
    bounding.gait.family)."""
    from bounding.gait.family import gait_family as family

    return family(E0, xdot, thetadot, kt_min=kt_min, kt_max=kt_max, points=points, params=parameters(params, **values),
                  model=model, progress=progress, floquet_crossings=floquet_crossings)


def switch_branch(special_point, *, kt_min=None, kt_max=None, members=5, params=None, progress=False, **values):
    """The branch born at a special point of a gait family (`gait-family --switch`; bounding.gait.switch): at a
    Floquet -1 crossing (special_point as in GaitFamily.special_points, or its JSON), the period-2 gaits at
    its touchdown angles, traced over [kt_min, kt_max] (default: half to twice its k_t); at a +1 crossing,
    whether another branch passes at its touchdown angles (switch.branched), with the evidence. At a crossing of a
    gait whose events are simultaneous (the hop), the branch that parts them (bounding.gait.parting; at a +1
    crossing traced over [kt_min, kt_max], default its k_t -+ 20 %). progress: a bar on a terminal naming the k_t
    the branch is traced to."""
    from bounding.gait.shooting import shoot
    from bounding.gait.switch import branched, period_doubled, traced_to
    from bounding.numerics.progress import progress as progress_bar

    if special_point.get("test") not in ("floquet_-1", "floquet_+1"):
        raise ValueError("switch_branch starts at a Floquet crossing (test 'floquet_-1': the period-2 branch; "
                         f"'floquet_+1': whether another branch passes), got test {special_point.get('test')!r}")
    m = special_point["member"]
    keys, state = m["apex_state_keys"], m["apex_state"]
    theta1 = state[keys.index("theta1")] if "theta1" in keys else 0.0
    p = parameters(params, **values)
    gait = shoot(m["kt"], m["E0"], m["xdot"], m["thetadot"], params=p, model=m["model"],
                 guess=(theta1, *m["touchdown_angles"]))
    if not gait.found:
        raise ValueError(f"no gait at k_t = {m['kt']:.6g}: {gait.message}")
    if special_point["test"] == "floquet_-1" and not any(abs(complex(v) + 1) < 1e-4 for v in gait.floquet):
        raise ValueError(f"no gait with a Floquet multiplier at -1 at k_t = {m['kt']:.6g}: {gait.message}")
    bar = progress_bar(1, "branch switching") if progress else None
    tell = None if bar is None else traced_to(bar, f"{special_point['test']} at k_t {gait.kt:.6g}")
    try:
        if special_point["test"] == "floquet_+1":
            out = branched(gait, at=special_point, kt_lo=kt_min, kt_hi=kt_max, members=members, on_point=tell)
        else:
            out = period_doubled(gait, kt_min or gait.kt / 2, kt_max or min(2 * gait.kt, 1e5), members,
                                 at=special_point, on_point=tell)
        if bar is not None:
            bar.update(1)
        return out
    finally:
        if bar is not None:
            bar.close()


def plot_gait(gait, path, samples=400):
    """A gait's own picture (PNG) with its trajectory as CSV beside it (`bounding plot gait`;
    bounding.studies.gait_plot.plot_gait)."""
    from bounding.studies.gait_plot import plot_gait as draw

    return draw(gait, path, samples)


def plot_orbit(orbit, path, samples=400):
    """A flexible body orbit's own picture (PNG) with its trajectory as CSV beside it (`bounding plot orbit`;
    bounding.studies.gait_plot.plot_orbit)."""
    from bounding.studies.gait_plot import plot_orbit as draw

    return draw(orbit, path, samples)


def animate_gait(gait, path, strides=3, fps=30, speed=0.25):
    """A gait's animation as a GIF (Pillow) or MP4 (ffmpeg) (`bounding animate gait`;
    bounding.studies.animation.animate_gait): {path, frames, size, writer, data}."""
    from bounding.studies.animation import animate_gait as draw

    return draw(gait, path, strides=strides, fps=fps, speed=speed)


def animate_orbit(orbit, path, periods=3, fps=30, speed=0.25):
    """A flexible body orbit's animation as a GIF (Pillow) or MP4 (ffmpeg) (`bounding animate orbit`;
    bounding.studies.animation.animate_orbit): {path, frames, size, writer, data}."""
    from bounding.studies.animation import animate_orbit as draw

    return draw(orbit, path, periods=periods, fps=fps, speed=speed)


def control(gait, Q=None, R=None):
    """A stride-to-stride controller of a found gait (`bounding control`; bounding.gait.control.control): the
    LQR gain on the touchdown angles, open- and closed-loop multipliers and the closed-loop simulations."""
    from bounding.gait.control import control as design

    return design(gait, Q=Q, R=R)


def open_atlas(path):
    """An atlas store as an xarray Dataset with units and long names (bounding.studies.atlas_store.open_atlas)."""
    from bounding.studies.atlas_store import open_atlas as opened

    return opened(str(path))


def optimize(*, E0, xdot, thetadot, vary="kt", bounds=None, objective="peak_grf", model="gait", starts=3,
             scan_points=12, constraint=None, params=None, **values):
    """The k_t (and k_leg) minimising a gait's peak GRF (magnitude or vertical), vertical impulse or largest
    Floquet modulus (`bounding optimize`; bounding.studies.optimize.optimize): vary as 'kt', 'kt,k_leg' or
    'kt,E0' (E0 with its bounds; the given E0 is where the search starts), bounds as {'kt': (50, 1000)},
    constraint as 'max_floquet<=1.5'."""
    from bounding.studies.optimize import optimize as run
    from bounding.studies.optimize import parse_constraint

    names = tuple(v.strip() for v in vary.split(",")) if isinstance(vary, str) else tuple(vary)
    return run(E0=E0, xdot=xdot, thetadot=thetadot, vary=names, bounds=bounds, objective=objective,
               params=parameters(params, **values), model="rigid" if model == "rigid" else "flexible", starts=starts,
               scan_points=scan_points, max_floquet=None if constraint is None else parse_constraint(constraint))


def special_curves(*, model="flexible", kt, E0=None, energy=None, xdot=None, thetadot=None, thetadot_ratio=None,
                   over="E0", n=1, kinds=None, seeds=3, impact="paper", params=None, **values):
    """Curves of special points (`bounding curves`): of the flexible body's k_t families over (k_t, E)
    (bounding.flexible.curves; kt and E0, or energy, as 'A:B' or (A, B)), or of the gait model's k_t
    branches (model "gait" or "rigid"; bounding.gait.curves) over (k_t, E0) at fixed xdot and thetadot (or
    thetadot_ratio), with over="xdot" over (k_t, xdot) at fixed E0 and thetadot_ratio (xdot 'A:B'), or with
    over="k_leg" over (k_t, k_leg) at fixed E0, xdot and thetadot (k_leg 'A:B', N/m: the design plane)."""
    def span(s):
        return tuple(float(v) for v in (s.split(":") if isinstance(s, str) else s))

    if (E0 is None) == (energy is None):
        raise TypeError("special_curves takes E0 or energy (the same axis), not both")
    E = E0 if E0 is not None else energy
    if model == "flexible":
        from bounding.flexible.curves import KINDS
        from bounding.flexible.curves import special_curves as curves

        return curves(n, kt=span(kt), energy=span(E), kinds=tuple(kinds or KINDS), seeds=seeds, impact=impact,
                      params=parameters(params, **values))
    if model not in ("gait", "rigid"):
        raise ValueError(f"special_curves: model must be 'flexible', 'gait' or 'rigid', got {model!r}")
    from bounding.gait.curves import KINDS, gait_curves

    if over == "k_leg":  # the box in k_leg, not the model's value; E0 and xdot fixed
        if "k_leg" not in values:
            raise TypeError("special_curves over='k_leg' takes k_leg='A:B' (N/m), the span of the leg stiffness")
        box, fixed = values.pop("k_leg"), {"E0": float(E), "xdot": float(xdot)}
    else:
        box, fixed = (E, {"xdot": float(xdot)}) if over == "E0" else (xdot, {"E0": float(E)})
    return gait_curves(kt=span(kt), over=over, span=span(box), thetadot=thetadot,
                       thetadot_ratio=thetadot_ratio, kinds=tuple(kinds or KINDS), seeds=seeds,
                       params=parameters(params, **values), model="rigid" if model == "rigid" else "flexible",
                       **fixed)


def _axis(value) -> str:
    """An atlas axis as the CLI takes it: 'A:B:K', or one value."""
    if isinstance(value, str):
        return value
    if isinstance(value, (tuple, list)):
        return ":".join(f"{float(v):.17g}" if i < 2 else str(int(v)) for i, v in enumerate(value))
    return f"{float(value):.17g}"


def atlas(*, model, store, kt, n=1, energy=None, phi=None, E0=None, xdot=None, thetadot=None, thetadot_ratio=None,
          impact="paper", workers=None, scheduler=None, progress=False, **values):
    """A design atlas over a grid of axes, on Dask, stored as Zarr, resumable (`bounding atlas`;
    bounding.studies.atlas.build). Axes as the CLI takes them: 'A:B:K' (K points from A to B), (A, B, K), or one value;
    kt is always an axis (log-spaced), and any model parameter keyword may be an axis too. Returns the
    summary {store, points, computed, skipped, failed, seconds, ...}."""
    from bounding.studies.atlas import build, spec_from_args
    from bounding.cli.main import parser
    from bounding.cli.parser import join_negative_values

    argv = ["atlas", "--model", model, "--store", str(store), "--kt", _axis(kt)]
    given = {"energy": energy, "phi": phi, "E0": E0, "xdot": xdot, "thetadot": thetadot,
             "thetadot-ratio": thetadot_ratio}
    for flag, value in given.items():
        if value is not None:
            argv += [f"--{flag}", _axis(value)]
    if model == "flexible":
        argv += ["--n", str(n), "--impact", impact]
    _only_parameters(values)
    for name, value in values.items():
        argv += [f"--{name.replace('_', '-')}", _axis(value)]
    try:
        args = parser().parse_args(join_negative_values(argv))
    except SystemExit:  # the parser has said why on stderr, in the CLI's words
        raise ValueError(f"invalid atlas arguments: {' '.join(argv[1:])}") from None
    return build(spec_from_args(args), str(store), workers=workers, scheduler=scheduler, progress=progress,
                 command="bounding.studies.atlas(" + ", ".join(argv[1:]) + ")")
