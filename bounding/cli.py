"""`bounding`: the command line. Exit 0 when the requested result succeeded, 2 on invalid input, 3 when a
solve did not succeed (not converged, off the requested family, or not admissible: the JSON is still
printed, with `success`, `status`, `message` and `violations` saying why). A family exits 0 when at
least one member was found (orbits) or succeeded (gaits), and names the others on stderr; 3 otherwise."""
from __future__ import annotations

import argparse
import json
import math
import sys

from bounding.parameters import Parameters


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own errors: exit 2 with one line, like ours
        print(f"bounding: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _add_params(p, leg=False):
    g = p.add_argument_group("model parameters (default: the paper's, Sec. II-A)")
    for name, unit in (("m", "kg"), ("J", "kg m^2"), ("L", "m"), ("l", "m"), ("g", "m/s^2")):
        g.add_argument(f"--{name}", type=float, default=None, help=f"{name} [{unit}]")
    if leg:
        g.add_argument("--k-leg", type=float, default=None, dest="k_leg", help="k_leg [N/m]")
    p.add_argument("--json", action="store_true", help="print JSON")


def _gait_args(p):
    p.add_argument("--E0", type=float, required=True, help="E_0 = 2 m g y_c(0) + 2 k_t theta1(0)^2 [J]")
    p.add_argument("--xdot", type=float, required=True, help="xdot_c(0) at the apex [m/s]")
    p.add_argument("--thetadot", type=float, required=True, help="thetadot1(0) at the apex [rad/s]")
    p.add_argument("--model", choices=("flexible", "rigid"), default="flexible")


def _params(args) -> Parameters:
    return Parameters().replace(m=args.m, J=args.J, L=args.L, l=args.l, g=args.g, k_leg=getattr(args, "k_leg", None))


def parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="bounding", description=__doc__)
    ap.add_argument("--debug", action="store_true", help="show the traceback of an unexpected error")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("approx", help="the approximate periodic solution (17) for (k_t, n, phi)")
    p.add_argument("--kt", type=float, required=True)
    p.add_argument("--n", type=int, default=1)
    p.add_argument("--phi", type=float, required=True)
    _add_params(p)

    p = sub.add_parser("orbit", help="a periodic orbit of the nonlinear model (1)-(3)")
    p.add_argument("--kt", type=float, required=True)
    p.add_argument("--n", type=int, default=1)
    anchor = p.add_mutually_exclusive_group(required=True)
    anchor.add_argument("--phi", type=float)
    anchor.add_argument("--energy", type=float)
    anchor.add_argument("--apex-height", type=float, dest="apex_height")
    anchor.add_argument("--period", type=float)
    p.add_argument("--impact", choices=("paper", "lagrangian"), default="paper")
    p.add_argument("--sensitivities", action="store_true", help="add d(output)/d(parameter) at the fixed anchor")
    _add_params(p)

    p = sub.add_parser("thresholds", help="phi_E (22) and phi_Gamma (25)")
    _add_params(p)

    p = sub.add_parser("family", help="nonlinear orbits along k_t at fixed energy (Fig. 4)")
    p.add_argument("--n", type=int, default=1)
    p.add_argument("--energy", type=float, required=True)
    p.add_argument("--kt-min", type=float, required=True, dest="kt_min")
    p.add_argument("--kt-max", type=float, required=True, dest="kt_max")
    p.add_argument("--points", type=int, default=50)
    p.add_argument("--impact", choices=("paper", "lagrangian"), default="paper")
    p.add_argument("--special-points", action="store_true", dest="special_points",
                   help='print {"members": [...], "special_points": [...]}: folds, Floquet crossings, grazing and '
                        "branch ends, located on the traced curve")
    _add_params(p)

    p = sub.add_parser("gait", help="a periodic gait of the bounding gait model (Sec. IV-C)")
    p.add_argument("--kt", type=float, required=True)
    _gait_args(p)
    _add_params(p, leg=True)

    p = sub.add_parser("gait-family", help="periodic gaits along a k_t grid (Fig. 7)")
    p.add_argument("--kt-min", type=float, required=True, dest="kt_min")
    p.add_argument("--kt-max", type=float, required=True, dest="kt_max")
    p.add_argument("--points", type=int, default=10)
    p.add_argument("--special-points", action="store_true", dest="special_points",
                   help='print {"members": [...], "special_points": [...]}: folds and branch ends located on the '
                        "traced curve, Floquet crossings between members")
    _gait_args(p)
    _add_params(p, leg=True)

    p = sub.add_parser("figures", help="Figs. 2-7 as PNG with the CSV behind each")
    p.add_argument("--out", default="figures")
    p.add_argument("--quick", action="store_true", help="coarse grids, Floquet crossings of the gait families not "
                                                        "located (the test suite's preview)")
    p.add_argument("--only", type=int, nargs="+", choices=range(2, 8), default=list(range(2, 8)), metavar="K",
                   help="draw only these of Figs. 2-7 (default: all)")
    _add_params(p)
    return ap


def _clean(obj):
    """JSON has no NaN or infinity: those become null."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


def _print(obj, as_json):
    if as_json:
        print(json.dumps(_clean(obj), indent=2))
    else:
        items = obj if isinstance(obj, list) else obj.get("members", [obj]) + obj.get("special_points", [])
        for item in items:
            print("  ".join(f"{k}={v}" for k, v in item.items()))


def _fail(result) -> int:
    """One line on stderr for a result that did not succeed; the exit code 3."""
    print(f"bounding: {result.status.label}: {result.message} (residual {result.residual:.3g})", file=sys.stderr)
    return 3


def _special(points) -> list:
    return [dict(sp, member=sp["member"].as_dict() if hasattr(sp["member"], "as_dict") else sp["member"])
            for sp in points]


def run(args) -> int:
    from bounding import approx as AP
    from bounding.orbit import sensitivities, solve_orbit

    params = _params(args)
    code = 0
    if args.command == "approx":
        _print(AP.approx(args.kt, args.n, args.phi, params).as_dict(), args.json)
    elif args.command == "orbit":
        orbit = solve_orbit(args.kt, args.n, phi=args.phi, energy=args.energy, apex_height=args.apex_height,
                            period=args.period, impact=args.impact, params=params, raise_on_failure=False)
        out = orbit.as_dict()
        if args.sensitivities and orbit.found:
            out["sensitivities"] = sensitivities(orbit)
        _print(out, args.json)
        code = 0 if orbit.success else _fail(orbit)
    elif args.command == "thresholds":
        _print(AP.thresholds(params), args.json)
    elif args.command == "family":
        from bounding.family import family

        fam = family(args.n, energy=args.energy, kt_min=args.kt_min, kt_max=args.kt_max, points=args.points,
                     impact=args.impact, params=params, progress=True)
        rows = [dict(o.as_dict(), branch=o.branch) for o in fam.orbits]
        if fam.missing:
            print(f"bounding: no orbit of n = {args.n} at energy {args.energy} for {len(fam.missing)} of "
                  f"{args.points} k_t values (first {fam.missing[0]:.6g})", file=sys.stderr)
        _print({"members": rows, "special_points": _special(fam.special_points)} if args.special_points else rows,
               args.json)
        code = 0 if rows else 3
    elif args.command == "gait":
        from bounding.gait import solve_gait

        gait = solve_gait(args.kt, args.E0, args.xdot, args.thetadot, params=params, model=args.model, progress=True,
                          raise_on_failure=False)
        _print(gait.as_dict(), args.json)
        code = 0 if gait.success else _fail(gait)
    elif args.command == "gait-family":
        from bounding.gait import gait_family

        fam = gait_family(args.E0, args.xdot, args.thetadot, kt_min=args.kt_min, kt_max=args.kt_max,
                          points=args.points, params=params, model=args.model, progress=True)
        for g in fam.members:
            if not g.success:
                print(f"bounding: no periodic gait at k_t = {g.kt:.6g}: {g.message}", file=sys.stderr)
        rows = [g.as_dict() for g in fam.members]
        _print({"members": rows, "special_points": _special(fam.special_points)} if args.special_points else rows,
               args.json)
        code = 0 if any(g.success for g in fam.members) else 3
    elif args.command == "figures":
        from bounding.figures import make_all

        for path in make_all(args.out, params, quick=args.quick, which=tuple(args.only)):
            print(path)
    return code


FLAGS = {"k_t": "--kt", "kt_min": "--kt-min", "kt_max": "--kt-max", "points": "--points", "n": "--n", "phi": "--phi",
         "energy": "--energy", "apex_height": "--apex-height", "period": "--period", "E0": "--E0", "xdot": "--xdot",
         "thetadot": "--thetadot", "k_leg": "--k-leg", "m": "--m", "J": "--J", "L": "--L", "l": "--l", "g": "--g"}


def _as_typed(message: str) -> str:
    """A refusal in the flag's own spelling: 'k_t must be ...' -> '--kt must be ...'."""
    name, _, rest = message.partition(" ")
    return f"{FLAGS[name]} {rest}" if name in FLAGS and rest.startswith("must") else message


def _check_out(args):
    """--out must be a folder that exists or can be made (refused before any work)."""
    import os
    import pathlib

    out = pathlib.Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out must be a folder, got the file {args.out!r}")
    parent = next((q for q in [out, *out.parents] if q.exists()), pathlib.Path("."))
    if not parent.is_dir() or not os.access(parent, os.W_OK):
        raise ValueError(f"--out must be a writable folder, got {args.out!r}")


MAX_POINTS = {"family": 10_000, "gait-family": 1_000}


class Terminated(BaseException):
    """SIGTERM, raised where the process is, so that the same clean-up as for Ctrl-C runs."""


def _on_sigterm(signum, frame):
    raise Terminated()


def main(argv=None) -> int:
    from bounding.orbit import ConvergenceError

    import signal
    import threading
    import warnings

    import numpy as np

    args = parser().parse_args(argv)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _on_sigterm)
    warnings.simplefilter("ignore", RuntimeWarning)  # results are checked; numpy's warnings are not answers
    np.seterr(all="ignore")
    try:
        if args.command in MAX_POINTS and not 1 <= args.points <= MAX_POINTS[args.command]:
            raise ValueError(f"points must be in [1, {MAX_POINTS[args.command]}], got {args.points}")
        if args.command == "figures":
            _check_out(args)
        return run(args)
    except ValueError as exc:
        print(f"bounding: invalid input: {_as_typed(str(exc))}", file=sys.stderr)
        return 2
    except ConvergenceError as exc:
        print(f"bounding: not converged: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("bounding: interrupted (Ctrl-C); nothing half-written is left", file=sys.stderr)
        return 130
    except Terminated:
        print("bounding: terminated (SIGTERM); nothing half-written is left", file=sys.stderr)
        return 143
    except Exception as exc:  # noqa: BLE001 - one line, never a traceback, unless asked for
        if getattr(args, "debug", False):
            raise
        print(f"bounding: unexpected error: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''} "
              "(rerun with --debug for the traceback)", file=sys.stderr)
        return 3


if __name__ == "__main__":
    raise SystemExit(main())
