"""`make compile`: build the most used compiled libraries (bounding.numerics.compiled), over all cores: the
gait models' step kernels and simulations, the flexible body's shooting at 16-128 macro steps (n = 1 at step
levels 0-3, n = 2 at 0-1) and its event step; and store the gaits' shooting graphs by solving them once (the
hop and both bounding cases at k_t = 250 N m/rad, E0 = 300 J, flexible and rigid). Later processes load them
from the cache without calling the compiler; two processes that need one library build it once
(bounding.numerics.compiled's locks)."""
from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor

from bounding.numerics import compiled as CC

CASES = ((0.0, 0.0), (0.5, -0.2), (1.0, -0.4))
# the gait models' step kernels first (the flexible body's takes 10-12 s), built while the flexible body's
# libraries are: every gait's shooting graphs call its model's kernel
TASKS = [("kernel", "flexible")] + [("flexible_shooting", steps) for steps in (16, 32, 64, 128)] + [
    ("kernel", "rigid")] + [("gait", (model, *case)) for model in ("flexible", "rigid") for case in CASES]


def build(task) -> str:
    """One task of TASKS: a flexible body shooting library (and the event step), or a gait solved once
    (its libraries built)."""
    kind, arg = task
    if kind == "kernel":
        from bounding.gait.model import model

        return f"{arg} gait model's step kernel {model(arg).step_kernel().name()}"
    if kind == "flexible_shooting":
        from bounding.flexible import shooting

        shooting.library(arg)
        shooting.event_functions()
        return f"flexible body shooting, {arg} steps"
    from bounding.gait import solve_gait

    model, xdot, thetadot = arg
    gait = solve_gait(250.0, 300.0, xdot, thetadot, model=model, raise_on_failure=False)
    return f"{model} gait ({xdot:g}, {thetadot:g}): {gait.status.label}"


def main():
    t0 = time.perf_counter()
    if not CC.active():
        print("bounding: compilation is off or impossible; nothing to build")
        return
    with ProcessPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        for line in pool.map(build, TASKS):
            print(f"{line} ({time.perf_counter() - t0:.1f} s)")
    libs, graphs = sorted(CC.cache_dir().glob("*.so")), sorted(CC.cache_dir().glob("*.casadi"))
    print(f"{len(libs)} compiled libraries and {len(graphs)} stored graphs in {CC.cache_dir()} "
          f"({time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    main()
