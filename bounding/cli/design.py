"""The commands of design, bifurcation analysis and pictures: `bounding optimize` (bounding.studies.optimize),
`bounding curves` (bounding.flexible.curves, bounding.gait.curves), `bounding animate gait` and `bounding plot gait` (bounding.studies.gait_plot)."""
from __future__ import annotations

import sys


def optimize(args, params, _print) -> int:
    """`bounding optimize`; _print(obj, as_json) is the command line's printer."""
    from bounding.studies.optimize import optimize, parse_constraint

    vary = tuple(v.strip() for v in args.vary.split(",") if v.strip())
    bounds = {}
    for item in filter(None, (s.strip() for s in args.bounds.split(","))):
        name, _, span = item.partition("=")
        try:
            lo, hi = (float(v) for v in span.split(":"))
        except ValueError:
            raise ValueError(f"--bounds takes NAME=LO:HI,... (e.g. kt=50:1000), got {item!r}") from None
        bounds[name.strip()] = (lo, hi)
    if set(bounds) - set(vary):
        raise ValueError(f"--bounds names {', '.join(sorted(set(bounds) - set(vary)))}, which --vary does not")
    if args.model == "rigid" and "kt" in vary:
        raise ValueError("--vary kt: the rigid body has no spine spring; vary k_leg")
    if (args.thetadot is None) == (args.thetadot_ratio is None):
        raise ValueError("give --thetadot or --thetadot-ratio (one of them)")
    thetadot = args.thetadot if args.thetadot is not None else args.thetadot_ratio * args.xdot
    design = optimize(E0=args.E0, xdot=args.xdot, thetadot=thetadot, vary=vary, bounds=bounds,
                      objective=args.objective, params=params, model="rigid" if args.model == "rigid" else "flexible",
                      starts=args.starts, scan_points=args.scan_points,
                      max_floquet=None if args.constraint is None else parse_constraint(args.constraint))
    out = design.as_dict()
    if args.json:
        _print(out, True)
    else:
        print(design.message)
        print(f"{design.iterations} SLSQP iterations, {design.evaluations} gait solves with their gradients, from "
              + "; ".join(", ".join(f"{k} = {v:.6g}" for k, v in s.items()) for s in design.starts)
              + (" (the last along the branch's end)" if design.along_end else ""))
    if not design.success:
        print(f"bounding: {design.status}: {design.message}", file=sys.stderr)
    return 0 if design.success else 3


def _curves_of(args, params):
    """(SpecialCurves, the second parameter's key, its unit) of `bounding curves`' model and plane."""
    over = args.over.split(",")[1]
    kinds = tuple(k.strip() for k in args.kinds.split(",")) if args.kinds else None
    if isinstance(args.k_leg, tuple) != (over == "k_leg"):
        raise ValueError("--k-leg is the box A:B with --over kt,k_leg, and one number otherwise" if over != "k_leg"
                         else "--over kt,k_leg needs the box in the leg stiffness: --k-leg A:B (N/m)")
    if args.model == "flexible":
        from bounding.flexible.curves import KINDS, special_curves

        if over in ("xdot", "k_leg"):
            raise ValueError(f"--over kt,{over} is for the gait models (--model gait or rigid): the flexible body "
                             f"has no {'forward speed' if over == 'xdot' else 'legs'}")
        if not isinstance(args.E0, tuple):
            raise ValueError(f"--E0 must be a range A:B with --over {args.over}, got {args.E0:g}")
        return special_curves(args.n, kt=args.kt, energy=args.E0, kinds=kinds or KINDS, seeds=args.seeds,
                              impact=args.impact, params=params), "energy", "J"
    from bounding.gait.curves import KINDS, gait_curves

    plane = "E0" if over == "energy" else over  # the second parameter; the others it holds fixed
    span_flag, span = {"E0": ("--E0", args.E0), "xdot": ("--xdot", args.xdot), "k_leg": ("--k-leg", args.k_leg)}[plane]
    fixed = {"E0": {"xdot": args.xdot}, "xdot": {"E0": args.E0}, "k_leg": {"E0": args.E0, "xdot": args.xdot}}[plane]
    if not isinstance(span, tuple):
        raise ValueError(f"{span_flag} must be a range A:B with --over {args.over}, got "
                         f"{'nothing' if span is None else format(span, 'g')}")
    if plane == "k_leg":
        from bounding.parameters import DOMAIN

        lower, upper, _ = DOMAIN["k_leg"]
        if not lower <= span[0] < span[1] <= upper:
            raise ValueError(f"--k-leg must be a range A:B with {lower:g} <= A < B <= {upper:g} N/m, got "
                             f"{span[0]:g}:{span[1]:g}")
    for name, value in fixed.items():
        if value is None or isinstance(value, tuple):
            raise ValueError(f"--{name} must be one number with --over {args.over}"
                             + ("" if value is None else f", got {value[0]:g}:{value[1]:g}"))
    if args.thetadot is not None and args.thetadot_ratio is not None:
        raise ValueError("give --thetadot or --thetadot-ratio, not both")
    if plane == "xdot" and args.thetadot is not None:
        raise ValueError("--over kt,xdot keeps thetadot1(0) / xdot_c(0) fixed: give --thetadot-ratio, not --thetadot")
    common = dict(kt=args.kt, over=plane, span=span, thetadot=args.thetadot, thetadot_ratio=args.thetadot_ratio,
                  kinds=kinds or KINDS, seeds=args.seeds, params=params,
                  model="rigid" if args.model == "rigid" else "flexible")
    return gait_curves(**common, **fixed), plane, {"E0": "J", "xdot": "m/s", "k_leg": "N/m"}[plane]


def curves(args, params, _print) -> int:
    """`bounding curves`; _print(obj, as_json) is the command line's printer."""
    curves, key, unit = _curves_of(args, params)
    out = curves.as_dict()
    name = {"energy": "E", "E0": "E0", "xdot": "xdot", "k_leg": "k_leg"}[key]
    if args.json:
        _print(out, True)
    else:
        for c in out["curves"]:
            a, b = c["points"][0], c["points"][-1]
            print(f"{c['kind']:<11} {len(c['points']):>3} points from (k_t {a['kt']:.6g}, {name} {a[key]:.6g}) to "
                  f"(k_t {b['kt']:.6g}, {name} {b[key]:.6g}); ends: {'; '.join(e['reason'] for e in c['ends'])}"
                  + "".join(f"; {p['kind']} at (k_t {p['kt']:.6g}, {name} {p[key]:.6g})" for p in c["codim2"]))
    for s in out["unfollowed"]:
        print(f"bounding: the {s['kind']} at k_t = {s['kt']:.6g}, {name} = {s[key]:.6g} {unit} was not continued: "
              f"{s['reason']}", file=sys.stderr)
    if not out["curves"] and args.model == "rigid":
        print(f"bounding: no special point in the rigid body's k_t families at the {args.seeds} seed values: its "
              "gaits do not depend on k_t (no spine spring), so nothing along k_t folds, ends or crosses; its special "
              f"points in this plane would be lines of constant {name}, which k_t families do not seed",
              file=sys.stderr)
    elif not out["curves"]:
        print(f"bounding: no special point of the kinds asked in the families at the {args.seeds} seed values "
              "inside the box", file=sys.stderr)
    return 0 if out["curves"] else 3


def _drawn_gait(args, params):
    """The gait `plot gait` and `animate gait` draw (k_t optional for the rigid body), or None after saying why
    there is none."""
    from bounding.gait import solve_gait
    from bounding.gait.solve import REFERENCE_KT

    kt = args.kt if args.kt is not None else (REFERENCE_KT if args.model == "rigid" else None)
    if kt is None:
        raise ValueError("--kt is required for --model flexible (the rigid body has no spine spring)")
    gait = solve_gait(kt, args.E0, args.xdot, args.thetadot, params=params, model=args.model, raise_on_failure=False)
    if not gait.found:
        print(f"bounding: {gait.status.label}: no gait to draw: {gait.message}", file=sys.stderr)
        return None
    return gait


def control(args, params, _print) -> int:
    """`bounding control`: the controller and its closed-loop simulations; exit 3 where there is no gait or it
    is not stabilised."""
    import numpy as np

    from bounding.gait.control import control as design

    gait = _drawn_gait(args, params)
    if gait is None:
        return 3
    Q = None if args.Q is None else np.diag(args.Q)
    size = (2 * gait.dynamics.nq - 3)  # the energy level's dimension on the apex section
    if Q is not None and len(args.Q) != size:
        raise ValueError(f"--Q must be {size} comma-separated numbers for --model {args.model} (the energy level's "
                         f"directions), got {len(args.Q)}")
    if (args.Q is not None and min(args.Q) < 0) or (args.R is not None and min(args.R) <= 0):
        raise ValueError("--Q must be >= 0 and --R > 0 (LQR weights)")
    try:
        out = design(gait, Q=Q, R=None if args.R is None else np.diag(args.R))
    except ValueError as exc:  # found while working: the gait has no linear controller
        print(f"bounding: no controller: {exc}", file=sys.stderr)
        return 3
    result = out.as_dict()
    if not args.json:  # the table: each direction's largest converging perturbation, not the 50-stride series
        result["basin"] = [b["largest_converging"] for b in result["basin"]]
        result["commanded_touchdown_angles"] = f"{len(result['commanded_touchdown_angles'])} strides (--json lists them)"
    _print(result, args.json)
    if not out.success:
        print(f"bounding: {out.message}", file=sys.stderr)
    return 0 if out.success else 3


def plot(args, params, _print) -> int:
    """`bounding plot gait` / `plot orbit`: the picture, or exit 3 with the reason where there is none to draw."""
    from bounding.studies import gait_plot

    if args.subject == "orbit":
        orbit = _drawn_orbit(args, params)
        if orbit is None:
            return 3
        print(gait_plot.plot_orbit(orbit, args.out, args.samples))
        return 0
    gait = _drawn_gait(args, params)
    if gait is None:
        return 3
    print(gait_plot.plot_gait(gait, args.out, args.samples))
    return 0


def _drawn_orbit(args, params):
    """The orbit `plot orbit` and `animate orbit` draw, or None after saying why there is none."""
    from bounding.flexible.orbit import solve_orbit

    orbit = solve_orbit(args.kt, args.n, phi=args.phi, energy=args.energy, apex_height=args.apex_height,
                        period=args.period, impact=args.impact, params=params, raise_on_failure=False)
    if not orbit.found:
        print(f"bounding: {orbit.status.label}: no orbit to draw: {orbit.message}", file=sys.stderr)
        return None
    return orbit


def animate(args, params, _print) -> int:
    """`bounding animate gait` / `animate orbit`: the animation, or exit 3 with the reason where there is no
    gait or orbit."""
    if not 0.01 <= args.speed <= 10:
        raise ValueError(f"--speed must be a number in [0.01, 10], got {args.speed:g}")
    from bounding.studies import animation

    animation.writable(args.out)  # the suffix and its writer, before the gait is solved
    if args.subject == "orbit":
        orbit = _drawn_orbit(args, params)
        if orbit is None:
            return 3
        done = animation.animate_orbit(orbit, args.out, periods=args.strides, fps=args.fps, speed=args.speed)
    else:
        gait = _drawn_gait(args, params)
        if gait is None:
            return 3
        done = animation.animate_gait(gait, args.out, strides=args.strides, fps=args.fps, speed=args.speed)
    print(f"{done['path']} ({done['frames']} frames, {done['size'][0]} x {done['size'][1]}, {done['writer']})")
    return 0
