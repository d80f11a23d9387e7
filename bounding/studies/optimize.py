"""Design by gradient-based optimisation: the spine stiffness k_t (and the leg stiffness k_leg) that minimise a
bounding gait's peak ground reaction force (its magnitude, or its vertical component), or its vertical impulse,
or the largest modulus of its Floquet multipliers (max_floquet), at fixed (E0, xdot_c(0), thetadot1(0)), optionally
subject to max_floquet <= X.

Reduced space: the gait is solved at every trial design (the shooting system G(w; p) = 0 as an equality
constraint eliminated by Newton, warm-started from the nearest gait met so far), and the objective's gradient
comes from the implicit function theorem on that system (bounding.gait.sensitivity.gait_sensitivities), not
from finite differences. peak_grf, the larger of the two legs' located peaks (of |F_i|; peak_grf_vertical: of
F_iy), is not smooth where they are equal; it is minimised in epigraph form: min t subject to
t >= peak_hind, t >= peak_fore; max_floquet likewise over the two largest of the nontrivial multipliers'
moduli (one of each conjugate pair), whose gradients are bounding.gait.sensitivity.floquet_sensitivities', and the constraint
max_floquet <= X is X - |lambda_i| >= 0 for each of them. Variables are
log k_t, log k_leg, log E0 and the logs of fore/hind values (bounding.studies.design_problem), within the given
bounds and within the gait branch: a dense scan along the branch
(bounding.gait.family, warm started member to member) finds where it exists and gives the starts, its best
points, for SciPy's SLSQP (a few variables and two smooth constraints: a dense SQP, no interior-point
machinery needed). The KKT residual is measured at the answer from the gradients and the active
constraints' non-negative multipliers (NNLS). With k_t and k_leg free the branch's end moves with k_leg: the
least along a grazing end is sought on the end's own curve, and a search that steps past an end in k_leg or
E0 is kept on the branch by a box shrunk towards the gaits, the end then bracketed (bounding.studies.branch_end).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from bounding.gait import gait_family, solve_gait
from bounding.gait.asymmetry import branch_along, lift
from bounding.parameters import PAPER, Parameters
from bounding.studies import branch_end as BE
from bounding.studies.design_problem import (EPIGRAPHS, FORE_HIND, OBJECTIVES, PEAKS, VARIABLES, DesignProblem,
                                             OffBranch)

UNITS = {"peak_grf": " N", "peak_grf_vertical": " N", "impulse": " N s", "max_floquet": ""}
FEASIBLE = 1e-6  # relative: how far past the constraint max_floquet <= X an answer may lie
SAME_PEAK = 1e-7  # relative: two legs' peaks this close are one (the symmetric model's R-symmetric gaits)
MAX_ITERATIONS = 60  # SLSQP's, a local search
END_MARGIN = 1e-6  # relative: how far inside a located branch end the search stays (the gait grazes there)
END_MARGIN_ASYMMETRIC = 1e-4  # the same in the fore/hind asymmetric model, whose full-cycle Newton (overdetermined,
# smallest singular value 6e-4 of 3e3) stalls at 1e-7 within 1e-6 of the end's fold (case 2, m2 = 18 kg: 56 s, then
# not converged; at 1e-4: the end's gait in 19 s)
KKT_TOLERANCE = 1e-5  # the KKT residual (_kkt), in log x and the objective relative to its value


def parse_constraint(text: str) -> float:
    """X of the constraint 'max_floquet<=X' (the one constraint there is), X in (0, inf)."""
    name, sep, bound = str(text).replace(" ", "").partition("<=")
    try:
        x = float(bound)
    except ValueError:
        x = math.nan
    if name != "max_floquet" or not sep or not 0 < x < math.inf:
        raise ValueError(f"--constraint takes max_floquet<=X with X in (0, inf), got {text!r}")
    return x


@dataclass
class Design:
    """An optimum with its evidence, after SciPy's OptimizeResult."""

    success: bool
    status: str
    message: str
    x: dict = field(default_factory=dict)  # the design: kt, k_leg
    objective: str = ""
    value: float | None = None
    gait: object = None
    active: list = field(default_factory=list)  # the bounds and constraints active at the optimum
    kkt_residual: float | None = None
    iterations: int = 0
    evaluations: int = 0  # gait solves (each with its gradient)
    starts: list = field(default_factory=list)  # the scan's designs the local solves began from
    scan: list = field(default_factory=list)  # (design, value) of the scan along the branch
    local_minima: list = field(default_factory=list)  # every local search's answer, the least first
    constraint: str | None = None  # "max_floquet<=X", where one was given
    evidence: dict = field(default_factory=dict)  # an infeasible constraint's: where the least max_floquet is
    along_end: bool = False  # the last start followed the branch's end as k_leg moves it (branch_end.along_end)

    def as_dict(self) -> dict:
        return {"success": self.success, "status": self.status, "message": self.message, "x": self.x,
                "objective": self.objective, "value": self.value, "active": self.active,
                "kkt_residual": self.kkt_residual, "iterations": self.iterations, "evaluations": self.evaluations,
                "starts": self.starts, "scan": [{"x": x, "value": v} for x, v in self.scan],
                "local_minima": self.local_minima, "constraint": self.constraint, "evidence": self.evidence,
                "gait": self.gait.as_dict() if self.gait is not None else None}


def optimize(*, E0, xdot, thetadot, vary=("kt",), bounds=None, objective="peak_grf", params: Parameters = PAPER,
             model="flexible", starts=3, scan_points=12, max_floquet=None) -> Design:
    """The design in `vary` (kt, k_leg, E0, fore/hind values) within `bounds` (name: (lo, hi)) that minimises
    `objective` (module doc), subject to max_floquet <= X where max_floquet = X is given. Never raises on a
    failed search: the Design says what happened."""
    design = _search(E0, xdot, thetadot, vary, bounds, objective, params, model, starts, scan_points, max_floquet)
    design.constraint = None if max_floquet is None else f"max_floquet<={max_floquet:g}"
    return design


def _search(E0, xdot, thetadot, vary, bounds, objective, params, model, starts, scan_points, max_floquet) -> Design:
    from scipy.optimize import minimize

    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    if max_floquet is not None and not (0 < max_floquet < math.inf):
        raise ValueError(f"the constraint max_floquet<=X needs 0 < X < inf, got {max_floquet}")
    vary = tuple(vary)
    if not vary or set(vary) - set(VARIABLES) - set(FORE_HIND) or len(set(vary)) != len(vary):
        raise ValueError(f"--vary must name some of {', '.join(VARIABLES)}, {', '.join(FORE_HIND)}, each once, got "
                         f"{','.join(vary)}")
    sides = tuple(v for v in vary if v in FORE_HIND)
    if sides and "E0" in vary:
        raise ValueError("--vary E0 with fore/hind values: not offered (the asymmetric gait is continued in the "
                         "parameters, at fixed E0)")
    if "k_leg" in vary and {"k_leg1", "k_leg2"} & set(vary):
        raise ValueError("--vary k_leg with k_leg1 or k_leg2: vary both legs' own stiffnesses instead")
    for name in sides:
        if name not in (bounds or {}):
            raise ValueError(f"--vary {name} needs its bounds: --bounds {name}=LO:HI")
    bounds = {**{"kt": (50.0, 1000.0), "k_leg": (0.5 * params.k_leg, 2.0 * params.k_leg)}, **(bounds or {})}
    if "E0" in vary and "E0" not in bounds:
        raise ValueError("--vary E0 needs its bounds: --bounds E0=LO:HI (J, above the energy floor)")
    if "E0" in vary and not bounds["E0"][0] <= E0 <= bounds["E0"][1]:
        raise ValueError(f"--E0 {E0:g} (the scan's energy, where the search starts) must lie in --bounds "
                         f"E0={bounds['E0'][0]:g}:{bounds['E0'][1]:g}")
    for name in vary:
        lo, hi = bounds[name]
        if not (0 < lo < hi and math.isfinite(hi)):
            raise ValueError(f"bounds must give {name}=LO:HI with 0 < LO < HI, got {lo}:{hi}")
    kt_lo, kt_hi = bounds["kt"] if "kt" in vary else (250.0, 250.0)
    # the scan along the branch in k_t at the bounds' middle k_leg: where the branch is, and the starts
    k_leg0 = math.sqrt(bounds["k_leg"][0] * bounds["k_leg"][1]) if "k_leg" in vary else params.k_leg
    # a fore/hind variable starts at its value in params where that is inside its bounds (the paper's gait at
    # equal values), else at the bounds' geometric middle
    now = {v: _value(params, v) for v in sides}
    side0 = {v: now[v] if bounds[v][0] <= now[v] <= bounds[v][1] else math.sqrt(bounds[v][0] * bounds[v][1])
             for v in sides}
    base = params.replace(k_leg=k_leg0, **side0)
    if "kt" in vary:
        fam = gait_family(E0, xdot, thetadot, kt_min=kt_lo, kt_max=kt_hi, points=scan_points, params=base, model=model,
                          floquet_crossings=False)
        members = [g for g in fam.members if g.success and g.peaks]
    else:
        g = solve_gait(params.k_t or 250.0, E0, xdot, thetadot, params=base, model=model, raise_on_failure=False)
        members = [g] if g.success and g.peaks else []
    if sides:  # in the asymmetric model, whose p holds the fore/hind variables
        members = [g if g.asymmetric else lift(g) for g in members]
        members = [g for g in members if g.success and g.peaks]
    kt_members = members  # the k_t scan's, in k_t
    if not members:
        return Design(False, "no_start", f"no confirmed gait of the branch in the bounds at E0 = {E0}, xdot = "
                      f"{xdot}, thetadot = {thetadot}", objective=objective)
    start = {"k_leg": k_leg0, "E0": E0, **side0}

    def value_of(g):
        if objective == "max_floquet":
            return g.largest_floquet_modulus
        return max(getattr(g, objective)) if objective in PEAKS else g.impulse["total_vertical"]

    def at(g):  # a gait's design: its k_t and fore/hind values, the others at the start's
        return {"kt": g.kt, **start, **{v: _value(g.params, v) for v in sides}}

    # the branch's extent along each fore/hind variable (from the scan's least gait, the others fixed) bounds
    # the search as the k_t scan's does; with k_t fixed, the scan along the first of them gives the starts
    extent, side_ends = {}, {}
    for v in sides:
        g0, along = min(members, key=value_of), []
        for side, limit in ((0, bounds[v][0]), (1, bounds[v][1])):
            if limit == side0[v]:  # the start on this bound: nothing to trace
                extent[(v, side)], side_ends[(v, side)] = limit, None
                continue
            got, reach, end = branch_along(g0, g0.params.replace(**{v: limit}), max(2, scan_points // 2))
            value = side0[v] + reach * (1 - END_MARGIN) * (limit - side0[v])
            extent[(v, side)] = value
            side_ends[(v, side)] = None if end is None and reach == 1 else (
                f"the branch's end ({end['kind']} at {v} = {value:.6g})" if end else
                f"the last {v} with a confirmed gait of the branch")
            along += got
        if "kt" not in vary and v == sides[0]:
            members = sorted(members + along, key=lambda g: _value(g.params, v))
        else:
            members += along
    known = [(np.log([at(g)[v] for v in vary]), g) for g in members]
    scan = [(at(g), value_of(g)) for g in members]
    problem = DesignProblem(E0, xdot, thetadot, vary, objective, params, model, known, max_floquet)
    # the branch's own extent in k_t bounds the search: its located end (a grazing, a branch end) if it has
    # one inside the bounds, else its last member; past it the gait is another or none
    ends = [s for s in (fam.special_points if "kt" in vary else []) if s["kind"] in ("grazing", "branch_end")
            and s["kt"] >= kt_members[-1].kt]
    margin = END_MARGIN_ASYMMETRIC if kt_members[-1].asymmetric else END_MARGIN
    kt_top = min([bounds["kt"][1], *[s["kt"] * (1 - margin) for s in ends]]) if ends else \
        min(bounds["kt"][1], kt_members[-1].kt)
    ends_at = {"kt": (f"the branch's end ({ends[0]['kind']} at k_t = {ends[0]['kt']:.6g})" if ends else
                      "the last k_t of the scan with a gait of the branch" if kt_top < bounds["kt"][1] else None),
               **{v: side_ends[(v, 1)] for v in sides}}
    lower_ends = {v: side_ends[(v, 0)] for v in sides}
    if "kt" in vary:  # the starts: the k_t scan's members (the others only warm-start the search)
        members = kt_members
    lo = np.log([max(bounds["kt"][0], kt_members[0].kt) if v == "kt" else extent.get((v, 0), bounds[v][0])
                 for v in vary])
    hi = np.log([kt_top if v == "kt" else extent.get((v, 1), bounds[v][1]) for v in vary])
    vals = [value_of(g) for g in members]
    # starts: the scan's local minima along the branch (its ends included), the least first; a landscape with
    # several minima (Fig. 7 at 400 J is not monotone) gets a local search from each
    minima = [i for i in range(len(vals)) if (i == 0 or vals[i] <= vals[i - 1]) and
              (i == len(vals) - 1 or vals[i] <= vals[i + 1])]
    over = [max(0.0, g.largest_floquet_modulus - max_floquet) if max_floquet is not None else 0.0 for g in members]
    # with k_t and k_leg free and the branch ending where an event grazes, the least along that end is sought
    # on its own (BE.along_end): no local search in (k_t, k_leg) from the scan's end, which the end's move
    # steps past
    along_end = set(vary) == {"kt", "k_leg"} and bool(ends) and ends[0]["kind"] == "grazing" and \
        objective != "max_floquet" and max_floquet is None
    chosen = [known[i][0] for i in sorted(minima, key=lambda i: (over[i], vals[i]))
              if not (along_end and i == len(vals) - 1)][:starts]  # feasible first
    if max_floquet is not None and min(over) > 0:
        # no gait of the scan meets the constraint: first the least max_floquet on the branch (a search of its
        # own); where even that exceeds X, no design does, and the answer says where the least is
        least = _search(E0, xdot, thetadot, vary, bounds, "max_floquet", params, model, starts, scan_points, None)
        where = ", ".join(f"{k} = {x:.6g}" for k, x in least.x.items())
        if not least.success or least.value > max_floquet * (1 + FEASIBLE):
            return Design(False, "infeasible" if least.success else "not_converged",
                          f"no design on the branch in the bounds meets max_floquet <= {max_floquet:g}: the least "
                          f"max_floquet there is {least.value:.6g} at {where} (KKT residual {least.kkt_residual:.2e})"
                          if least.success else "no gait of the scan meets max_floquet <= "
                          f"{max_floquet:g} and the least max_floquet was not found: {least.message}",
                          objective=objective, evaluations=least.evaluations, scan=scan,
                          evidence={"least_max_floquet": least.value, "at": least.x,
                                    "kkt_residual": least.kkt_residual} if least.success else {})
        y_least = np.log([least.x[v] for v in vary])
        problem.known.append((y_least, least.gait))
        chosen = [y_least] + chosen[:max(0, starts - 1)]
    past = {}  # (variable, side) -> log x of the nearest trial past the branch's end there (BE.shrink)
    kt_j = vary.index("kt") if "kt" in vary else None
    box = (lo.copy(), hi.copy(), dict(lower_ends), dict(ends_at))  # before any shrink (BE.located_end)
    best, iterations, failures, local = None, 0, [], []  # best: (value, y, SLSQP's success and message, active,
    # KKT residual, the gait where it is not problem.gait(y)'s)
    for y0 in chosen:
        values0, _ = problem.pieces(y0)
        scale = float(np.max(values0))
        n = len(vary)
        # the symmetric model's gaits are R-symmetric: both legs' peaks are one function, and two identical
        # constraints would make SLSQP's subproblems degenerate; then the peak itself is the objective
        epigraph = objective == "max_floquet" and len(values0) > 1 or \
            objective in PEAKS and abs(values0[0] - values0[1]) > SAME_PEAK * scale

        def f(z):
            return z[-1] if epigraph else problem.values(z[:n])[0][0] / scale

        def df(z):
            return np.r_[np.zeros(n), 1.0] if epigraph else np.r_[problem.pieces(z[:n])[1][0] / scale, 0.0]

        cons = [{"type": "ineq", "fun": lambda z, k=k: z[-1] - problem.values(z[:n])[0][k] / scale,
                 "jac": lambda z, k=k: np.r_[-problem.pieces(z[:n])[1][k] / scale, 1.0]}
                for k in range(len(values0))] if epigraph else []
        if max_floquet is not None:  # X - |lambda_i| >= 0, relative to X
            cons += [{"type": "ineq", "fun": lambda z, k=k: 1.0 - problem.values(z[:n])[1][k] / max_floquet,
                      "jac": lambda z, k=k: np.r_[-problem.floquet_pieces(z[:n])[1][k] / max_floquet, 0.0]}
                     for k in range(len(problem.floquet_pieces(y0)[0]))]
        z0 = np.r_[y0, float(np.max(values0)) / scale]
        missed = []  # the trials past the branch's end met by this start's searches
        for _ in range(BE.MAX_SHRINKS + 1):
            try:
                res = minimize(f, z0, jac=df, method="SLSQP", constraints=cons, bounds=[*zip(lo, hi), (0.0, 10.0)],
                               options={"ftol": 1e-12, "maxiter": MAX_ITERATIONS})
            except OffBranch as exc:  # past the branch's end in k_leg or E0: the box shrinks towards the gaits
                res = exc
                again = exc.y is not None and any(np.allclose(exc.y, m, rtol=0, atol=1e-9) for m in missed)
                missed.append(exc.y)
                if along_end and exc.trial is not None and exc.trial[kt_j] >= hi[kt_j] - 1e-12:
                    break  # a trial on the box's k_t edge, past the end that moves with k_leg: along_end's
                if again or not BE.shrink(exc, problem, vary, lo, hi, lower_ends, ends_at, past):
                    break  # the same trial again (its end lies elsewhere: located_end restored the box)
                continue
            if not BE.located_end(res.x[:len(vary)], problem, vary, lo, hi, past, lower_ends, ends_at, box):
                break  # else: on a shrunk bound, moved out to the end located between it and the failure
            z0 = res.x
        if isinstance(res, OffBranch):
            failures.append(str(res))
            continue
        iterations += int(res.nit)
        try:
            values, _ = problem.pieces(res.x[:n])
        except OffBranch as exc:
            failures.append(str(exc))
            continue
        v = float(np.max(values)) if objective in EPIGRAPHS else float(values[0])
        y = res.x[:n]
        active, kkt = _kkt(problem, y, lo, hi, objective, vary, v, ends_at, lower_ends)
        largest = float(np.max(problem.floquet_pieces(y)[0])) if max_floquet is not None else None
        if largest is not None and largest > max_floquet * (1 + FEASIBLE):
            failures.append(f"a local search from {problem.design(y0)} ended at {problem.design(y)} with max_floquet "
                            f"{largest:.6g} > {max_floquet:g}")
            continue
        if not any(np.allclose(y, m[0], rtol=0, atol=1e-6) for m in local):
            local.append((y, v, active, kkt))
        if best is None or v < best[0]:  # SLSQP's failed line search (mode 8) where no step descends: a minimum
            # where the KKT residual (ours) says so (case 2's least max_floquet at 300 J: 8.8e-9, k_t 323.023)
            best = (v, y, bool(res.success) or res.status == 8, f"SLSQP: {res.message}", active, kkt, None)
    if along_end:  # the end moves with k_leg: the least along it (bounding.studies.branch_end)
        end = BE.along_end(ends[0], problem, vary, kt_top, k_leg0, bounds["k_leg"], objective, bounds["kt"])
        iterations += end.get("iterations", 0)
        problem.evaluations += end.get("evaluations", 0)
        if "failure" in end:
            failures.append(end["failure"])
        else:
            y = np.log([end[v] for v in vary])
            local.append((y, end["value"], end["active"], end["kkt"]))
            if best is None or end["value"] < best[0]:
                best = (end["value"], y, end["success"], f"along the branch's end: SLSQP: {end['slsqp']}",
                        end["active"], end["kkt"], end["gait"])
    if best is None:  # not infeasible: with a constraint, a start met it (a scan gait, or the least max_floquet's)
        return Design(False, "not_converged", ("every local search left the branch: " if max_floquet is None else
                                               f"no local search ended on the branch with max_floquet <= "
                                               f"{max_floquet:g}: ") + "; ".join(failures),
                      objective=objective, evaluations=problem.evaluations, scan=scan)
    v, y, converged, solver, active, kkt, gait = best
    gait = gait if gait is not None else problem.gait(y)
    ok = converged and kkt <= KKT_TOLERANCE
    message = (f"minimum of {objective} = {v:.6g}{UNITS[objective]} at "
               + ", ".join(f"{k} = {x:.6g}" for k, x in problem.design(y).items())
               + (f"; active: {', '.join(active)}" if active else "; interior")
               + f"; KKT residual {kkt:.2e}; {solver}")
    others = sorted((m for m in local if not np.allclose(m[0], y, rtol=0, atol=1e-6)), key=lambda m: m[1])
    if others:
        message += "; other local minima: " + "; ".join(
            f"{m[1]:.6g} at " + ", ".join(f"{k} = {x:.6g}" for k, x in problem.design(m[0]).items()) for m in others)
    starts_met = [problem.design(c) for c in chosen] + ([{"kt": kt_top, "k_leg": k_leg0}] if along_end else [])
    return Design(ok, "success" if ok else "not_converged", message, problem.design(y), objective, v, gait, active,
                  kkt, iterations, problem.evaluations, starts_met, scan,
                  [{"x": problem.design(m[0]), "value": m[1], "active": m[2], "kkt_residual": m[3]}
                   for m in sorted(local, key=lambda m: m[1])], along_end=along_end)


def _value(params: Parameters, name: str) -> float:
    """A fore/hind value of params (D1, D2: the hip offsets, L1, L2 where unset)."""
    return params.hip_offset(int(name[1])) if name in ("D1", "D2") else float(getattr(params, name))


def _kkt(problem, y, lo, hi, objective, vary, scale, upper_is=None, lower_is=None):
    """(active bounds and constraints, KKT residual): the norm of the objective's gradient less the best
    non-negative combination of the active constraints' gradients (NNLS), in the variables log x and the
    objective divided by its value (dimensionless)."""
    from scipy.optimize import nnls

    values, grads = problem.pieces(y)
    values, grads = values / scale, grads / scale
    n = len(y)
    active, normals = [], []
    for j in range(n):
        if y[j] <= lo[j] + 1e-9:
            what = (lower_is or {}).get(vary[j])
            active.append(f"{vary[j]} at " + (what if what else f"its lower bound {math.exp(lo[j]):.6g}"))
            normals.append(np.eye(n + 1)[j])
        elif y[j] >= hi[j] - 1e-9:
            what = (upper_is or {}).get(vary[j])
            active.append(f"{vary[j]} at " + (what if what else f"its upper bound {math.exp(hi[j]):.6g}"))
            normals.append(-np.eye(n + 1)[j])
    if objective in EPIGRAPHS:  # min t: grad (0, 1); constraints t - piece_k >= 0, active where t = piece_k
        g = np.r_[np.zeros(n), 1.0]
        t = float(np.max(values))
        on = [k for k in range(len(values)) if values[k] >= t * (1 - 1e-6)]
        for k in on:
            if objective == "max_floquet":
                active.append(f"|lambda_{k + 1}| = {values[k] * scale:.6g} is the largest modulus")
            else:
                leg = ("hind", "fore")[k]
                active.append(f"{objective}_{leg} is the larger peak" if len(on) == 1 else
                              f"{objective}_{leg} = the other leg's peak")
            normals.append(np.r_[-grads[k], 1.0])
    else:
        g = np.r_[grads[0], 0.0]
    if problem.max_floquet is not None:  # X - |lambda_i| >= 0, active where |lambda_i| = X
        moduli, dm = problem.floquet_pieces(y)
        for k in np.flatnonzero(moduli >= problem.max_floquet * (1 - FEASIBLE)):
            active.append(f"max_floquet <= {problem.max_floquet:g} (|lambda| = {moduli[k]:.6g})")
            normals.append(np.r_[-dm[k] / problem.max_floquet, 0.0])
    if not normals:
        return active, float(np.linalg.norm(g))
    _, r = nnls(np.array(normals).T, g)
    return active, float(r)
