"""`bounding`: the command line. Exit 0 when the requested result succeeded, 2 on invalid input, 3 when a
solve did not succeed (not converged, off the requested family, or not admissible: the JSON is still
printed, with `success`, `status`, `message` and `violations` saying why, or a time or iteration budget was
spent). A family exits 0 when every grid point has a member, or some have and --partial was given; it names
the others on stderr."""
from __future__ import annotations

import errno
import json
import math
import sys

from bounding.cli.parser import build as _build_parser
from bounding.cli.parser import join_negative_values
from bounding.parameters import SIDES, Parameters


def parser():
    """The parser of every command (bounding.cli.parser), described by this module's docstring."""
    return _build_parser(__doc__)


def _params(args) -> Parameters:
    if args.command in ("atlas", "atlas-plot", "export-c"):
        return Parameters()  # the atlas reads its parameter axes itself; the C export takes p as an argument
    k_leg = getattr(args, "k_leg", None)  # a range A:B only for bounding curves --over kt,k_leg (its box)
    return Parameters().replace(m=args.m, J=args.J, L=args.L, l=args.l, g=args.g,
                                k_leg=None if isinstance(k_leg, tuple) else k_leg,
                                **{side: getattr(args, side, None) for side in SIDES + ("D", "D1", "D2")})


def _clean(obj):
    """JSON has no NaN or infinity: those become null."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


class OutputFailed(Exception):
    """Writing the answer to standard output failed for want of room (WRITE_FAILURES)."""


def _print(obj, as_json, columns=None):
    """JSON (the contract), or a readable table: one result as name / value / unit, a family one row per member."""
    try:
        print(_text(obj, as_json, columns))
        sys.stdout.flush()  # a full disk is met here, not in the interpreter's shutdown
    except OSError as exc:
        if exc.errno in WRITE_FAILURES:
            raise OutputFailed(exc.strerror) from exc
        raise


def _text(obj, as_json, columns=None) -> str:
    if as_json:
        return json.dumps(_clean(obj), indent=2)
    from bounding.cli import table

    if columns is None:
        return table.result_table(_clean(obj))
    members = obj if isinstance(obj, list) else obj["members"]
    text = table.family_table(_clean(members), columns)
    if isinstance(obj, dict):
        text += "\nspecial points:\n" + table.special_table(_clean(obj["special_points"]))
    return text


def _fail(result) -> int:
    """One line on stderr for a result that did not succeed; the exit code 3."""
    residual = "" if result.residual is None or not math.isfinite(result.residual) else \
        f" (residual {result.residual:.3g})"
    print(f"bounding: {result.status.label}: {result.message}{residual}", file=sys.stderr)
    return 3


def _special(points) -> list:
    return [dict(sp, member=sp["member"].as_dict() if hasattr(sp["member"], "as_dict") else sp["member"])
            for sp in points]


def _family_code(found: int, failed: int, partial: bool) -> int:
    """0 when every grid point has a member (or some have and --partial was given), else 3 (and say so)."""
    if failed and found:
        print(f"bounding: {failed} of {found + failed} grid points have no member"
              + ("" if partial else " (exit 3; --partial accepts a partial family)"), file=sys.stderr)
    return 0 if found and (partial or not failed) else 3


def run(args) -> int:
    from bounding.flexible import approx as AP
    from bounding.cli import table
    from bounding.flexible.orbit import sensitivities, solve_orbit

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
        from bounding.flexible.family import family

        _check_csv(args)
        fam = family(args.n, energy=args.energy, kt_min=args.kt_min, kt_max=args.kt_max, points=args.points,
                     impact=args.impact, params=params, progress=True)
        _write_csv(args, fam)
        rows = [dict(o.as_dict(), branch=o.branch) for o in fam.orbits]
        if fam.missing:
            print(f"bounding: no orbit of n = {args.n} at energy {args.energy} for {len(fam.missing)} of "
                  f"{args.points} k_t values (first {fam.missing[0]:.6g})", file=sys.stderr)
        _print({"members": rows, "special_points": _special(fam.special_points)} if args.special_points else rows,
               args.json, table.ORBIT_COLUMNS)
        code = _family_code(len(rows), len(fam.missing), args.partial)
    elif args.command == "gait":
        code = _gait(args, params)
    elif args.command == "gait-family":
        from bounding.gait import gait_family

        _check_csv(args)
        fam = gait_family(args.E0, args.xdot, args.thetadot, kt_min=args.kt_min, kt_max=args.kt_max,
                          points=args.points, params=params, model=args.model, progress=True)
        _write_csv(args, fam)
        failed = [g for g in fam.members if not g.success]
        for g in failed:
            print(f"bounding: no periodic gait at k_t = {g.kt:.6g}: {g.message}", file=sys.stderr)
        rows = [g.as_dict() for g in fam.members]
        out = {"members": rows, "special_points": _special(fam.special_points)}
        if args.switch:
            from bounding.gait.switch import switched

            out["switched"] = [b.as_dict() for b in switched(fam, progress=True)]
            for b in (b for b in out["switched"] if not b["success"]):
                print(f"bounding: no branch started at k_t = {b['at']['kt']:.6g}: {b['message']}", file=sys.stderr)
        _print(out if args.special_points or args.switch else rows, args.json, table.GAIT_COLUMNS)
        code = _family_code(len(rows) - len(failed), len(failed) + args.points - len(rows), args.partial)
    elif args.command == "atlas":
        from bounding.studies.atlas import build, spec_from_args

        spec = spec_from_args(args)
        probe_folder("--store", args.store)
        summary = build(spec, args.store, workers=args.workers, scheduler=args.scheduler,
                        command="bounding " + " ".join(sys.argv[1:]), progress=True)
        _print(summary, args.json)
        code = 0 if not summary["failed"] else 3
        if summary["failed"]:
            print(f"bounding: {summary['failed']} atlas lines raised (first: {summary['errors'][0]}); rerun the same "
                  "command to retry them", file=sys.stderr)
    elif args.command in ("curves", "optimize", "plot", "animate", "control"):
        from bounding.cli import design

        if args.command in ("plot", "animate"):
            import pathlib

            probe_folder("--out", str(pathlib.Path(args.out).resolve().parent))
        code = getattr(design, args.command)(args, params, _print)
    elif args.command == "atlas-plot":
        from bounding.studies.atlas_plot import plot_store

        _check_out(args)
        for path in plot_store(args.path, args.out):
            print(path)
    elif args.command == "export-c":
        from bounding.cli.export_c import export

        _check_out(args)
        for path in export(args.model, args.out, controller=args.controller):
            print(path)
    elif args.command == "figures":
        from bounding.studies.figures import make_all

        from bounding.studies.figures import FIGURES

        which = FIGURES if args.only is None else tuple(int(k) if k.isdigit() else k for k in args.only)
        for path in make_all(args.out, params, quick=args.quick, which=which):
            print(path)
    return code


def _check_csv(args):
    """--csv's folder must be writable (refused before any work)."""
    if args.csv:
        import pathlib

        probe_folder("--csv", str(pathlib.Path(args.csv).resolve().parent))


def _write_csv(args, fam):
    """--csv: the family's DataFrame as CSV (df.to_csv, no index), written whole or not at all."""
    if not args.csv:
        return
    import pathlib

    from bounding.studies.figure_io import atomic

    with atomic(pathlib.Path(args.csv)) as tmp:
        fam.to_dataframe().to_csv(tmp, index=False)


def _gait_request(args, params):
    """(k_t, E0, xdot, thetadot, guess) of `bounding gait`: --kt optional where the model has no spine spring;
    --apex-state (with --touchdown-angles) gives E0, xdot, thetadot and the guess; --guess the guess."""
    from bounding.gait.multistart import apex_condition
    from bounding.gait.solve import REFERENCE_KT

    kt = args.kt
    if kt is None and args.model != "rigid":
        raise ValueError("--kt is required for --model flexible (the rigid body has no spine spring)")
    if kt is None:
        kt = REFERENCE_KT  # enters no equation of the rigid body
    elif args.model == "rigid":
        print("bounding: --kt has no effect on --model rigid (no spine spring): ignored", file=sys.stderr)
    given = [f for f, v in (("--E0", args.E0), ("--xdot", args.xdot), ("--thetadot", args.thetadot)) if v is not None]
    if (args.touchdown_angles is None) != (args.apex_state is None):
        raise ValueError("--apex-state and --touchdown-angles go together")
    if args.apex_state is not None:
        if given or args.guess is not None or args.all:
            raise ValueError("--apex-state gives E0, xdot, thetadot and the start: leave out "
                             + ", ".join(given + (["--guess"] if args.guess is not None else [])
                                         + (["--all"] if args.all else [])))
        E0, xdot, thetadot, theta1 = apex_condition(args.apex_state, params, args.model, kt)
        return kt, E0, xdot, thetadot, (theta1, *args.touchdown_angles)
    missing = [f for f in ("--E0", "--xdot", "--thetadot") if f not in given]
    if missing:
        raise ValueError(f"{', '.join(missing)} required (or --apex-state with --touchdown-angles)")
    if args.guess is not None and args.all:
        raise ValueError("--guess refines one gait; --all searches for every one: give one of them")
    return kt, args.E0, args.xdot, args.thetadot, args.guess


def _gait(args, params) -> int:
    """`bounding gait`: the paper's branch member, a user's own start refined, or (--all) every gait found."""
    from bounding.cli import table
    from bounding.gait import solve_gait
    from bounding.gait.multistart import refine_guess, solve_gaits

    kt, E0, xdot, thetadot, guess = _gait_request(args, params)
    if args.all:
        gaits = solve_gaits(kt, E0, xdot, thetadot, params=params, model=args.model, max_gaits=args.max_gaits,
                            progress=True)
        print(f"bounding: {len(gaits)} gaits found ({gaits.search['starts']} starts, "
              f"{gaits.search['returned_to_apex']} returned to an apex, {gaits.search['shot']} shot)", file=sys.stderr)
        _print([g.as_dict() for g in gaits], args.json, table.GAIT_COLUMNS)
        return 0 if gaits else 3
    if guess is not None:
        gait = refine_guess(kt, E0, xdot, thetadot, guess, params=params, model=args.model)
    else:
        gait = solve_gait(kt, E0, xdot, thetadot, params=params, model=args.model, progress=True,
                          raise_on_failure=False)
    _print(gait.as_dict(), args.json)
    return 0 if gait.success else _fail(gait)


FLAGS = {"k_t": "--kt", "kt_min": "--kt-min", "kt_max": "--kt-max", "points": "--points", "n": "--n", "phi": "--phi",
         "energy": "--energy", "apex_height": "--apex-height", "period": "--period", "E0": "--E0", "xdot": "--xdot",
         "thetadot": "--thetadot", "kinds": "--kinds", "k_leg": "--k-leg", "m": "--m", "J": "--J", "L": "--L",
         "l": "--l", "g": "--g",
         **{side: "--" + side.replace("_", "-") for side in SIDES + ("D", "D1", "D2")}}


def _as_typed(message: str) -> str:
    """A refusal in the flag's own spelling: 'k_t must be ...' -> '--kt must be ...'."""
    name, _, rest = message.partition(" ")
    return f"{FLAGS[name]} {rest}" if name in FLAGS and rest.startswith("must") else message


def _check_out(args):
    """--out must be a folder that exists or can be made (refused before any work)."""
    probe_folder("--out", args.out)


def probe_folder(flag: str, target: str):
    """Refuse, before any work, a target folder (an --out, a Zarr --store) that cannot be written: the nearest
    existing folder on its path must take a probe file (created and removed; os.access says yes to root even
    where nothing can be written, as in /proc)."""
    import pathlib
    import tempfile

    out = pathlib.Path(target)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{flag} must be a folder, got the file {target!r}")
    existing = next((q for q in [out, *out.parents] if q.exists()), pathlib.Path("."))
    if not existing.is_dir():
        raise ValueError(f"{flag} must be a writable folder: {str(existing)!r} on its path is not a folder, got "
                         f"{target!r}")
    try:
        with tempfile.NamedTemporaryFile(dir=existing, prefix=".bounding-probe-"):
            pass
    except OSError as exc:
        raise ValueError(f"{flag} must be a writable folder: nothing can be written in {str(existing)!r} "
                         f"({exc.strerror or exc}), got {target!r}") from None


WRITE_FAILURES = (errno.ENOSPC, errno.EIO, errno.EDQUOT, errno.EFBIG)
"""Errors of a write that failed for want of room or a device (a full disk, a size limit): one line, exit 3."""


class Terminated(BaseException):
    """SIGTERM, raised where the process is, so that the same clean-up as for Ctrl-C runs."""


def _on_sigterm(signum, frame):
    raise Terminated()


def main(argv=None) -> int:
    from bounding.numerics.budget import BudgetExceeded, iteration_limit, time_limit
    from bounding.flexible.orbit import ConvergenceError
    from bounding.studies.cluster import ClusterError

    import signal
    import threading
    import warnings

    import numpy as np

    try:
        args = parser().parse_args(join_negative_values(list(sys.argv[1:] if argv is None else argv)))
    except SystemExit as exc:  # a refusal by argparse (2), or --help / --version (0): returned, as ours are
        return int(exc.code or 0)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _on_sigterm)
    warnings.simplefilter("ignore", RuntimeWarning)  # results are checked; numpy's warnings are not answers
    np.seterr(all="ignore")
    try:
        if not 0 < args.max_seconds <= 86400:
            raise ValueError(f"--max-seconds must be in (0, 86400] s, got {args.max_seconds}")
        if args.command == "figures":
            _check_out(args)
        with time_limit(args.max_seconds), iteration_limit(args.max_iterations):
            return run(args)
    except OutputFailed as exc:
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # the unwritten rest is dropped
        print(f"bounding: {exc} writing standard output", file=sys.stderr)
        return 3
    except ValueError as exc:
        print(f"bounding: invalid input: {_as_typed(str(exc))}", file=sys.stderr)
        return 2
    except ConvergenceError as exc:
        print(f"bounding: not converged: {exc}", file=sys.stderr)
        return 3
    except ClusterError as exc:
        print(f"bounding: {exc}; no result, nothing half-written", file=sys.stderr)
        return 3
    except BudgetExceeded as exc:
        print(f"bounding: stopped: {exc} (--max-seconds {args.max_seconds:g}); no result, nothing half-written",
              file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("bounding: interrupted (Ctrl-C); nothing half-written is left", file=sys.stderr)
        return 130
    except Terminated:
        print("bounding: terminated (SIGTERM); nothing half-written is left", file=sys.stderr)
        return 143
    except BrokenPipeError:  # the reader went away (`bounding ... | head`): nothing more to say
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as exc:  # noqa: BLE001 - one line, never a traceback, unless asked for
        if isinstance(exc, OSError) and exc.errno in WRITE_FAILURES and exc.filename:
            print(f"bounding: {exc.strerror} writing {exc.filename}", file=sys.stderr)  # a file it names
            return 3
        if getattr(args, "debug", False):
            raise
        print(f"bounding: unexpected error: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''} "
              "(rerun with --debug for the traceback)", file=sys.stderr)
        return 3


def entry() -> int:
    """The `bounding` command: main, then Ctrl-C ignored while the interpreter shuts down. The answer is
    out by then; Python restores the default action of SIGINT late in its shutdown, where an interrupt
    killed the process with no message and exit status -2 (seen when Ctrl-C came just as an atlas ended)."""
    import signal
    import threading

    code = main()
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    return code

