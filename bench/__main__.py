"""`make bench`: times, in one process and on the same orbits, the toolkit and the SciPy baseline.

Not a test: it prints a table of medians and ratios, then the speed goals with what was measured, met or
not, and where the time of each goal not met goes (its hot functions timed alone). The first solve of
each kind builds or loads its compiled functions and is excluded; first-use compilation is measured in a
separate process with an empty cache.
"""
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from bench import baseline as B


def median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def row(name, t, goal="", base=None):
    ratio = f"{base / t:8.1f}x" if base else " " * 9
    print(f"{name:<52} {t * 1e3:10.3f} ms {ratio}  {goal}")


class _Tee:
    """stdout, kept as well: the run's own output becomes docs/performance.md."""

    def __init__(self, out):
        self.out, self.lines = out, []

    def write(self, text):
        self.lines.append(text)
        return self.out.write(text)

    def flush(self):
        self.out.flush()


def write_page(text: str, seconds: float):
    """docs/performance.md from this run: the machine, the table, the goals and where the time goes."""
    import pathlib
    import platform

    import casadi
    import scipy

    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")),
               platform.processor()) if os.path.exists("/proc/cpuinfo") else platform.processor()
    page = (f"# Performance\n\nWritten by `make bench` from its own run ({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
            f"{seconds:.0f} s): the toolkit against the strongest plain SciPy formulation of the same problem, in one "
            "process; medians; ratios are SciPy's time over the toolkit's. Each goal not met says where its time "
            "goes (its compiled calls counted and timed).\n\n"
            f"Machine: {os.cpu_count()} cores, {cpu}; Python {platform.python_version()}, CasADi {casadi.__version__}, "
            f"NumPy {np.__version__}, SciPy {scipy.__version__}.\n\n```text\n{text.rstrip()}\n```\n")
    path = pathlib.Path(__file__).resolve().parent.parent / "docs" / "performance.md"
    tmp = path.with_suffix(".md.tmp")
    tmp.write_text(page)
    os.replace(tmp, path)  # atomic: an interrupted bench leaves the previous page
    print(f"wrote {path}")


def main():
    tee = _Tee(sys.stdout)
    sys.stdout = tee
    try:
        seconds = _run()
    finally:
        sys.stdout = tee.out
    write_page("".join(tee.lines), seconds)


def _run() -> float:
    t0 = time.perf_counter()
    from bounding.flexible import approx as AP
    from bounding.flexible.family import family
    from bounding.flexible.orbit import solve_orbit

    print(f"{'':<52} {'median':>13} {'vs SciPy':>9}  goal")
    got = {}
    cases = [("orbit k_t=500 n=1 phi=pi/2", dict(kt=500.0, phi=math.pi / 2)),
             ("orbit k_t=200 n=1 E=300 J", dict(kt=200.0, energy=300.0))]
    for name, kw in cases:
        kt = kw["kt"]
        anchor = {k: v for k, v in kw.items() if k != "kt"}
        solve_orbit(kt, 1, **anchor)  # build the CasADi functions once (reported below)
        ours = median_time(lambda: solve_orbit(kt, 1, **anchor), 50)
        o = solve_orbit(kt, 1, **anchor)
        a = AP.approx(kt, 1, o.phi)
        guess = a.q0
        if "phi" in anchor:
            run = lambda: B.orbit_at_phi(kt, anchor["phi"], guess, 3 * a.period)  # noqa: E731
        else:
            run = lambda: B.orbit_at_energy(kt, anchor["energy"], guess, 3 * a.period)  # noqa: E731
        q0, T, res = run()
        base = median_time(run, 5)
        row(f"{name} (toolkit, residual {o.residual:.0e})", ours, "<= 0.3 ms, >= 200x", base)
        got.setdefault("orbit", (ours, base / ours, o))
        row(f"{name} (SciPy baseline, residual {res:.0e})", base)
        print(f"{'':<4}same orbit: |q0 - q0_scipy| = {np.max(np.abs(q0 - o.q0)):.1e}, "
              f"|T - T_scipy| = {abs(T - o.period):.1e} s")
    family(1, energy=300.0, kt_min=50.0, kt_max=1000.0, points=10)
    t_fam = median_time(lambda: family(1, energy=300.0, kt_min=50.0, kt_max=1000.0, points=200), 3)
    row("Fig. 4 family, n=1, E=300 J, 200 k_t in [50, 1000]", t_fam, "<= 80 ms")
    got["family"] = t_fam
    from bench import gait_baseline as GB
    from bounding.gait import solve_gait
    from bounding.gait.starts import clear_cache
    from bounding.parameters import PAPER

    def cold_gait(*args):  # a cold start is cached per process: time it from nothing
        clear_cache()
        return solve_gait(*args)

    hop = solve_gait(250.0, 300.0, 0.0, 0.0)
    cold = median_time(lambda: cold_gait(250.0, 300.0, 0.0, 0.0), 3)
    warm = median_time(lambda: solve_gait(255.0, 300.0, 0.0, 0.0, guess=hop), 5)
    guess = hop.w[0] + 0.01
    th1, T, res = GB.hop(250.0, 300.0, guess, PAPER)
    base = median_time(lambda: GB.hop(250.0, 300.0, guess, PAPER), 2)
    half = median_time(lambda: GB.hop_half(255.0, 300.0, hop.w[0], PAPER), 3)
    th_h, T_h = GB.hop_half(255.0, 300.0, hop.w[0], PAPER)
    g255 = solve_gait(255.0, 300.0, 0.0, 0.0, guess=hop)
    row(f"hopping gait k_t=250 E0=300, warm (residual {hop.residual:.0e})", warm, "<= 20 ms, >= 20x", base)
    row("hopping gait, SciPy R-symmetric half cycle, warm 250 -> 255", half, "(the strongest SciPy)")
    row("hopping gait, warm: toolkit against the half-cycle SciPy", warm, ">= 8x", half)
    print(f"{'':<4}same gait: |theta1 - theta1_scipy_half| = {abs(th_h - g255.w[0]):.1e}, "
          f"|T - T_scipy_half| = {abs(T_h - g255.period):.1e} s")
    row("hopping gait, cold (scan of hops, then shooting)", cold, "<= 1 s")
    got["cold_hop"] = cold
    row(f"hopping gait, SciPy baseline from theta1 +0.01 (apex mismatch {res:.0e})", base)
    print(f"{'':<4}same gait: |theta1 - theta1_scipy| = {abs(th1 - hop.w[0]):.1e}, |T - T_scipy| = {abs(T - hop.period):.1e} s")
    bound = solve_gait(250.0, 300.0, 0.5, -0.2)
    cold = median_time(lambda: cold_gait(250.0, 300.0, 0.5, -0.2), 1)
    warm = median_time(lambda: solve_gait(255.0, 300.0, 0.5, -0.2, guess=bound), 3)
    guess = bound.w[:3] + 0.01
    u, T, res = GB.bound(250.0, 300.0, 0.5, -0.2, guess, PAPER)
    base = median_time(lambda: GB.bound(250.0, 300.0, 0.5, -0.2, guess, PAPER), 1)
    half = median_time(lambda: GB.bound_half(255.0, 300.0, 0.5, -0.2, bound.w[:3], PAPER), 3)
    u_h, T_h = GB.bound_half(255.0, 300.0, 0.5, -0.2, bound.w[:3], PAPER)
    b255 = solve_gait(255.0, 300.0, 0.5, -0.2, guess=bound)
    row(f"bounding (0.5 m/s, -0.2 rad/s), warm (residual {bound.residual:.0e})", warm, "<= 20 ms, >= 20x", base)
    row("bounding, SciPy R-symmetric half cycle, warm 250 -> 255", half, "(the strongest SciPy)")
    row("bounding, warm: toolkit against the half-cycle SciPy", warm, ">= 8x", half)
    got["warm_bound"] = (warm, half / warm, bound)
    print(f"{'':<4}same gait: |u - u_scipy_half| = {np.max(np.abs(u_h - b255.w[:3])):.1e}, "
          f"|T - T_scipy_half| = {abs(T_h - b255.period):.1e} s")
    row("bounding, cold (hops scan, branch from hopping, continuation)", cold, "<= 1 s")
    got["cold_bound"] = cold
    near = median_time(lambda: solve_gait(250.0, 300.0, 0.5, -0.2, guess=tuple(guess)), 3)
    row("bounding, from [theta1, gamma1, gamma2] +0.01 (the baseline's guess)", near, "", base)
    row(f"bounding, SciPy fsolve on [theta1, gamma1, gamma2] +0.01 (mismatch {res:.0e})", base)
    print(f"{'':<4}same gait: |u - u_scipy| = {np.max(np.abs(u - bound.w[:3])):.1e}, |T - T_scipy| = {abs(T - bound.period):.1e} s")
    imp = [float(subprocess.run([sys.executable, "-X", "importtime", "-c", "import bounding.flexible.orbit"],
                                capture_output=True, text=True).stderr.strip().splitlines()[-1].split("|")[1])
           for _ in range(5)]
    row("import bounding.flexible.orbit (cumulative, -X importtime)", statistics.median(imp) / 1e6, "<= 500 ms")
    from bounding.gait import gait_family

    gait_family(300.0, 0.5, -0.2, kt_min=200.0, kt_max=300.0, points=11)  # its phase sequences' functions once
    t_gf = median_time(lambda: gait_family(300.0, 0.5, -0.2, kt_min=200.0, kt_max=300.0, points=11), 3) / 11
    row("gait family (0.5 m/s, -0.2 rad/s), 11 k_t in [200, 300], per point", t_gf, "<= 20 ms")
    got["gait_family"] = t_gf
    got["all"] = every_gait_at_a_point()
    got["curves"] = curves_against_bisection()
    got["optimize"] = optimize_against_finite_differences()
    got["optimize_more"] = optimize_designs()
    got["compile"] = first_use_compilation()
    goals(got)
    print(f"(whole benchmark: {time.perf_counter() - t0:.1f} s; first solve of each kind builds its CasADi "
          "functions, excluded above)")
    return time.perf_counter() - t0


def every_gait_at_a_point() -> float:
    """`bounding gait --all` (solve_gaits) at the paper's three cases at k_t = 250, E0 = 300 J, each timed once
    after a first call (which builds the functions of the phase sequences it meets); then its shots alone on
    the first three starts it shoots, against the strongest plain SciPy formulation refining the same starts:
    fsolve on the R-symmetric half cycle (solve_ivp, DOP853), at most 60 evaluations a start (the toolkit's
    shots stop at 12 Levenberg-Marquardt iterations, or after 5 above 0.5). --all runs its simulations and
    shots over every core; the same search in one process is timed too. Returns the slowest case's --all
    time."""
    from bench import gait_baseline as GB
    from bounding.gait.multistart import _candidates, _shot, chosen_starts, solve_gaits
    from bounding.numerics.pool import cores
    from bounding.parameters import PAPER

    worst = 0.0
    for xdot, thetadot, name in ((0.0, 0.0, "hop"), (0.5, -0.2, "case 2"), (1.0, -0.4, "case 3")):
        gaits = solve_gaits(250.0, 300.0, xdot, thetadot)
        t = median_time(lambda: solve_gaits(250.0, 300.0, xdot, thetadot), 1)
        row(f"gait --all, {name} (k_t 250, E0 300): {len(gaits)} found, {gaits.search['shot']} shot, "
            f"{cores()} cores", t, "<= 2 s")
        row("  the same in one process", median_time(lambda: solve_gaits(250.0, 300.0, xdot, thetadot, workers=1), 1))
        worst = max(worst, t)
        if not (xdot or thetadot):
            continue  # the half-cycle SciPy baseline is for bounding (the hop's has one unknown)
        starts = chosen_starts(_candidates(250.0, 300.0, xdot, thetadot, PAPER, "flexible", 5, None), limit=3)

        def ours():
            for guess in starts:
                _shot((guess, 250.0, 300.0, xdot, thetadot, PAPER, "flexible"))

        def scipy_shots():
            import warnings

            for guess in starts:
                try:
                    with warnings.catch_warnings():  # fsolve's word for a start it cannot follow
                        warnings.simplefilter("ignore", RuntimeWarning)
                        GB.bound_half(250.0, 300.0, xdot, thetadot, np.array(guess), PAPER, maxfev=60)
                except Exception:  # noqa: BLE001 - a start SciPy cannot follow is a start it lost
                    pass
        row(f"  its first {len(starts)} shots, toolkit", median_time(ours, 1), "", median_time(scipy_shots, 1))
    return worst


def curves_against_bisection() -> float:
    """Fig. B1's curves: (a) case 3's grazing edge over E0 in [250, 450] J (gait_curves, one seed) against the
    plain way to the same edge, an atlas row of 8 k_t a energy (gait_family's members only) and bisection
    in k_t on `success` between its last gait and the next grid point, each trial one warm shooting from the
    last gait (shoot: no cold restart where it fails), to the curve's 1e-6,
    at three of the curve's energies (the baseline's time scaled to all of them); (b) the three cases'
    Fig. B1 curves over (k_t, E0) as `bounding curves` computes them (existence_figure.curves_task): each
    panel in this process and its pool's workers over the cores. Returns (b)'s seconds."""
    from bounding.gait import gait_family
    from bounding.gait.curves import gait_curves
    from bounding.gait.shooting import shoot
    from bounding.parameters import PAPER
    from bounding.studies import existence_figure as EF

    t0 = time.perf_counter()
    (edge,) = gait_curves(kt=EF.KT, over="E0", span=EF.E0_SPAN, xdot=1.0, thetadot=-0.4, kinds=("grazing",), seeds=1)
    ours = time.perf_counter() - t0
    energies = [p["E0"] for p in edge.points]
    sample = energies[1::max(1, len(energies) // 3)][:3]
    t0, worst = time.perf_counter(), 0.0
    for E0 in sample:
        row_ = gait_family(E0, 1.0, -0.4, kt_min=EF.KT[0], kt_max=EF.KT[1], points=8, floquet_crossings=False)
        last = max((g for g in row_.members if g.success), key=lambda g: g.kt)
        lo, hi, g = last.kt, min(g.kt for g in row_.members if g.kt > last.kt), last
        while hi / lo - 1 > 1e-6:
            mid = math.sqrt(lo * hi)
            trial = shoot(mid, E0, 1.0, -0.4, params=PAPER, model="flexible", guess=g)
            lo, hi, g = (mid, hi, trial) if trial.success else (lo, mid, g)
        (kt,) = edge.at(E0)
        worst = max(worst, abs(lo - kt) / kt)
    base = (time.perf_counter() - t0) / len(sample) * len(energies)
    row(f"case 3's grazing edge, {len(energies)} energies (curve; vs bisection on an atlas)", ours, "", base)
    print(f"{'':<4}same edge: |k_t(bisection) - k_t(curve)| / k_t <= {worst:.1e} at {len(sample)} energies")
    t0 = time.perf_counter()
    for title, over, fixed in EF.PANELS[:3]:
        out = EF.curves_task(over, PAPER, **fixed)
        row(f"  Fig. B1 {title.split(':')[0]}: {len(out['curves'])} curves", out["seconds"])
    return time.perf_counter() - t0


def optimize_against_finite_differences() -> float:
    """bounding optimize --objective max_floquet, case 2 at 300 J over k_t in [50, 1000] (its least is interior,
    at 323.0), against the plain way: the same scan along the branch, then SciPy's minimize (SLSQP) from the
    scan's best k_t with finite-difference gradients of the same objective, each evaluation a gait solved warm
    from the last one (solve_gait), in the same process. Returns the toolkit's seconds."""
    from scipy.optimize import minimize

    import bounding as bd
    from bounding.gait import gait_family, solve_gait

    t0 = time.perf_counter()
    design = bd.optimize(E0=300, xdot=0.5, thetadot=-0.2, vary="kt", bounds={"kt": (50, 1000)}, objective="max_floquet")
    ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    fam = gait_family(300.0, 0.5, -0.2, kt_min=50.0, kt_max=1000.0, points=12, floquet_crossings=False)
    found = [g for g in fam.members if g.success]
    last = {"gait": min(found, key=lambda g: g.largest_floquet_modulus)}
    evaluations = [0]

    def f(y):
        evaluations[0] += 1
        last["gait"] = solve_gait(math.exp(y[0]), 300.0, 0.5, -0.2, guess=last["gait"], raise_on_failure=False)
        return last["gait"].largest_floquet_modulus if last["gait"].success else 10.0

    res = minimize(f, [math.log(last["gait"].kt)], method="SLSQP", bounds=[(math.log(50.0), math.log(found[-1].kt))],
                   options={"ftol": 1e-12, "maxiter": 60})
    base = time.perf_counter() - t0
    row(f"optimize max_floquet, case 2, 300 J (k_t {design.x['kt']:.6g}; vs SciPy SLSQP, FD)", ours, "<= 10 s", base)
    row(f"  SciPy SLSQP, finite differences: k_t {math.exp(res.x[0]):.6g}, {evaluations[0]} gait solves", base)
    print(f"{'':<4}same optimum: |k_t - k_t_scipy| / k_t = {abs(math.exp(res.x[0]) - design.x['kt']) / design.x['kt']:.1e}, "
          f"max_floquet {design.value:.8f} against {res.fun:.8f}; KKT residual {design.kkt_residual:.1e}")
    return ours


def optimize_designs() -> float:
    """The optimiser's slowest problems of the README's table and docs/models.md: the fore mass m2 in [14, 18.4]
    kg that minimises max_floquet (case 2, k_t 250, 300 J), and k_t, k_leg free for the least peak GRF (cases 2
    and 3, 400 J; each least lies on the branch's end that k_leg moves). No plain baseline: SciPy's SLSQP with
    finite-difference gradients from the same start, each evaluation a gait solved warm from the last, steps past
    the branch's ends, where the solves fail or the homotopy in p stalls (it ran over 10 minutes on the first
    problem without finishing). Returns the slowest of their times."""
    import bounding as bd

    problems = (("m2 (max_floquet, case 2, k_t 250, 300 J)", dict(E0=300, xdot=0.5, thetadot=-0.2, vary="m2",
                 bounds={"m2": (14.0, 18.4)}, objective="max_floquet")),
                ("k_t, k_leg (peak GRF, case 2, 400 J)", dict(E0=400, xdot=0.5, thetadot=-0.2, vary=("kt", "k_leg"))),
                ("k_t, k_leg (peak GRF, case 3, 400 J)", dict(E0=400, xdot=1.0, thetadot=-0.4, vary=("kt", "k_leg"))))
    worst = 0.0
    for name, kw in problems:
        t0 = time.perf_counter()
        design = bd.optimize(**kw)
        ours = time.perf_counter() - t0
        worst = max(worst, ours)
        row(f"optimize {name}", ours, "<= 10 s")
        print(f"{'':<4}" + ", ".join(f"{k} {x:.6g}" for k, x in design.x.items())
              + f": {design.value:.6g} ({design.evaluations} gait solves; {design.status})")
    return worst


def first_use_compilation() -> float:
    """Seconds of `make compile` (bounding.cli.precompile: the most used libraries and graphs) into an empty cache."""
    with tempfile.TemporaryDirectory() as cache:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "bounding.cli.precompile"], env=os.environ | {"BOUNDING_CACHE": cache},
                       check=True, capture_output=True)
        return time.perf_counter() - t0


def where_time_goes(fn, repeat=1) -> str:
    """`repeat` runs of fn with every compiled call (bounding.numerics.buffered) counted and timed: per run, the five
    that take the most, as calls x mean time, and what it spends outside them (Python, NumPy)."""
    from bounding.numerics import buffered as BF

    calls, spent, names, plain = {}, {}, {}, BF.Buffered.__call__

    def timed(self, *args):
        t = time.perf_counter()
        try:
            return plain(self, *args)
        finally:
            dt = time.perf_counter() - t
            name = names.get(id(self)) or names.setdefault(id(self), self.fn.name())
            calls[name] = calls.get(name, 0) + 1
            spent[name] = spent.get(name, 0.0) + dt

    BF.Buffered.__call__ = timed
    try:
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn()
        total = (time.perf_counter() - t0) / repeat
    finally:
        BF.Buffered.__call__ = plain
    calls = {name: c / repeat for name, c in calls.items()}
    spent = {name: t / repeat for name, t in spent.items()}
    top = sorted(spent, key=spent.get, reverse=True)
    parts = [f"{name} {calls[name]:.3g} x {spent[name] / calls[name] * 1e6:.0f} us" for name in top[:5]]
    rest = sum(spent[name] for name in top[5:])
    return (f"in one run of {_ms(total)}: compiled calls {', '.join(parts)}" + (f", others {_ms(rest)}" if rest else "")
            + f"; outside them (Python, NumPy) {_ms(total - sum(spent.values()))}")


def _ms(seconds: float) -> str:
    return f"{seconds * 1e3:.2f} ms" if seconds < 0.1 else f"{seconds:.2f} s"


def goals(got):
    """The speed goals: measured, met or not, and (where not) the hot functions that take the time."""
    from bounding.flexible.family import family
    from bounding.gait import gait_family, solve_gait
    from bounding.flexible.orbit import solve_orbit

    t_orbit, r_orbit, o = got["orbit"]
    warm, r_bound, b = got["warm_bound"]
    rows = [
        ("one orbit, Python API, warm process", f"{t_orbit * 1e3:.2f} ms, {r_orbit:.0f}x",
         "<= 0.3 ms, >= 200x", t_orbit <= 3e-4 and r_orbit >= 200,
         where_time_goes(lambda: solve_orbit(o.kt, o.n, phi=o.anchor_value), repeat=50)
         + " (shooting: 16 order-12 steps, 592 right-hand sides with 3 AD directions an evaluation)"),
        ("Fig. 4 family, 200 orbits", f"{got['family']:.3f} s", "<= 0.08 s", got["family"] <= 0.08,
         where_time_goes(lambda: family(1, energy=300.0, kt_min=50.0, kt_max=1000.0, points=200))
         + " (continuation_*: the correctors and special points; newton_*, check_*, steps and local: each "
         "member's solve and confirmation)"),
        ("bounding gait, warm from a neighbour", f"{warm * 1e3:.1f} ms, {r_bound:.1f}x the half-cycle SciPy",
         "<= 20 ms, >= 8x", warm <= 0.02 and r_bound >= 8,
         where_time_goes(lambda: solve_gait(255.0, 300.0, 0.5, -0.2, guess=b), repeat=3) + " (half_cycle_jacobian: "
         "the half cycle's Newton; gait_poincare: the Floquet multipliers; advance and step: the confirmation)"),
        ("bounding gait-family, per point", f"{got['gait_family'] * 1e3:.0f} ms", "<= 20 ms",
         got["gait_family"] <= 0.02,
         where_time_goes(lambda: gait_family(300.0, 0.5, -0.2, kt_min=200.0, kt_max=300.0, points=11))
         + " (gait_shooting: the branch's full-cycle shooting; gait_poincare: Floquet multipliers)"),
        ("cold gait (no guess): hop / bounding", f"{got['cold_hop']:.2f} / {got['cold_bound']:.2f} s", "<= 1 s",
         max(got["cold_hop"], got["cold_bound"]) <= 1.0,
         "bounding: the hop scan, the branch point on the hopping family and the continuation to the requested "
         "speed, each a sequence of warm solves"),
        ("bounding gait --all, the paper's three cases (slowest)", f"{got['all']:.2f} s", "<= 2 s",
         got["all"] <= 2.0, "the grid's 75 event-located simulations (about 12 ms each) and the shots from the "
         "closest returns (warm full-cycle shooting, 0.1-0.9 s where a start converges slowly or not at all)"),
        ("Fig. B1's curves, the three cases over (k_t, E0)", f"{got['curves']:.0f} s", "<= 60 s",
         got["curves"] <= 60, "over both cores: the three seed families side by side, then the curves of different "
         "kinds; each curve point's corrector (the shooting and, for a Floquet curve, the defining row's "
         "forward-difference gradient, a Floquet matrix an unknown) and its member confirmed; the longest "
         "chain a panel's -1 curves, traced one after the other"),
        ("optimize, one parameter (max_floquet, case 2, 300 J)", f"{got['optimize']:.1f} s", "<= 10 s",
         got["optimize"] <= 10, "the scan along the branch (a gait family of 12 k_t), then each SLSQP step's gait "
         "solve, its IFT tangent and the Poincare blocks either side of it"),
        ("optimize, the slowest (m2; k_t and k_leg, 400 J)", f"{got['optimize_more']:.1f} s", "<= 10 s",
         got["optimize_more"] <= 10, "m2: the branch along m2 to its fold (pseudo-arclength steps that shorten "
         "in s as the branch turns), then SLSQP's trials at the max_floquet kink, each a homotopy in p; k_t, k_leg: "
         "the scan in k_t (its cold start 2 s), the local searches from the scan's interior minima to the end, "
         "and the march along the end (case 3: 120 gait solves)"),
        ("first-use compilation, all models (make compile)", f"{got['compile']:.1f} s", "<= 30 s in all, then 0",
         got["compile"] <= 30, "the kernels, simulations and flexible body libraries over the cores"),
        ("make paper", "not timed here", "<= 60 s", None,
         "it prints its own total"),
    ]
    print("\nThe speed goals (this run):")
    for what, measured, goal, met, cause in rows:
        verdict = "met" if met else ("see make paper" if met is None else "NOT MET")
        print(f"  {what:<50} {measured:<38} goal {goal:<22} {verdict}")
        if not met:
            print(f"      where the time goes: {cause}")


if __name__ == "__main__":
    main()
