"""`make bench`: times, in one process and on the same orbits, the toolkit and the SciPy baseline.

Not a test: it prints a table of medians and ratios. Goals (issue 3, tightened by issue 9 in the README): one orbit <= 1 ms and >= 50x the
baseline; a Fig. 4 family of 200 k_t values <= 0.3 s; `import bounding` <= 0.5 s.
"""
import math
import statistics
import subprocess
import sys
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


def main():
    t0 = time.perf_counter()
    from bounding import approx as AP
    from bounding.family import family
    from bounding.orbit import solve_orbit

    print(f"{'':<52} {'median':>13} {'vs SciPy':>9}  goal")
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
        row(f"{name} (toolkit, residual {o.residual:.0e})", ours, "<= 1 ms, >= 50x", base)
        row(f"{name} (SciPy baseline, residual {res:.0e})", base)
        print(f"{'':<4}same orbit: |q0 - q0_scipy| = {np.max(np.abs(q0 - o.q0)):.1e}, "
              f"|T - T_scipy| = {abs(T - o.period):.1e} s")
    family(1, energy=300.0, kt_min=50.0, kt_max=1000.0, points=10)
    t_fam = median_time(lambda: family(1, energy=300.0, kt_min=50.0, kt_max=1000.0, points=200), 3)
    row("Fig. 4 family, n=1, E=300 J, 200 k_t in [50, 1000]", t_fam, "<= 300 ms")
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
    row("hopping gait, cold (scan of hops, then shooting)", cold)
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
    print(f"{'':<4}same gait: |u - u_scipy_half| = {np.max(np.abs(u_h - b255.w[:3])):.1e}, "
          f"|T - T_scipy_half| = {abs(T_h - b255.period):.1e} s")
    row("bounding, cold (hops scan, branch from hopping, continuation)", cold)
    near = median_time(lambda: solve_gait(250.0, 300.0, 0.5, -0.2, guess=tuple(guess)), 3)
    row("bounding, from [theta1, gamma1, gamma2] +0.01 (the baseline's guess)", near, "", base)
    row(f"bounding, SciPy fsolve on [theta1, gamma1, gamma2] +0.01 (mismatch {res:.0e})", base)
    print(f"{'':<4}same gait: |u - u_scipy| = {np.max(np.abs(u - bound.w[:3])):.1e}, |T - T_scipy| = {abs(T - bound.period):.1e} s")
    imp = [float(subprocess.run([sys.executable, "-X", "importtime", "-c", "import bounding.orbit"],
                                capture_output=True, text=True).stderr.strip().splitlines()[-1].split("|")[1])
           for _ in range(5)]
    row("import bounding.orbit (cumulative, -X importtime)", statistics.median(imp) / 1e6, "<= 500 ms")
    print(f"(whole benchmark: {time.perf_counter() - t0:.1f} s; first solve of each kind builds its CasADi "
          "functions, excluded above)")


if __name__ == "__main__":
    main()
