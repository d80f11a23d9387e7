"""Branch ends that move with the design (bounding.studies.optimize): the least objective along the end of the
k_t branch as k_leg moves it (along_end), and the ends in k_leg or E0 a local search steps past (shrink,
located_end: the box shrunk towards the confirmed gaits, then the end bracketed by bisection).

Where the peak GRF falls with k_t all the way to the end of the bounding branch (Fig. 7: the hind liftoff
grazes there), the end moves with k_leg, and the search in (k_t, k_leg) steps past it. There the least value
lies on the end's curve, on which the gait is a function of k_leg alone: X = [w, log k_t, log k_leg] solves
the augmented system [G; rows; T_j - tau] = 0 of bounding.gait.curves on the (k_t, k_leg) plane, T_j the
grazing event's crossing rate held at tau, its value at the k_t search's end (END_MARGIN inside the end), so
that every gait on it is a gait of the branch, confirmed by the event-located simulation. The derivative of
the objective along that curve comes from its tangent dX/du (the null vector of the augmented Jacobian,
the implicit function theorem on that system) and the objective's partial derivatives in w and p (the
located peak's, bounding.gait.sensitivity.grf_at; the impulse's quadratures): with them SciPy's SLSQP
minimises over log k_leg within its bounds.
"""
from __future__ import annotations

import math

import numpy as np

from bounding.gait.branch import crossing_rates, grazing_tests
from bounding.gait.curves import curve_problem
from bounding.gait.segments import kt_direction, shooting_sensitivity
from bounding.gait.sensitivity import grf_at
from bounding.numerics.continuation import tangent
from bounding.numerics.curves import Seed, on_level
from bounding.numerics.newton import solve
from bounding.parameters import GAIT_INDEX, INDEX
from bounding.studies.design_problem import OffBranch

STEP = 0.15  # log k_leg: the largest step along the end's curve (a tangent predictor, then Newton at that k_leg)
MIN_STEP = 0.01  # log k_leg: the shortest step before the end's curve is declared lost
KKT_TOLERANCE = 1e-5  # |dF/dlog k_leg| / F at an interior answer; the wrong-way part of it at a bound
END_GAP = 1e-3  # log x: how closely located_end brackets a branch's end in k_leg or E0
GRAZE_CANDIDATES = 2.0  # located_graze tries the events whose crossing rates are within this factor of the least
GRAZE_ITERATIONS = 8  # ... each by Newton from the gait next to the end, given up after this many iterations, or
# after two full Newton steps that have not cut the rate a hundredfold (an event that does not graze there)
MAX_SHRINKS = 8  # a local search's restarts with its box shrunk past a branch's end in k_leg or E0 (shrink)


class EndCurve:
    """The gait on a branch's end at each log k_leg u, its objective and that objective's derivative in u."""

    def __init__(self, top, test: str, objective: str):
        """top: the confirmed gait of the branch next to its end; tau, the crossing rate of its grazing event (the
        transversality test `test`) there, is the curve's level."""
        self.objective, self.level = objective, 0
        X = np.r_[top.w, math.log(top.kt), math.log(top.params.k_leg)]
        system, self.member = curve_problem(Seed("grazing", X, 0, test, top), "k_leg")
        self.tau = tau = float(system(X, 0)[0][-1])  # the defining row: T_j at top

        def shifted(Y, lev):  # the crossing rate held at tau instead of zero
            H, J = system(Y, lev)
            return np.r_[H[:-1], H[-1] - tau], J
        self.system = shifted
        self.known = [(X, top)]  # (X, gait) on the curve
        self.path = []  # the points marched through, without their gaits
        self.evaluations = 0

    def _add(self, X):
        gait = self.member(X, self.level)
        self.evaluations += 1
        if not gait.success or not gait.peaks:
            raise ArithmeticError(f"the gait on the branch's end at k_leg = {math.exp(X[-1]):.6g} N/m, k_t = "
                                  f"{math.exp(X[-2]):.6g} was not confirmed: {gait.message}")
        self.known.append((X, gait))
        return X, gait

    def at(self, u: float):
        """(X, gait) on the curve at u = log k_leg: marched from the nearest point met along the tangent, in
        steps of at most STEP, the gait solved and confirmed at u alone."""
        for X, gait in self.known:
            if X[-1] == u:
                return X, gait
        X = min([k[0] for k in self.known] + self.path, key=lambda Y: abs(Y[-1] - u))
        step = STEP
        while X[-1] != u:
            target = u if abs(u - X[-1]) <= step else X[-1] + math.copysign(step, u - X[-1])
            Y = on_level(self.system, X, X + self._tangent(X) * (target - X[-1]), target, self.level)
            if Y is None:  # a shorter step, down to MIN_STEP
                if step < MIN_STEP:
                    raise ArithmeticError(f"the branch's end was lost between k_leg = {math.exp(X[-1]):.6g} and "
                                          f"{math.exp(target):.6g} N/m")
                step /= 2
                continue
            X = Y
            X[-1] = target  # on_level holds u = target to round-off
            self.path.append(X)
        return self._add(X)

    def _tangent(self, X):
        """dX/du along the curve: the augmented Jacobian's null vector, scaled to du = 1."""
        t = tangent(self.system(X, self.level)[1])
        return t / t[-1]

    def value(self, u: float) -> float:
        return _value(self.at(u)[1], self.objective)

    def gradient(self, u: float) -> float:
        """dF/du along the curve: F_w dw/du + F_log kt dlog kt/du + F_u."""
        X, gait = self.at(u)
        dX = self._tangent(X)
        kt, k_leg = math.exp(X[-2]), math.exp(X[-1])
        e_kt, e_kleg = kt_direction(gait.dynamics), np.zeros(gait.dynamics.np)
        for key in ("k_leg1", "k_leg2") if gait.asymmetric else ("k_leg",):  # both legs' in the asymmetric p
            e_kleg[(GAIT_INDEX if gait.asymmetric else INDEX)[key]] = 1.0
        cond = np.array([gait.E0, gait.xdot, gait.thetadot])
        pieces = []
        for Fw, Fp in _partials(gait, self.objective, cond):
            pieces.append(float(Fw @ dX[:-2] + (Fp @ e_kt) * kt * dX[-2] + (Fp @ e_kleg) * k_leg))
        values = _pieces(gait, self.objective)
        return pieces[int(np.argmax(values))]


def _pieces(gait, objective):
    if objective == "impulse":
        return [gait.impulse["total_vertical"]]
    return list(getattr(gait, objective))


def _value(gait, objective):
    return float(max(_pieces(gait, objective)))


def _partials(gait, objective, cond):
    """(F_w, F_p) of each piece of the objective at the gait (the located peaks of both legs; the impulse)."""
    if objective == "impulse":
        sens = shooting_sensitivity(gait.model, tuple(gait.segments), gait.steps, gait.asymmetric)
        _, _, _, Iw, Ip, _, _ = (np.array(v) for v in sens(gait.w, cond, gait.p))
        rows = [1, 3]  # hind and fore vertical impulses (IMPULSE_NAMES)
        return [(Iw[rows].sum(axis=0), Ip[rows].sum(axis=0))]
    peaks = gait.peaks if objective == "peak_grf" else gait.vertical_peaks
    out = []
    for leg, (_, k, frac) in enumerate(peaks):
        fn = grf_at(gait.model, tuple(gait.segments), gait.steps, k, leg, gait.asymmetric,
                    vertical=objective == "peak_grf_vertical")
        _, Fw, Fp, _ = (np.array(v) for v in fn(gait.w, frac, cond, gait.p))
        out.append((Fw.ravel(), Fp.ravel()))
    return out


def minimise_along_end(top, test, objective, bounds_kleg):
    """The least objective on the branch's end over log k_leg in log(bounds_kleg), from the gait `top` next to
    it (EndCurve): a dict of the design, value, gait, active bounds, KKT residual, iterations and gait
    solves; raises ArithmeticError where the end's curve is lost."""
    from scipy.optimize import minimize

    curve = EndCurve(top, test, objective)
    log_kleg0 = math.log(top.params.k_leg)
    lo, hi = (math.log(b) for b in bounds_kleg)
    scale = curve.value(log_kleg0)
    res = minimize(lambda z: curve.value(float(z[0])) / scale, np.array([log_kleg0]), method="SLSQP",
                   jac=lambda z: np.array([curve.gradient(float(z[0])) / scale]), bounds=[(lo, hi)],
                   options={"ftol": 1e-12, "maxiter": 60})
    u = float(res.x[0])
    X, gait = curve.at(u)
    slope = curve.gradient(u) / scale
    active = []
    if u <= lo + 1e-9:
        active.append(f"k_leg at its lower bound {math.exp(lo):.6g}")
        kkt = max(0.0, -slope)
    elif u >= hi - 1e-9:
        active.append(f"k_leg at its upper bound {math.exp(hi):.6g}")
        kkt = max(0.0, slope)
    else:
        kkt = abs(slope)
    return {"kt": math.exp(X[-2]), "k_leg": math.exp(u), "value": _value(gait, objective), "gait": gait,
            "active": active, "kkt": float(kkt), "iterations": int(res.nit), "evaluations": curve.evaluations,
            "success": bool(res.success) and kkt <= KKT_TOLERANCE, "slsqp": str(res.message)}


def located_end(y, problem, vary, lo, hi, past, lower_ends, upper_ends, box=None) -> bool:
    """Where the answer y sits on a bound that shrink moved, bisect between it and the nearest trial past the
    branch's end (at the other variables' values of y) to END_GAP in log x, and move the bound out to the last
    confirmed gait: True if a bound moved (the search runs again from there). That trial's value is tried first
    at y's other values: where a gait is confirmed there, the end shrink met lies elsewhere (an end in k_t that
    moved with k_leg, say), and the bound goes back to the box's (box = (lo, hi) before any shrink; its
    ends' names with it)."""
    moved = False
    for j, v in enumerate(vary):
        for side, bound in ((0, lo), (1, hi)):
            if (v, side) not in past or abs(y[j] - bound[j]) > 1e-9:
                continue
            good, bad = float(y[j]), past[(v, side)]
            trial = np.array(y, float)
            trial[j] = bad
            try:
                problem.gait(trial, cold=False)
            except OffBranch:
                pass
            else:  # a gait past the recorded end, here: no end between them
                del past[(v, side)]
                if box is not None:
                    bound[j] = box[side][j]
                    (lower_ends if side == 0 else upper_ends)[v] = box[2 + side].get(v)
                    moved = True
                continue
            while abs(bad - good) > END_GAP:
                trial = np.array(y, float)
                trial[j] = 0.5 * (good + bad)
                try:
                    problem.gait(trial, cold=False)
                    good = trial[j]
                except OffBranch:
                    bad = trial[j]
            past[(v, side)] = bad
            trial = np.array(y, float)
            trial[j] = good  # the last confirmed trial: problem.gait's last gait, not solved again
            graze = located_graze(problem.gait(trial), v, min(good, bad) - END_GAP, max(good, bad) + END_GAP)
            (lower_ends if side == 0 else upper_ends)[v] = _end_text(v, side, bad, graze)
            if good != bound[j]:
                bound[j], moved = good, True
    return moved


def _end_text(v, side, bad, graze=None) -> str:
    where = f"no confirmed gait {('below', 'above')[side]} it: at {math.exp(bad):.6g}"
    if graze is not None:
        where = f"{graze[1]} at {v} = {graze[0]:.6g}; {where}"
    return f"the branch's end in {v} ({where})"


def located_graze(gait, v, lo_u, hi_u):
    """(the value of v, k_leg or E0, the event's reason) where one of the gait's touchdowns or liftoffs grazes
    its guard (its crossing rate zero) at the gait's k_t, with log v in [lo_u, hi_u]: Newton on the curve's
    augmented system of bounding.gait.curves on the plane (k_t, v), k_t held; None where no rate's zero is there
    (the end is another: a fold, a phase of zero duration). Only the events whose rates at the gait are within
    GRAZE_CANDIDATES of the least are tried (where one grazes, its rate is the one falling to zero; events that
    the symmetry makes simultaneous graze together), each Newton given up as GRAZE_ITERATIONS says."""
    if not getattr(gait, "found", False):
        return None
    kt = math.log(gait.kt)
    X0 = np.r_[gait.w, kt, math.log(gait.E0 if v == "E0" else gait.params.k_leg)]
    tests, rates = grazing_tests(gait), crossing_rates(gait)
    for k in np.argsort(rates, kind="stable"):
        if not 0 < rates[k] <= GRAZE_CANDIDATES * rates.min():
            break
        test = tests[k]
        system, _ = curve_problem(Seed("grazing", X0, 0, test.name, gait), v)

        def evaluate(X, system=system):
            H, J = system(X, 0)
            return np.r_[H, X[-2] - kt], np.vstack([J, np.eye(X.size)[-2]]), None
        try:
            sol = solve(evaluate, X0, tol=1e-10, max_iter=GRAZE_ITERATIONS, give_up=(2, 1e-2 * rates[k]),
                        backtrack=False)
        except (ArithmeticError, ValueError):
            continue
        if sol.converged and lo_u <= sol.x[-1] <= hi_u:
            return math.exp(sol.x[-1]), test.reason.rsplit(": the phase sequence", 1)[0]
    return None


def shrink(exc, problem, vary, lo, hi, lower_ends, upper_ends, past) -> bool:
    """Where a local search stepped past the branch's end in k_leg or E0 (exc.y, no confirmed gait there), move
    that bound (lo, hi in log x, in place) halfway to the nearest confirmed gait's value, naming it as the
    branch's end; False where no such variable moved (the search cannot be kept on the branch this way)."""
    if exc.y is None:
        return False
    near = min(problem.known, key=lambda k: float(np.linalg.norm(k[0] - exc.y)))[0]
    moved = False
    for j, v in enumerate(vary):
        if v not in ("k_leg", "E0") or abs(exc.y[j] - near[j]) < 1e-9:
            continue
        mid = 0.5 * (exc.y[j] + near[j])
        side = 0 if exc.y[j] < near[j] else 1
        if (mid > lo[j]) if side == 0 else (mid < hi[j]):
            (lo if side == 0 else hi)[j], moved = mid, True
            (lower_ends if side == 0 else upper_ends)[v] = _end_text(v, side, exc.y[j])
            past[(v, side)] = exc.y[j] if (v, side) not in past else (
                max(past[(v, side)], exc.y[j]) if side == 0 else min(past[(v, side)], exc.y[j]))
    return moved


def along_end(end, problem, vary, kt_top, k_leg0, bounds_kleg, objective, kt_bounds) -> dict:
    """The least objective along the branch's end (`end`, the grazing the k_t scan located at k_leg0) as k_leg
    moves it, the crossing rate held at its value at kt_top (the k_t search's END_MARGIN inside); {"failure":
    why} where the end's curve was lost or its least leaves the k_t bounds."""
    test = end["test"].split(",")[0].strip()
    try:
        top = problem.gait(np.log([kt_top if v == "kt" else k_leg0 for v in vary]))
        out = minimise_along_end(top, test, objective, bounds_kleg)
    except (OffBranch, ArithmeticError, ValueError) as exc:  # ValueError: top's sequence lacks the event
        return {"failure": f"along the branch's end: {exc}"}
    if not kt_bounds[0] <= out["kt"] <= kt_bounds[1]:
        return {"failure": f"along the branch's end: its least at k_leg = {out['k_leg']:.6g} lies at k_t = "
                           f"{out['kt']:.6g}, outside the bounds of k_t", "iterations": out["iterations"]}
    event = test.split("_", 2)[2].replace("_", " ")
    out["active"] = [f"kt at the branch's end (the {event} grazes; there at k_leg = {out['k_leg']:.6g}: k_t = "
                     f"{out['kt']:.6g})", *out["active"]]
    return out
