"""Design atlases: dense maps of periodic orbits or gaits over a grid of named axes, computed on Dask
(`dask.distributed`) and stored in Zarr through xarray, resumable.

An atlas is a grid over axes: `kt` (always, log-spaced, the last dimension) and the others of its model
(flexible: `energy` or `phi`, and any of m, J, L, l, g; gait: `E0`, `xdot`, `thetadot_ratio` or
`thetadot`, and any of m, J, L, k_leg). A task is one continuation line along k_t at one combination of
the other axes (`family` / `gait_family`, warm-started member to member, special points recorded);
lines are independent, so they run on any worker in any order and the atlas is the same value for value.

The store (`xarray.open_zarr(PATH)`) has one variable per number of the `orbit --json` / `gait --json`
result, NaN where no orbit was found (booleans as 1/0/NaN, the status as a code); the special points of
each line in `special_kt` / `special_kind`; `done` marks the lines written. Each line is written as it
finishes (into its own chunks, by the one writer: the client), its data before its `done` flag, so an
interrupted run leaves a valid store that the next run completes, computing only what is missing.
"""
from __future__ import annotations

import json
import math
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from bounding.studies.atlas_store import KINDS, SPECIAL, LineWriter, StoreBusy, StoreMismatch, open_or_create, write_line
from bounding.studies.cluster import QUIET_CLUSTER, local_cluster
from bounding.parameters import SIDES, Parameters
from bounding.results import Status

__all__ = ["AtlasSpec", "parse_axis", "spec_from_args", "run_line", "build", "StoreMismatch", "StoreBusy",
           "open_or_create", "write_line", "SPECIAL", "KINDS"]

STATUS = tuple(s.label for s in Status)

# variable: (path into the result's as_dict(), unit, description)
FLEXIBLE_VARIABLES = {
    "period": (("period",), "s", "period T"), "impulse": (("impulse",), "N s", "whole-body impulse per cycle"),
    "flight_energy": (("energy",), "J", "flight energy (the JSON key energy; the name energy is the axis)"),
    "apex_height": (("apex_height",), "m", "COM height at the apex"),
    "phi": (("phi",), "rad", "phase at take-off (9b)"), "margin": (("margin",), "m", "highest interior max of r"),
    "touchdown_speed": (("touchdown_speed",), "m/s", "dr/dt at touchdown"),
    "largest_floquet_modulus": (("largest_floquet_modulus",), "1", "largest nontrivial Floquet modulus"),
    "integration_error": (("integration_error",), "1", "flow error estimate"),
    "n_observed": (("n_observed",), "1", "body oscillations seen in the flight"),
    "q0_y": (("q0", 0), "m", "post-impact y"), "q0_theta": (("q0", 1), "rad", "post-impact theta"),
    "q0_ydot": (("q0", 2), "m/s", "post-impact ydot"), "q0_thetadot": (("q0", 3), "rad/s", "post-impact thetadot"),
}
GAIT_VARIABLES = {
    "period": (("period",), "s", "period"), "jump_height": (("jump_height",), "m", "jump height"),
    "touchdown_angle_hind": (("touchdown_angles", 0), "rad", "gamma1"),
    "touchdown_angle_fore": (("touchdown_angles", 1), "rad", "gamma2"),
    "duty_factor_hind": (("duty_factors", 0), "1", "hind duty factor"),
    "duty_factor_fore": (("duty_factors", 1), "1", "fore duty factor"),
    "peak_grf_hind": (("peak_grf", 0), "N", "hind peak GRF"), "peak_grf_fore": (("peak_grf", 1), "N", "fore peak GRF"),
    "impulse_hind_vertical": (("impulse", "hind_vertical"), "N s", "hind vertical impulse"),
    "impulse_fore_vertical": (("impulse", "fore_vertical"), "N s", "fore vertical impulse"),
    "impulse_hind_horizontal": (("impulse", "hind_horizontal"), "N s", "hind horizontal impulse"),
    "impulse_fore_horizontal": (("impulse", "fore_horizontal"), "N s", "fore horizontal impulse"),
    "impulse_total_vertical": (("impulse", "total_vertical"), "N s", "total vertical impulse"),
    "energy_b": (("energy_b",), "J", "E_b"),
    "largest_floquet_modulus": (("largest_floquet_modulus",), "1", "largest nontrivial Floquet modulus"),
    "apex_y_c": (("apex", "y_c"), "m", "apex COM height"), "apex_theta1": (("apex", "theta1"), "rad", "apex theta1"),
}
COMMON = {
    "success": (("success",), "1", "1: found and admissible"), "converged": (("converged",), "1", "1: converged"),
    "admissible": (("admissible",), "1", "1: admissible"), "residual": (("residual",), "1", "max |G|"),
    "iterations": (("iterations",), "1", "solver iterations"),
}
PER_LINE = {  # computed once per line
    "flexible": {"rigid_impulse": ("N s", "the rigid body's impulse at the line's energy (Sec. IV-B)")},
    "gait": {"rigid_peak_grf": ("N", "the rigid-body gait's larger peak GRF at the line's E0 and speed"),
             "rigid_impulse_vertical": ("N s", "the rigid-body gait's larger per-leg vertical impulse")},
}
RATIOS = {  # ratio: (numerator, rigid reference, description)
    "flexible": {"impulse_ratio": ("impulse", "rigid_impulse", "impulse / the rigid body's at the same energy")},
    "gait": {"peak_grf_ratio": ("peak_grf_max", "rigid_peak_grf", "larger peak GRF / the rigid-body gait's"),
             "impulse_ratio": ("impulse_vertical_max", "rigid_impulse_vertical",
                               "larger per-leg vertical impulse / the rigid-body gait's")},
}
PARAMETER_AXES = {"flexible": ("m", "J", "L", "l", "g"), "gait": ("m", "J", "L", "l", "g", "k_leg") + SIDES}


def parse_axis(flag: str, text, log: bool = False, bounds=(-math.inf, math.inf), max_points: int = 1000):
    """'A:B:K' -> K points from A to B (geometric if log, else linear); 'A' -> one value. A ValueError that
    names the flag and the syntax otherwise."""
    parts = str(text).split(":")
    try:
        if len(parts) == 1:
            values = np.array([float(parts[0])])
        elif len(parts) == 3:
            a, b, k = float(parts[0]), float(parts[1]), int(parts[2])
            if not 1 <= k <= max_points:
                raise ValueError
            values = np.geomspace(a, b, k) if log else np.linspace(a, b, k)
        else:
            raise ValueError
    except (ValueError, OverflowError):
        raise ValueError(f"{flag} must be A:B:K (K points in [1, {max_points}] from A to B"
                         f"{', log-spaced' if log else ''}) or one value, got {text!r}") from None
    lo, hi = bounds
    if not (np.all(np.isfinite(values)) and np.all(values > lo) and np.all(values <= hi)) or \
            (len(values) > 1 and not np.all(np.diff(values) > 0)):
        raise ValueError(f"{flag} must be increasing values in ({lo:g}, {hi:g}], got {text!r}")
    return values


@dataclass
class AtlasSpec:
    """The grid of an atlas: its model, its axes (name -> values; kt last) and its fixed settings."""

    model: str  # "flexible" or "gait"
    axes: dict  # name -> 1-D array, in dimension order; "kt" is the last
    fixed: dict = field(default_factory=dict)  # n, impact, gait_model, fixed parameters, thetadot mode

    @property
    def line_axes(self) -> list:
        return [a for a in self.axes if a != "kt"]

    @property
    def shape(self) -> tuple:
        return tuple(len(v) for v in self.axes.values())

    @property
    def lines(self) -> list:
        """Index tuples of every line (one per combination of the non-kt axes)."""
        return list(np.ndindex(*[len(self.axes[a]) for a in self.line_axes]))

    def variables(self) -> dict:
        base = FLEXIBLE_VARIABLES if self.model == "flexible" else GAIT_VARIABLES
        out = {**base, **COMMON}
        out = {k: (u, d) for k, (_, u, d) in out.items()}
        out["status"] = ("1", "status code: " + ", ".join(f"{i} {s}" for i, s in enumerate(STATUS)))
        out["members"] = ("1", "orbits found at this grid point (more than one past a fold: the first is stored)")
        if self.model == "gait":
            out["peak_grf_max"] = ("N", "the larger of the two legs' peak GRF")
            out["impulse_vertical_max"] = ("N s", "the larger of the two legs' vertical impulse")
        out.update({k: (u, d) for k, (u, d) in PER_LINE[self.model].items()})
        out.update({k: ("1", d) for k, (_, _, d) in RATIOS[self.model].items()})
        return out

    def parameters(self) -> Parameters:
        """The parameters fixed for the whole atlas (the paper's unless given)."""
        return _params(self, {})

    def identity(self) -> str:
        """What makes two atlases the same grid (stored in the attributes, checked on resume)."""
        return json.dumps({"model": self.model, "axes": {k: [float(x) for x in v] for k, v in self.axes.items()},
                           "fixed": self.fixed}, sort_keys=True)


def _pick(d, path):
    v = d
    for key in path:
        if v is None:
            return math.nan
        v = v[key] if isinstance(key, int) else v.get(key)
    if v is None or isinstance(v, str):
        return math.nan
    return float(v)


def _params(spec: AtlasSpec, at: dict) -> Parameters:
    return Parameters().replace(**spec.fixed.get("parameters", {}),
                                **{k: at[k] for k in PARAMETER_AXES[spec.model] if k in at})


def run_line(spec: AtlasSpec, index: tuple) -> dict:
    """One task: the continuation line along k_t at `index` of the non-kt axes. Returns arrays (one value
    per k_t) for every variable, the per-line rigid references and the special points."""
    at = {a: float(spec.axes[a][i]) for a, i in zip(spec.line_axes, index)}
    kts = spec.axes["kt"]
    params = _params(spec, at)
    names = spec.variables()
    out = {name: np.full(len(kts), np.nan) for name in names}
    out["members"][:] = 0
    special_kt, special_kind = np.full(SPECIAL, np.nan), np.full(SPECIAL, np.nan)
    if spec.model == "flexible":
        results, specials, refs = _flexible_line(spec, at, params)
        base = {**FLEXIBLE_VARIABLES, **COMMON}
    else:
        results, specials, refs = _gait_line(spec, at, params)
        base = {**GAIT_VARIABLES, **COMMON}
    for j, kt in enumerate(kts):
        here = [r for r in results if math.isclose(r["kt"], float(kt), rel_tol=1e-12)]
        out["members"][j] = sum(1 for r in here if r["converged"])
        if not here:
            continue
        d = here[0]
        for name, (path, _, _) in base.items():
            out[name][j] = _pick(d, path)
        out["status"][j] = STATUS.index(d["status"])
        if spec.model == "gait" and d["peak_grf"] is not None:
            out["peak_grf_max"][j], out["impulse_vertical_max"][j] = _leg_maxima(d)
    for name, value in refs.items():
        out[name][:] = value
    for name, (num, ref, _) in RATIOS[spec.model].items():
        out[name] = out[num] / out[ref]
    for k, sp in enumerate(sorted(specials, key=lambda s: s["kt"])[:SPECIAL]):
        special_kt[k], special_kind[k] = sp["kt"], KINDS.index(sp["kind"]) if sp["kind"] in KINDS else np.nan
    out = {k: np.where(np.isfinite(v), v, np.nan) for k, v in out.items()}  # +-inf (a ratio by 0) is NaN too
    return {"index": index, "values": out, "special_kt": special_kt, "special_kind": special_kind}


def _leg_maxima(gait: dict) -> tuple:
    """(the larger peak GRF, the larger vertical impulse) of the two legs of a gait's as_dict()."""
    return (float(max(gait["peak_grf"])),
            float(max(gait["impulse"]["hind_vertical"], gait["impulse"]["fore_vertical"])))


def _flexible_line(spec, at, params):
    from bounding.flexible import approx as AP
    from bounding.flexible.family import family

    kts = spec.axes["kt"]
    anchor = {"energy": at["energy"]} if "energy" in at else {"phi": at["phi"]}
    try:
        fam = family(spec.fixed["n"], **anchor, kt_min=float(kts[0]), kt_max=float(kts[-1]), points=len(kts),
                     impact=spec.fixed["impact"], params=params)
    except ValueError:  # the whole line lies outside the model's domain (an energy below every floor)
        return [], [], {"rigid_impulse": math.nan}
    rows = [o.as_dict() for o in fam.orbits]
    # the rigid body at the line's energy (with a fixed phi each orbit has its own energy: no one number)
    rigid = AP.rigid_impulse(at["energy"], params) if "energy" in at and at["energy"] > params.ground_energy \
        else math.nan
    return rows, fam.special_points, {"rigid_impulse": rigid}


def _gait_line(spec, at, params):
    from bounding.gait import gait_family, solve_gait

    kts = spec.axes["kt"]
    xdot = at["xdot"]
    thetadot = at["thetadot"] if "thetadot" in at else at["thetadot_ratio"] * xdot
    model = spec.fixed.get("gait_model", "flexible")
    try:
        fam = gait_family(at["E0"], xdot, thetadot, kt_min=float(kts[0]), kt_max=float(kts[-1]), points=len(kts),
                          params=params, model=model, floquet_crossings=False)
    except ValueError:
        return [], [], {"rigid_peak_grf": math.nan, "rigid_impulse_vertical": math.nan}
    refs = {"rigid_peak_grf": math.nan, "rigid_impulse_vertical": math.nan}
    try:
        rigid = solve_gait(float(kts[0]), at["E0"], xdot, thetadot, params=params, model="rigid",
                           raise_on_failure=False)
        if rigid.success:
            refs = dict(zip(("rigid_peak_grf", "rigid_impulse_vertical"), _leg_maxima(rigid.as_dict())))
    except ValueError:
        pass
    return [g.as_dict() for g in fam.members], fam.special_points, refs


def build(spec: AtlasSpec, path: str, *, workers: int | None = None, scheduler: str | None = None,
          command: str = "", progress: bool = False) -> dict:
    """Compute the lines of the atlas that the store at path does not hold yet, on Dask, writing each as it
    finishes. scheduler: None (an embedded LocalCluster of `workers` processes, default one per core), a
    'tcp://host:port' address of a running dask.distributed scheduler, or 'synchronous' (this process,
    Dask's synchronous scheduler). Returns the summary {store, points, computed, skipped, failed, seconds}."""
    t0 = time.perf_counter()
    done = open_or_create(spec, path, command)
    todo = [ix for ix in spec.lines if not done[ix]]
    per_line = len(spec.axes["kt"])
    summary = {"store": os.path.abspath(path), "points": int(np.prod(spec.shape)), "computed": 0,
               "skipped": (len(spec.lines) - len(todo)) * per_line, "failed": 0, "seconds": 0.0}
    from bounding.numerics.progress import progress as bar_of

    bar = bar_of(len(todo), "atlas lines") if progress else None
    errors = []
    writer = LineWriter(spec, path) if todo else None

    def finished(result):
        writer.write(result)
        summary["computed"] += per_line
        if bar is not None:
            bar.update(1)

    try:
        if todo and scheduler == "synchronous":
            import dask

            for ix in todo:
                try:
                    finished(dask.delayed(run_line)(spec, ix).compute(scheduler="synchronous"))
                except Exception as exc:  # noqa: BLE001 - a line that raised is counted, the others go on
                    errors.append(f"{ix}: {type(exc).__name__}: {exc}")
        elif todo:
            _distributed(spec, todo, workers, scheduler, finished, errors, progress)
    finally:
        if writer is not None:
            writer.close()  # the store's lock, for the next writer
    if bar is not None:
        bar.close()
    summary["failed"] = len(errors)
    if errors:
        summary["errors"] = errors[:20]
    summary["seconds"] = round(time.perf_counter() - t0, 3)
    return summary


def _distributed(spec, todo, workers, scheduler, finished, errors, progress):
    import contextlib

    import dask
    from dask.distributed import Client, as_completed

    show = progress and sys.stderr.isatty()  # the scheduler and its dashboard, once, on a terminal only
    with contextlib.ExitStack() as stack:  # closed in reverse: the client, then the embedded cluster
        if scheduler:
            client = stack.enter_context(Client(scheduler, timeout=30))
        else:
            stack.enter_context(dask.config.set(QUIET_CLUSTER))
            cluster = stack.enter_context(local_cluster(workers, show))
            client = stack.enter_context(Client(cluster))
        if show:
            import importlib.util

            link = client.dashboard_link if importlib.util.find_spec("bokeh") else None
            print(f"bounding: atlas on {client.scheduler.address}, {len(client.scheduler_info()['workers'])} workers; "
                  f"dashboard: {link or 'none (install bokeh for it)'}", file=sys.stderr)
        futures = {client.submit(run_line, spec, ix, pure=False, retries=2): ix for ix in todo}
        for fut in as_completed(futures):
            if fut.status == "error":
                errors.append(f"{futures[fut]}: {fut.exception()!r}")
                continue
            finished(fut.result())


MAX_ATLAS_POINTS = 1_000_000


def spec_from_args(args) -> AtlasSpec:
    """The AtlasSpec of `bounding atlas`: every axis parsed and checked against the model's domain."""
    from bounding.parameters import DOMAIN, PHI_MARGIN

    model = args.model
    flexible_only = {"energy": args.energy, "phi": args.phi}
    gait_only = {"E0": args.E0, "xdot": args.xdot, "thetadot_ratio": args.thetadot_ratio, "thetadot": args.thetadot}
    if model == "flexible":
        wrong = [k for k, v in gait_only.items() if v is not None] + [
            k for k in ("k_leg",) + SIDES if getattr(args, k, None) is not None]
        if (args.energy is None) == (args.phi is None):
            raise ValueError("atlas --model flexible needs exactly one of --energy, --phi")
    else:
        wrong = [k for k, v in flexible_only.items() if v is not None]
        if args.E0 is None or args.xdot is None or (args.thetadot_ratio is None) == (args.thetadot is None):
            raise ValueError("atlas --model gait needs --E0, --xdot and exactly one of --thetadot-ratio, --thetadot")
    if wrong:
        flags = ", ".join("--" + w.replace("_", "-") for w in wrong)
        raise ValueError(f"atlas --model {model} does not take {flags}")
    axes = {}
    if model == "flexible":
        if args.energy is not None:
            axes["energy"] = parse_axis("--energy", args.energy, bounds=(0.0, 1e7))
        else:
            axes["phi"] = parse_axis("--phi", args.phi, bounds=(PHI_MARGIN / 2, math.pi - PHI_MARGIN))
    else:
        axes["E0"] = parse_axis("--E0", args.E0, bounds=(0.0, 1e7))
        axes["xdot"] = parse_axis("--xdot", args.xdot, bounds=(-100.0, 100.0))
        key = "thetadot_ratio" if args.thetadot_ratio is not None else "thetadot"
        axes[key] = parse_axis("--" + key.replace("_", "-"), getattr(args, key), bounds=(-100.0, 100.0))
    fixed_params = {}
    for name in PARAMETER_AXES[model]:
        text = getattr(args, name, None)
        if text is None:
            continue
        lower, upper, _ = DOMAIN[name.rstrip("12")]
        values = parse_axis("--" + name.replace("_", "-"), text, bounds=(lower * (1 - 1e-12) if lower else 0.0, upper))
        if len(values) == 1:
            fixed_params[name] = float(values[0])
        else:
            axes[name] = values
    axes["kt"] = parse_axis("--kt", args.kt, log=True, bounds=DOMAIN["k_t"][:2])
    if len(axes["kt"]) < 2:
        raise ValueError(f"--kt must have K >= 2 points (each task is a continuation line along k_t), got {args.kt!r}")
    spec = AtlasSpec(model, axes, {"parameters": fixed_params})
    if model == "flexible":
        spec.fixed.update(n=args.n, impact=args.impact)
    points = int(np.prod(spec.shape))
    if points > MAX_ATLAS_POINTS:
        raise ValueError(f"the atlas must have at most {MAX_ATLAS_POINTS} points, got {points}")
    Parameters().replace(**fixed_params)  # L < l and the rest, checked now
    return spec

